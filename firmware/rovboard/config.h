// config: the sketch's build options, in one place. Edit them here for the
// Arduino IDE; scripts/build-firmware.sh sets them with -D for its builds
// (every option is only defined here when the build did not define it).
#pragma once

// --- The thrusters' outputs --------------------------------------------------
// What drives the three brushed thrusters (pins.h has each kind's pins):
//   ROV_OUTPUTS_HBRIDGE  dual H-bridges of the L298N kind (the paper's "two
//                        motor drivers"): per channel a PWM enable (ENA/ENB)
//                        and two direction inputs (IN1/IN2). The default.
//   ROV_OUTPUTS_PWM_DIR  drivers with one PWM and one direction input per
//                        channel (Cytron MD10C/MD13S, DRV8871 boards in
//                        PWM/DIR mode, ...).
//   ROV_OUTPUTS_ESC      bidirectional ESCs: servo pulses, 1100..1900 us at
//                        50 Hz, 1500 us neutral.
#define ROV_OUTPUTS_HBRIDGE 1
#define ROV_OUTPUTS_PWM_DIR 2
#define ROV_OUTPUTS_ESC 3
#ifndef ROV_OUTPUTS
#define ROV_OUTPUTS ROV_OUTPUTS_HBRIDGE
#endif

// The motor drivers' PWM frequency, Hz (31..40000). 490 Hz is what the
// Arduino's analogWrite gives on these pins, and most likely what the paper's
// thrust curve was measured with; drivers whose datasheet allows it run
// quieter at 20000. Not used by the ESC build.
#ifndef ROV_PWM_HZ
#define ROV_PWM_HZ 490
#endif

// The duty span, percent: the duty at the smallest and at the full command
// (a 12 V thruster on a higher supply wants a lower maximum). A command at
// neutral is always a true zero: PWM disconnected, pin low, bridge off.
#ifndef ROV_DUTY_MIN_PCT
#define ROV_DUTY_MIN_PCT 0
#endif
#ifndef ROV_DUTY_MAX_PCT
#define ROV_DUTY_MAX_PCT 100
#endif

// A reversal passes through zero for this long, milliseconds: the bridge is
// off (coasting) before it drives the other way.
#ifndef ROV_DEAD_TIME_MS
#define ROV_DEAD_TIME_MS 5
#endif

// --- The link to the topside -------------------------------------------------
// The MAVLink system id the board and the topside's vehicle share.
#ifndef ROV_SYSID
#define ROV_SYSID 1
#endif
// The serial port of the link: 0 = Serial (D0/D1, the USB port; the
// bootloader listens there after every reset), 1 = Serial1 (D18 TX1 / D19
// RX1), 2 = Serial2 (D16 TX2 / D17 RX2), for an RS-485 transceiver or a
// serial tether. On 1 or 2 the USB port is left to uploads, and the
// bootloader never hears the link.
#ifndef ROV_LINK_PORT
#define ROV_LINK_PORT 0
#endif
// The link's baud rate, 8N1: 115200, 250000 or 500000 (the topside's URL
// must say the same, e.g. serial:/dev/ttyUSB0:500000). 250000 and 500000
// are exact at 16 MHz; 115200 runs 2.1 % fast (117647), as on every Arduino.
#ifndef ROV_LINK_BAUD
#define ROV_LINK_BAUD 115200
#endif

// --- The depth sensor ----------------------------------------------------------
// A Blue Robotics Bar30 (MS5837-30BA) or Bar02 (MS5837-02BA) on the I2C bus
// at 0x76, told apart by its PROM: 1 looks for one (and keeps looking every
// second while none answers), 0 leaves the driver out.
#ifndef ROV_DEPTH
#define ROV_DEPTH 1
#endif
// Its oversampling, as the datasheet's OSR index: 0..5 for 256..8192. 4
// (OSR 4096: 0.2 mbar RMS on the Bar30, 9.04 ms a conversion) is ArduSub's.
#ifndef ROV_DEPTH_OSR
#define ROV_DEPTH_OSR 4
#endif
