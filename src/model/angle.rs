//! Angles: the one wrap to (-pi, pi] that the estimator, the controller, the
//! simulated board and the tools share.

use num_traits::{Float, FloatConst};

/// Wraps an angle to (-pi, pi]; a non-finite angle is returned as it is, so a
/// NaN is never turned into a plausible heading.
pub fn wrap_pi<T: Float + FloatConst>(a: T) -> T {
    if !a.is_finite() {
        return a;
    }
    let tau = T::TAU();
    let mut x = a % tau;
    if x <= -T::PI() {
        x = x + tau;
    } else if x > T::PI() {
        x = x - tau;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::wrap_pi;
    use std::f64::consts::PI;

    #[test]
    fn wraps_into_the_half_open_interval_in_both_precisions() {
        for (a, w) in [
            (3.0 * PI, PI),
            (-PI, PI),
            (0.5, 0.5),
            (-7.0, -7.0 + 2.0 * PI),
        ] {
            assert!((wrap_pi(a) - w).abs() < 1e-12, "{a}");
            assert!((wrap_pi(a as f32) - w as f32).abs() < 1e-5, "{a}");
        }
        assert!(wrap_pi(f32::NAN).is_nan());
        assert_eq!(wrap_pi(f64::INFINITY), f64::INFINITY);
    }
}
