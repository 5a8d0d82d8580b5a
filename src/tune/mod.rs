//! Controller design and analysis, pure maths: polynomial and frequency
//! response tools ([`poly`]), stability margins ([`margins`]), the LQR of the
//! paper's Annex A with its own Riccati solver ([`lqr`]), and the closed-loop
//! transfer function of the PI loop (equation 25).
//!
//! In: plant transfer functions and gains. Out: poles, margins, gains. No I/O.

pub mod ga;
pub mod lqr;
pub mod margins;
pub mod mpa;
pub mod poly;
pub mod root_locus;

use crate::sitl::plant::TransferFunction;

/// The PI loop closed around `plant` (equation 25 for equation 18):
/// `(b(s) (kp s + ki)) / (s a(s) + b(s) (kp s + ki))`.
pub fn closed_loop(plant: &TransferFunction, kp: f64, ki: f64) -> TransferFunction {
    let pi = [kp, ki];
    let num = poly::mul(&plant.num, &pi);
    let den = poly::add(&poly::mul(&plant.den, &[1.0, 0.0]), &num);
    TransferFunction { num, den }
}

/// The loop gain `C(s) G(s) = (kp s + ki) / s * b(s) / a(s)`.
pub fn loop_gain(plant: &TransferFunction, kp: f64, ki: f64) -> TransferFunction {
    TransferFunction {
        num: poly::mul(&plant.num, &[kp, ki]),
        den: poly::mul(&plant.den, &[1.0, 0.0]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `v` shows as `printed` when given to `digits` decimals (a half unit
    /// of the last digit either way).
    fn printed(v: &[f64], printed: &[f64], digits: i32) -> bool {
        let half = 0.5 * 10f64.powi(-digits) + 1e-12;
        v.len() == printed.len() && v.iter().zip(printed).all(|(x, p)| (x - p).abs() <= half)
    }

    #[test]
    fn equations_25_28_and_32_to_the_printed_digits() {
        let g = TransferFunction::paper_tf();
        // Equation 28 (hand-tuned 225/110): (3.136 s + 1.533) / (s^3 + 2.08 s^2 + 3.605 s + 1.533).
        let t = closed_loop(&g, 225.0, 110.0);
        assert!(printed(&t.num, &[3.136, 1.533], 3), "{:?}", t.num);
        assert!(
            printed(&t.den, &[1.0, 2.08, 3.605, 1.533], 3),
            "{:?}",
            t.den
        );
        // Equation 32 (GA 260/70): (3.624 s + 0.9758) / (s^3 + 2.08 s^2 + 4.092 s + 0.9758).
        let t = closed_loop(&g, 260.0, 70.0);
        assert!(
            printed(&t.num[..1], &[3.624], 3) && printed(&t.num[1..], &[0.9758], 4),
            "{:?}",
            t.num
        );
        assert!(
            printed(&t.den[..3], &[1.0, 2.08, 4.092], 3) && printed(&t.den[3..], &[0.9758], 4),
            "{:?}",
            t.den
        );
        // Equation 25 in general: the s coefficient is 0.4681 + 0.01394 kp.
        let t = closed_loop(&g, 200.0, 50.0);
        assert!((t.den[2] - (0.4681 + 0.01394 * 200.0)).abs() < 1e-12);
        assert!((t.den[3] - 0.01394 * 50.0).abs() < 1e-12);
    }
}
