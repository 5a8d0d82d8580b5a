// link: see link.h.
#include "link.h"

#include <string.h>

#include "mavlink_bridge.h"
#include "uart.h"

mavlink_system_t mavlink_system = {ROV_SYSID, ROV_COMPID};

// uart's rings, checked against the link's numbers.
// Transmit: one cycle of the slowest line (230 bytes at 115200), so queuing a
// cycle's frames never waits while the line keeps up (about 65 bytes a cycle
// on average; the 1 Hz report's burst of about 230 bytes may wait for its
// last frames: tx_waits, reported as TX_WAIT). A faster line drains it sooner.
static_assert(UART_TX_CAPACITY >= 115200UL / LINK_BITS_PER_BYTE / LINK_SAMPLE_HZ,
              "TX ring smaller than one cycle of a 115200 line");
// Receive: what arrives during the longest pass of the loop must fit. A
// line running flat out brings 32 bytes at 115200 and 135 at 500000 in
// 2.7 ms; the topside sends at most a command and a heartbeat per cycle
// (RC_CHANNELS_OVERRIDE and HEARTBEAT at their full length: 71 bytes).
constexpr uint32_t RX_LINE_BYTES = LINK_BYTES_PER_S * LINK_LONGEST_PASS_US / 1000000UL;
constexpr uint32_t RX_TOPSIDE_BYTES =
    MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE_LEN + MAVLINK_MSG_ID_HEARTBEAT_LEN +
    2 * MAVLINK_NUM_NON_PAYLOAD_BYTES;
static_assert(UART_RX_CAPACITY >= (RX_LINE_BYTES < RX_TOPSIDE_BYTES ? RX_LINE_BYTES : RX_TOPSIDE_BYTES),
              "RX ring smaller than what a pass of the loop can bring");

// The messages the board takes (sorted by id): the CRC table the parser
// checks frames with. Every other message is counted as unknown.
static const mavlink_msg_entry_t RX_MESSAGES[] = {
    {MAVLINK_MSG_ID_HEARTBEAT, MAVLINK_MSG_ID_HEARTBEAT_CRC,
     MAVLINK_MSG_ID_HEARTBEAT_MIN_LEN, MAVLINK_MSG_ID_HEARTBEAT_LEN, 0, 0, 0},
    {MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE, MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE_CRC,
     MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE_MIN_LEN,
     MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE_LEN, 3, 16, 17},
};

static inline const mavlink_msg_entry_t *mavlink_get_msg_entry(uint32_t msgid) {
  for (uint8_t i = 0; i < sizeof(RX_MESSAGES) / sizeof(RX_MESSAGES[0]); i++)
    if (RX_MESSAGES[i].msgid == msgid) return &RX_MESSAGES[i];
  return nullptr;
}

namespace {
LinkCounters counters;
mavlink_message_t rx_msg;
mavlink_status_t rx_status;
const mavlink_channel_t CH = MAVLINK_COMM_0;

// The vehicle's component on the topside (MAV_COMP_ID_AUTOPILOT1): the only
// sender whose thruster commands the board obeys.
const uint8_t VEHICLE_COMPID = 1;

void handle(const mavlink_message_t &m, uint32_t now_ms) {
  if (m.msgid != MAVLINK_MSG_ID_RC_CHANNELS_OVERRIDE) return;
  // Only from the vehicle: a ground station's frame that reached the line
  // (a router forwarding it, a second client on the port) must not drive the
  // thrusters past the vehicle's arming, failsafes and limits.
  if (m.sysid != mavlink_system.sysid || m.compid != VEHICLE_COMPID) {
    counters.refused++;
    return;
  }
  mavlink_rc_channels_override_t o;
  mavlink_msg_rc_channels_override_decode(&m, &o);
  // Only commands for this board: a ground station's override meant for the
  // autopilot (component 1) must not reach the thrusters.
  if (o.target_system != mavlink_system.sysid ||
      o.target_component != mavlink_system.compid)
    return;
  const uint16_t pulses[OUTPUT_CHANNELS] = {o.chan1_raw, o.chan2_raw,
                                            o.chan3_raw, o.chan4_raw};
  outputs_command(pulses, now_ms);
}
}  // namespace

void link_write_bytes(const uint8_t *buf, uint16_t len) { uart_write(buf, len); }

void link_begin() { uart_begin(); }

void link_poll(uint32_t now_ms) {
  int16_t c;
  while ((c = uart_read()) >= 0) {
    uint8_t r = mavlink_frame_char(CH, (uint8_t)c, &rx_msg, &rx_status);
    if (r == MAVLINK_FRAMING_OK) {
      counters.frames_in++;
      handle(rx_msg, now_ms);
    } else if (r == MAVLINK_FRAMING_BAD_CRC) {
      if (mavlink_get_msg_entry(mavlink_get_channel_buffer(CH)->msgid))
        counters.bad_frames++;
      else
        counters.unknown++;
    }
  }
}

const LinkCounters &link_counters() {
  UartCounters u = uart_counters();
  counters.overruns = u.rx_dropped + u.rx_overruns;
  counters.tx_waits = u.tx_waits;
  return counters;
}

void link_send_heartbeat(bool healthy) {
  mavlink_msg_heartbeat_send(CH, MAV_TYPE_ONBOARD_CONTROLLER,
                             MAV_AUTOPILOT_INVALID, 0, 0,
                             healthy ? MAV_STATE_ACTIVE : MAV_STATE_CRITICAL);
}

void link_send_sample(const uint16_t applied_us[OUTPUT_CHANNELS],
                      uint32_t applied_at_us, const ImuSample &s,
                      uint32_t sample_ms) {
  mavlink_msg_servo_output_raw_send(CH, applied_at_us, 0, applied_us[0],
                                    applied_us[1], applied_us[2], applied_us[3],
                                    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
  mavlink_msg_scaled_imu_send(CH, sample_ms, s.acc_mg[0], s.acc_mg[1],
                              s.acc_mg[2], s.gyro_mrad_s[0], s.gyro_mrad_s[1],
                              s.gyro_mrad_s[2], s.mag_mgauss[0], s.mag_mgauss[1],
                              s.mag_mgauss[2], s.temp_cdeg);
}

void link_send_power(const AnalogReadings &a) {
  uint16_t flags = MAV_POWER_STATUS_BRICK_VALID;
  if (a.supply_mv > 0) flags |= MAV_POWER_STATUS_SERVO_VALID;
  mavlink_msg_power_status_send(CH, a.vcc_mv, a.supply_mv, flags);
}

void link_send_sys_status(const ImuHealth &h, const DepthHealth &d,
                          uint16_t supply_mv, uint16_t load_permille) {
  const uint32_t motion = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL;
  const uint32_t mag = MAV_SYS_STATUS_SENSOR_3D_MAG;
  const uint32_t baro = MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
  // Present: found now (a chip that stopped answering is not); enabled:
  // what the board uses (no compass on an MPU-6500); health: working now
  // (the magnetometer's data fresh, without overflow or overrun).
  bool found = h.fault == IMU_OK || h.fault == IMU_STARTING || h.fault == IMU_CONFIG_LOST;
  uint32_t present = (found ? motion : 0) | (h.mag_present ? mag : 0);
  uint32_t enabled = motion | (h.has_mag || h.who_am_i == 0 ? mag : 0);
  uint32_t health = (h.motion_ok ? motion : 0) | (h.mag_ok ? mag : 0);
  // The depth sensor: present once it answers (a bad PROM too), enabled
  // when built in, healthy while its readings come.
  if (d.fault != DEPTH_DISABLED) enabled |= baro;
  if (d.fault == DEPTH_OK || d.fault == DEPTH_BAD_CRC) present |= baro;
  if (d.healthy) health |= baro;
  link_counters();  // the UART's counts, fresh
  uint16_t errors = counters.bad_frames + counters.overruns;
  mavlink_msg_sys_status_send(CH, present, enabled, health, load_permille,
                              supply_mv, -1, -1, 0, errors,
                              counters.bad_frames, counters.overruns,
                              counters.unknown, h.read_errors, 0, 0, 0);
}

void link_send_pressure(const DepthReading &r) {
  mavlink_msg_scaled_pressure2_send(CH, r.time_ms, r.pressure_pa / 100.0f, 0.0f, r.temp_cdeg, 0);
}

void link_send_named_int(const char *name, int32_t value, uint32_t now_ms) {
  mavlink_msg_named_value_int_send(CH, now_ms, name, value);
}

void link_send_text(uint8_t severity, const char *text) {
  // MAVLink's packer copies all 50 bytes of the field from `text`: a shorter
  // string goes through a buffer of zeros first, so nothing after its end
  // (another string's bytes, the stack) reaches the wire.
  char field[MAVLINK_MSG_STATUSTEXT_FIELD_TEXT_LEN];
  strncpy(field, text, sizeof(field));
  mavlink_msg_statustext_send(CH, severity, field, 0, 0);
}
