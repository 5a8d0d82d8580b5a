// outputs: the three thrusters and the lights, made by hardware timers.
// The thrusters, by the build's ROV_OUTPUTS (config.h):
//   H-bridge (the default): a phase-correct PWM duty at ROV_PWM_HZ on each
//     channel's enable pin and the direction on IN1/IN2;
//   PWM/DIR: the same duty and one direction pin;
//   ESC: servo pulses, 50 Hz, 1100..1900 us, 1500 neutral.
// A command is a pulse width (1100..1900 us, 1500 neutral) whatever the
// kind; a driver's duty is |pulse - 1500| / 400 mapped onto the duty span.
// At neutral, at boot and in the failsafe a driver's channel is a true zero
// (PWM disconnected, pin low, both inputs low); a reversal passes through
// zero for ROV_DEAD_TIME_MS. The lights are always a servo pulse (Timer3).
// In: commanded pulses (channels 1-4) and the time. Out: what is applied,
// as the pulse it stands for (1500 during a dead time).
#pragma once
#include <stdint.h>

#define OUTPUT_CHANNELS 4  // port rear, starboard rear, vertical, lights
#define OUTPUT_MIN_US 1100
#define OUTPUT_MAX_US 1900
#define OUTPUT_NEUTRAL_US 1500
// No command for this long: thrusters to zero (the link's failsafe).
#define OUTPUTS_TIMEOUT_MS 500

void outputs_begin();
// Applies a command; 0 and 65535 leave a channel unchanged.
void outputs_command(const uint16_t pulse_us[OUTPUT_CHANNELS], uint32_t now_ms);
// Zero thrusters when commands have stopped, and the end of dead times;
// call every loop pass.
void outputs_update(uint32_t now_ms);
// The pulses being applied (the lights' too).
void outputs_applied(uint16_t pulse_us[OUTPUT_CHANNELS]);
// Every thruster to zero at once, from an interrupt (the hang guard, the
// watchdog): registers only. The next command drives them again.
void outputs_stop_from_isr();
// Where the ESC build's 50 Hz frame is: microseconds since its period began
// (a new width goes out at the next period's start). -1 in the drivers'
// builds, whose PWM period (2 ms at 490 Hz) no command waits long for.
int16_t outputs_frame_phase_us();
// The build's kind, for the boot banner ("H-bridge", "PWM/DIR", "ESC").
const char *outputs_kind();
