//! The one PI controller every loop of the vehicle uses: the paper's
//! heading controller (equation 21 of `shared/paper/yaw-rov-paper.txt`,
//! `u = kp e + ki ∫e` with `e` the yaw error in rad, wrapped to (-pi, pi],
//! and `u` the differential thruster PWM: [`Pi::update`]) and ACRO's yaw
//! rate loop (`e` in rad/s, not wrapped: [`Pi::update_error`]); the next
//! loop (depth, say) reuses it with its own [`PiConfig`].
//!
//! Guarded as ArduPilot's AC_PID is: non-finite inputs or gains give neutral
//! output, the integral term is clamped to `imax`, the output to `limit`,
//! and while the output is saturated in the direction of the error the
//! integrator may only shrink (anti-windup). `reset` clears it; `preload`
//! sets it for a bumpless entry from another mode.

use crate::model::wrap_pi;

/// Gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiConfig {
    /// Proportional gain, PWM per rad.
    pub kp: f32,
    /// Integral gain, PWM per rad per second.
    pub ki: f32,
    /// Largest magnitude of the integral term, PWM.
    pub imax_pwm: f32,
    /// Largest magnitude of the output, PWM.
    pub limit_pwm: f32,
}

impl PiConfig {
    /// The paper's GA-tuned gains (kp 260, ki 70) with the full thruster range.
    pub fn paper_ga() -> PiConfig {
        PiConfig {
            kp: 260.0,
            ki: 70.0,
            imax_pwm: 400.0,
            limit_pwm: 400.0,
        }
    }
}

/// One step's terms, for telemetry (PID_TUNING).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PiTerms {
    /// Error used, in the loop's units (rad for heading, wrapped; rad/s for a rate).
    pub error: f32,
    /// Proportional term, PWM.
    pub p_pwm: f32,
    /// Integral term, PWM.
    pub i_pwm: f32,
    /// Saturated output, PWM.
    pub output_pwm: f32,
}

/// The controller's state.
#[derive(Debug, Clone, Default)]
pub struct Pi {
    /// Integral term, kept in PWM (ki already applied) so a change of ki does
    /// not jump the output.
    i_pwm: f32,
    /// Terms of the last update.
    last: PiTerms,
}

impl Pi {
    pub fn new() -> Pi {
        Pi::default()
    }

    /// Clears the integrator.
    pub fn reset(&mut self) {
        self.i_pwm = 0.0;
        self.last = PiTerms::default();
    }

    /// Sets the integral term so that, at zero error, the output equals
    /// `output_pwm` (clamped to `imax`): entering heading hold with the thrust
    /// that was already applied.
    pub fn preload(&mut self, output_pwm: f32, cfg: &PiConfig) {
        let imax = cfg.imax_pwm.abs();
        self.i_pwm = if output_pwm.is_finite() {
            output_pwm.clamp(-imax, imax)
        } else {
            0.0
        };
    }

    pub fn integral_pwm(&self) -> f32 {
        self.i_pwm
    }

    pub fn last(&self) -> PiTerms {
        self.last
    }

    /// One step of an angle loop: `target` and `yaw` in rad, `dt_s` since
    /// the previous step (0 on the first); the error is wrapped the short
    /// way. Returns the differential PWM.
    pub fn update(&mut self, target_rad: f32, yaw_rad: f32, dt_s: f32, cfg: &PiConfig) -> f32 {
        self.update_error(wrap_pi(target_rad - yaw_rad), dt_s, cfg)
    }

    /// One step on an error already formed (a rate loop's `target - rate`).
    pub fn update_error(&mut self, e: f32, dt_s: f32, cfg: &PiConfig) -> f32 {
        let gains_ok = [cfg.kp, cfg.ki, cfg.imax_pwm, cfg.limit_pwm]
            .iter()
            .all(|v| v.is_finite());
        if !(e.is_finite() && dt_s.is_finite() && gains_ok) {
            self.last = PiTerms::default();
            return 0.0;
        }
        let dt = dt_s.max(0.0);
        let limit = cfg.limit_pwm.abs();
        let imax = cfg.imax_pwm.abs();
        let p = cfg.kp * e;
        // Integrate unless that would push a saturated output further.
        let candidate = (self.i_pwm + cfg.ki * e * dt).clamp(-imax, imax);
        let unsat = p + self.i_pwm;
        let saturating = (unsat >= limit && e > 0.0) || (unsat <= -limit && e < 0.0);
        if !saturating || candidate.abs() < self.i_pwm.abs() {
            self.i_pwm = candidate;
        }
        let out = (p + self.i_pwm).clamp(-limit, limit);
        self.last = PiTerms {
            error: e,
            p_pwm: p,
            i_pwm: self.i_pwm,
            output_pwm: out,
        };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_and_integral_terms() {
        let cfg = PiConfig::paper_ga();
        let mut pi = Pi::new();
        assert_eq!(pi.update(0.5, 0.0, 0.0, &cfg), 130.0);
        // 1 s of 0.5 rad error at ki 70 adds 35.
        let u = pi.update(0.5, 0.0, 1.0, &cfg);
        assert!((u - 165.0).abs() < 1e-4);
    }

    #[test]
    fn error_is_wrapped_the_short_way() {
        let cfg = PiConfig::paper_ga();
        let mut pi = Pi::new();
        // Target 179 deg, yaw -179 deg: the error is -2 deg, not +358.
        let u = pi.update(179f32.to_radians(), (-179f32).to_radians(), 0.0, &cfg);
        assert!((u - 260.0 * (-2f32).to_radians()).abs() < 1e-3);
    }

    #[test]
    fn output_saturates_and_integrator_does_not_wind_up() {
        let cfg = PiConfig {
            limit_pwm: 100.0,
            ..PiConfig::paper_ga()
        };
        let mut pi = Pi::new();
        for _ in 0..1000 {
            assert_eq!(pi.update(1.0, 0.0, 0.02, &cfg), 100.0);
        }
        assert_eq!(pi.integral_pwm(), 0.0, "integrated while saturated");
        // Error reverses: the output leaves saturation at once.
        assert!(pi.update(0.0, 0.1, 0.02, &cfg) < 0.0);
    }

    #[test]
    fn integrator_is_clamped() {
        let cfg = PiConfig {
            imax_pwm: 50.0,
            ..PiConfig::paper_ga()
        };
        let mut pi = Pi::new();
        for _ in 0..10_000 {
            pi.update(0.01, 0.0, 0.02, &cfg);
        }
        assert_eq!(pi.integral_pwm(), 50.0);
    }

    #[test]
    fn non_finite_inputs_give_neutral() {
        let cfg = PiConfig::paper_ga();
        let mut pi = Pi::new();
        pi.update(0.3, 0.0, 0.02, &cfg);
        assert_eq!(pi.update(f32::NAN, 0.0, 0.02, &cfg), 0.0);
        assert_eq!(pi.update(0.0, f32::INFINITY, 0.02, &cfg), 0.0);
        let bad = PiConfig {
            kp: f32::NAN,
            ..cfg
        };
        assert_eq!(pi.update(0.1, 0.0, 0.02, &bad), 0.0);
    }

    #[test]
    fn a_rate_error_is_not_wrapped() {
        let cfg = PiConfig {
            limit_pwm: 2000.0,
            ..PiConfig::paper_ga()
        };
        let mut pi = Pi::new();
        // 4 rad/s of rate error is 4, where an angle error of 4 rad wraps to 4 - 2 pi.
        assert_eq!(pi.update_error(4.0, 0.0, &cfg), 260.0 * 4.0);
        assert_eq!(pi.last().error, 4.0);
        let mut angle = Pi::new();
        let u = angle.update(4.0, 0.0, 0.0, &cfg);
        assert!(
            (u - 260.0 * (4.0 - std::f32::consts::TAU)).abs() < 1e-3,
            "{u}"
        );
        assert_eq!(pi.update_error(f32::NAN, 0.02, &cfg), 0.0);
    }

    #[test]
    fn preload_makes_entry_bumpless_and_a_gain_change_does_not_jump() {
        let cfg = PiConfig::paper_ga();
        let mut pi = Pi::new();
        pi.preload(80.0, &cfg);
        assert_eq!(pi.update(0.2, 0.2, 0.02, &cfg), 80.0);
        // At zero error a new ki leaves the output where it was.
        let cfg2 = PiConfig { ki: 10.0, ..cfg };
        assert_eq!(pi.update(0.2, 0.2, 0.02, &cfg2), 80.0);
    }
}
