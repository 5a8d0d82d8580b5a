//! Controller design and analysis, pure maths: every tuner behind one
//! interface ([`tuner`]: the [`Tuner`] trait, [`Problem`], [`Outcome`] with
//! its [`Termination`], [`Observer`]; [`error`]: [`TuneError`] and the
//! settings checks), the cost the search tuners minimise ([`cost`]: ITAE,
//! ISE, IAE of the simulated step, plus penalties), the loop the search
//! tuners share ([`search`]), the tuners themselves, each with its own config
//! ([`root_locus`] of section 6, the [`ga`] of section 8, the [`mpa`] of
//! section 10, the [`lqr`] of Annex A on its own Riccati solver
//! [`riccati`]), the table of them by name ([`registry`]), stability margins
//! ([`margins`]), robustness and comparisons ([`robust`]), the robust PI tuner over
//! inertia ([`robust_pi`]), the multivariable LQI on the three axes stacked
//! ([`mimo`]: on the paper's models it splits into three single-axis
//! LQIs), the registry's methods on the depth loop ([`depth`]), and the
//! closed-loop transfer function of the PI loop (equation 25).
//!
//! Imports inside `tune/` go one way: `riccati`, `error` at the bottom,
//! then `cost`, `tuner`, `search`, the tuners, `robust`, `robust_pi`,
//! `depth` (the depth loop's designs, built on the tuners), `registry`.
//!
//! In: a plant ([`crate::model`]), settings, gains. Out: gains, poles,
//! margins, figures. No I/O, no async: progress goes to an observer the
//! caller attaches. Constraints (`autotune`'s requirements) reach the GA as
//! penalties on the [`Problem`].
//!
//! A new tuner is one file: a config, a constructor that validates it, and
//! `impl Tuner` (a search tuner only its population and step, run by
//! [`search`]); then one line in [`registry`], from which the CLI's
//! `--method` list comes.

pub mod cost;
pub mod depth;
pub mod error;
pub mod ga;
pub mod lqr;
pub mod margins;
pub mod mimo;
pub mod mpa;
pub mod registry;
pub mod riccati;
pub mod robust;
pub mod robust_pi;
pub mod root_locus;
pub mod search;
pub mod tuner;

pub use cost::{Cost, CostConfig};
pub use tuner::{
    Custom, Gains, Observer, Outcome, Problem, Progress, Quiet, Termination, TuneError, Tuner,
};

use crate::model::lti::TransferFunction;
use crate::model::poly;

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

/// The linear analysis of PI gains on a plant, as `rovpilot analyze` reports
/// it (JSON field names are its contract).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoopAnalysis {
    /// Closed-loop poles (re, im).
    pub poles: Vec<(f64, f64)>,
    /// Gain margin of the loop gain C(s)G(s), dB (`null`: infinite).
    pub gain_margin_db: Option<f64>,
    /// Phase margin of the loop gain, degrees.
    pub phase_margin_deg: Option<f64>,
    /// Margins of the closed loop read as a loop gain (the paper's table 7).
    pub cl_gain_margin_db: Option<f64>,
    pub cl_phase_margin_deg: Option<f64>,
    /// The closed-loop transfer function (equation 25).
    pub closed_loop: TransferFunction,
}

/// Poles and both kinds of margins of `kp`, `ki` on `plant`.
pub fn analyze(plant: &TransferFunction, kp: f64, ki: f64) -> LoopAnalysis {
    let cl = closed_loop(plant, kp, ki);
    let lm = margins::margins(&loop_gain(plant, kp, ki));
    let cm = margins::margins(&cl);
    LoopAnalysis {
        poles: poly::roots(&cl.den).iter().map(|c| (c.re, c.im)).collect(),
        gain_margin_db: lm.gain_margin_db,
        phase_margin_deg: lm.phase_margin_deg,
        cl_gain_margin_db: cm.gain_margin_db,
        cl_phase_margin_deg: cm.phase_margin_deg,
        closed_loop: cl,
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
