//! Reference shaping for the paper's PI (YAW_INPUT_TC): a commanded
//! heading reaches the PI through two first-order lags of time constant
//! `tc_s` in series, a critically damped second-order filter
//! `1 / (tc s + 1)^2`, so a GUIDED step of heading is taken as a smooth
//! turn rather than at once. The PI's loop and its margins are unchanged
//! (the filter is outside the loop): station keeping, disturbance rejection
//! and the stick release are what they were; only a commanded change of
//! heading is shaped. `tc_s` 0 passes the target through unchanged, the
//! paper's loop (equation 21 as the paper flies it).
//!
//! The filter works on angles: each stage moves by the wrapped difference,
//! so a target across +-pi is approached the short way, as the PI's error
//! is. Each stage is stepped exactly for a held input (`1 - e^(-dt/tc)`),
//! so the response does not depend on the sample period.
//!
//! In: the target, rad; the sample period, s; the time constant, s.
//! Out: the shaped target, rad, wrapped to (-pi, pi]. Pure.

use crate::model::wrap_pi;

/// The filter's two stages, rad.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TargetShaper {
    /// First stage.
    first_rad: f32,
    /// Second stage: the shaped target.
    out_rad: f32,
}

impl TargetShaper {
    /// Both stages at `target_rad`: the next [`Self::follow`] of the same
    /// target returns it unchanged (a heading captured, not commanded).
    pub fn snap(&mut self, target_rad: f32) {
        let t = if target_rad.is_finite() {
            wrap_pi(target_rad)
        } else {
            self.out_rad
        };
        self.first_rad = t;
        self.out_rad = t;
    }

    /// The shaped target now, rad.
    pub fn output_rad(&self) -> f32 {
        self.out_rad
    }

    /// One sample: moves both stages towards `target_rad` over `dt_s` with
    /// time constant `tc_s`, and returns the shaped target. A time constant
    /// of 0 (or not finite) snaps to the target; a non-finite target or
    /// period leaves the filter where it is.
    pub fn follow(&mut self, target_rad: f32, dt_s: f32, tc_s: f32) -> f32 {
        if !(tc_s.is_finite() && tc_s > 0.0) {
            self.snap(target_rad);
            return self.out_rad;
        }
        if !(target_rad.is_finite() && dt_s.is_finite()) {
            return self.out_rad;
        }
        let a = 1.0 - (-(dt_s.max(0.0) / tc_s)).exp();
        self.first_rad = wrap_pi(self.first_rad + a * wrap_pi(target_rad - self.first_rad));
        self.out_rad = wrap_pi(self.out_rad + a * wrap_pi(self.first_rad - self.out_rad));
        self.out_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    /// The filter's unit-step response, `1 - (1 + t/tc) e^(-t/tc)`.
    fn analytic(t: f32, tc: f32) -> f32 {
        1.0 - (1.0 + t / tc) * (-t / tc).exp()
    }

    #[test]
    fn a_step_is_the_critically_damped_response_and_never_overshoots() {
        // Sampled exactly at 50 Hz the two stages are a discretised
        // 1/(tc s + 1)^2: within a sample's share of the analytic response.
        let (tc, dt) = (1.0f32, 0.02f32);
        let mut s = TargetShaper::default();
        let mut prev = 0.0;
        for k in 1..=500 {
            let y = s.follow(0.5, dt, tc);
            let t = k as f32 * dt;
            assert!(y >= prev && y <= 0.5, "k {k}: {y} after {prev}");
            assert!(
                (y / 0.5 - analytic(t, tc)).abs() < 0.012,
                "t {t}: {} against {}",
                y / 0.5,
                analytic(t, tc)
            );
            prev = y;
        }
        assert!((s.output_rad() - 0.5).abs() < 1e-3);
    }

    #[test]
    fn the_response_does_not_depend_on_the_sample_period() {
        let run = |dt: f32| {
            let mut s = TargetShaper::default();
            let n = (2.0 / dt).round() as usize;
            (0..n).map(|_| s.follow(1.0, dt, 0.8)).last().unwrap()
        };
        // Held input, exact stages: 2 s at 10 ms and at 20 ms agree closely
        // (the stages' coupling is sampled, so not to the bit).
        assert!((run(0.01) - run(0.02)).abs() < 0.01);
    }

    #[test]
    fn zero_time_constant_passes_the_target_through() {
        let mut s = TargetShaper::default();
        assert_eq!(s.follow(1.2, 0.02, 0.0), 1.2);
        assert_eq!(s.follow(-0.3, 0.02, f32::NAN), -0.3);
        // Switched on afterwards, it starts from the last target: no jump.
        assert_eq!(s.follow(-0.3, 0.02, 1.0), -0.3);
    }

    #[test]
    fn a_target_across_pi_is_approached_the_short_way() {
        let mut s = TargetShaper::default();
        s.snap(179f32.to_radians());
        let target = (-179f32).to_radians();
        for _ in 0..1000 {
            let y = s.follow(target, 0.02, 0.5);
            // Always within the 2 deg arc through 180, never back through 0.
            assert!(y.abs() > 178.9f32.to_radians(), "{}", y.to_degrees());
            assert!(y > -PI && y <= PI);
        }
        assert!((s.output_rad() - target).abs() < 1e-4);
    }

    #[test]
    fn snap_holds_a_captured_heading_and_bad_input_moves_nothing() {
        let mut s = TargetShaper::default();
        s.snap(0.7);
        assert_eq!(s.follow(0.7, 0.02, 1.0), 0.7);
        let before = s;
        assert_eq!(s.follow(f32::NAN, 0.02, 1.0), 0.7);
        assert_eq!(s.follow(1.0, f32::INFINITY, 1.0), 0.7);
        s.snap(f32::NAN);
        assert_eq!(s, before);
        // A zero period (the first cycle after a gap) moves nothing either.
        assert_eq!(s.follow(2.0, 0.0, 1.0), 0.7);
    }
}
