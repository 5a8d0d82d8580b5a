//! Depth control, pure maths: ArduSub's vertical position controller
//! (AC_PosControl's U axis) as a cascade of three loops, each in
//! ArduSub's units so its `PSC_*` parameters read as they do there:
//!
//! 1. position: the altitude error through a square-root controller
//!    (`PSC_POSZ_P`, linear near the target, limited to the acceleration
//!    available far from it) gives a velocity correction;
//! 2. velocity: the velocity error times `PSC_VELZ_P` gives an acceleration
//!    target, on top of the shaped command's own acceleration;
//! 3. acceleration: a PID on the acceleration error in cm/s^2
//!    (`PSC_ACCZ_P/I/D`, integrator limited to `PSC_ACCZ_IMAX`, error
//!    filtered at `PSC_ACCZ_FLTE`), whose output times 0.001 is throttle,
//!    0.5 of throttle being the vertical thruster's full 400 us.
//!
//! The pilot's climb rate is shaped before it reaches the target: the
//! desired velocity moves toward the command at no more than
//! `PILOT_ACCEL_Z`, and the target altitude integrates it, so a released
//! stick stops the vehicle at its stopping point with no bounce back.
//!
//! In: the depth estimate (altitude, climb, vertical acceleration), the
//! commanded climb rate, gains and limits, the sample time. Out: the
//! vertical thruster's offset from neutral, us (positive up).

/// One unit of ArduSub's throttle, in us of pulse (1100..1900 is 0..1).
pub const PWM_PER_THROTTLE: f64 = 800.0;

/// The vertical thruster's largest offset, us.
pub const MAX_HEAVE_PWM: f64 = 400.0;

/// The cascade's gains, in ArduSub's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PscGains {
    /// Position P, 1/s (`PSC_POSZ_P`).
    pub pos_p: f64,
    /// Velocity P, 1/s (`PSC_VELZ_P`).
    pub vel_p: f64,
    /// Acceleration P, throttle per 1000 cm/s^2 (`PSC_ACCZ_P`).
    pub acc_p: f64,
    /// Acceleration I (`PSC_ACCZ_I`), per s.
    pub acc_i: f64,
    /// Acceleration D (`PSC_ACCZ_D`), s.
    pub acc_d: f64,
    /// The integrator's limit, in the PID's output units (`PSC_ACCZ_IMAX`;
    /// 1000 is full throttle).
    pub acc_imax: f64,
    /// The acceleration error's filter, Hz (`PSC_ACCZ_FLTE`; 0: none).
    pub acc_filt_hz: f64,
}

impl Default for PscGains {
    /// This vehicle's defaults: ArduSub's velocity gain (8) as it is, its
    /// position gain halved (3 to 1.5: at 3 the vehicle, slowed by its
    /// thruster's 0.3 s lag, comes back 13 mm after a stop; at 1.5, 7 mm);
    /// its acceleration PID (0.5, 0.1, IMAX 100) scaled
    /// to a vehicle of 2.7 kg with added mass whose vertical thruster gives
    /// 2.25 N (a BlueROV2 moves 20 times the mass per unit of throttle), and
    /// its integrator's limit widened to hold 1.8 N of buoyancy; the error
    /// filter at 10 Hz, the 50 Hz loop's own band. The grid behind them:
    /// `cargo test --lib gain_grid -- --ignored --nocapture`.
    fn default() -> Self {
        PscGains {
            pos_p: 1.5,
            vel_p: 8.0,
            acc_p: 10.0,
            acc_i: 6.0,
            acc_d: 0.0,
            acc_imax: 400.0,
            acc_filt_hz: 10.0,
        }
    }
}

/// Speed and acceleration limits, SI (from `PILOT_SPEED_UP/DN` and
/// `PILOT_ACCEL_Z`, which ArduSub gives in cm/s and cm/s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PscLimits {
    pub speed_up_m_s: f64,
    pub speed_dn_m_s: f64,
    pub accel_m_s2: f64,
}

impl PscLimits {
    /// From ArduSub's parameters (cm/s, cm/s^2); `PILOT_SPEED_DN` 0 means
    /// `PILOT_SPEED_UP`, as ArduSub reads it. Never below 1 cm/s.
    pub fn from_pilot_cm(up_cm_s: f64, dn_cm_s: f64, accel_cm_s2: f64) -> PscLimits {
        let pos = |v: f64, fallback: f64| {
            if v.is_finite() && v > 0.0 {
                v
            } else {
                fallback
            }
        };
        let up = pos(up_cm_s, 50.0).max(1.0);
        PscLimits {
            speed_up_m_s: up / 100.0,
            speed_dn_m_s: pos(dn_cm_s, up).max(1.0) / 100.0,
            accel_m_s2: pos(accel_cm_s2, 100.0).max(1.0) / 100.0,
        }
    }
}

/// ArduPilot's square-root controller: `p * error` near the target, and
/// far from it the speed from which acceleration `accel_max` stops in the
/// remaining distance.
pub fn sqrt_controller(error: f64, p: f64, accel_max: f64) -> f64 {
    if accel_max <= 0.0 || p <= 0.0 {
        return error * p;
    }
    let linear = accel_max / (p * p);
    if error.abs() > linear {
        error.signum() * (2.0 * accel_max * (error.abs() - linear / 2.0)).sqrt()
    } else {
        error * p
    }
}

/// The position error from which the square-root controller asks for
/// `speed_m_s` (the inverse of [`sqrt_controller`]).
pub fn stopping_distance_m(speed_m_s: f64, p: f64, accel_max: f64) -> f64 {
    if p <= 0.0 {
        return f64::INFINITY;
    }
    if accel_max <= 0.0 {
        return speed_m_s / p;
    }
    let linear = accel_max / (p * p);
    if speed_m_s <= linear * p {
        speed_m_s / p
    } else {
        speed_m_s * speed_m_s / (2.0 * accel_max) + linear / 2.0
    }
}

/// The pilot's climb rate from the throttle stick (-1..1, positive up), as
/// ArduSub's `get_pilot_desired_climb_rate`: nothing within the dead zone
/// (a fraction of the stick), then linear to the speed limit.
pub fn pilot_climb_rate_m_s(stick: f64, dead_zone: f64, lim: &PscLimits) -> f64 {
    let s = if stick.is_finite() {
        stick.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let dz = dead_zone.clamp(0.0, 0.9);
    if s.abs() <= dz {
        return 0.0;
    }
    let frac = (s.abs() - dz) / (1.0 - dz);
    if s > 0.0 {
        frac * lim.speed_up_m_s
    } else {
        -frac * lim.speed_dn_m_s
    }
}

/// What the controller did in its last update (PID_TUNING's terms).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PscTerms {
    /// Target and measured acceleration, m/s^2.
    pub accel_target_m_s2: f64,
    pub accel_m_s2: f64,
    /// The acceleration PID's P, I and D, us.
    pub p_pwm: f64,
    pub i_pwm: f64,
    pub d_pwm: f64,
}

/// The depth row of the stacked LQI ([`crate::tune::mimo`]): thrust per
/// metre of depth error, per m/s of its rate, per metre-second of its
/// integral, us.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LqiGains {
    pub pos_pwm_m: f64,
    pub vel_pwm_m_s: f64,
    pub int_pwm_m_s: f64,
}

/// The cascade's state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DepthController {
    /// The altitude held or moved, m (negative below the surface).
    pub target_alt_m: f64,
    /// The shaped command's velocity and acceleration, m/s, m/s^2 (up).
    vel_desired_m_s: f64,
    accel_desired_m_s2: f64,
    /// The acceleration PID's integrator, in its output units.
    integ: f64,
    /// The filtered acceleration error, cm/s^2, and the last one (for D).
    err_filt: f64,
    last_err: Option<f64>,
    terms: PscTerms,
    /// The thruster saturated in the last update: +1 up, -1 down, 0 not.
    saturated: i8,
    /// The climb measured in the last update, m/s.
    last_climb_m_s: f64,
}

impl DepthController {
    /// Starts at the vehicle's altitude and climb (bumpless: the desired
    /// velocity starts at the one the vehicle has), with the integrator at
    /// `integ_pwm` (the thrust already holding it, us).
    pub fn new(alt_m: f64, climb_m_s: f64, integ_pwm: f64) -> DepthController {
        DepthController {
            target_alt_m: alt_m,
            vel_desired_m_s: climb_m_s,
            integ: integ_pwm / PWM_PER_THROTTLE * 1000.0,
            ..Default::default()
        }
    }

    /// The shaped command's velocity now, m/s (up).
    pub fn vel_desired_m_s(&self) -> f64 {
        self.vel_desired_m_s
    }

    pub fn terms(&self) -> PscTerms {
        self.terms
    }

    /// Moves the target at `climb_m_s` (limited to the speeds), reached
    /// at no more than the acceleration limit.
    pub fn set_climb_rate(&mut self, climb_m_s: f64, lim: &PscLimits, dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return;
        }
        let cmd = if climb_m_s.is_finite() {
            climb_m_s.clamp(-lim.speed_dn_m_s, lim.speed_up_m_s)
        } else {
            0.0
        };
        let step = lim.accel_m_s2 * dt_s;
        // Where the thruster is at its limit the vehicle cannot go faster
        // that way: the desired velocity does not run ahead of the one it
        // has (ArduPilot's motor-limit flags), so the target stays with it
        // and a release stops where the vehicle is.
        let mut vel = self.vel_desired_m_s;
        if self.saturated < 0 && vel < self.last_climb_m_s {
            vel = self.last_climb_m_s.min(0.0);
        }
        if self.saturated > 0 && vel > self.last_climb_m_s {
            vel = self.last_climb_m_s.max(0.0);
        }
        self.vel_desired_m_s = vel;
        let dv = (cmd - self.vel_desired_m_s).clamp(-step, step);
        self.vel_desired_m_s += dv;
        self.accel_desired_m_s2 = dv / dt_s;
        self.target_alt_m += self.vel_desired_m_s * dt_s;
    }

    /// Holds the target no higher than `alt_m` (the surface), stopping
    /// an upward command there.
    pub fn limit_target_below(&mut self, alt_m: f64) {
        if self.target_alt_m > alt_m {
            self.target_alt_m = alt_m;
            self.vel_desired_m_s = self.vel_desired_m_s.min(0.0);
            self.accel_desired_m_s2 = self.accel_desired_m_s2.min(0.0);
        }
    }

    /// One update: the vertical thruster's offset, us (positive up).
    pub fn update(
        &mut self,
        alt_m: f64,
        climb_m_s: f64,
        accel_up_m_s2: f64,
        g: &PscGains,
        lim: &PscLimits,
        dt_s: f64,
    ) -> f64 {
        if ![alt_m, climb_m_s, accel_up_m_s2, dt_s]
            .iter()
            .all(|v| v.is_finite())
            || dt_s <= 0.0
        {
            return self.output_pwm(self.integ);
        }
        // Position: the target is kept within the distance the largest
        // correction speed comes from (the leash), the correction limited
        // to what the vehicle can stop from, the velocity to the limits.
        let leash = stopping_distance_m(
            lim.speed_up_m_s.max(lim.speed_dn_m_s),
            g.pos_p,
            lim.accel_m_s2,
        );
        self.target_alt_m = self.target_alt_m.clamp(alt_m - leash, alt_m + leash);
        let e_pos = self.target_alt_m - alt_m;
        let vel_target = (self.vel_desired_m_s + sqrt_controller(e_pos, g.pos_p, lim.accel_m_s2))
            .clamp(-lim.speed_dn_m_s, lim.speed_up_m_s);
        // Velocity.
        let accel_target = self.accel_desired_m_s2 + g.vel_p * (vel_target - climb_m_s);
        // Acceleration PID, cm/s^2 in, throttle * 1000 out.
        let e = (accel_target - accel_up_m_s2) * 100.0;
        let alpha = if g.acc_filt_hz > 0.0 {
            let rc = 1.0 / (std::f64::consts::TAU * g.acc_filt_hz);
            dt_s / (dt_s + rc)
        } else {
            1.0
        };
        self.err_filt += (e - self.err_filt) * alpha;
        let d = match self.last_err {
            Some(last) => g.acc_d * (self.err_filt - last) / dt_s,
            None => 0.0,
        };
        self.last_err = Some(self.err_filt);
        let p = g.acc_p * self.err_filt;
        let unclamped = p + self.integ + d;
        let full = MAX_HEAVE_PWM / PWM_PER_THROTTLE * 1000.0;
        // The integrator stops where the thruster saturates in its direction.
        let i_step = g.acc_i * self.err_filt * dt_s;
        if !((unclamped >= full && i_step > 0.0) || (unclamped <= -full && i_step < 0.0)) {
            self.integ = (self.integ + i_step).clamp(-g.acc_imax, g.acc_imax);
        }
        let out = p + self.integ + d;
        self.saturated = if out >= full {
            1
        } else if out <= -full {
            -1
        } else {
            0
        };
        self.last_climb_m_s = climb_m_s;
        let scale = PWM_PER_THROTTLE / 1000.0;
        self.terms = PscTerms {
            accel_target_m_s2: accel_target,
            accel_m_s2: accel_up_m_s2,
            p_pwm: p * scale,
            i_pwm: self.integ * scale,
            d_pwm: d * scale,
        };
        self.output_pwm(out)
    }

    fn output_pwm(&self, out: f64) -> f64 {
        (out * PWM_PER_THROTTLE / 1000.0).clamp(-MAX_HEAVE_PWM, MAX_HEAVE_PWM)
    }

    /// One update of the stacked LQI's depth row ([`LqiGains`]) instead of
    /// the cascade, on the same shaped target: `u = k_pos e + k_vel e' +
    /// k_int int(e)` with `e` the target's altitude less the vehicle's, the
    /// integrator (in us) held where the thruster saturates its way.
    /// Returns the vertical thruster's offset, us (positive up).
    pub fn update_lqi(
        &mut self,
        alt_m: f64,
        climb_m_s: f64,
        k: &LqiGains,
        lim: &PscLimits,
        dt_s: f64,
    ) -> f64 {
        if ![alt_m, climb_m_s, dt_s].iter().all(|v| v.is_finite()) || dt_s <= 0.0 {
            return self.output_pwm(self.integ);
        }
        // The same leash as the cascade's, at the LQI's own stiffness.
        let leash = lim.speed_up_m_s.max(lim.speed_dn_m_s) * 2.0;
        self.target_alt_m = self.target_alt_m.clamp(alt_m - leash, alt_m + leash);
        let e = self.target_alt_m - alt_m;
        let de = self.vel_desired_m_s - climb_m_s;
        // The integrator lives in the cascade's units (bumpless either way).
        let mut i_pwm = self.integ_pwm();
        let unclamped = k.pos_pwm_m * e + k.vel_pwm_m_s * de + i_pwm;
        let i_step = k.int_pwm_m_s * e * dt_s;
        if !((unclamped >= MAX_HEAVE_PWM && i_step > 0.0)
            || (unclamped <= -MAX_HEAVE_PWM && i_step < 0.0))
        {
            i_pwm = (i_pwm + i_step).clamp(-MAX_HEAVE_PWM, MAX_HEAVE_PWM);
            self.integ = i_pwm / PWM_PER_THROTTLE * 1000.0;
        }
        let out = k.pos_pwm_m * e + k.vel_pwm_m_s * de + i_pwm;
        self.saturated = if out >= MAX_HEAVE_PWM {
            1
        } else if out <= -MAX_HEAVE_PWM {
            -1
        } else {
            0
        };
        self.last_climb_m_s = climb_m_s;
        out.clamp(-MAX_HEAVE_PWM, MAX_HEAVE_PWM)
    }

    /// The integrator as thrust, us (what holds the vehicle against its
    /// buoyancy).
    pub fn integ_pwm(&self) -> f64 {
        self.integ * PWM_PER_THROTTLE / 1000.0
    }
}

#[cfg(test)]
#[path = "depth_tests.rs"]
mod tests;
