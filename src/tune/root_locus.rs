//! The multi-parameter root-locus design of the paper's section 6: from the
//! performance requirements (equations 22 and 23) to the desired closed-loop
//! pole, then, for each proportional gain of a set, the integral gain whose
//! closed-loop poles pass closest to it (the contour plot of equation 27).
//!
//! Equation 23 (`Ts = 3 / (zeta wn)`, the 5 % criterion) with the paper's
//! Ts = 5 s and zeta = 0.456 gives wn = 1.32 rad/s; its equation 24 states
//! wn = 1.75, which corresponds to Ts = 3.8 s. `--wn` sets wn directly to
//! rerun the paper's design point.
//!
//! In: a transfer function (or, through the [`Tuner`] interface, a
//! [`Problem`]'s plant) and [`RootLocusConfig`]. Out: candidates sorted by
//! their distance to the desired pole; as an [`Outcome`], the closest one
//! (its cost is that distance), in closed form.

use nalgebra::Complex;

use super::closed_loop;
use super::tuner::{
    check, Gains, Observer, Outcome, Problem, Progress, Termination, TuneError, Tuner,
};
use crate::model::lti::TransferFunction;
use crate::model::poly;

/// Equation 22: damping ratio for a percentage overshoot.
pub fn zeta_for_overshoot(os_pct: f64) -> f64 {
    let l = (os_pct / 100.0).ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Equation 23: natural frequency for a settling time (5 % criterion).
pub fn wn_for_settling(zeta: f64, ts_s: f64) -> f64 {
    3.0 / (zeta * ts_s)
}

/// Overshoot of a second-order pair with damping `zeta`, percent.
pub fn overshoot_pct(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        0.0
    } else {
        100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp()
    }
}

/// The best integral gain for one proportional gain.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Candidate {
    pub kp: f64,
    pub ki: f64,
    /// Distance from the nearest closed-loop pole to the desired pole.
    pub distance: f64,
    /// Damping of that pole.
    pub zeta: f64,
    /// Natural frequency of that pole, rad/s.
    pub wn: f64,
    /// Second-order overshoot predicted from `zeta`, percent.
    pub predicted_overshoot_pct: f64,
}

fn nearest(
    plant: &TransferFunction,
    kp: f64,
    ki: f64,
    target: Complex<f64>,
) -> (f64, Complex<f64>) {
    poly::roots(&closed_loop(plant, kp, ki).den)
        .into_iter()
        .map(|p| ((p - target).norm(), p))
        .fold((f64::INFINITY, Complex::new(0.0, 0.0)), |a, b| {
            if b.0 < a.0 {
                b
            } else {
                a
            }
        })
}

/// For each `kp`, the `ki` in `0..=ki_max` whose closed-loop poles pass
/// closest to the pole of (`zeta`, `wn`); sorted best first.
pub fn design(
    plant: &TransferFunction,
    zeta: f64,
    wn: f64,
    kps: &[f64],
    ki_max: f64,
) -> Vec<Candidate> {
    let target = Complex::new(-zeta * wn, wn * (1.0 - zeta * zeta).max(0.0).sqrt());
    let mut out: Vec<Candidate> = kps
        .iter()
        .filter(|kp| kp.is_finite())
        .map(|&kp| {
            // Scan, then refine around the best point by golden-section search.
            let n = 2000;
            let (mut best_ki, mut best_d) = (0.0, f64::INFINITY);
            for k in 0..=n {
                let ki = ki_max * k as f64 / n as f64;
                let d = nearest(plant, kp, ki, target).0;
                if d < best_d {
                    best_d = d;
                    best_ki = ki;
                }
            }
            let step = ki_max / n as f64;
            let (mut a, mut b) = ((best_ki - step).max(0.0), (best_ki + step).min(ki_max));
            let g = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..60 {
                let c = b - g * (b - a);
                let d = a + g * (b - a);
                if nearest(plant, kp, c, target).0 < nearest(plant, kp, d, target).0 {
                    b = d;
                } else {
                    a = c;
                }
            }
            let ki = (a + b) / 2.0;
            let (distance, p) = nearest(plant, kp, ki, target);
            let (zeta_p, wn_p) = (-p.re / p.norm(), p.norm());
            Candidate {
                kp,
                ki,
                distance,
                zeta: zeta_p,
                wn: wn_p,
                predicted_overshoot_pct: overshoot_pct(zeta_p),
            }
        })
        .collect();
    out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    out
}

/// Root-locus settings (defaults: the paper's requirements, figure 12's gains).
#[derive(Debug, Clone, PartialEq)]
pub struct RootLocusConfig {
    /// Largest overshoot, percent (equation 22).
    pub overshoot_pct: f64,
    /// Settling time (equation 23).
    pub settling_s: f64,
    /// The natural frequency set directly instead of from `settling_s`.
    pub wn_rad_s: Option<f64>,
    /// The proportional gains to try.
    pub kp_set: Vec<f64>,
    /// The integral gains searched, `0..=ki_max`.
    pub ki_max: f64,
}

impl Default for RootLocusConfig {
    fn default() -> Self {
        RootLocusConfig {
            overshoot_pct: 20.0,
            settling_s: 5.0,
            wn_rad_s: None,
            kp_set: vec![200.0, 230.0, 250.0],
            ki_max: 1000.0,
        }
    }
}

/// The root-locus design, with settings checked.
#[derive(Debug, Clone)]
pub struct RootLocus {
    cfg: RootLocusConfig,
    zeta: f64,
    wn: f64,
}

impl RootLocus {
    /// Refuses settings the design cannot use as given.
    pub fn new(cfg: RootLocusConfig) -> Result<RootLocus, TuneError> {
        check(
            cfg.overshoot_pct > 0.0 && cfg.overshoot_pct < 100.0,
            "overshoot_pct",
            "within 0..100 % (exclusive)",
            cfg.overshoot_pct,
        )?;
        check(
            cfg.settling_s.is_finite() && cfg.settling_s > 0.0,
            "settling_s",
            "a positive finite time",
            cfg.settling_s,
        )?;
        if let Some(w) = cfg.wn_rad_s {
            check(
                w.is_finite() && w > 0.0,
                "wn_rad_s",
                "positive and finite",
                w,
            )?;
        }
        check(
            !cfg.kp_set.is_empty() && cfg.kp_set.iter().all(|k| k.is_finite() && *k >= 0.0),
            "kp_set",
            "one or more finite gains >= 0",
            &cfg.kp_set,
        )?;
        check(
            cfg.ki_max.is_finite() && cfg.ki_max > 0.0,
            "ki_max",
            "positive and finite",
            cfg.ki_max,
        )?;
        let zeta = zeta_for_overshoot(cfg.overshoot_pct);
        let wn = cfg
            .wn_rad_s
            .unwrap_or_else(|| wn_for_settling(zeta, cfg.settling_s));
        Ok(RootLocus { cfg, zeta, wn })
    }

    /// The desired pole's damping and natural frequency (rad/s).
    pub fn target(&self) -> (f64, f64) {
        (self.zeta, self.wn)
    }
}

impl Tuner for RootLocus {
    fn name(&self) -> &'static str {
        "root-locus"
    }

    fn tune(
        &self,
        problem: &Problem,
        _seed: u64,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, TuneError> {
        problem.refuse_penalty(self.name())?;
        problem.refuse_custom(self.name())?;
        let tf = problem.plant().transfer_function();
        let (zeta, wn) = (self.zeta, self.wn);
        let c = design(&tf, zeta, wn, &self.cfg.kp_set, self.cfg.ki_max);
        let best = c.first().ok_or(TuneError::NoCandidate("root-locus"))?;
        observer.observe(&Progress {
            iteration: 1,
            max_iterations: 1,
            best_cost: best.distance,
            evaluations: c.len(),
        });
        let mut lines = vec![format!("desired zeta {zeta:.3}, wn {wn:.3} rad/s")];
        lines.extend(c.iter().map(|x| {
            format!(
                "kp {:>7.1}: ki {:>7.2}, nearest pole {:.4} away (zeta {:.3}, wn {:.3}, overshoot {:.1} %)",
                x.kp, x.ki, x.distance, x.zeta, x.wn, x.predicted_overshoot_pct
            )
        }));
        let figures = serde_json::json!({
            "zeta": zeta, "wn": wn,
            "predicted_overshoot_pct": best.predicted_overshoot_pct, "candidates": c,
        });
        Ok(Outcome {
            gains: Gains::Pi {
                kp: best.kp,
                ki: best.ki,
            },
            cost: best.distance,
            iterations: 1,
            evaluations: c.len(),
            termination: Termination::ClosedForm,
            figures: match figures {
                serde_json::Value::Object(m) => m,
                _ => serde_json::Map::new(),
            },
            lines,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requirements_to_damping_and_frequency() {
        // Equation 22 for 20 %: zeta = 0.456 (the paper rounds to 0.45).
        assert!((zeta_for_overshoot(20.0) - 0.4559).abs() < 1e-4);
        assert!((overshoot_pct(zeta_for_overshoot(20.0)) - 20.0).abs() < 1e-9);
        assert!((wn_for_settling(0.45, 3.0 / (0.45 * 1.75)) - 1.75).abs() < 1e-12);
    }

    #[test]
    fn finds_the_gains_that_place_a_known_pole() {
        // Take the dominant pole of kp 230, ki 90 as the target: the design
        // must return ki 90 for kp 230, at distance ~0.
        let g = TransferFunction::paper_tf();
        let p = poly::roots(&closed_loop(&g, 230.0, 90.0).den)
            .into_iter()
            .find(|p| p.im > 0.0)
            .unwrap();
        let (zeta, wn) = (-p.re / p.norm(), p.norm());
        let c = design(&g, zeta, wn, &[200.0, 230.0, 250.0], 300.0);
        assert_eq!(c[0].kp, 230.0);
        assert!((c[0].ki - 90.0).abs() < 1e-3, "{:?}", c[0]);
        assert!(c[0].distance < 1e-6);
    }

    #[test]
    fn the_papers_design_point() {
        // zeta 0.45, wn 1.75, kp in {200, 230, 250} (figure 12).
        let c = design(
            &TransferFunction::paper_tf(),
            0.45,
            1.75,
            &[200.0, 230.0, 250.0],
            300.0,
        );
        let by_kp = |kp: f64| c.iter().find(|x| x.kp == kp).unwrap().clone();
        assert!((by_kp(230.0).ki - 100.2).abs() < 0.5, "{:?}", by_kp(230.0));
        assert!((by_kp(250.0).ki - 116.2).abs() < 0.5);
        assert_eq!(c[0].kp, 250.0, "closest of the three");
    }

    #[test]
    fn the_tuner_gives_the_closest_candidate_in_closed_form() {
        use crate::model::plants::PlantSpec;
        use crate::tune::cost::CostConfig;
        use crate::tune::tuner::Quiet;
        let rl = RootLocus::new(RootLocusConfig {
            wn_rad_s: Some(1.75),
            ..RootLocusConfig::default()
        })
        .unwrap();
        let p = Problem::new(PlantSpec::default(), CostConfig::default()).unwrap();
        let o = rl.tune(&p, 0, &mut Quiet).unwrap();
        let (kp, ki) = o.gains.pi().unwrap();
        assert_eq!(kp, 250.0);
        assert!((ki - 112.98).abs() < 0.01, "{o:?}");
        assert_eq!(o.termination, Termination::ClosedForm);
        assert_eq!(o.figures["candidates"].as_array().map(|c| c.len()), Some(3));
        let pen = |_: f64, _: f64| 0.0;
        assert_eq!(
            rl.tune(&p.with_penalty(&pen), 0, &mut Quiet),
            Err(TuneError::PenaltyUnsupported("root-locus"))
        );
    }

    #[test]
    fn defaults_and_refusals() {
        let d = RootLocusConfig::default();
        assert_eq!(
            (d.overshoot_pct, d.settling_s, d.wn_rad_s),
            (20.0, 5.0, None)
        );
        assert_eq!(
            (d.kp_set.as_slice(), d.ki_max),
            (&[200.0, 230.0, 250.0][..], 1000.0)
        );
        let (zeta, wn) = RootLocus::new(d.clone()).unwrap().target();
        assert!((zeta - 0.456).abs() < 1e-3 && (wn - 1.316).abs() < 1e-3);
        let refused = |c: RootLocusConfig| RootLocus::new(c).unwrap_err().to_string();
        let e = refused(RootLocusConfig {
            overshoot_pct: 0.0,
            ..d.clone()
        });
        assert_eq!(
            e,
            "overshoot_pct must be within 0..100 % (exclusive), got 0.0"
        );
        assert!(refused(RootLocusConfig {
            settling_s: -1.0,
            ..d.clone()
        })
        .starts_with("settling_s"));
        assert!(refused(RootLocusConfig {
            wn_rad_s: Some(-1.0),
            ..d.clone()
        })
        .starts_with("wn_rad_s must be positive"));
        assert!(refused(RootLocusConfig {
            kp_set: vec![],
            ..d.clone()
        })
        .starts_with("kp_set must be one or more"));
        assert!(refused(RootLocusConfig {
            kp_set: vec![f64::NAN],
            ..d.clone()
        })
        .starts_with("kp_set"));
        assert!(refused(RootLocusConfig { ki_max: 0.0, ..d }).starts_with("ki_max"));
    }
}
