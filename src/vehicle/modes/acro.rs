//! ACRO (1): the yaw stick commands a yaw rate (full stick: ACRO_YAW_P x
//! 45 deg/s, as ArduSub scales its 4500 cdeg stick) and a PI loop on the
//! gyro's yaw rate (the estimator's `yaw_rate_rad_s`) holds it, with
//! ATC_RAT_YAW_P/I/IMAX; no heading is held, so centred sticks hold a zero
//! rate. Surge and heave pass through from the sticks.
//!
//! The shared heading controller is kept following the vehicle (its target
//! latched, its integrator preloaded with ACRO's output) so that a switch to
//! STABILIZE or GUIDED starts from where ACRO left off, without a jump.

use super::{Cycle, EnterCtx, FlightMode, ModeInfo};
use crate::mixer::Demand;
use crate::params::Param;

pub static INFO: ModeInfo = ModeInfo {
    number: 1,
    name: "ACRO",
    requires_attitude: true,
    uses_pilot: true,
    auto: false,
    guided: false,
    make: || Box::new(Acro::default()),
};

/// Yaw rate at full stick for ACRO_YAW_P = 1, deg/s (ArduSub's 4500 cdeg).
pub const ACRO_RATE_PER_P_DEG_S: f32 = 45.0;

/// The yaw rate loop's state.
#[derive(Debug, Default)]
pub struct Acro {
    /// Integral term, PWM (ki already applied, so a gain change does not jump).
    i_pwm: f32,
}

/// The rate loop's settings.
#[derive(Debug, Clone, Copy)]
pub struct RateConfig {
    /// PWM per rad/s of rate error.
    pub kp: f32,
    /// PWM per rad of integrated rate error.
    pub ki: f32,
    pub imax_pwm: f32,
    pub limit_pwm: f32,
}

impl RateConfig {
    pub fn from_params(p: &crate::params::ParamStore) -> RateConfig {
        RateConfig {
            kp: p.value(Param::ATC_RAT_YAW_P),
            ki: p.value(Param::ATC_RAT_YAW_I),
            imax_pwm: p.value(Param::ATC_RAT_YAW_IMAX),
            limit_pwm: p.value(Param::THR_LIMIT),
        }
    }
}

impl Acro {
    /// One step of the rate loop: differential PWM towards `target_rad_s`.
    /// Non-finite inputs give 0 and leave the integrator alone; while the
    /// output saturates in the error's direction the integrator is frozen.
    pub fn step(&mut self, target_rad_s: f32, rate_rad_s: f32, dt_s: f32, cfg: &RateConfig) -> f32 {
        let e = target_rad_s - rate_rad_s;
        if !e.is_finite() || !dt_s.is_finite() {
            return 0.0;
        }
        let p = cfg.kp * e;
        let unsat = p + self.i_pwm;
        let saturating = unsat.abs() >= cfg.limit_pwm && unsat.signum() == e.signum();
        if !saturating {
            self.i_pwm = (self.i_pwm + cfg.ki * e * dt_s).clamp(-cfg.imax_pwm, cfg.imax_pwm);
        }
        (p + self.i_pwm).clamp(-cfg.limit_pwm, cfg.limit_pwm)
    }
}

impl FlightMode for Acro {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        // Bumpless: the integrator takes over the yaw thrust applied now.
        let cfg = RateConfig::from_params(ctx.params);
        self.i_pwm = if ctx.armed {
            ctx.applied_yaw_pwm.clamp(-cfg.imax_pwm, cfg.imax_pwm)
        } else {
            0.0
        };
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        let dz = c.params.value(Param::YAW_DZ);
        let s = c.yaw_stick;
        let stick = if s.abs() > dz {
            (s.abs() - dz) / (1.0 - dz).max(1e-3) * s.signum()
        } else {
            0.0
        };
        let rate_max_rad_s =
            (c.params.value(Param::ACRO_YAW_P) * ACRO_RATE_PER_P_DEG_S).to_radians();
        let cfg = RateConfig::from_params(c.params);
        let yaw_pwm = self.step(stick * rate_max_rad_s, a.yaw_rate_rad_s, c.dt_s, &cfg);
        c.hold.latch(a.yaw_rad);
        c.hold
            .pi
            .preload(yaw_pwm, &crate::vehicle::heading::pi_config(c.params));
        Demand { yaw_pwm, ..c.pilot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_loop_guards_and_saturates() {
        let cfg = RateConfig {
            kp: 300.0,
            ki: 1500.0,
            imax_pwm: 300.0,
            limit_pwm: 400.0,
        };
        let mut a = Acro::default();
        assert_eq!(a.step(f32::NAN, 0.0, 0.02, &cfg), 0.0);
        assert_eq!(a.i_pwm, 0.0);
        for _ in 0..1000 {
            assert!(a.step(10.0, 0.0, 0.02, &cfg).abs() <= 400.0);
        }
        // Frozen while saturated: the integrator did not wind up to IMAX.
        assert!(a.i_pwm < 300.0);
        let u = a.step(0.0, 0.0, 0.02, &cfg);
        assert!(u.abs() < 300.0);
    }
}
