//! The one interface of every tuner (root locus, GA, MPA, LQR): a
//! [`Tuner`] takes a [`Problem`] (the plant, how the cost is simulated, and
//! optional penalties for constraints), a seed and an [`Observer`], and
//! returns an [`Outcome`] (the gains, their cost, the work done and why it
//! stopped) or a [`TuneError`].
//!
//! In: validated settings (each tuner's constructor refuses bad ones with a
//! [`TuneError`], nothing is adjusted silently). Out: gains and figures;
//! progress goes to the observer, which the caller attaches (a progress bar,
//! a log, a recording in tests). No I/O.

use serde::Serialize;

use super::cost::{CostConfig, Evaluator, Objective};
pub use super::error::{check, check_bounds, TuneError};
use crate::model::plants::PlantSpec;

/// A penalty on gains: 0 where the constraints hold, positive where not.
pub type Penalty<'a> = &'a dyn Fn(f64, f64) -> f64;

/// What is tuned: the plant, how the cost is simulated, and the penalties;
/// or, for another loop than the heading's (the depth loop), a cost of two
/// gains of its own that the search tuners minimise as they are.
#[derive(Clone)]
pub struct Problem<'a> {
    plant: PlantSpec,
    cost: CostConfig,
    penalty: Option<Penalty<'a>>,
    custom: Option<Custom<'a>>,
}

/// A cost of two gains other than the heading step's: its name (for the
/// outcome's figures) and the function.
#[derive(Clone, Copy)]
pub struct Custom<'a> {
    pub name: &'static str,
    pub cost: Penalty<'a>,
}

impl<'a> Problem<'a> {
    /// Refuses cost settings the simulation cannot use.
    pub fn new(plant: PlantSpec, cost: CostConfig) -> Result<Self, TuneError> {
        cost.validate()?;
        Ok(Problem {
            plant,
            cost,
            penalty: None,
            custom: None,
        })
    }

    /// A problem whose cost is `custom` (two gains in, a cost out): only
    /// the search tuners take it; the heading's analytic designs refuse it.
    pub fn custom(custom: Custom<'a>) -> Self {
        Problem {
            plant: PlantSpec::default(),
            cost: CostConfig::default(),
            penalty: None,
            custom: Some(custom),
        }
    }

    /// The custom cost's name, when the problem has one.
    pub fn custom_name(&self) -> Option<&'static str> {
        self.custom.map(|c| c.name)
    }

    /// For the heading's analytic tuners: an error on a custom problem.
    pub fn refuse_custom(&self, tuner: &'static str) -> Result<(), TuneError> {
        match self.custom {
            Some(c) => Err(TuneError::CustomUnsupported(tuner, c.name)),
            None => Ok(()),
        }
    }

    /// Adds `penalty(kp, ki)` to every cost: constraints as penalties, as
    /// MATLAB's `ga` treats nonlinear ones.
    pub fn with_penalty(mut self, penalty: Penalty<'a>) -> Self {
        self.penalty = Some(penalty);
        self
    }

    pub fn plant(&self) -> &PlantSpec {
        &self.plant
    }

    pub fn cost_config(&self) -> &CostConfig {
        &self.cost
    }

    pub fn has_penalty(&self) -> bool {
        self.penalty.is_some()
    }

    /// The cost plus penalty, with the plant discretised (search tuners).
    pub fn objective(&self) -> Result<Objective<'a>, TuneError> {
        if let Some(c) = self.custom {
            return Ok(Objective::of_fn(c.cost, self.penalty));
        }
        Ok(Objective::new(
            Evaluator::new(&self.plant, &self.cost)?,
            self.penalty,
        ))
    }

    /// For analytic tuners: an error when the problem has penalties.
    pub fn refuse_penalty(&self, tuner: &'static str) -> Result<(), TuneError> {
        match self.penalty {
            Some(_) => Err(TuneError::PenaltyUnsupported(tuner)),
            None => Ok(()),
        }
    }
}

/// The gains a tuner designs.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Gains {
    /// PI gains, PWM/rad and PWM/(rad s): what YAW_KP and YAW_KI hold.
    Pi { kp: f64, ki: f64 },
    /// State feedback `u = n_bar r - k x` on (yaw, yaw rate).
    StateFeedback { k: Vec<f64>, n_bar: f64 },
}

impl Gains {
    /// (kp, ki) when these are PI gains.
    pub fn pi(&self) -> Option<(f64, f64)> {
        match self {
            Gains::Pi { kp, ki } => Some((*kp, *ki)),
            Gains::StateFeedback { .. } => None,
        }
    }
}

impl std::fmt::Display for Gains {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Gains::Pi { kp, ki } => write!(f, "kp {kp:>7.2}, ki {ki:>7.2}"),
            Gains::StateFeedback { k, n_bar } => {
                let k: Vec<String> = k.iter().map(|v| format!("{v:.2}")).collect();
                write!(f, "K = [{}], N = {n_bar:.2}", k.join(" "))
            }
        }
    }
}

/// Why a tuner stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The iteration (generation) budget is spent.
    MaxIterations,
    /// The best cost reached the configured target.
    TargetCost,
    /// The best cost stopped improving (the GA's stall generations).
    Stall,
    /// An analytic design (root locus, LQR): no search.
    ClosedForm,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Termination::MaxIterations => "iteration budget spent",
            Termination::TargetCost => "target cost reached",
            Termination::Stall => "stalled",
            Termination::ClosedForm => "closed form",
        })
    }
}

/// What a tuner found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    #[serde(flatten)]
    pub gains: Gains,
    /// The minimised cost (root locus: distance to the desired pole).
    pub cost: f64,
    pub iterations: usize,
    /// Cost evaluations (analytic tuners: designs computed).
    pub evaluations: usize,
    pub termination: Termination,
    /// Figures particular to the method (JSON fields beside the above).
    #[serde(flatten)]
    pub figures: serde_json::Map<String, serde_json::Value>,
    /// The same figures as lines of text, for a report.
    #[serde(skip)]
    pub lines: Vec<String>,
}

/// Progress of a run, once per iteration (generation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// 1-based.
    pub iteration: usize,
    pub max_iterations: usize,
    /// Best cost so far.
    pub best_cost: f64,
    pub evaluations: usize,
}

/// Watches a run from outside (progress bar, log, test recording).
pub trait Observer {
    fn observe(&mut self, progress: &Progress);
}

/// An observer that ignores everything.
pub struct Quiet;

impl Observer for Quiet {
    fn observe(&mut self, _: &Progress) {}
}

impl<F: FnMut(&Progress)> Observer for F {
    fn observe(&mut self, progress: &Progress) {
        self(progress)
    }
}

/// A controller design method. Constructors validate the settings, so a
/// built tuner only fails on the problem (a plant it cannot use).
pub trait Tuner {
    /// The method's name, as on the command line (`ga`, `root-locus`).
    fn name(&self) -> &'static str;

    /// True when the seed matters (stochastic search).
    fn seeded(&self) -> bool {
        false
    }

    /// Tunes `problem`; the same seed gives the same outcome.
    fn tune(
        &self,
        problem: &Problem,
        seed: u64,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, TuneError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_checked_not_adjusted() {
        let e = check(false, "population", "at least 4", 2).unwrap_err();
        assert_eq!(e.to_string(), "population must be at least 4, got 2");
        assert!(check(true, "x", "", 0).is_ok());
        let bad = CostConfig {
            horizon_s: -1.0,
            ..CostConfig::default()
        };
        assert!(Problem::new(PlantSpec::default(), bad).is_err());
    }

    #[test]
    fn penalties_are_carried_and_refused_by_analytic_tuners() {
        let p = Problem::new(PlantSpec::default(), CostConfig::default()).unwrap();
        assert!(!p.has_penalty() && p.refuse_penalty("lqr").is_ok());
        let pen = |_: f64, _: f64| 1.0;
        let p = p.with_penalty(&pen);
        assert_eq!(
            p.refuse_penalty("lqr"),
            Err(TuneError::PenaltyUnsupported("lqr"))
        );
        let o = p.objective().unwrap();
        let plain = Problem::new(PlantSpec::default(), CostConfig::default())
            .unwrap()
            .objective()
            .unwrap();
        assert_eq!(o.cost(240.0, 80.0), plain.cost(240.0, 80.0) + 1.0);
    }

    #[test]
    fn gains_print_and_serialise_by_kind() {
        let pi = Gains::Pi {
            kp: 300.0,
            ki: 76.9,
        };
        assert_eq!(pi.to_string(), "kp  300.00, ki   76.90");
        assert_eq!(pi.pi(), Some((300.0, 76.9)));
        let sf = Gains::StateFeedback {
            k: vec![457.47, 147.43],
            n_bar: 491.05,
        };
        assert_eq!(sf.to_string(), "K = [457.47 147.43], N = 491.05");
        assert_eq!(sf.pi(), None);
        assert_eq!(
            serde_json::to_value(&sf).unwrap(),
            serde_json::json!({"k": [457.47, 147.43], "n_bar": 491.05})
        );
        assert_eq!(
            serde_json::to_value(Termination::TargetCost).unwrap(),
            "target_cost"
        );
    }
}
