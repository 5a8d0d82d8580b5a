//! The LQR of the paper's Annex A, on the Riccati solver of
//! [`super::riccati`] (written here: nalgebra has none).
//!
//! The paper reports K = [458 147] and N = 491 for Q = diag(240, 0.1),
//! R = 1/1000 on equation 18 in the states (yaw, yaw rate). Those numbers
//! come out of plain state feedback `u = -K x + N r` with MATLAB's reference
//! scaling `N = -1 / (C (A - B K)^-1 B)`, and with `B = [0; 0.01394]`, the
//! gain of equation 18: Annex A's printed `B = [0; 0.1394]` is a misprint
//! (with it K = [487 70.5]). It is not an integral servo, whatever the text
//! says: the prefilter, not an integrator, removes the steady-state error.
//!
//! In: a second-order transfer function and the weights ([`LqrConfig`]
//! through the [`Tuner`] interface). Out: the gains K and N, the solution's
//! residual, the closed-loop poles and step figures, in closed form.

use nalgebra::DMatrix;

pub use super::riccati::{care_newton, care_sign, residual, LqrError};
use super::tuner::{
    self, Gains, Observer, Outcome, Problem, Progress, Termination, TuneError, Tuner,
};
use crate::control::sim::SimSettings;
use crate::model::lti::TransferFunction;

/// An LQR design on a second-order plant in the states (yaw, yaw rate).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LqrDesign {
    /// State-feedback gains [yaw, yaw rate].
    pub k: Vec<f64>,
    /// Reference prefilter N = -1 / (C (A - B K)^-1 B).
    pub n_bar: f64,
    /// Riccati residual of the solution.
    pub residual: f64,
    /// Largest difference between the two solvers' P.
    pub solver_gap: f64,
    /// Closed-loop poles (re, im).
    pub poles: Vec<(f64, f64)>,
}

/// The Annex A design for `plant = b0 / (s^2 + a1 s + a0)`.
pub fn design(
    plant: &TransferFunction,
    q_yaw: f64,
    q_rate: f64,
    r: f64,
) -> Result<LqrDesign, LqrError> {
    let (num, den) = (&plant.num, &plant.den);
    if num.len() != 1 || den.len() != 3 || den[0] == 0.0 {
        return Err(LqrError::NotSecondOrder);
    }
    let (b0, a1, a0) = (num[0] / den[0], den[1] / den[0], den[2] / den[0]);
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -a0, -a1]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, b0]);
    let q = DMatrix::from_row_slice(2, 2, &[q_yaw, 0.0, 0.0, q_rate]);
    let rm = DMatrix::from_element(1, 1, r);
    let p = care_sign(&a, &b, &q, &rm)?;
    let k = (b.transpose() * &p) / r;
    // Newton-Kleinman needs a stabilising start: none when A is stable,
    // else the sign method's own gain.
    let stable = a.complex_eigenvalues().iter().all(|e| e.re < 0.0);
    let k0 = if stable {
        DMatrix::zeros(1, 2)
    } else {
        k.clone()
    };
    let p2 = care_newton(&a, &b, &q, &rm, &k0)?;
    let acl = &a - &b * &k;
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let inv = acl.clone().try_inverse().ok_or(LqrError::Singular)?;
    let dc = (c * inv * &b)[0];
    let poles = acl
        .complex_eigenvalues()
        .iter()
        .map(|e| (e.re, e.im))
        .collect();
    Ok(LqrDesign {
        k: k.iter().copied().collect(),
        n_bar: -1.0 / dc,
        residual: residual(&a, &b, &q, &rm, &p),
        solver_gap: (&p - &p2).iter().fold(0.0f64, |m, v| m.max(v.abs())),
        poles,
    })
}

/// Step figures of an LQR design on its plant (see [`step_response`]).
pub fn step_metrics(
    d: &LqrDesign,
    plant: &TransferFunction,
    step_rad: f64,
    dt_s: f64,
    horizon_s: f64,
) -> Result<crate::control::StepMetrics, crate::model::lti::PlantError> {
    Ok(step_response(d, plant, step_rad, dt_s, horizon_s)?.metrics())
}

/// The step response of an LQR design on its plant: `u = N r - K x`,
/// simulated exactly (the closed loop is linear) with the effort from the
/// states.
pub fn step_response(
    d: &LqrDesign,
    plant: &TransferFunction,
    step_rad: f64,
    dt_s: f64,
    horizon_s: f64,
) -> Result<crate::control::sim::StepResponse, crate::model::lti::PlantError> {
    use crate::model::lti::{DiscretePlant, StateSpace};
    let (b0, a1, a0) = (
        plant.num[0] / plant.den[0],
        plant.den[1] / plant.den[0],
        plant.den[2] / plant.den[0],
    );
    // y / r = N b0 / (s^2 + (a1 + b0 k2) s + (a0 + b0 k1)).
    let cl = TransferFunction {
        num: vec![d.n_bar * b0],
        den: vec![1.0, a1 + b0 * d.k[1], a0 + b0 * d.k[0]],
    };
    let mut p = DiscretePlant::new(StateSpace::from_tf(&cl)?, dt_s)?;
    let n = (horizon_s / dt_s).round() as usize;
    let mut r = crate::control::sim::StepResponse::default();
    for k in 0..=n {
        let (yaw, rate) = (p.output(), p.output_rate(step_rad));
        r.t_s.push(k as f64 * dt_s);
        r.target_rad.push(step_rad);
        r.yaw_rad.push(yaw);
        r.u_pwm
            .push(d.n_bar * step_rad - d.k[0] * yaw - d.k[1] * rate);
        p.step(step_rad);
    }
    Ok(r)
}

/// LQR settings (defaults: Annex A's weights; table 6's 0.5 rad step over
/// 30 s for the figures).
#[derive(Debug, Clone)]
pub struct LqrConfig {
    pub q_yaw: f64,
    pub q_rate: f64,
    pub r: f64,
    /// How the step figures (and the reported cost) are simulated.
    pub sim: SimSettings,
}

impl Default for LqrConfig {
    fn default() -> Self {
        LqrConfig {
            q_yaw: 240.0,
            q_rate: 0.1,
            r: 1e-3,
            sim: SimSettings::default(),
        }
    }
}

/// The Annex A design, with settings checked.
#[derive(Debug, Clone)]
pub struct Lqr {
    cfg: LqrConfig,
}

impl Lqr {
    /// Refuses weights and simulation settings the design cannot use.
    pub fn new(cfg: LqrConfig) -> Result<Lqr, TuneError> {
        for (name, v) in [("q_yaw", cfg.q_yaw), ("q_rate", cfg.q_rate), ("r", cfg.r)] {
            tuner::check(
                v.is_finite() && v > 0.0,
                name,
                "a positive finite weight",
                v,
            )?;
        }
        let s = &cfg.sim;
        tuner::check(
            s.step_rad.is_finite() && s.step_rad != 0.0,
            "sim.step_rad",
            "a finite non-zero angle",
            s.step_rad,
        )?;
        tuner::check(
            s.dt_s.is_finite()
                && s.dt_s > 0.0
                && s.horizon_s > s.dt_s
                && s.horizon_s / s.dt_s <= 1e7,
            "sim (dt_s, horizon_s)",
            "positive with horizon_s above dt_s and at most 1e7 periods",
            (s.dt_s, s.horizon_s),
        )?;
        Ok(Lqr { cfg })
    }
}

impl Tuner for Lqr {
    fn name(&self) -> &'static str {
        "lqr"
    }

    fn tune(
        &self,
        problem: &Problem,
        _seed: u64,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, TuneError> {
        problem.refuse_penalty(self.name())?;
        problem.refuse_custom(self.name())?;
        let c = &self.cfg;
        let tf = problem.plant().transfer_function();
        let d = design(&tf, c.q_yaw, c.q_rate, c.r)?;
        let m = step_metrics(&d, &tf, c.sim.step_rad, c.sim.dt_s, c.sim.horizon_s)?;
        let cost = problem.cost_config().cost.of_metrics(&m);
        observer.observe(&Progress {
            iteration: 1,
            max_iterations: 1,
            best_cost: cost,
            evaluations: 1,
        });
        let lines = vec![
            format!("Q = diag({}, {}), R = {}", c.q_yaw, c.q_rate, c.r),
            format!(
                "Riccati residual {:.1e}, the two solvers agree to {:.1e}",
                d.residual, d.solver_gap
            ),
            format!("closed-loop poles {:?}", d.poles),
            format!(
                "{} rad step: tp {:.2} s, ts2 {:.2} s, overshoot {:.2} %, peak effort {:.0} PWM, ITAE {:.4}",
                c.sim.step_rad, m.tp_s, m.ts2_s, m.overshoot_pct, m.peak_effort_pwm, m.itae
            ),
        ];
        let figures = serde_json::json!({
            "residual": d.residual, "solver_gap": d.solver_gap, "poles": d.poles, "step": m,
        });
        Ok(Outcome {
            gains: Gains::StateFeedback {
                k: d.k,
                n_bar: d.n_bar,
            },
            cost,
            iterations: 1,
            evaluations: 1,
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
    fn step_figures_match_table_6() {
        // Table 6's LQR column: peak time 1.96 s, overshoot 1.7 %, and about
        // twice the GA controller's effort (GA: 132 PWM for this step).
        let g = TransferFunction::paper_tf();
        let d = design(&g, 240.0, 0.1, 1e-3).unwrap();
        let m = step_metrics(&d, &g, 0.5, 0.02, 30.0).unwrap();
        assert!((m.tp_s - 1.96).abs() < 0.03, "{m:?}");
        assert!((m.overshoot_pct - 1.7).abs() < 0.1, "{m:?}");
        assert!(m.peak_effort_pwm > 1.8 * 132.0 && m.ss_error < 1e-9);
    }

    #[test]
    fn reproduces_annex_a() {
        let d = design(&TransferFunction::paper_tf(), 240.0, 0.1, 1e-3).unwrap();
        assert!(
            (d.k[0] - 458.0).abs() < 1.0 && (d.k[1] - 147.0).abs() < 1.0,
            "{:?}",
            d.k
        );
        assert!((d.n_bar - 491.0).abs() < 1.0, "{}", d.n_bar);
        assert!(d.residual < 1e-9, "residual {}", d.residual);
        assert!(d.solver_gap < 1e-6, "solvers differ by {}", d.solver_gap);
        assert!(d.poles.iter().all(|p| p.0 < 0.0));
        // With the misprinted B = [0; 0.1394] the gains are not the paper's.
        let misprint = TransferFunction {
            num: vec![0.1394],
            den: vec![1.0, 2.08, 0.4681],
        };
        let m = design(&misprint, 240.0, 0.1, 1e-3).unwrap();
        assert!(
            (m.k[0] - 486.6).abs() < 1.0 && (m.k[1] - 70.5).abs() < 1.0,
            "{:?}",
            m.k
        );
    }

    #[test]
    fn scalar_riccati_has_its_closed_form() {
        // a = 1, b = 1, q = 1, r = 1: p = 1 + sqrt(2).
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        let p = care_sign(&one(1.0), &one(1.0), &one(1.0), &one(1.0)).unwrap();
        assert!((p[0] - (1.0 + 2f64.sqrt())).abs() < 1e-12);
        let p2 = care_newton(&one(1.0), &one(1.0), &one(1.0), &one(1.0), &one(3.0)).unwrap();
        assert!((p2[0] - p[0]).abs() < 1e-12);
        assert!(residual(&one(1.0), &one(1.0), &one(1.0), &one(1.0), &p) < 1e-12);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        assert_eq!(
            care_sign(&one(1.0), &one(1.0), &one(1.0), &one(0.0)).unwrap_err(),
            LqrError::SingularR
        );
        let a2 = DMatrix::<f64>::zeros(2, 2);
        assert_eq!(
            care_sign(&a2, &one(1.0), &one(1.0), &one(1.0)).unwrap_err(),
            LqrError::Shape
        );
        assert!(design(&TransferFunction::paper_armax(), 240.0, 0.1, 1e-3).is_err());
    }

    #[test]
    fn the_tuner_reports_annex_a_in_closed_form() {
        use crate::model::plants::{Model, PlantSpec};
        use crate::tune::cost::CostConfig;
        use crate::tune::tuner::Quiet;
        let lqr = Lqr::new(LqrConfig::default()).unwrap();
        let p = Problem::new(PlantSpec::default(), CostConfig::default()).unwrap();
        let o = lqr.tune(&p, 0, &mut Quiet).unwrap();
        let Gains::StateFeedback { k, n_bar } = &o.gains else {
            panic!("{o:?}")
        };
        assert!((k[0] - 457.5).abs() < 0.1 && (n_bar - 491.0).abs() < 0.1);
        assert!((o.cost - 0.1441).abs() < 1e-4 && o.termination == Termination::ClosedForm);
        let armax = Problem::new(
            PlantSpec {
                model: Model::Armax,
                ..PlantSpec::default()
            },
            CostConfig::default(),
        )
        .unwrap();
        assert_eq!(
            lqr.tune(&armax, 0, &mut Quiet),
            Err(TuneError::Lqr(LqrError::NotSecondOrder))
        );
    }

    #[test]
    fn defaults_and_refusals() {
        let d = LqrConfig::default();
        assert_eq!((d.q_yaw, d.q_rate, d.r), (240.0, 0.1, 1e-3));
        assert_eq!(
            (d.sim.step_rad, d.sim.dt_s, d.sim.horizon_s),
            (0.5, 0.02, 30.0)
        );
        let refused = |c: LqrConfig| Lqr::new(c).unwrap_err().to_string();
        assert_eq!(
            refused(LqrConfig {
                r: 0.0,
                ..d.clone()
            }),
            "r must be a positive finite weight, got 0.0"
        );
        assert!(refused(LqrConfig {
            q_yaw: f64::NAN,
            ..d.clone()
        })
        .starts_with("q_yaw"));
        assert!(refused(LqrConfig {
            q_rate: -1.0,
            ..d.clone()
        })
        .starts_with("q_rate"));
        let mut bad = d;
        bad.sim.dt_s = 0.0;
        assert!(refused(bad).starts_with("sim (dt_s, horizon_s)"));
    }
}
