//! The gamepad's buttons, as ArduSub gives them meaning: QGroundControl sends
//! the raw button bits in MANUAL_CONTROL (`buttons` for 0-15, `buttons2` for
//! 16-31) and the vehicle's BTNn_FUNCTION / BTNn_SFUNCTION parameters say what
//! each does (ArduSub's `JSButton` numbers). A button acts once, on the frame
//! its bit goes from 0 to 1; while any button whose function is "shift" is
//! held, the others act by their SFUNCTION.
//!
//! Owns the joystick state ArduSub keeps beside the sticks: the pilot gain
//! (stepped within JS_GAIN_MIN..JS_GAIN_MAX in JS_GAIN_STEPS), the lights
//! outputs (1100-1900 PWM in JS_LIGHTS_STEPS: Lights1 sent to the board on
//! channel 4; Lights2, which this board has no output for, kept and
//! reported), the camera mount (tilt and pan servos moved while their
//! buttons are held, centred by mount-center; reported, no output on this
//! board) and the input hold (surge and heave latched from the sticks).
//!
//! In: button bits and raw sticks per MANUAL_CONTROL, the parameters. Out:
//! [`Action`]s for the vehicle to carry out (arm, disarm, mode changes,
//! messages to the pilot), the shaped sticks, the gain and the lights pulse.
//! Pure; [`super::pilot`] calls it.

use super::pilot::Sticks;
use crate::params::{Param, ParamStore};

/// ArduSub's button function numbers (`JSButton::button_function_t`) that
/// rovpilot acts on. Every other number (camera trigger and source, relays,
/// servos, trims, scripts) is accepted and does nothing, as on an ArduSub
/// without that hardware.
pub mod function {
    pub const NONE: u8 = 0;
    pub const SHIFT: u8 = 1;
    pub const ARM_TOGGLE: u8 = 2;
    pub const ARM: u8 = 3;
    pub const DISARM: u8 = 4;
    pub const MODE_MANUAL: u8 = 5;
    pub const MODE_STABILIZE: u8 = 6;
    pub const MODE_DEPTH_HOLD: u8 = 7;
    pub const MODE_POSHOLD: u8 = 8;
    pub const MODE_AUTO: u8 = 9;
    pub const MODE_CIRCLE: u8 = 10;
    pub const MODE_GUIDED: u8 = 11;
    pub const MODE_ACRO: u8 = 12;
    pub const MODE_SURFTRAK: u8 = 13;
    pub const MOUNT_CENTER: u8 = 21;
    pub const MOUNT_TILT_UP: u8 = 22;
    pub const MOUNT_TILT_DOWN: u8 = 23;
    pub const MOUNT_PAN_RIGHT: u8 = 26;
    pub const MOUNT_PAN_LEFT: u8 = 27;
    pub const LIGHTS1_CYCLE: u8 = 31;
    pub const LIGHTS1_BRIGHTER: u8 = 32;
    pub const LIGHTS1_DIMMER: u8 = 33;
    pub const LIGHTS2_CYCLE: u8 = 34;
    pub const LIGHTS2_BRIGHTER: u8 = 35;
    pub const LIGHTS2_DIMMER: u8 = 36;
    pub const GAIN_TOGGLE: u8 = 41;
    pub const GAIN_INC: u8 = 42;
    pub const GAIN_DEC: u8 = 43;
    pub const INPUT_HOLD_SET: u8 = 48;
}

/// Number of buttons MANUAL_CONTROL carries (16 in `buttons`, 16 in `buttons2`).
pub const BUTTONS: usize = 32;

/// Lights output range, PWM (ArduSub's lights channel min and max).
pub const LIGHTS_MIN_PWM: u16 = 1100;
pub const LIGHTS_MAX_PWM: u16 = 1900;

/// The mount's servo range and centre, PWM (ArduPilot's SERVOn_MIN, _MAX,
/// _TRIM defaults).
pub const MOUNT_MIN_PWM: f32 = 1100.0;
pub const MOUNT_MAX_PWM: f32 = 1900.0;
pub const MOUNT_TRIM_PWM: f32 = 1500.0;

/// How fast a held tilt or pan button moves the mount, PWM per second: the
/// whole range in 4 s (ArduSub's buttons hold the mount's RC input at full
/// rate while pressed).
pub const MOUNT_RATE_PWM_S: f32 = 200.0;

/// The longest gap between two MANUAL_CONTROL frames that still counts as
/// a button held throughout, s.
const MOUNT_MAX_STEP_S: f32 = 0.1;

/// A servo's pulse as ArduPilot's normalised output: -1 at min, 0 at trim,
/// 1 at max.
pub fn servo_norm(pwm: f32) -> f32 {
    if pwm >= MOUNT_TRIM_PWM {
        (pwm - MOUNT_TRIM_PWM) / (MOUNT_MAX_PWM - MOUNT_TRIM_PWM)
    } else {
        (pwm - MOUNT_TRIM_PWM) / (MOUNT_TRIM_PWM - MOUNT_MIN_PWM)
    }
}

/// The camera mount's two servos and which way each is being driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    pub tilt_pwm: f32,
    pub pan_pwm: f32,
    /// -1, 0 or 1: the direction the held buttons drive tilt and pan.
    tilt_dir: f32,
    pan_dir: f32,
}

impl Default for Mount {
    fn default() -> Self {
        Mount {
            tilt_pwm: MOUNT_TRIM_PWM,
            pan_pwm: MOUNT_TRIM_PWM,
            tilt_dir: 0.0,
            pan_dir: 0.0,
        }
    }
}

/// A stick closer to neutral than this (of full deflection) is neutral for
/// the input hold (ArduSub's 50 of 1000).
const HOLD_NEUTRAL: f32 = 0.05;

/// What a button asks of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Arm,
    Disarm,
    /// Enter the mode with this ArduSub number (refused modes say why).
    Mode(u32),
    /// A message for the pilot (STATUSTEXT, INFO).
    Say(String),
}

/// The joystick state.
#[derive(Debug, Clone)]
pub struct Joystick {
    /// Button bits of the last MANUAL_CONTROL (bit n: button n), for edges.
    prev_bits: u32,
    /// The pilot gain set by the gain buttons; `None`: JS_GAIN_DEFAULT's.
    gain_set: Option<f32>,
    /// Gain toggle: the next press selects the low gain (50 %).
    toggle_to_low: bool,
    /// Lights output, PWM.
    pub lights_pwm: u16,
    /// Lights cycle: the next step brightens.
    lights_rising: bool,
    /// The second lights channel, PWM, and its cycle's direction.
    pub lights2_pwm: u16,
    lights2_rising: bool,
    /// The camera mount.
    pub mount: Mount,
    /// Input hold: surge and heave latched, stick units (-1..1).
    hold: Option<(f32, f32)>,
    /// After the hold is set, the sticks are ignored until they return to
    /// neutral, so letting go does not cancel it.
    hold_wait_neutral: bool,
    /// The raw sticks of the last MANUAL_CONTROL (what the hold latches).
    last_raw: Sticks,
}

impl Default for Joystick {
    fn default() -> Self {
        Joystick {
            prev_bits: 0,
            gain_set: None,
            toggle_to_low: true,
            lights_pwm: LIGHTS_MIN_PWM,
            lights_rising: true,
            lights2_pwm: LIGHTS_MIN_PWM,
            lights2_rising: true,
            mount: Mount::default(),
            hold: None,
            hold_wait_neutral: false,
            last_raw: Sticks::default(),
        }
    }
}

/// The function button `i` has now (`shift`: its SFUNCTION). The table
/// declares BTN0_FUNCTION, BTN0_SFUNCTION, BTN1_FUNCTION, ... in order, so
/// this is an index, not a name search.
pub fn button_function(p: &ParamStore, i: usize, shift: bool) -> u8 {
    if i >= BUTTONS {
        return function::NONE;
    }
    let index = Param::BTN0_FUNCTION as usize + 2 * i + usize::from(shift);
    match p.get_index(index) {
        Some((_, v)) if v.is_finite() && v >= 0.0 => v as u8,
        _ => function::NONE,
    }
}

/// Gain limits from the parameters, ordered even if the user set them crossed.
fn gain_limits(p: &ParamStore) -> (f32, f32, f32) {
    let min = p.value(Param::JS_GAIN_MIN).clamp(0.1, 0.8);
    let max = p.value(Param::JS_GAIN_MAX).clamp(min, 1.0);
    let steps = p.value(Param::JS_GAIN_STEPS).clamp(1.0, 10.0).round();
    (min, max, steps)
}

/// The gain at start, as ArduSub's `init_joystick` picks it: JS_GAIN_DEFAULT
/// when it lies within the limits (or there is one step), else the step
/// nearest the middle.
pub fn initial_gain(p: &ParamStore) -> f32 {
    let (min, max, steps) = gain_limits(p);
    let default = p.value(Param::JS_GAIN_DEFAULT);
    let g = if steps <= 1.0 || (default < max + 0.01 && default > min - 0.01) {
        default.clamp(min, max)
    } else {
        min + ((steps / 2.0).floor() - 1.0) * (max - min) / (steps - 1.0)
    };
    g.clamp(0.1, 1.0)
}

impl Joystick {
    /// The pilot gain now: the fraction of full thrust full stick commands.
    pub fn gain(&self, p: &ParamStore) -> f32 {
        self.gain_set.unwrap_or_else(|| initial_gain(p))
    }

    /// Drops the input hold (on disarm and on a mode change, as ArduSub).
    pub fn clear_hold(&mut self) {
        self.hold = None;
        self.hold_wait_neutral = false;
    }

    /// Whether an input hold is engaged.
    pub fn holding(&self) -> bool {
        self.hold.is_some()
    }

    /// One MANUAL_CONTROL: button edges become actions; `armed` gates the
    /// input hold as ArduSub does.
    pub fn update(&mut self, bits: u32, raw: Sticks, armed: bool, p: &ParamStore) -> Vec<Action> {
        let pressed = |i: usize| bits & (1u32 << i) != 0;
        let shift =
            (0..BUTTONS).any(|i| pressed(i) && button_function(p, i, false) == function::SHIFT);
        let mut actions = Vec::new();
        // The mount moves while its buttons are held (ArduSub sets its RC
        // input on every frame a button is down, not only on the press).
        self.mount.tilt_dir = 0.0;
        self.mount.pan_dir = 0.0;
        for i in (0..BUTTONS).filter(|&i| pressed(i)) {
            let f = button_function(p, i, shift);
            if self.prev_bits & (1u32 << i) == 0 {
                self.press(f, armed, p, &mut actions);
            }
            match f {
                function::MOUNT_TILT_UP => self.mount.tilt_dir = 1.0,
                function::MOUNT_TILT_DOWN => self.mount.tilt_dir = -1.0,
                function::MOUNT_PAN_RIGHT => self.mount.pan_dir = 1.0,
                function::MOUNT_PAN_LEFT => self.mount.pan_dir = -1.0,
                _ => {}
            }
        }
        self.prev_bits = bits;
        // The hold latches the sticks of the frame before the press, as
        // ArduSub's x_last/z_last: a press must not move the sticks it reads.
        self.last_raw = raw;
        actions
    }

    fn press(&mut self, f: u8, armed: bool, p: &ParamStore, out: &mut Vec<Action>) {
        use function as F;
        match f {
            F::ARM_TOGGLE => out.push(if armed { Action::Disarm } else { Action::Arm }),
            F::ARM => out.push(Action::Arm),
            F::DISARM => out.push(Action::Disarm),
            F::MODE_MANUAL => out.push(Action::Mode(19)),
            F::MODE_STABILIZE => out.push(Action::Mode(0)),
            F::MODE_DEPTH_HOLD => out.push(Action::Mode(2)),
            F::MODE_POSHOLD => out.push(Action::Mode(16)),
            F::MODE_AUTO => out.push(Action::Mode(3)),
            F::MODE_CIRCLE => out.push(Action::Mode(7)),
            F::MODE_GUIDED => out.push(Action::Mode(4)),
            F::MODE_ACRO => out.push(Action::Mode(1)),
            F::MODE_SURFTRAK => out.push(Action::Mode(21)),
            F::LIGHTS1_CYCLE | F::LIGHTS1_BRIGHTER | F::LIGHTS1_DIMMER => {
                let steps = lights_steps(p);
                step_lights(&mut self.lights_pwm, &mut self.lights_rising, f - 31, steps);
            }
            F::LIGHTS2_CYCLE | F::LIGHTS2_BRIGHTER | F::LIGHTS2_DIMMER => {
                let steps = lights_steps(p);
                step_lights(
                    &mut self.lights2_pwm,
                    &mut self.lights2_rising,
                    f - 34,
                    steps,
                );
            }
            F::MOUNT_CENTER => {
                self.mount.tilt_pwm = MOUNT_TRIM_PWM;
                self.mount.pan_pwm = MOUNT_TRIM_PWM;
            }
            F::GAIN_TOGGLE => {
                let g = if self.toggle_to_low { 0.5 } else { 1.0 };
                self.toggle_to_low = !self.toggle_to_low;
                self.gain_set = Some(g);
                out.push(Action::Say(format!("#Gain: {:.0}%", g * 100.0)));
            }
            F::GAIN_INC | F::GAIN_DEC => {
                let (min, max, steps) = gain_limits(p);
                let g = if steps <= 1.0 {
                    p.value(Param::JS_GAIN_DEFAULT).clamp(min, max)
                } else {
                    let step = (max - min) / (steps - 1.0);
                    let dir = if f == F::GAIN_INC { 1.0 } else { -1.0 };
                    (self.gain(p) + dir * step).clamp(min, max)
                };
                self.gain_set = Some(g);
                out.push(Action::Say(format!("#Gain is {:.0}%", g * 100.0)));
            }
            F::INPUT_HOLD_SET if armed => {
                let keep = |v: f32| if v.abs() > HOLD_NEUTRAL { v } else { 0.0 };
                let (surge, heave) = (keep(self.last_raw.surge), keep(self.last_raw.heave));
                let was = self.hold.is_some();
                if surge != 0.0 || heave != 0.0 {
                    self.hold = Some((surge, heave));
                    self.hold_wait_neutral = true;
                    out.push(Action::Say("#Input Hold Set".into()));
                } else {
                    self.clear_hold();
                    if was {
                        out.push(Action::Say("#Input Hold Disabled".into()));
                    }
                }
            }
            _ => {}
        }
    }

    /// Moves the mount for `dt_s` the way its held buttons drive it (the
    /// time since the last MANUAL_CONTROL, at most [`MOUNT_MAX_STEP_S`]).
    pub fn move_mount(&mut self, dt_s: f32) {
        let step = MOUNT_RATE_PWM_S * dt_s.clamp(0.0, MOUNT_MAX_STEP_S);
        let m = &mut self.mount;
        m.tilt_pwm = (m.tilt_pwm + m.tilt_dir * step).clamp(MOUNT_MIN_PWM, MOUNT_MAX_PWM);
        m.pan_pwm = (m.pan_pwm + m.pan_dir * step).clamp(MOUNT_MIN_PWM, MOUNT_MAX_PWM);
    }

    /// The sticks the vehicle flies by: with an input hold, surge and heave
    /// are the held values until the sticks have been back at neutral, and
    /// the held values plus the sticks after that.
    pub fn shape(&mut self, raw: Sticks) -> Sticks {
        let Some((surge, heave)) = self.hold else {
            return raw;
        };
        if self.hold_wait_neutral {
            self.hold_wait_neutral =
                !(raw.surge.abs() < HOLD_NEUTRAL && raw.heave.abs() < HOLD_NEUTRAL);
            return Sticks {
                surge,
                heave,
                yaw: raw.yaw,
            };
        }
        Sticks {
            surge: (raw.surge + surge).clamp(-1.0, 1.0),
            heave: (raw.heave + heave).clamp(-1.0, 1.0),
            yaw: raw.yaw,
        }
    }
}

/// JS_LIGHTS_STEPS, within its range.
fn lights_steps(p: &ParamStore) -> u16 {
    p.value(Param::JS_LIGHTS_STEPS).clamp(1.0, 10.0) as u16
}

/// One press on a lights channel, as ArduSub's: `which` 0 cycles (up to the
/// top, then down to the bottom), 1 brightens, 2 dims, by a `steps`th of
/// the range.
fn step_lights(pwm: &mut u16, rising: &mut bool, which: u8, steps: u16) {
    let step = (LIGHTS_MAX_PWM - LIGHTS_MIN_PWM) / steps.max(1);
    let up = match which {
        1 => true,
        2 => false,
        _ => *rising,
    };
    let l = if up {
        pwm.saturating_add(step)
    } else {
        pwm.saturating_sub(step)
    };
    *pwm = l.clamp(LIGHTS_MIN_PWM, LIGHTS_MAX_PWM);
    if which == 0 && (*pwm >= LIGHTS_MAX_PWM || *pwm <= LIGHTS_MIN_PWM) {
        *rising = !*rising;
    }
}

#[cfg(test)]
#[path = "buttons_tests.rs"]
mod tests;
