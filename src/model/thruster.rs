//! One thruster (pure maths): the paper's thruster model (eq 13-15): force
//! in proportion to the pulse's offset from neutral (0.006 N per
//! microsecond), through a first-order lag of 0.3 s, with the dead zone of
//! its ESC either side of neutral.
//!
//! In: pulse offsets, time steps. Out: force, N.

/// A thruster's static curve and its lag.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ThrusterSpec {
    /// Gain, N per microsecond of offset beyond the dead zone (eq 15).
    pub n_per_pwm: f64,
    /// Time constant, s (eq 14).
    pub tau_s: f64,
    /// The ESC's dead zone either side of neutral, microseconds.
    pub dead_zone_pwm: f64,
    /// Largest offset it takes, microseconds.
    pub max_pwm: f64,
}

impl Default for ThrusterSpec {
    fn default() -> Self {
        ThrusterSpec {
            n_per_pwm: 0.006,
            tau_s: 0.3,
            dead_zone_pwm: 25.0,
            max_pwm: 400.0,
        }
    }
}

impl ThrusterSpec {
    /// The steady force for a pulse offset, N (the offset's sign): nothing
    /// inside the dead zone, then linear from its edge; 0 for a non-finite
    /// offset.
    pub fn static_n(&self, pwm: f64) -> f64 {
        if !pwm.is_finite() {
            return 0.0;
        }
        let p = pwm.clamp(-self.max_pwm, self.max_pwm);
        let beyond = (p.abs() - self.dead_zone_pwm).max(0.0);
        p.signum() * beyond * self.n_per_pwm
    }

    /// The force at full offset, N.
    pub fn full_n(&self) -> f64 {
        self.static_n(self.max_pwm)
    }

    /// One lag step of `h_s` toward `target_n` from `now_n` (exact for a
    /// target held over the step).
    pub fn lag(&self, now_n: f64, target_n: f64, h_s: f64) -> f64 {
        let k = if self.tau_s > 0.0 {
            1.0 - (-h_s / self.tau_s).exp()
        } else {
            1.0
        };
        now_n + (target_n - now_n) * k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_gain_limits_and_lag() {
        let s = ThrusterSpec::default();
        assert_eq!(s.static_n(20.0), 0.0);
        assert_eq!(s.static_n(-25.0), 0.0);
        assert!((s.static_n(125.0) - 0.6).abs() < 1e-12);
        assert!((s.static_n(-900.0) + 375.0 * 0.006).abs() < 1e-12);
        assert_eq!(s.static_n(f64::NAN), 0.0);
        // After one time constant in small steps, 63 % of a step.
        let mut f = 0.0;
        for _ in 0..30 {
            f = s.lag(f, 1.0, 0.01);
        }
        assert!((f - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{f}");
    }
}
