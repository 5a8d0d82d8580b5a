//! ACRO (1): the yaw stick commands a yaw rate (full stick: ACRO_YAW_P x
//! 45 deg/s, as ArduSub scales its 4500 cdeg stick) and a PI loop on the
//! gyro's yaw rate (the estimator's `yaw_rate_rad_s`) holds it, with
//! ATC_RAT_YAW_P/I/IMAX; no heading is held, so centred sticks hold a zero
//! rate. Surge and heave pass through from the sticks.
//!
//! The shared heading controller is kept following the vehicle (its target
//! latched, its integrator preloaded with ACRO's output) so that a switch to
//! STABILIZE or GUIDED starts from where ACRO left off, without a jump.

use super::{Cycle, EnterCtx, FlightMode, LoopTuning, ModeInfo};
use crate::control::{Pi, PiConfig};
use crate::mixer::Demand;
use crate::params::Param;
use crate::vehicle::gains;

pub static INFO: ModeInfo = ModeInfo {
    number: 1,
    name: "ACRO",
    requires_attitude: true,
    holds_heading: false,
    uses_pilot: true,
    auto: false,
    guided: false,
    make: || Box::new(Acro::default()),
};

/// Yaw rate at full stick for ACRO_YAW_P = 1, deg/s (ArduSub's 4500 cdeg).
pub const ACRO_RATE_PER_P_DEG_S: f32 = 45.0;

/// The yaw rate loop: the vehicle's one PI ([`Pi`]) on the rate error, its
/// gains the [`gains::ACRO_RATE`] group.
#[derive(Debug, Default)]
pub struct Acro {
    pi: Pi,
    /// The rate commanded and measured at the last step, rad/s (PID_TUNING).
    target_rad_s: f32,
    rate_rad_s: f32,
}

impl Acro {
    /// One step of the rate loop: differential PWM towards `target_rad_s`.
    pub fn step(&mut self, target_rad_s: f32, rate_rad_s: f32, dt_s: f32, cfg: &PiConfig) -> f32 {
        self.target_rad_s = target_rad_s;
        self.rate_rad_s = rate_rad_s;
        self.pi.update_error(target_rad_s - rate_rad_s, dt_s, cfg)
    }
}

impl FlightMode for Acro {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        // Bumpless: the integrator takes over the yaw thrust applied now.
        let cfg = gains::ACRO_RATE.config(ctx.params);
        self.pi.reset();
        if ctx.armed {
            self.pi.preload(ctx.applied_yaw_pwm, &cfg);
        }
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
        let cfg = gains::ACRO_RATE.config(c.params);
        let yaw_pwm = self.step(stick * rate_max_rad_s, a.yaw_rate_rad_s, c.dt_s, &cfg);
        c.hold.latch(a.yaw_rad);
        c.hold
            .pi
            .preload(yaw_pwm, &crate::vehicle::heading::pi_config(c.params));
        Demand { yaw_pwm, ..c.pilot }
    }

    fn own_loop(&self) -> Option<LoopTuning> {
        Some(LoopTuning {
            desired: self.target_rad_s.to_degrees(),
            achieved: self.rate_rad_s.to_degrees(),
            terms: self.pi.last(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_loop_guards_and_saturates() {
        let cfg = PiConfig {
            kp: 300.0,
            ki: 1500.0,
            imax_pwm: 300.0,
            limit_pwm: 400.0,
        };
        let mut a = Acro::default();
        assert_eq!(a.step(f32::NAN, 0.0, 0.02, &cfg), 0.0);
        assert_eq!(a.pi.integral_pwm(), 0.0);
        for _ in 0..1000 {
            assert!(a.step(10.0, 0.0, 0.02, &cfg).abs() <= 400.0);
        }
        // Frozen while saturated: the integrator did not wind up to IMAX.
        assert!(a.pi.integral_pwm() < 300.0);
        // Non-finite gains give neutral, as in every loop of the vehicle.
        let bad = PiConfig {
            ki: f32::INFINITY,
            ..cfg
        };
        assert_eq!(a.step(1.0, 0.0, 0.02, &bad), 0.0);
        let u = a.step(0.0, 0.0, 0.02, &cfg);
        assert!(u.abs() < 300.0);
    }
}
