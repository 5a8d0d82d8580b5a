//! The one loop every search tuner runs ([`run`]): it seeds the random
//! generator, asks the search for its best candidate each iteration, reports
//! progress to the observer, stops on the iteration budget, a target cost or
//! a stall, and builds the [`Outcome`]. A search tuner (the GA, the MPA) is
//! then only its population and its step function ([`Search`]).
//!
//! In: [`Limits`] (checked by the tuner's constructor), a [`Problem`], a seed
//! and an [`Observer`]; the search's `init` draws the first population from
//! the seeded generator (ChaCha8), so the same seed gives the same run. Out:
//! an [`Outcome`] with PI gains whose `iterations` is the number of
//! iterations the observer saw.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::cost::Objective;
use super::tuner::{Gains, Observer, Outcome, Problem, Progress, Termination, TuneError};

/// When a search stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The iteration (generation) budget, at least 1.
    pub max_iterations: usize,
    /// Stop as soon as the best cost is at or below this.
    pub target_cost: Option<f64>,
    /// Stop when the best cost stops improving.
    pub stall: Option<Stall>,
}

/// MATLAB's `ga` stall test: the best cost changed by at most `tolerance`
/// (relative) over the last `iterations` iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall {
    pub iterations: usize,
    pub tolerance: f64,
}

/// Where a search is, as its step function sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// 1-based: the iteration whose population was just reported.
    pub index: usize,
    pub max: usize,
    /// The best cost improved on the previous iteration's.
    pub improved: bool,
}

/// A population search: its state between iterations.
pub trait Search {
    /// The best candidate `(kp, ki)` and its cost: of the current population,
    /// or of all so far for a search with memory.
    fn best(&mut self) -> ((f64, f64), f64);

    /// One iteration: the next population, evaluated through `objective`.
    fn step(&mut self, at: Iteration, objective: &Objective, rng: &mut ChaCha8Rng);
}

/// Runs the search that `init` makes (from the objective and the seeded
/// generator) on `problem` within `limits`.
pub fn run<S: Search>(
    problem: &Problem,
    seed: u64,
    limits: Limits,
    observer: &mut dyn Observer,
    init: impl FnOnce(&Objective, &mut ChaCha8Rng) -> S,
) -> Result<Outcome, TuneError> {
    let objective = problem.objective()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut search = init(&objective, &mut rng);
    let mut history: Vec<f64> = Vec::new();
    let mut termination = Termination::MaxIterations;
    for index in 1..=limits.max_iterations {
        let (_, best) = search.best();
        history.push(best);
        observer.observe(&Progress {
            iteration: index,
            max_iterations: limits.max_iterations,
            best_cost: best,
            evaluations: objective.evaluations(),
        });
        if limits.target_cost.is_some_and(|t| best <= t) {
            termination = Termination::TargetCost;
            break;
        }
        if let Some(stall) = limits.stall {
            if history.len() > stall.iterations {
                let old = history[history.len() - 1 - stall.iterations];
                if (old - best).abs() <= stall.tolerance * old.abs().max(1e-12) {
                    termination = Termination::Stall;
                    break;
                }
            }
        }
        let improved = history.len() >= 2 && best < history[history.len() - 2];
        let at = Iteration {
            index,
            max: limits.max_iterations,
            improved,
        };
        search.step(at, &objective, &mut rng);
    }
    let ((kp, ki), cost) = search.best();
    let c_cfg = problem.cost_config();
    let mut figures = serde_json::Map::new();
    let (label, horizon) = match problem.custom_name() {
        Some(name) => (serde_json::json!(name), String::new()),
        None => (
            serde_json::json!(c_cfg.cost),
            format!(" over {} s", c_cfg.horizon_s),
        ),
    };
    figures.insert("cost_function".into(), label);
    Ok(Outcome {
        gains: Gains::Pi { kp, ki },
        cost,
        iterations: history.len(),
        evaluations: objective.evaluations(),
        termination,
        figures,
        lines: vec![format!(
            "cost {}{horizon}{}",
            problem
                .custom_name()
                .map_or_else(|| format!("{:?}", c_cfg.cost), str::to_string),
            if problem.has_penalty() {
                ", with penalties"
            } else {
                ""
            }
        )],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::PlantSpec;
    use crate::tune::cost::CostConfig;
    use rand::Rng;

    /// A random walk that keeps its best: the smallest search there is.
    struct Walk {
        at: (f64, f64),
        best: ((f64, f64), f64),
        steps: usize,
    }

    impl Search for Walk {
        fn best(&mut self) -> ((f64, f64), f64) {
            self.best
        }

        fn step(&mut self, at: Iteration, objective: &Objective, rng: &mut ChaCha8Rng) {
            assert_eq!(at.index, self.steps + 1);
            self.steps += 1;
            self.at.0 = (self.at.0 + rng.random_range(-20.0..20.0)).clamp(50.0, 300.0);
            self.at.1 = (self.at.1 + rng.random_range(-20.0..20.0)).clamp(0.0, 200.0);
            let c = objective.cost(self.at.0, self.at.1);
            if c < self.best.1 {
                self.best = (self.at, c);
            }
        }
    }

    fn walk(o: &Objective, _: &mut ChaCha8Rng) -> Walk {
        let at = (100.0, 50.0);
        Walk {
            at,
            best: (at, o.cost(at.0, at.1)),
            steps: 0,
        }
    }

    fn problem() -> Problem<'static> {
        Problem::new(PlantSpec::default(), CostConfig::default()).unwrap()
    }

    #[test]
    fn budget_target_and_stall_each_stop_the_loop() {
        let limits = Limits {
            max_iterations: 30,
            target_cost: None,
            stall: None,
        };
        let mut seen = Vec::new();
        let o = run(
            &problem(),
            4,
            limits,
            &mut |p: &Progress| seen.push(*p),
            walk,
        )
        .unwrap();
        assert_eq!(o.termination, Termination::MaxIterations);
        assert_eq!((o.iterations, seen.len()), (30, 30));
        assert!(seen.windows(2).all(|w| w[1].best_cost <= w[0].best_cost));
        assert_eq!(
            o,
            run(&problem(), 4, limits, &mut |_: &Progress| {}, walk).unwrap()
        );

        let start = walk(
            &problem().objective().unwrap(),
            &mut ChaCha8Rng::seed_from_u64(0),
        );
        let target = Limits {
            target_cost: Some(start.best.1),
            ..limits
        };
        let o = run(&problem(), 4, target, &mut |_: &Progress| {}, walk).unwrap();
        assert_eq!((o.termination, o.iterations), (Termination::TargetCost, 1));

        // A search that never improves stalls after `iterations` more.
        let stall = Limits {
            stall: Some(Stall {
                iterations: 3,
                tolerance: 0.0,
            }),
            ..limits
        };
        let frozen = |o: &Objective, _: &mut ChaCha8Rng| Walk {
            at: (f64::NAN, f64::NAN),
            best: ((100.0, 50.0), o.cost(100.0, 50.0)),
            steps: 0,
        };
        let o = run(&problem(), 4, stall, &mut |_: &Progress| {}, frozen).unwrap();
        assert_eq!((o.termination, o.iterations), (Termination::Stall, 4));
        assert_eq!(
            o.gains,
            Gains::Pi {
                kp: 100.0,
                ki: 50.0
            }
        );
    }
}
