// outputs: see outputs.h. Timer4 (OC4A/B/C) makes the thrusters' PWM or
// pulses; Timer3 (OC3A) the lights' pulse.
#include "outputs.h"

#include <Arduino.h>

#include "config.h"
#include "pins.h"

namespace {

const uint8_t THRUSTERS = 3;
const int16_t SPAN_US = OUTPUT_MAX_US - OUTPUT_NEUTRAL_US;  // 400

#if ROV_OUTPUTS == ROV_OUTPUTS_ESC
// Fast PWM, TOP = ICR4, clock / 8 = 2 MHz: 0.5 us a tick, 20 ms a period.
const uint16_t PWM_TOP_TICKS = 39999;
const uint8_t TIMER4_MODE_A = _BV(WGM41);
const uint8_t TIMER4_MODE_B = _BV(WGM43) | _BV(WGM42) | _BV(CS41);
#elif ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE || ROV_OUTPUTS == ROV_OUTPUTS_PWM_DIR
// Fast PWM, TOP = ICR4: F_CPU / (prescale * (TOP + 1)) Hz, clock / 1 down
// to 245 Hz and clock / 8 below. OCR4x take a new value at the end of a
// period only (no pulse is cut short or doubled by a change); OCR 0 would
// still give a one-tick spike each period, so a zero disconnects the pin.
static_assert(ROV_PWM_HZ >= 31 && ROV_PWM_HZ <= 40000, "ROV_PWM_HZ out of 31..40000");
static_assert(ROV_DUTY_MIN_PCT >= 0 && ROV_DUTY_MIN_PCT < ROV_DUTY_MAX_PCT &&
                  ROV_DUTY_MAX_PCT <= 100,
              "duty span must be 0 <= ROV_DUTY_MIN_PCT < ROV_DUTY_MAX_PCT <= 100");
const bool SLOW_PWM = F_CPU / ROV_PWM_HZ > 65536UL;
const uint16_t PWM_TOP_TICKS = F_CPU / (SLOW_PWM ? 8 : 1) / ROV_PWM_HZ - 1;
const uint8_t TIMER4_MODE_A = _BV(WGM41);
const uint8_t TIMER4_MODE_B = _BV(WGM43) | _BV(WGM42) | (SLOW_PWM ? _BV(CS41) : _BV(CS40));
const uint8_t in1_pins[THRUSTERS] = {PIN_IN1_PORT, PIN_IN1_STBD, PIN_IN1_VERT};
#if ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE
const uint8_t in2_pins[THRUSTERS] = {PIN_IN2_PORT, PIN_IN2_STBD, PIN_IN2_VERT};
#endif
#else
#error "ROV_OUTPUTS must be ROV_OUTPUTS_HBRIDGE, ROV_OUTPUTS_PWM_DIR or ROV_OUTPUTS_ESC"
#endif

const uint8_t pwm_pins[THRUSTERS] = {PIN_THRUSTER_PORT, PIN_THRUSTER_STBD, PIN_THRUSTER_VERT};
const uint8_t com_bits[THRUSTERS] = {_BV(COM4A1), _BV(COM4B1), _BV(COM4C1)};
volatile uint16_t *const ocr[THRUSTERS] = {&OCR4A, &OCR4B, &OCR4C};

// Per thruster, offsets from neutral in microseconds of command (-400..400).
int16_t target_off[THRUSTERS];   // what the last command asked for
int16_t applied_off[THRUSTERS];  // what the pins carry now
uint32_t zero_since_us[THRUSTERS];  // when the channel last went to zero
uint16_t lights_us = OUTPUT_MIN_US;
uint32_t last_command_ms;
bool commanded;

int8_t sign(int16_t v) { return (v > 0) - (v < 0); }

// The pins for one thruster. Registers and pin writes only.
void drive(uint8_t ch, int16_t off) {
  applied_off[ch] = off;
#if ROV_OUTPUTS == ROV_OUTPUTS_ESC
  *ocr[ch] = (uint16_t)(OUTPUT_NEUTRAL_US + off) * 2 - 1;  // high OCR + 1 ticks
#else
  if (off == 0) {
    // A true zero: the compare output let go, the pin low, the bridge off.
    TCCR4A &= ~com_bits[ch];
    digitalWrite(pwm_pins[ch], LOW);
    *ocr[ch] = 0;
    digitalWrite(in1_pins[ch], LOW);
#if ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE
    digitalWrite(in2_pins[ch], LOW);
#endif
    return;
  }
  uint16_t mag = off > 0 ? off : -off;
  const uint32_t lo = ROV_DUTY_MIN_PCT, hi = ROV_DUTY_MAX_PCT;
  uint32_t duty_x400 = lo * SPAN_US + (hi - lo) * mag;  // percent * 400
  // The direction first, then the duty: never a pulse the wrong way.
  digitalWrite(in1_pins[ch], off > 0 ? HIGH : LOW);
#if ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE
  digitalWrite(in2_pins[ch], off > 0 ? LOW : HIGH);
#endif
  // High for OCR + 1 ticks of TOP + 1; full duty is the pin held high, as
  // zero is the pin held low, rather than the timer's corner cases.
  uint32_t high = (uint32_t)(PWM_TOP_TICKS + 1) * duty_x400 / (100UL * SPAN_US);
  if (high > PWM_TOP_TICKS) {
    TCCR4A &= ~com_bits[ch];
    digitalWrite(pwm_pins[ch], HIGH);
    return;
  }
  *ocr[ch] = high > 0 ? (uint16_t)(high - 1) : 0;
  TCCR4A |= com_bits[ch];
#endif
}

// Moves a thruster toward its target: at once unless that would reverse it;
// a reversal goes to zero first and waits out the dead time there.
void settle(uint8_t ch) {
  int16_t want = target_off[ch], have = applied_off[ch];
  if (want == have) return;
  uint32_t now_us = micros();
  if (have != 0 && sign(want) != sign(have)) {
    drive(ch, 0);
    zero_since_us[ch] = now_us;
    if (want == 0) return;
    have = 0;
  }
  if (have == 0 && now_us - zero_since_us[ch] < ROV_DEAD_TIME_MS * 1000UL) return;
  drive(ch, want);
}

int16_t offset_for(uint16_t us) {
  if (us < OUTPUT_MIN_US) us = OUTPUT_MIN_US;
  if (us > OUTPUT_MAX_US) us = OUTPUT_MAX_US;
  return (int16_t)us - OUTPUT_NEUTRAL_US;
}

void write_lights(uint16_t us) {
  lights_us = us;
  OCR3A = us * 2 - 1;
}

}  // namespace

int16_t outputs_frame_phase_us() {
#if ROV_OUTPUTS == ROV_OUTPUTS_ESC
  uint8_t sreg = SREG;
  cli();
  uint16_t ticks = TCNT4;  // 0.5 us a tick
  SREG = sreg;
  return (int16_t)(ticks / 2);
#else
  return -1;
#endif
}

void outputs_begin() {
  // Compare registers and direction pins first, then the timer: the first
  // period is already at zero.
  TCCR4A = 0;
  TCCR4B = 0;
  ICR4 = PWM_TOP_TICKS;
  TCNT4 = 0;
  for (uint8_t ch = 0; ch < THRUSTERS; ch++) {
#if ROV_OUTPUTS != ROV_OUTPUTS_ESC
    pinMode(in1_pins[ch], OUTPUT);
#if ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE
    pinMode(in2_pins[ch], OUTPUT);
#endif
#endif
    drive(ch, 0);
    pinMode(pwm_pins[ch], OUTPUT);
  }
#if ROV_OUTPUTS == ROV_OUTPUTS_ESC
  TCCR4A = TIMER4_MODE_A | _BV(COM4A1) | _BV(COM4B1) | _BV(COM4C1);
#else
  TCCR4A = TIMER4_MODE_A;  // compare outputs connected per channel by drive()
#endif
  TCCR4B = TIMER4_MODE_B;

  // Lights: a servo-style pulse, fast PWM at 2 MHz, 50 Hz.
  TCCR3A = 0;
  TCCR3B = 0;
  ICR3 = 39999;
  TCNT3 = 0;
  write_lights(OUTPUT_MIN_US);
  pinMode(PIN_LIGHTS, OUTPUT);
  TCCR3A = _BV(COM3A1) | _BV(WGM31);
  TCCR3B = _BV(WGM33) | _BV(WGM32) | _BV(CS31);
}

void outputs_command(const uint16_t pulse_us[OUTPUT_CHANNELS], uint32_t now_ms) {
  for (uint8_t ch = 0; ch < THRUSTERS; ch++) {
    uint16_t us = pulse_us[ch];
    if (us == 0 || us == 0xFFFF) continue;  // "no change"
    target_off[ch] = offset_for(us);
    settle(ch);
  }
  uint16_t l = pulse_us[3];
  if (l != 0 && l != 0xFFFF) write_lights(OUTPUT_NEUTRAL_US + offset_for(l));
  last_command_ms = now_ms;
  commanded = true;
}

void outputs_update(uint32_t now_ms) {
  if (commanded && now_ms - last_command_ms >= OUTPUTS_TIMEOUT_MS) {
    for (uint8_t ch = 0; ch < THRUSTERS; ch++) target_off[ch] = 0;
    commanded = false;
  }
  for (uint8_t ch = 0; ch < THRUSTERS; ch++) settle(ch);
}

void outputs_applied(uint16_t pulse_us[OUTPUT_CHANNELS]) {
  for (uint8_t ch = 0; ch < THRUSTERS; ch++)
    pulse_us[ch] = OUTPUT_NEUTRAL_US + applied_off[ch];
  pulse_us[3] = lights_us;
}

void outputs_stop_from_isr() {
  for (uint8_t ch = 0; ch < THRUSTERS; ch++) {
    target_off[ch] = 0;
    drive(ch, 0);
  }
  commanded = false;
}

const char *outputs_kind() {
#if ROV_OUTPUTS == ROV_OUTPUTS_HBRIDGE
  return "H-bridge";
#elif ROV_OUTPUTS == ROV_OUTPUTS_PWM_DIR
  return "PWM/DIR";
#else
  return "ESC";
#endif
}
