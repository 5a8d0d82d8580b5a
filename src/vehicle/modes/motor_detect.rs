//! MOTOR_DETECT (20): ArduSub's thruster direction detection. While armed,
//! each rear thruster in turn is pulsed (1500 +- 300 PWM for 500 ms, the
//! others neutral, the pulse sent as it is, without MOT_n_DIRECTION) once
//! the vehicle has been still for 500 ms; the gyro's yaw rate at the end of
//! the pulse is compared with what the model predicts for a normal thruster
//! (port forward turns to starboard, yaw rate positive; starboard forward,
//! negative). The result is saved in MOT_n_DIRECTION (persisted as a
//! PARAM_SET is) and reported by STATUSTEXT in ArduSub's words; then the
//! vehicle returns to the mode it came from and disarms.
//!
//! The vertical thruster (3) turns the vehicle about no axis, and ArduSub's
//! detection reads the gyro alone, so it is not detectable this way (its
//! push shows in depth, which ArduSub's detection does not use): it is not
//! pulsed and MOT_3_DIRECTION is left alone.

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::{Cycle, EnterCtx, FlightMode, Mode, ModeInfo};
use crate::mixer::{Demand, NEUTRAL, NEUTRAL_PWM};
use crate::params::Param;

pub static INFO: ModeInfo = ModeInfo {
    number: 20,
    name: "MOTOR_DETECT",
    requires_attitude: true,
    holds_heading: false,
    uses_pilot: false,
    auto: true,
    guided: false,
    make: || Box::new(MotorDetect::new(Mode::MANUAL)),
};

/// Still: squared gyro rate below this (ArduSub's 0.01, (rad/s)^2).
const STILL_RATE2: f32 = 0.01;
/// How long the vehicle must be still, and how long a pulse lasts, us.
const SETTLE_US: u64 = 500_000;
const PULSE_US: u64 = 500_000;
/// Pulse amplitude, PWM from neutral (ArduSub's 300).
const PULSE_PWM: i32 = 300;
/// A yaw rate at the end of a pulse smaller than this is no reading, rad/s.
/// The model predicts about 0.5 rad/s for a 300 PWM pulse of one rear
/// thruster (150 PWM differential); a fifth of that is a clear sign.
const MIN_RATE_RAD_S: f32 = 0.1;
/// Rear thrusters tested, and the sign of yaw rate each gives pushing forward.
const EXPECTED_SIGN: [(usize, f32); 2] = [(0, 1.0), (1, -1.0)];
const DIRECTION_PARAMS: [Param; 2] = [Param::MOT_1_DIRECTION, Param::MOT_2_DIRECTION];

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    /// Waiting for the vehicle to be still since `since_us` for SETTLE_US.
    Settling {
        since_us: Option<u64>,
    },
    Thrusting {
        since_us: u64,
    },
    Done,
}

/// The detection's progress.
pub struct MotorDetect {
    state: State,
    /// Index into [`EXPECTED_SIGN`].
    motor: usize,
    /// +1 forward, -1 the second try backwards.
    direction: i32,
    /// Where to return when done.
    back_to: Mode,
}

impl MotorDetect {
    fn new(back_to: Mode) -> MotorDetect {
        MotorDetect {
            state: State::Settling { since_us: None },
            motor: 0,
            direction: 1,
            back_to,
        }
    }

    fn say(c: &mut Cycle<'_>, sev: MavSeverity, text: String) {
        c.requests.texts.push((sev, text));
    }

    /// The reading at the end of a pulse.
    fn detect(&mut self, c: &mut Cycle<'_>, rate_rad_s: f32) {
        let (out, expected) = EXPECTED_SIGN[self.motor];
        let n = out + 1;
        let seen = if rate_rad_s > MIN_RATE_RAD_S {
            1.0
        } else if rate_rad_s < -MIN_RATE_RAD_S {
            -1.0
        } else {
            0.0
        } * self.direction as f32;
        if seen == expected {
            Self::say(
                c,
                MavSeverity::MAV_SEVERITY_INFO,
                format!("Thruster {n} is ok!"),
            );
            c.requests
                .set_params
                .push((DIRECTION_PARAMS[self.motor], 1.0));
        } else if seen == -expected {
            Self::say(
                c,
                MavSeverity::MAV_SEVERITY_INFO,
                format!("Thruster {n} is reversed! Saving it!"),
            );
            c.requests
                .set_params
                .push((DIRECTION_PARAMS[self.motor], -1.0));
        } else {
            Self::say(
                c,
                MavSeverity::MAV_SEVERITY_INFO,
                "Bad thrust read, trying to push the other way...".into(),
            );
            if self.direction < 0 {
                Self::say(
                    c,
                    MavSeverity::MAV_SEVERITY_WARNING,
                    format!("Failed! Please check Thruster {n} and frame setup!"),
                );
                self.state = State::Done;
                return;
            }
            self.direction = -1;
            self.state = State::Settling { since_us: None };
            return;
        }
        self.motor += 1;
        self.direction = 1;
        self.state = State::Settling { since_us: None };
        if self.motor >= EXPECTED_SIGN.len() {
            Self::say(
                c,
                MavSeverity::MAV_SEVERITY_INFO,
                "Thruster 3 (vertical) is not detectable on this vehicle, left as is".into(),
            );
            Self::say(
                c,
                MavSeverity::MAV_SEVERITY_WARNING,
                "Motor direction detection is complete.".into(),
            );
            self.state = State::Done;
        }
    }
}

impl FlightMode for MotorDetect {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        *self = MotorDetect::new(ctx.from);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        // Whatever happens next starts from the vehicle as it is.
        c.hold.latch(a.yaw_rad);
        c.hold.pi.reset();
        let mut out = NEUTRAL;
        match self.state {
            State::Settling { since_us } => {
                let g2 = a.roll_rate_rad_s.powi(2)
                    + a.pitch_rate_rad_s.powi(2)
                    + a.yaw_rate_rad_s.powi(2);
                let since = if g2 > STILL_RATE2 || !g2.is_finite() {
                    None
                } else {
                    since_us.or(Some(c.now_us))
                };
                self.state = match since {
                    Some(t) if c.now_us.saturating_sub(t) >= SETTLE_US => {
                        State::Thrusting { since_us: c.now_us }
                    }
                    _ => State::Settling { since_us: since },
                };
            }
            State::Thrusting { since_us } => {
                if c.now_us.saturating_sub(since_us) < PULSE_US {
                    let (i, _) = EXPECTED_SIGN[self.motor];
                    out[i] = (NEUTRAL_PWM as i32 + PULSE_PWM * self.direction) as u16;
                } else {
                    self.detect(c, a.yaw_rate_rad_s);
                }
            }
            State::Done => {}
        }
        if self.state == State::Done {
            c.requests.finished = Some(self.back_to);
        }
        c.requests.raw_outputs = Some(out);
        Demand::default()
    }
}
