// depth: the MS5837 driver (see depth.h). Commands, timings, the CRC-4 and
// the compensation from TE Connectivity's MS5837-30BA and MS5837-02BA
// datasheets; the part told apart by the PROM's version as Blue Robotics'
// own library does.
#include "depth.h"

#include <Arduino.h>
#include <Wire.h>
#include <stdio.h>

#include "config.h"

namespace {

const uint8_t ADDR = 0x76;
const uint8_t CMD_RESET = 0x1E, CMD_CONVERT_D1 = 0x40, CMD_CONVERT_D2 = 0x50,
              CMD_ADC_READ = 0x00, CMD_PROM_READ = 0xA0;
// The PROM's version field (word 0, bits 11..5) of the 02BA's two issues
// (the 30BA's is 0x1A).
const uint8_t VERSION_02BA_01 = 0x00, VERSION_02BA_21 = 0x15;

static_assert(ROV_DEPTH_OSR >= 0 && ROV_DEPTH_OSR <= 5, "ROV_DEPTH_OSR is 0..5 (OSR 256..8192)");
// The datasheets' largest conversion time at each OSR, us (the ADC reads 0
// when read sooner).
const uint16_t CONVERSION_US[6] = {600, 1170, 2280, 4540, 9040, 18080};
const uint16_t CONVERT_US = CONVERSION_US[ROV_DEPTH_OSR] + 40;  // micros() steps 4 us
// The PROM's reload after a RESET takes 2.8 ms.
const uint16_t RESET_US = 3000;
// One temperature and one pressure conversion every 40 ms: 25 Hz.
const uint32_t PERIOD_US = 40000;
static_assert(2UL * CONVERT_US < PERIOD_US, "both conversions must fit in the period");
const uint32_t PROBE_PERIOD_US = 1000000;
const uint32_t STALE_US = 200000;
// Failed transfers in a row before the sensor is taken as gone.
const uint8_t FAILS_TO_LOSE = 3;

enum State : uint8_t {
  ST_OFF,
  ST_PROBE,       // RESET sent when due
  ST_RESET_WAIT,  // the PROM reloading
  ST_PROM,        // reading word prom_i
  ST_IDLE,        // D2 started when due
  ST_D2_WAIT,     // temperature converting
  ST_D1_WAIT,     // pressure converting
  ST_COMPUTE,     // both raw values in: the arithmetic, in a pass of its own
};

State state = ST_OFF;
uint32_t due_us, cycle_start_us, last_reading_us;
uint16_t prom[8];
uint8_t prom_i, fails;
uint32_t d1, d2, d1_ms;
DepthHealth health = {DEPTH_NO_ANSWER, DEPTH_MODEL_NONE, 0, false, 0, 0, 0};
DepthReading reading;
bool fresh, have_reading, changed;

void set_fault(DepthFault f) {
  if (health.fault != f) changed = true;
  health.fault = f;
}

bool command(uint8_t c) {
  Wire.beginTransmission(ADDR);
  Wire.write(c);
  return Wire.endTransmission() == 0;
}

// A command, then n bytes read big-endian; false on a NACK or a short read.
bool read_be(uint8_t c, uint8_t n, uint32_t *out) {
  if (!command(c)) return false;
  if (Wire.requestFrom(ADDR, n) != n) return false;
  uint32_t v = 0;
  for (uint8_t i = 0; i < n; i++) v = (v << 8) | (uint8_t)Wire.read();
  *out = v;
  return true;
}

// The datasheets' CRC-4 over words 0..6 (word 0's CRC bits as 0, an eighth
// word of 0).
uint8_t crc4(const uint16_t words[7]) {
  uint16_t n[8];
  for (uint8_t i = 0; i < 7; i++) n[i] = words[i];
  n[0] &= 0x0FFF;
  n[7] = 0;
  uint16_t rem = 0;
  for (uint8_t cnt = 0; cnt < 16; cnt++) {
    rem ^= (cnt & 1) ? (n[cnt >> 1] & 0x00FF) : (n[cnt >> 1] >> 8);
    for (uint8_t bit = 8; bit > 0; bit--)
      rem = (rem & 0x8000) ? (uint16_t)((rem << 1) ^ 0x3000) : (uint16_t)(rem << 1);
  }
  return (rem >> 12) & 0x0F;
}

// Gone (or never there): probed again in a second.
void lose(uint32_t now_us) {
  set_fault(DEPTH_NO_ANSWER);
  if (health.model != DEPTH_MODEL_NONE) changed = true;
  health.model = DEPTH_MODEL_NONE;
  state = ST_PROBE;
  due_us = now_us + PROBE_PERIOD_US;
  fails = 0;
}

// A transfer failed: the cycle starts again at its next period; the sensor
// is taken as gone after FAILS_TO_LOSE in a row.
void fail(uint32_t now_us) {
  health.read_errors++;
  if (++fails >= FAILS_TO_LOSE) {
    lose(now_us);
    return;
  }
  state = ST_IDLE;
  due_us = cycle_start_us + PERIOD_US;
}

void prom_done(uint32_t now_us) {
  health.crc_read = prom[0] >> 12;
  health.crc_computed = crc4(prom);
  health.version = (prom[0] >> 5) & 0x7F;
  if (health.crc_read != health.crc_computed) {
    if (health.model != DEPTH_MODEL_NONE) changed = true;
    health.model = DEPTH_MODEL_NONE;
    set_fault(DEPTH_BAD_CRC);
    state = ST_PROBE;
    due_us = now_us + PROBE_PERIOD_US;
    return;
  }
  // Blue Robotics' rule: 0x00 and 0x15 are the 02BA, anything else the 30BA.
  DepthModel m = health.version == VERSION_02BA_01 || health.version == VERSION_02BA_21
                     ? DEPTH_MODEL_02BA
                     : DEPTH_MODEL_30BA;
  if (health.model != m) changed = true;
  health.model = m;
  set_fault(DEPTH_OK);
  state = ST_IDLE;
  due_us = now_us;
}

// The datasheet's first- and second-order compensation of d1 and d2, its
// divisions by powers of two as arithmetic shifts (its worked example:
// TEMP 1981, P 39998).
void compute() {
  const int64_t c1 = prom[1], c2 = prom[2], c3 = prom[3], c4 = prom[4], c5 = prom[5],
                c6 = prom[6];
  const bool ba30 = health.model == DEPTH_MODEL_30BA;
  int32_t dT = (int32_t)d2 - (int32_t)(c5 << 8);
  int32_t temp = 2000 + (int32_t)(((int64_t)dT * c6) >> 23);
  int64_t off = ba30 ? (c2 << 16) + ((c4 * dT) >> 7) : (c2 << 17) + ((c4 * dT) >> 6);
  int64_t sens = ba30 ? (c1 << 15) + ((c3 * dT) >> 8) : (c1 << 16) + ((c3 * dT) >> 7);
  int64_t dt2 = (int64_t)dT * dT;
  int64_t t20 = (int64_t)(temp - 2000) * (temp - 2000);
  int32_t ti = 0;
  int64_t offi = 0, sensi = 0;
  if (ba30) {
    if (temp < 2000) {
      ti = (int32_t)((3 * dt2) >> 33);
      offi = (3 * t20) >> 1;
      sensi = (5 * t20) >> 3;
      if (temp < -1500) {
        int64_t t15 = (int64_t)(temp + 1500) * (temp + 1500);
        offi += 7 * t15;
        sensi += 4 * t15;
      }
    } else {
      ti = (int32_t)((2 * dt2) >> 37);
      offi = t20 >> 4;
    }
  } else if (temp < 2000) {
    ti = (int32_t)((11 * dt2) >> 35);
    offi = (31 * t20) >> 3;
    sensi = (63 * t20) >> 5;
  }
  off -= offi;
  sens -= sensi;
  int64_t p = ((((int64_t)d1 * sens) >> 21) - off) >> (ba30 ? 13 : 15);
  // 0.1 mbar (10 Pa) a count on the 30BA, 0.01 mbar (1 Pa) on the 02BA.
  reading.pressure_pa = (int32_t)(ba30 ? p * 10 : p);
  reading.temp_cdeg = (int16_t)(temp - ti);
  reading.time_ms = d1_ms;
}

}  // namespace

void depth_begin() {
#if ROV_DEPTH
  state = ST_PROBE;
  due_us = micros();
  // The first look at once (the RESET, its reload, the PROM: about 4 ms),
  // so the boot's report says what is there.
  depth_service(due_us);
  if (state == ST_RESET_WAIT) {
    delayMicroseconds(RESET_US);
    while (state == ST_RESET_WAIT || state == ST_PROM) depth_service(micros());
  }
  changed = false;
#else
  health.fault = DEPTH_DISABLED;
#endif
}

void depth_service(uint32_t now_us) {
  if (state == ST_OFF) return;
  health.healthy = health.fault == DEPTH_OK && have_reading &&
                   (uint32_t)(now_us - last_reading_us) < STALE_US;
  if ((int32_t)(now_us - due_us) < 0) return;
  uint32_t v;
  switch (state) {
    case ST_OFF:
      return;
    case ST_PROBE:
      if (command(CMD_RESET)) {
        state = ST_RESET_WAIT;
        due_us = micros() + RESET_US;
      } else {
        lose(now_us);
      }
      return;
    case ST_RESET_WAIT:
      prom_i = 0;
      state = ST_PROM;
      // fall through: the first word now
    case ST_PROM:
      if (!read_be(CMD_PROM_READ + 2 * prom_i, 2, &v)) {
        health.read_errors++;
        lose(now_us);
        return;
      }
      prom[prom_i] = (uint16_t)v;
      if (++prom_i == 7) prom_done(now_us);
      return;
    case ST_IDLE:
      cycle_start_us = now_us;
      if (!command(CMD_CONVERT_D2 + 2 * ROV_DEPTH_OSR)) {
        fail(now_us);
        return;
      }
      state = ST_D2_WAIT;
      due_us = micros() + CONVERT_US;  // from the command's end
      return;
    case ST_D2_WAIT:
      if (!read_be(CMD_ADC_READ, 3, &v) || v == 0) {
        fail(now_us);
        return;
      }
      d2 = v;
      if (!command(CMD_CONVERT_D1 + 2 * ROV_DEPTH_OSR)) {
        fail(now_us);
        return;
      }
      state = ST_D1_WAIT;
      due_us = micros() + CONVERT_US;
      return;
    case ST_D1_WAIT:
      if (!read_be(CMD_ADC_READ, 3, &v) || v == 0) {
        fail(now_us);
        return;
      }
      d1 = v;
      d1_ms = millis();
      fails = 0;
      state = ST_COMPUTE;
      return;
    case ST_COMPUTE:
      compute();
      fresh = have_reading = true;
      last_reading_us = now_us;
      health.healthy = true;
      state = ST_IDLE;
      due_us = cycle_start_us + PERIOD_US;
      // After a stall, start again from now.
      if ((int32_t)(now_us - due_us) >= 0) due_us = now_us;
      return;
  }
}

bool depth_due(uint32_t now_us) {
  return state != ST_OFF && (int32_t)(now_us - due_us) >= 0;
}

bool depth_take(DepthReading *out) {
  if (!fresh) return false;
  fresh = false;
  *out = reading;
  return true;
}

const DepthHealth &depth_health() { return health; }

bool depth_take_change() {
  bool c = changed;
  changed = false;
  return c;
}

void depth_describe(char *buf, uint8_t len) {
  const DepthHealth &h = health;
  switch (h.fault) {
    case DEPTH_OK:
      snprintf(buf, len, "depth: %s ok (PROM version 0x%02X)",
               h.model == DEPTH_MODEL_02BA ? "Bar02 MS5837-02BA" : "Bar30 MS5837-30BA",
               h.version);
      break;
    case DEPTH_NO_ANSWER:
      snprintf(buf, len, "depth: no sensor at 0x76");
      break;
    case DEPTH_BAD_CRC:
      snprintf(buf, len, "depth: PROM CRC bad (holds %u, computed %u)", h.crc_read,
               h.crc_computed);
      break;
    case DEPTH_DISABLED:
      snprintf(buf, len, "depth: not built in (ROV_DEPTH 0)");
      break;
  }
}
