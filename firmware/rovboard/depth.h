// depth: the depth sensor on I2C, a Blue Robotics Bar30 (MS5837-30BA) or
// Bar02 (MS5837-02BA) at 0x76, as its datasheet drives it: RESET, the PROM
// read and its CRC-4 checked, the part told apart by the PROM's version,
// then D2 (temperature) and D1 (pressure) conversions at ROV_DEPTH_OSR,
// each read after the datasheet's conversion time, and the first- and
// second-order temperature compensation of that part. One step per call,
// each at most one short I2C transfer or the compensation's arithmetic, so
// no pass of the loop waits for a conversion.
// Its faults: nothing answering (probed again every second: a sensor
// plugged in later is found), a PROM whose CRC fails (read again every
// second; never read as numbers), reads that fail or come back 0 (a
// conversion not done).
// In: the I2C bus (Wire, set up by imu), the time. Out: DepthReading at
// 25 Hz and the health, for SCALED_PRESSURE2, SYS_STATUS and STATUSTEXT.
#pragma once
#include <stdint.h>

enum DepthFault : uint8_t {
  DEPTH_OK = 0,
  DEPTH_NO_ANSWER,  // nothing acknowledged at 0x76 (or transfers kept failing)
  DEPTH_BAD_CRC,    // the PROM's CRC-4 did not match its words
  DEPTH_DISABLED,   // built without the driver (ROV_DEPTH 0)
};

enum DepthModel : uint8_t {
  DEPTH_MODEL_NONE = 0,
  DEPTH_MODEL_30BA,  // Bar30: 0.1 mbar per count
  DEPTH_MODEL_02BA,  // Bar02: 0.01 mbar per count
};

struct DepthReading {
  int32_t pressure_pa;  // absolute
  int16_t temp_cdeg;
  uint32_t time_ms;     // when its pressure conversion ended
};

struct DepthHealth {
  DepthFault fault;
  DepthModel model;
  uint8_t version;       // the PROM's version field (word 0, bits 11..5)
  bool healthy;          // found, sound, and a reading within 200 ms
  uint16_t read_errors;  // failed transfers and reads of 0 since boot
  uint16_t crc_read;     // the CRC the PROM holds, and the one computed
  uint16_t crc_computed;
};

// Looks for the sensor (a RESET; the PROM follows in depth_service). The bus
// must be up (imu_begin).
void depth_begin();
// Whether the driver has a step due now.
bool depth_due(uint32_t now_us);
// One step of the driver; call from the loop's spare passes.
void depth_service(uint32_t now_us);
// True, with the reading, once for each new one.
bool depth_take(DepthReading *out);
const DepthHealth &depth_health();
// True once after each change of the fault or the model found.
bool depth_take_change();
// A one-line description of the state, for STATUSTEXT (<= 50 characters).
void depth_describe(char *buf, uint8_t len);
