//! ArduSub's heading hold as a pure controller, written from ArduPilot's
//! source (not copied): the yaw axis of `AC_AttitudeControl` with the
//! Sub defaults of `AC_AttitudeControl_Sub`, and the stick-release rule of
//! `ArduSub/mode_stabilize.cpp`. The files, functions and defaults used are
//! listed in `docs/heading-benchmark.md`.
//!
//! The chain, once per sample:
//! 1. input shaping: a yaw *rate* request (the pilot's stick, or zero for
//!    250 ms after it centres) is acceleration-limited
//!    ([`YawConfig::accel_max_rad_s2`], `input_shaping_ang_vel`); a yaw
//!    *angle* request (the heading held) becomes a rate through
//!    [`sqrt_controller`] with gain `1/ATC_INPUT_TC`, limited to
//!    `ATC_RATE_Y_MAX`, acceleration-limited (`input_shaping_angle`) and
//!    limited to `ATC_SLEW_YAW` (`slew_yaw` of
//!    `input_euler_angle_roll_pitch_yaw`). The
//!    shaped rate moves the attitude target and is fed forward.
//! 2. the angle P loop (`ATC_ANG_YAW_P`): the error between the attitude
//!    target and the heading, limited to what the rate loop can correct
//!    (the inverse of the sqrt controller at the rate error that saturates
//!    the rate P term, at most 45 deg), through [`sqrt_controller`] with
//!    half of `ATC_ACCEL_Y_MAX` clamped to 10..120 deg/s/s.
//! 3. the rate PID (`ATC_RAT_YAW_*`, `AC_PID::update_all`): target filter
//!    FLTT, error filter FLTE, derivative filter FLTD, the integrator
//!    clamped to IMAX and frozen while the output is saturated unless it
//!    shrinks, the output limited to the thrusters' range.
//!
//! Units: ArduSub's rate PID outputs a normalised yaw command (-1..1, the
//! mixer's full differential range). Here it outputs differential PWM
//! directly, so the rate gains are ArduSub's multiplied by
//! [`PWM_PER_UNIT`] (one unit = 400 PWM, MOT_PWM_MAX - 1500: the mixer's
//! full differential range); [`YawConfig::sub_defaults`] is exactly that.
//!
//! In: the heading and gyro yaw rate (rad, rad/s), the sample period, the
//! pilot's rate request. Out: differential thrust, PWM. No I/O, no clock.

use crate::model::wrap_pi;

/// Differential PWM of one unit of ArduSub's normalised yaw command.
pub const PWM_PER_UNIT: f32 = 400.0;

/// After the stick centres, zero rate is commanded this long before the
/// heading is captured (`mode_stabilize.cpp`: 250 ms).
pub const RELEASE_ZERO_RATE_S: f32 = 0.25;

/// Largest heading error the angle loop sees (AC_ATTITUDE_YAW_MAX_ERROR_ANGLE, 45 deg).
pub const YAW_MAX_ERROR_RAD: f32 = std::f32::consts::FRAC_PI_4;

/// Bounds of the angle loop's acceleration limit (AC_ATTITUDE_ACCEL_Y_CONTROLLER_MIN/MAX_RADSS).
pub const ANGLE_ACCEL_MIN_RAD_S2: f32 = 10.0 * std::f32::consts::PI / 180.0;
pub const ANGLE_ACCEL_MAX_RAD_S2: f32 = 120.0 * std::f32::consts::PI / 180.0;

/// Why a configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum YawError {
    #[error("{name} must be a finite number >= 0, got {value}")]
    Bad { name: &'static str, value: f32 },
}

/// The cascade's gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawConfig {
    /// ATC_ANG_YAW_P: rate demanded per rad of heading error, 1/s.
    pub ang_p: f32,
    /// ATC_RAT_YAW_P, PWM per rad/s.
    pub rate_p_pwm: f32,
    /// ATC_RAT_YAW_I, PWM per rad (per rad/s, per s).
    pub rate_i_pwm: f32,
    /// ATC_RAT_YAW_D, PWM per rad/s/s.
    pub rate_d_pwm: f32,
    /// ATC_RAT_YAW_IMAX, PWM.
    pub imax_pwm: f32,
    /// ATC_RAT_YAW_FLTT / FLTE / FLTD, Hz (0: no filter).
    pub fltt_hz: f32,
    pub flte_hz: f32,
    pub fltd_hz: f32,
    /// Output limit (THR_LIMIT), PWM.
    pub limit_pwm: f32,
    /// ATC_INPUT_TC, s.
    pub input_tc_s: f32,
    /// ATC_ACCEL_Y_MAX, rad/s/s (0: no limit).
    pub accel_max_rad_s2: f32,
    /// ATC_RATE_Y_MAX, rad/s (0: no limit).
    pub rate_max_rad_s: f32,
    /// ATC_SLEW_YAW: the largest rate of the shaped target while a
    /// heading is held, rad/s (0: no limit).
    pub slew_yaw_rad_s: f32,
}

impl YawConfig {
    /// ArduSub's Sub defaults (`AC_AttitudeControl_Sub.h`: ANGLE_P 6,
    /// ACCEL_Y_MAX 110000 cdeg/s/s, RATE_YAW P 0.18 I 0.018 D 0 IMAX 0.222,
    /// FILT_HZ 5 as FLTT and FLTD, FLTE 0; `AC_AttitudeControl.cpp`:
    /// INPUT_TC 0.15, RATE_Y_MAX 0, SLEW_YAW 6000 cdeg/s) with the rate
    /// gains in PWM
    /// ([`PWM_PER_UNIT`]) and the full thruster range.
    pub fn sub_defaults() -> YawConfig {
        YawConfig {
            ang_p: 6.0,
            rate_p_pwm: 0.18 * PWM_PER_UNIT,
            rate_i_pwm: 0.018 * PWM_PER_UNIT,
            rate_d_pwm: 0.0,
            imax_pwm: 0.222 * PWM_PER_UNIT,
            fltt_hz: 5.0,
            flte_hz: 0.0,
            fltd_hz: 5.0,
            limit_pwm: PWM_PER_UNIT,
            input_tc_s: 0.15,
            accel_max_rad_s2: 1100f32.to_radians(),
            rate_max_rad_s: 0.0,
            slew_yaw_rad_s: 60f32.to_radians(),
        }
    }

    /// The configuration, or the first field that is not a finite number >= 0.
    pub fn checked(self) -> Result<YawConfig, YawError> {
        for (name, value) in [
            ("ang_p", self.ang_p),
            ("rate_p_pwm", self.rate_p_pwm),
            ("rate_i_pwm", self.rate_i_pwm),
            ("rate_d_pwm", self.rate_d_pwm),
            ("imax_pwm", self.imax_pwm),
            ("fltt_hz", self.fltt_hz),
            ("flte_hz", self.flte_hz),
            ("fltd_hz", self.fltd_hz),
            ("limit_pwm", self.limit_pwm),
            ("input_tc_s", self.input_tc_s),
            ("accel_max_rad_s2", self.accel_max_rad_s2),
            ("rate_max_rad_s", self.rate_max_rad_s),
            ("slew_yaw_rad_s", self.slew_yaw_rad_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(YawError::Bad { name, value });
            }
        }
        Ok(self)
    }
}

/// ArduPilot's square-root controller (`AP_Math/control.cpp`): `error * p`
/// near zero, and beyond `accel_max / p^2` the rate that stops within
/// `error` at `accel_max`; limited so one step of `dt` does not pass zero.
pub fn sqrt_controller(error: f32, p: f32, accel_max: f32, dt_s: f32) -> f32 {
    let rate = if accel_max <= 0.0 {
        error * p
    } else if p == 0.0 {
        (2.0 * accel_max * error.abs()).sqrt() * error.signum()
    } else {
        let linear_dist = accel_max / (p * p);
        if error.abs() > linear_dist {
            (2.0 * accel_max * (error.abs() - linear_dist / 2.0)).sqrt() * error.signum()
        } else {
            error * p
        }
    };
    if dt_s > 0.0 {
        rate.clamp(-error.abs() / dt_s, error.abs() / dt_s)
    } else {
        rate
    }
}

/// The error at which [`sqrt_controller`] (without its dt limit) outputs
/// `output` (`inv_sqrt_controller`).
pub fn inv_sqrt_controller(output: f32, p: f32, accel_max: f32) -> f32 {
    if accel_max > 0.0 && p == 0.0 {
        return output * output / (2.0 * accel_max);
    }
    if accel_max <= 0.0 {
        return if p == 0.0 { 0.0 } else { output / p };
    }
    let linear_rate = accel_max / p;
    if output.abs() < linear_rate {
        return output / p;
    }
    let linear_dist = accel_max / (p * p);
    (linear_dist / 2.0 + output * output / (2.0 * accel_max)) * output.signum()
}

/// `target` moved towards `desired` by at most `accel_max * dt` (no limit
/// when `accel_max` is 0): `input_shaping_ang_vel` without a time constant.
pub fn shape_rate(target: f32, desired: f32, accel_max: f32, dt_s: f32) -> f32 {
    if accel_max > 0.0 {
        let d = accel_max * dt_s;
        desired.clamp(target - d, target + d)
    } else {
        desired
    }
}

/// A first-order low-pass's gain for one step (`get_filt_alpha`; 1 when off).
pub fn filt_alpha(dt_s: f32, hz: f32) -> f32 {
    if hz <= 0.0 {
        return 1.0;
    }
    let rc = 1.0 / (2.0 * std::f32::consts::PI * hz);
    dt_s / (dt_s + rc)
}

/// The rate PID's state (`AC_PID`).
#[derive(Debug, Clone, Default)]
pub struct RatePid {
    /// Filtered target, rad/s.
    target: f32,
    /// Filtered error, rad/s.
    error: f32,
    /// Filtered derivative of the error, rad/s/s.
    derivative: f32,
    /// Integral term, PWM.
    integrator_pwm: f32,
    /// The filters start from the next sample.
    fresh: bool,
    /// Last output, PWM.
    output_pwm: f32,
    /// Last P and D terms, PWM (for PID_TUNING).
    p_pwm: f32,
    d_pwm: f32,
}

impl RatePid {
    pub fn new() -> RatePid {
        RatePid {
            fresh: true,
            ..RatePid::default()
        }
    }

    /// One step towards `target_rad_s` from `measured_rad_s`, PWM.
    pub fn update(
        &mut self,
        target_rad_s: f32,
        measured_rad_s: f32,
        dt_s: f32,
        c: &YawConfig,
    ) -> f32 {
        if !(target_rad_s.is_finite() && measured_rad_s.is_finite()) {
            return 0.0;
        }
        if self.fresh {
            self.fresh = false;
            self.target = target_rad_s;
            self.error = target_rad_s - measured_rad_s;
            self.derivative = 0.0;
        } else {
            let last = self.error;
            self.target += filt_alpha(dt_s, c.fltt_hz) * (target_rad_s - self.target);
            self.error +=
                filt_alpha(dt_s, c.flte_hz) * ((self.target - measured_rad_s) - self.error);
            if dt_s > 0.0 {
                let raw = (self.error - last) / dt_s;
                self.derivative += filt_alpha(dt_s, c.fltd_hz) * (raw - self.derivative);
            }
        }
        // Anti-windup: while saturated the integrator may only shrink.
        let saturated = self.output_pwm.abs() >= c.limit_pwm;
        if c.rate_i_pwm == 0.0 {
            self.integrator_pwm = 0.0;
        } else if dt_s > 0.0
            && (!saturated
                || (self.integrator_pwm > 0.0 && self.error < 0.0)
                || (self.integrator_pwm < 0.0 && self.error > 0.0))
        {
            self.integrator_pwm = (self.integrator_pwm + self.error * c.rate_i_pwm * dt_s)
                .clamp(-c.imax_pwm, c.imax_pwm);
        }
        self.p_pwm = self.error * c.rate_p_pwm;
        self.d_pwm = self.derivative * c.rate_d_pwm;
        let out = self.p_pwm + self.integrator_pwm + self.d_pwm;
        self.output_pwm = out.clamp(-c.limit_pwm, c.limit_pwm);
        self.output_pwm
    }

    /// Sets the integrator so the output continues from `output_pwm`
    /// (bumpless entry), clamped to IMAX.
    pub fn preload(&mut self, output_pwm: f32, c: &YawConfig) {
        self.integrator_pwm = if output_pwm.is_finite() {
            output_pwm.clamp(-c.imax_pwm, c.imax_pwm)
        } else {
            0.0
        };
        self.output_pwm = self.integrator_pwm;
        self.fresh = true;
    }

    pub fn output_pwm(&self) -> f32 {
        self.output_pwm
    }

    /// The last step's P, I and D terms, PWM.
    pub fn terms_pwm(&self) -> (f32, f32, f32) {
        (self.p_pwm, self.integrator_pwm, self.d_pwm)
    }
}

/// What the pilot asks of the cascade this sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum YawInput {
    /// A yaw rate (the stick outside its dead zone), rad/s.
    Rate(f32),
    /// No stick: hold a heading (captured 250 ms after release).
    Hold,
}

/// The cascade's state: attitude target, shaped rate, release timer, PID.
#[derive(Debug, Clone)]
pub struct ArduSubYaw {
    /// Attitude target, rad (`_euler_angle_target.z`).
    pub target_rad: f32,
    /// Shaped rate target fed forward, rad/s (`_euler_rate_target.z`).
    rate_target_rad_s: f32,
    /// Heading held once captured (`last_pilot_heading`), rad.
    pub held_rad: f32,
    /// Time since the stick centred, s (None: steering, or captured).
    since_release_s: Option<f32>,
    pid: RatePid,
}

impl Default for ArduSubYaw {
    fn default() -> Self {
        ArduSubYaw {
            target_rad: 0.0,
            rate_target_rad_s: 0.0,
            held_rad: 0.0,
            since_release_s: None,
            pid: RatePid::new(),
        }
    }
}

impl ArduSubYaw {
    /// Takes over at heading `yaw_rad` with `output_pwm` being applied.
    pub fn engage(&mut self, yaw_rad: f32, output_pwm: f32, c: &YawConfig) {
        self.target_rad = wrap_pi(yaw_rad);
        self.held_rad = self.target_rad;
        self.rate_target_rad_s = 0.0;
        self.since_release_s = None;
        self.pid.preload(output_pwm, c);
    }

    /// Starts afresh at heading `yaw_rad`: no target rate, no integrator.
    pub fn reset(&mut self, yaw_rad: f32) {
        *self = ArduSubYaw::default();
        self.target_rad = wrap_pi(yaw_rad);
        self.held_rad = self.target_rad;
    }

    /// Holds `heading_rad` from now on (GUIDED's target, a failsafe's latch).
    pub fn hold(&mut self, heading_rad: f32) {
        self.held_rad = wrap_pi(heading_rad);
        self.since_release_s = None;
    }

    /// Whether the 250 ms of zero rate after a release are running.
    pub fn releasing(&self) -> bool {
        self.since_release_s.is_some()
    }

    /// One sample: the pilot's input, the heading and gyro rate; PWM out.
    pub fn update(
        &mut self,
        input: YawInput,
        yaw_rad: f32,
        gyro_rad_s: f32,
        dt_s: f32,
        c: &YawConfig,
    ) -> f32 {
        if !(yaw_rad.is_finite() && gyro_rad_s.is_finite()) {
            return 0.0;
        }
        let accel = c.accel_max_rad_s2;
        match input {
            YawInput::Rate(r) => {
                self.since_release_s = Some(0.0);
                self.held_rad = wrap_pi(yaw_rad);
                self.rate_target_rad_s = shape_rate(self.rate_target_rad_s, r, accel, dt_s);
            }
            YawInput::Hold => {
                let zero_rate = match self.since_release_s {
                    Some(t) if t < RELEASE_ZERO_RATE_S => {
                        self.since_release_s = Some(t + dt_s);
                        true
                    }
                    _ => {
                        self.since_release_s = None;
                        false
                    }
                };
                if zero_rate {
                    self.held_rad = wrap_pi(yaw_rad);
                    self.rate_target_rad_s = shape_rate(self.rate_target_rad_s, 0.0, accel, dt_s);
                } else {
                    let err = wrap_pi(self.held_rad - self.target_rad);
                    let mut desired =
                        sqrt_controller(err, 1.0 / c.input_tc_s.max(0.01), accel, dt_s);
                    if c.rate_max_rad_s > 0.0 {
                        desired = desired.clamp(-c.rate_max_rad_s, c.rate_max_rad_s);
                    }
                    let shaped = shape_rate(self.rate_target_rad_s, desired, accel, dt_s);
                    // `slew_yaw`: the held heading is approached at most at
                    // ATC_SLEW_YAW (and ATC_RATE_Y_MAX when set).
                    let slew = match (c.rate_max_rad_s > 0.0, c.slew_yaw_rad_s > 0.0) {
                        (true, true) => c.rate_max_rad_s.min(c.slew_yaw_rad_s),
                        (true, false) => c.rate_max_rad_s,
                        (false, true) => c.slew_yaw_rad_s,
                        (false, false) => f32::INFINITY,
                    };
                    self.rate_target_rad_s = shaped.clamp(-slew, slew);
                }
            }
        }
        self.target_rad = wrap_pi(self.target_rad + self.rate_target_rad_s * dt_s);
        // The angle loop, its error limited to what the rate loop corrects.
        let angle_accel = (accel / 2.0).clamp(ANGLE_ACCEL_MIN_RAD_S2, ANGLE_ACCEL_MAX_RAD_S2);
        let mut err = wrap_pi(self.target_rad - yaw_rad);
        if c.rate_p_pwm > 0.0 && c.ang_p > 0.0 {
            let max_err = inv_sqrt_controller(c.limit_pwm / c.rate_p_pwm, c.ang_p, angle_accel)
                .min(YAW_MAX_ERROR_RAD);
            if err.abs() > max_err {
                err = err.clamp(-max_err, max_err);
                self.target_rad = wrap_pi(yaw_rad + err);
            }
        }
        let mut rate = sqrt_controller(err, c.ang_p, angle_accel, dt_s) + self.rate_target_rad_s;
        if c.rate_max_rad_s > 0.0 {
            rate = rate.clamp(-c.rate_max_rad_s, c.rate_max_rad_s);
        }
        self.pid.update(rate, gyro_rad_s, dt_s, c)
    }

    pub fn output_pwm(&self) -> f32 {
        self.pid.output_pwm()
    }

    /// The rate PID's last P, I and D terms, PWM.
    pub fn terms_pwm(&self) -> (f32, f32, f32) {
        self.pid.terms_pwm()
    }
}

#[cfg(test)]
#[path = "ardusub_yaw_tests.rs"]
mod tests;
