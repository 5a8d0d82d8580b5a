// board: the board's cycle (see board.h).
#include "board.h"

#include <Arduino.h>
#include <stdio.h>

#include "analog.h"
#include "config.h"
#include "cycletime.h"
#include "depth.h"
#include "imu.h"
#include "link.h"
#include "outputs.h"
#include "safety.h"

#ifndef ROVBOARD_VERSION
#define ROVBOARD_VERSION "0.1.0"
#endif

namespace {
const uint32_t SAMPLE_PERIOD_US = 1000000UL / LINK_SAMPLE_HZ;
const uint32_t HEARTBEAT_PERIOD_MS = 1000;
const uint32_t POWER_PERIOD_MS = 500;   // POWER_STATUS at 2 Hz
const uint32_t REPORT_PERIOD_MS = 1000;  // SYS_STATUS and timings
const uint32_t FAULT_TEXT_PERIOD_MS = 5000;
// The ATmega2560 at 16 MHz is specified from 4.5 V; its brown-out detector
// (extended fuse 0xFC) resets it at 4.3 V. Below this the pilot is told.
const uint16_t VCC_LOW_MV = 4600;
const uint32_t VCC_TEXT_PERIOD_MS = 10000;
const uint32_t DEPTH_TEXT_PERIOD_MS = 5000;
uint32_t next_depth_text_ms;

uint32_t next_imu_svc_ms;  // the IMU's upkeep time, reported apart
uint32_t next_sample_us, next_heartbeat_ms, next_power_ms, next_report_ms,
    next_fault_text_ms;
AnalogReadings analog;
DepthReading depth;
uint16_t late_samples;  // cycles that started a whole period late
uint32_t next_vcc_text_ms;

// The 1 Hz report goes out one message per control cycle: at once, its
// burst (SYS_STATUS and up to nine NAMED_VALUE_INTs, about 300 bytes, 26 ms
// at 115200) would hold the next sample behind it on the line, and the
// topside would wait 38 ms for that cycle. Its figures are taken when it
// is due; `report_next` is the message to send next (0: none).
struct Report {
  uint8_t next;
  bool slot;  // a control cycle has passed since the last message
  uint16_t load_permille;
  uint32_t cyc, imu, tx, rx, dep;
};
Report report;
const uint8_t REPORT_ITEMS = 11;

// A Vcc under VCC_LOW_MV, at most every VCC_TEXT_PERIOD_MS.
void check_vcc(uint32_t now_ms) {
  if (analog.vcc_mv == 0 || analog.vcc_mv >= VCC_LOW_MV) return;
  if ((int32_t)(now_ms - next_vcc_text_ms) < 0) return;
  next_vcc_text_ms = now_ms + VCC_TEXT_PERIOD_MS;
  char text[51];
  snprintf(text, sizeof(text), "Vcc low: %u mV (brown-out at 4300)", analog.vcc_mv);
  link_send_text(LINK_SEVERITY_WARNING, text);
}

void report_reset() {
  ResetCause c = safety_reset_cause();
  char text[51];
  snprintf(text, sizeof(text), "reset: %s", safety_reset_name(c));
  bool bad = c == RESET_WATCHDOG || c == RESET_BROWN_OUT;
  link_send_text(bad ? LINK_SEVERITY_WARNING : LINK_SEVERITY_INFO, text);
  link_send_named_int("RST_CAUS", c, millis());
}

bool imu_ok() { return imu_health().motion_ok; }

// The ESC build's 50 Hz frame and the sample clock share the crystal, so
// their phase is fixed from the first sample on: it is set, not left to how
// long the boot took. A sample starts this long after a frame begins, so
// its command (back within 12.6 ms at 115200, 4.6 ms at 500000) is in the
// compare registers before the next frame, 20 - 6 = 14 ms on: none waits a
// whole frame or is replaced unseen.
const uint16_t SAMPLE_AFTER_FRAME_US = 6000;

// The first moment at or after at_us that a control cycle may start at.
uint32_t sample_slot_us(uint32_t at_us) {
  int16_t phase = outputs_frame_phase_us();
  if (phase < 0) return at_us;
  uint32_t now_us = micros();
  int32_t wait = ((int32_t)SAMPLE_AFTER_FRAME_US - phase) % (int32_t)SAMPLE_PERIOD_US;
  if (wait < 0) wait += SAMPLE_PERIOD_US;
  uint32_t slot = now_us + (uint32_t)wait;
  while ((int32_t)(slot - at_us) < 0) slot += SAMPLE_PERIOD_US;
  return slot;
}

void report_depth() {
  char text[51];
  depth_describe(text, sizeof(text));
  DepthFault f = depth_health().fault;
  link_send_text(f == DEPTH_OK || f == DEPTH_DISABLED ? LINK_SEVERITY_INFO : LINK_SEVERITY_WARNING,
                 text);
}

void report_imu() {
  char text[51];
  imu_describe(text, sizeof(text));
  const ImuHealth &h = imu_health();
  uint8_t severity = !h.motion_ok                 ? LINK_SEVERITY_CRITICAL
                     : h.has_mag && !h.mag_ok ? LINK_SEVERITY_WARNING
                                              : LINK_SEVERITY_INFO;
  link_send_text(severity, text);
}

// The control cycle: what the thrusters got over the period just ended,
// then the IMU, then both on the link.
void sample_cycle() {
  uint16_t t0 = cycle_ticks();
  uint16_t applied_us[OUTPUT_CHANNELS];
  outputs_applied(applied_us);
  uint32_t applied_at_us = micros();
  ImuSample s;
  uint32_t sample_ms = millis();
  bool got = imu_read(&s);
  uint16_t t1 = cycle_ticks();
  if (got) link_send_sample(applied_us, applied_at_us, s, sample_ms);
  uint16_t t2 = cycle_ticks();
  cycle_record(PART_IMU, t0, t1);
  cycle_record(PART_TX, t1, t2);
  cycle_record(PART_SAMPLE, t0, t2);
  report.slot = true;
}

// Takes the report's figures now; its messages follow, one a cycle.
void start_report() {
  uint32_t sample_cycles = cycle_take_max_cpu_cycles(PART_SAMPLE);
  // Load: the worst control cycle as a share of its period, in permille.
  report.load_permille = sample_cycles / (F_CPU / 1000000UL) * 1000 / SAMPLE_PERIOD_US;
  report.cyc = sample_cycles;
  report.imu = cycle_take_max_cpu_cycles(PART_IMU);
  report.tx = cycle_take_max_cpu_cycles(PART_TX);
  report.rx = cycle_take_max_cpu_cycles(PART_RX);
  report.dep = cycle_take_max_cpu_cycles(PART_DEPTH);
  report.next = 1;
  report.slot = false;
}

// Sends the report's next message; false when it has none left. The counts
// that are zero on a healthy board are sent only when they are not.
bool send_report_item(uint32_t now_ms) {
  while (report.next > 0 && report.next <= REPORT_ITEMS) {
    uint8_t item = report.next++;
    switch (item) {
      case 1: link_send_sys_status(imu_health(), depth_health(), analog.supply_mv, report.load_permille); return true;
      case 2: link_send_named_int("CYC_MAX", (int32_t)report.cyc, now_ms); return true;
      case 3: link_send_named_int("IMU_MAX", (int32_t)report.imu, now_ms); return true;
      case 4: link_send_named_int("TX_MAX", (int32_t)report.tx, now_ms); return true;
      case 5: link_send_named_int("RX_MAX", (int32_t)report.rx, now_ms); return true;
      case 6: link_send_named_int("TURB_MV", analog.turbidity_mv, now_ms); return true;
      case 7: link_send_named_int("LATE", late_samples, now_ms); return true;
      // Thruster commands refused for their sender (none on a healthy link).
      case 8:
        if (!link_counters().refused) break;
        link_send_named_int("CMD_RFSD", link_counters().refused, now_ms);
        return true;
      // Times the hang guard stopped the thrusters (none on a healthy board).
      case 9:
        if (!safety_hang_stops()) break;
        link_send_named_int("HANGSTOP", safety_hang_stops(), now_ms);
        return true;
      // Writes that waited for room in the transmit ring (since boot).
      case 10:
        if (!link_counters().tx_waits) break;
        link_send_named_int("TX_WAIT", link_counters().tx_waits, now_ms);
        return true;
      // The depth driver's longest step (a transfer, or the compensation).
      case 11:
        if (depth_health().fault == DEPTH_DISABLED) break;
        link_send_named_int("DEP_MAX", (int32_t)report.dep, now_ms);
        return true;
    }
  }
  report.next = 0;
  return false;
}

// At most one housekeeping job per pass, so a pass stays short.
void housekeeping(uint32_t now_ms) {
  if (imu_take_change()) {
    report_imu();  // every change of the IMU's health, as it happens
    next_fault_text_ms = now_ms + FAULT_TEXT_PERIOD_MS;
  } else if (depth_take_change()) {
    report_depth();
    next_depth_text_ms = now_ms + DEPTH_TEXT_PERIOD_MS;
  } else if (depth_health().fault == DEPTH_BAD_CRC &&
             (int32_t)(now_ms - next_depth_text_ms) >= 0) {
    // A sensor that is there but broken, said again for a station that
    // connects later (a board built without one, or with none plugged
    // in, says so once).
    next_depth_text_ms = now_ms + DEPTH_TEXT_PERIOD_MS;
    report_depth();
  } else if ((int32_t)(now_ms - next_heartbeat_ms) >= 0) {
    next_heartbeat_ms += HEARTBEAT_PERIOD_MS;
    link_send_heartbeat(imu_ok());
  } else if ((int32_t)(now_ms - next_power_ms) >= 0) {
    next_power_ms += POWER_PERIOD_MS;
    analog_read(&analog);
    link_send_power(analog);
    check_vcc(now_ms);
  } else if (report.next == 0 && (int32_t)(now_ms - next_report_ms) >= 0) {
    next_report_ms += REPORT_PERIOD_MS;
    start_report();
  } else if (report.next != 0 && report.slot && send_report_item(now_ms)) {
    report.slot = false;
  } else if ((int32_t)(now_ms - next_imu_svc_ms) >= 0) {
    // Half a second after the report's burst, so the transmit ring never
    // holds both (a full ring makes the next control cycle wait).
    next_imu_svc_ms += REPORT_PERIOD_MS;
    link_send_named_int("IMU_SVC", (int32_t)cycle_take_max_cpu_cycles(PART_IMU_SERVICE), now_ms);
  } else if (!imu_ok() && (int32_t)(now_ms - next_fault_text_ms) >= 0) {
    next_fault_text_ms = now_ms + FAULT_TEXT_PERIOD_MS;
    report_imu();
  } else if (depth_take(&depth)) {
    link_send_pressure(depth);
  } else if (depth_due(micros())) {
    // The depth sensor's next step (one transfer, or the arithmetic), measured.
    uint16_t t0 = cycle_ticks();
    depth_service(micros());
    cycle_record(PART_DEPTH, t0, cycle_ticks());
  } else {
    // The IMU's upkeep (probe, bus recovery, read-back), measured.
    uint16_t t0 = cycle_ticks();
    imu_service(now_ms);
    cycle_record(PART_IMU_SERVICE, t0, cycle_ticks());
  }
}
}  // namespace

void board_setup() {
  outputs_begin();  // zero thrust from the first period
  cycle_begin();
  link_begin();
  link_send_heartbeat(false);
  {
    char text[51];
    snprintf(text, sizeof(text), "rovboard %s (%s)", ROVBOARD_VERSION, outputs_kind());
    link_send_text(LINK_SEVERITY_INFO, text);
  }
  analog_begin();
  imu_begin();  // about 0.6 s: reset, checks, gyro bias while still
  report_imu();
  depth_begin();  // about 4 ms: reset, PROM, CRC
  report_depth();
  uint32_t now_ms = millis();
  next_heartbeat_ms = now_ms;
  next_power_ms = now_ms + 250;
  next_report_ms = now_ms + 500;
  next_imu_svc_ms = now_ms + 1000;
  next_fault_text_ms = now_ms + FAULT_TEXT_PERIOD_MS;
  next_sample_us = sample_slot_us(micros());
  // The hang guard and the watchdog (thrusters at zero within 40 ms of a
  // hang, a reset at 500 ms); the cause of this boot, read first.
  safety_begin();
  report_reset();
}

void board_loop() {
  safety_kick();
  uint16_t t0 = cycle_ticks();
  link_poll(millis());
  cycle_record(PART_RX, t0, cycle_ticks());
  outputs_update(millis());
  uint32_t now_us = micros();
  if ((int32_t)(now_us - next_sample_us) >= 0) {
    // Fixed rate from the crystal; after a stall, start again a period on
    // (in the ESC build, at the frame's phase).
    next_sample_us += SAMPLE_PERIOD_US;
    if ((int32_t)(now_us - next_sample_us) >= 0) {
      late_samples++;
      next_sample_us = sample_slot_us(now_us + SAMPLE_PERIOD_US);
    }
    sample_cycle();
  } else {
    housekeeping(millis());
  }
}
