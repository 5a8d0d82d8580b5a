// link: the board link, MAVLink 2 on the USART and at the baud config.h
// chooses (ROV_LINK_PORT, ROV_LINK_BAUD; UART0 at 115200 8N1 by default), through
// uart (docs/board-link.md). Owns the frames' encoding and sequence numbers, the parser and its
// counters (bad frames, frames of unknown messages, receive overruns), and
// the board's identity (system ROV_SYSID, component 158).
// In: bytes from the topside; RC_CHANNELS_OVERRIDE for this board, sent by
// the vehicle (system ROV_SYSID, component 1) and no one else, goes to
// outputs. Out: HEARTBEAT, SERVO_OUTPUT_RAW + SCALED_IMU per sample,
// SCALED_PRESSURE2 per depth reading, POWER_STATUS, SYS_STATUS,
// NAMED_VALUE_INT, STATUSTEXT.
#pragma once
#include <stdint.h>

#include "analog.h"
#include "config.h"
#include "depth.h"
#include "imu.h"
#include "outputs.h"

#define LINK_BAUD ((uint32_t)ROV_LINK_BAUD)
#define LINK_BITS_PER_BYTE 10  // 8N1: start, 8 data, stop
// 11520 at 115200, 25000 at 250000, 50000 at 500000.
#define LINK_BYTES_PER_S (LINK_BAUD / LINK_BITS_PER_BYTE)
#define LINK_SAMPLE_HZ 50
// What the line carries in one control cycle: 230 bytes at 115200.
#define LINK_BYTES_PER_CYCLE (LINK_BYTES_PER_S / LINK_SAMPLE_HZ)
// The longest pass of the loop: the control cycle (CYC_MAX measured in the
// emulator: 2.2 ms at 115200, 2.6 ms at 500000, where the UART's interrupts
// come four times as often), with a margin.
#define LINK_LONGEST_PASS_US 2700UL

#define ROV_COMPID 158  // MAV_COMP_ID_PERIPHERAL

struct LinkCounters {
  uint32_t frames_in;    // good frames received
  uint16_t bad_frames;   // CRC errors in frames of known messages
  uint16_t unknown;      // frames of messages the board does not take
  uint16_t overruns;     // bytes lost on the way in (ring full, USART overrun)
  uint16_t tx_waits;     // writes that had to wait for room in the ring
  uint16_t refused;      // thruster commands not from the vehicle (1/1)
};

void link_begin();
// Reads and parses what has arrived; applies thruster commands.
void link_poll(uint32_t now_ms);
const LinkCounters &link_counters();

void link_send_heartbeat(bool healthy);
// SERVO_OUTPUT_RAW (applied pulses, at applied_at_us) then SCALED_IMU.
void link_send_sample(const uint16_t applied_us[OUTPUT_CHANNELS],
                      uint32_t applied_at_us, const ImuSample &imu,
                      uint32_t sample_ms);
void link_send_power(const AnalogReadings &a);
void link_send_sys_status(const ImuHealth &h, const DepthHealth &d,
                          uint16_t supply_mv, uint16_t load_permille);
// SCALED_PRESSURE2, as ArduSub sends its external depth sensor's.
void link_send_pressure(const DepthReading &r);
void link_send_named_int(const char *name, int32_t value, uint32_t now_ms);
// STATUSTEXT severities (MAV_SEVERITY), without the MAVLink headers.
#define LINK_SEVERITY_CRITICAL 2
#define LINK_SEVERITY_WARNING 4
#define LINK_SEVERITY_INFO 6
void link_send_text(uint8_t severity, const char *text);
