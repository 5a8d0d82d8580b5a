//! The cost every search tuner minimises: the ITAE, ISE or IAE (equations
//! 29 to 31) of the closed-loop heading step, simulated with the actuator
//! limit, plus optional penalties (constraints that are 0 where they hold).
//!
//! In: a plant, [`CostConfig`] (which integral, step, horizon, sample period,
//! limit) and PI gains. Out: a cost, `f64::INFINITY` where the loop cannot be
//! simulated. [`Evaluator`] discretises the plant once, then each cost runs
//! the same loop as [`crate::control::sim::simulate_step`] and integrates on
//! the fly, with no allocation. [`Objective`] adds the penalty and counts
//! the evaluations.

use std::cell::Cell;

use super::error::{check, TuneError};
use crate::control::metrics::StepMetrics;
use crate::control::{Pi, PiConfig};
use crate::model::plants::{Plant, PlantSpec};

/// Which integral of the error is minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Cost {
    Itae,
    Ise,
    Iae,
}

impl Cost {
    /// This integral, read from a step's figures.
    pub fn of_metrics(self, m: &StepMetrics) -> f64 {
        match self {
            Cost::Itae => m.itae,
            Cost::Ise => m.ise,
            Cost::Iae => m.iae,
        }
    }
}

/// How the cost is simulated (defaults: the paper's 0.5 rad step, 20 s at
/// 50 Hz, 400 PWM limit, ITAE).
#[derive(Debug, Clone, PartialEq)]
pub struct CostConfig {
    pub cost: Cost,
    pub step_rad: f64,
    pub horizon_s: f64,
    pub dt_s: f64,
    /// Actuator (and integrator) limit.
    pub limit_pwm: f32,
}

impl Default for CostConfig {
    fn default() -> Self {
        CostConfig {
            cost: Cost::Itae,
            step_rad: 0.5,
            horizon_s: 20.0,
            dt_s: 0.02,
            limit_pwm: 400.0,
        }
    }
}

impl CostConfig {
    /// Refuses settings the simulation cannot use.
    pub fn validate(&self) -> Result<(), TuneError> {
        let s = self;
        check(
            s.step_rad.is_finite() && s.step_rad != 0.0,
            "step_rad",
            "a finite non-zero angle",
            s.step_rad,
        )?;
        check(
            s.dt_s.is_finite() && s.dt_s > 0.0,
            "dt_s",
            "a positive finite period",
            s.dt_s,
        )?;
        check(
            s.horizon_s.is_finite()
                && (1.0..=600.0).contains(&s.horizon_s)
                && s.horizon_s > s.dt_s
                && s.horizon_s / s.dt_s <= 1e7,
            "horizon_s",
            "within 1..=600 s, above dt_s and at most 1e7 periods dt_s",
            s.horizon_s,
        )?;
        check(
            s.limit_pwm.is_finite() && s.limit_pwm > 0.0,
            "limit_pwm",
            "a positive finite PWM",
            s.limit_pwm,
        )
    }
}

/// Evaluates the cost of gains: the plant is discretised once, then every
/// evaluation runs the same closed loop as `simulate_step` and integrates the
/// cost on the fly, with no allocation.
pub struct Evaluator {
    /// The plant at rest, cloned for each evaluation.
    base: Plant,
    cfg: CostConfig,
}

impl Evaluator {
    pub fn new(plant: &PlantSpec, cfg: &CostConfig) -> Result<Evaluator, TuneError> {
        cfg.validate()?;
        Ok(Evaluator {
            base: plant.build(cfg.dt_s, 1)?,
            cfg: cfg.clone(),
        })
    }

    /// The cost of (kp, ki); infinite when it is not finite.
    pub fn cost(&self, kp: f64, ki: f64) -> f64 {
        let c = &self.cfg;
        let pi_cfg = PiConfig {
            kp: kp as f32,
            ki: ki as f32,
            imax_pwm: c.limit_pwm,
            limit_pwm: c.limit_pwm,
        };
        let mut p = self.base.clone();
        let mut pi = Pi::new();
        let n = (c.horizon_s / c.dt_s).round() as usize;
        let (mut acc, mut prev) = (0.0, None::<(f64, f64)>);
        for k in 0..=n {
            let t = k as f64 * c.dt_s;
            let y = p.yaw_rad();
            let e = c.step_rad - y;
            let g = match c.cost {
                Cost::Itae => t * e.abs(),
                Cost::Ise => e * e,
                Cost::Iae => e.abs(),
            };
            if let Some((tp, gp)) = prev {
                acc += (t - tp) * (g + gp) / 2.0;
            }
            prev = Some((t, g));
            let u = pi.update(c.step_rad as f32, y as f32, c.dt_s as f32, &pi_cfg);
            p.step(u as f64);
        }
        if acc.is_finite() {
            acc
        } else {
            f64::INFINITY
        }
    }
}

/// The cost of gains on a plant (see [`Evaluator`]; build one for many calls).
pub fn cost_of(plant: &PlantSpec, cfg: &CostConfig, kp: f64, ki: f64) -> Result<f64, TuneError> {
    Ok(Evaluator::new(plant, cfg)?.cost(kp, ki))
}

/// What a search tuner minimises: the [`Evaluator`]'s cost plus the
/// problem's penalty, with a count of the evaluations.
pub struct Objective<'a> {
    source: Source<'a>,
    penalty: Option<&'a dyn Fn(f64, f64) -> f64>,
    evaluations: Cell<usize>,
}

/// Where an objective's cost comes from.
enum Source<'a> {
    /// The heading step, simulated.
    Step(Box<Evaluator>),
    /// Any cost of two gains (another loop's).
    Fn(&'a dyn Fn(f64, f64) -> f64),
}

impl<'a> Objective<'a> {
    pub fn new(evaluator: Evaluator, penalty: Option<&'a dyn Fn(f64, f64) -> f64>) -> Self {
        Objective {
            source: Source::Step(Box::new(evaluator)),
            penalty,
            evaluations: Cell::new(0),
        }
    }

    /// An objective whose cost is `f` (not finite counts as infinite).
    pub fn of_fn(
        f: &'a dyn Fn(f64, f64) -> f64,
        penalty: Option<&'a dyn Fn(f64, f64) -> f64>,
    ) -> Self {
        Objective {
            source: Source::Fn(f),
            penalty,
            evaluations: Cell::new(0),
        }
    }

    /// Cost plus penalty of (kp, ki).
    pub fn cost(&self, kp: f64, ki: f64) -> f64 {
        self.evaluations.set(self.evaluations.get() + 1);
        let c = match &self.source {
            Source::Step(e) => e.cost(kp, ki),
            Source::Fn(f) => {
                let c = f(kp, ki);
                if c.is_finite() {
                    c
                } else {
                    f64::INFINITY
                }
            }
        };
        match self.penalty {
            Some(p) => c + p(kp, ki),
            None => c,
        }
    }

    /// How many costs have been computed.
    pub fn evaluations(&self) -> usize {
        self.evaluations.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::sim::simulate_step;

    #[test]
    fn fast_cost_equals_the_simulated_step_figures() {
        let p = PlantSpec::default();
        for cost in [Cost::Itae, Cost::Ise, Cost::Iae] {
            let cfg = CostConfig {
                cost,
                ..CostConfig::default()
            };
            let pi = PiConfig {
                kp: 240.0,
                ki: 80.0,
                imax_pwm: 400.0,
                limit_pwm: 400.0,
            };
            let m = simulate_step(&p, &pi, 0.5, 0.02, 20.0).unwrap().metrics();
            let want = cost.of_metrics(&m);
            let got = cost_of(&p, &cfg, 240.0, 80.0).unwrap();
            assert!(
                (got - want).abs() < 1e-12 * want.max(1.0),
                "{cost:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn defaults_and_refusals() {
        let d = CostConfig::default();
        assert_eq!(
            (d.cost, d.step_rad, d.horizon_s, d.dt_s, d.limit_pwm),
            (Cost::Itae, 0.5, 20.0, 0.02, 400.0)
        );
        assert!(d.validate().is_ok());
        let bad = |c: CostConfig| c.validate().unwrap_err().to_string();
        let e = bad(CostConfig {
            horizon_s: 0.5,
            ..d.clone()
        });
        assert!(e.contains("horizon_s must be within 1..=600 s"), "{e}");
        assert!(bad(CostConfig {
            dt_s: 0.0,
            ..d.clone()
        })
        .contains("dt_s"));
        assert!(bad(CostConfig {
            step_rad: f64::NAN,
            ..d.clone()
        })
        .contains("step_rad"));
        assert!(bad(CostConfig {
            limit_pwm: -1.0,
            ..d.clone()
        })
        .contains("limit_pwm"));
    }

    #[test]
    fn the_objective_adds_the_penalty_and_counts() {
        let p = PlantSpec::default();
        let ev = || Evaluator::new(&p, &CostConfig::default()).unwrap();
        let plain = Objective::new(ev(), None);
        let pen = |kp: f64, _ki: f64| kp / 100.0;
        let with = Objective::new(ev(), Some(&pen));
        let c = plain.cost(240.0, 80.0);
        assert_eq!(with.cost(240.0, 80.0), c + 2.4);
        assert_eq!((plain.evaluations(), with.evaluations()), (1, 1));
    }
}
