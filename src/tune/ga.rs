//! A genetic algorithm for the PI gains with the paper's table 4 settings:
//! bounds kp 50..300 and ki 0..200, uniform creation (seeded around the
//! root-locus gains, as the paper suggests), stochastic-uniform selection on
//! rank-scaled fitness, intermediate crossover, adaptive-feasible mutation,
//! elitism, and a stop after 50 stall generations with a function tolerance
//! of 1e-3 (MATLAB's `ga` semantics: relative change of the best cost).
//!
//! In: [`GaConfig`] (validated by [`Ga::new`]) and a [`Problem`], whose
//! cost (see [`super::cost`]) may carry penalties: that is how `autotune`
//! puts its requirements in as constraints. Out: an [`Outcome`] with PI
//! gains, stopping on the generation budget, the stall test or a target
//! cost. Seeded (ChaCha8): the same seed gives the same run.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::cost::Objective;
use super::search::{self, Iteration, Limits, Search, Stall};
use super::tuner::{check, check_bounds, Observer, Outcome, Problem, TuneError, Tuner};

/// GA settings (defaults: table 4, MATLAB's defaults elsewhere).
#[derive(Debug, Clone, PartialEq)]
pub struct GaConfig {
    pub kp_bounds: (f64, f64),
    pub ki_bounds: (f64, f64),
    pub population: usize,
    pub max_generations: usize,
    pub stall_generations: usize,
    /// Relative change of the best cost over the stall generations.
    pub tolerance: f64,
    pub crossover_fraction: f64,
    pub elite: usize,
    /// Individuals created around this point (the root-locus gains), the rest uniform.
    pub seed_point: Option<(f64, f64)>,
    /// Stop as soon as the best cost is at or below this.
    pub target_cost: Option<f64>,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            kp_bounds: (50.0, 300.0),
            ki_bounds: (0.0, 200.0),
            population: 50,
            max_generations: 200,
            stall_generations: 50,
            tolerance: 1e-3,
            crossover_fraction: 0.8,
            elite: 2,
            seed_point: Some((230.0, 90.0)),
            target_cost: None,
        }
    }
}

/// The GA, with settings checked.
#[derive(Debug, Clone)]
pub struct Ga {
    cfg: GaConfig,
}

impl Ga {
    /// Refuses settings the algorithm cannot use as given.
    pub fn new(cfg: GaConfig) -> Result<Ga, TuneError> {
        check_bounds("kp_bounds", cfg.kp_bounds)?;
        check_bounds("ki_bounds", cfg.ki_bounds)?;
        check(
            cfg.population >= 4,
            "population",
            "at least 4",
            cfg.population,
        )?;
        check(
            cfg.max_generations >= 1,
            "max_generations",
            "at least 1",
            cfg.max_generations,
        )?;
        check(
            cfg.stall_generations >= 1,
            "stall_generations",
            "at least 1",
            cfg.stall_generations,
        )?;
        check(
            cfg.tolerance.is_finite() && cfg.tolerance >= 0.0,
            "tolerance",
            "finite and >= 0",
            cfg.tolerance,
        )?;
        check(
            (0.0..=1.0).contains(&cfg.crossover_fraction),
            "crossover_fraction",
            "within 0..=1",
            cfg.crossover_fraction,
        )?;
        check(
            cfg.elite < cfg.population,
            "elite",
            format!("below the population ({})", cfg.population),
            cfg.elite,
        )?;
        if let Some((kp, ki)) = cfg.seed_point {
            let inside = |x: f64, b: (f64, f64)| (b.0..=b.1).contains(&x);
            check(
                inside(kp, cfg.kp_bounds) && inside(ki, cfg.ki_bounds),
                "seed_point",
                "within kp_bounds and ki_bounds",
                (kp, ki),
            )?;
        }
        if let Some(t) = cfg.target_cost {
            check(t.is_finite(), "target_cost", "finite", t)?;
        }
        Ok(Ga { cfg })
    }

    pub fn config(&self) -> &GaConfig {
        &self.cfg
    }

    fn clamp(&self, x: (f64, f64)) -> (f64, f64) {
        let c = &self.cfg;
        (
            x.0.clamp(c.kp_bounds.0, c.kp_bounds.1),
            x.1.clamp(c.ki_bounds.0, c.ki_bounds.1),
        )
    }
}

impl Tuner for Ga {
    fn name(&self) -> &'static str {
        "ga"
    }

    fn seeded(&self) -> bool {
        true
    }

    fn tune(
        &self,
        problem: &Problem,
        seed: u64,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, TuneError> {
        let cfg = &self.cfg;
        let limits = Limits {
            max_iterations: cfg.max_generations,
            target_cost: cfg.target_cost,
            stall: Some(Stall {
                iterations: cfg.stall_generations,
                tolerance: cfg.tolerance,
            }),
        };
        search::run(problem, seed, limits, observer, |objective, rng| {
            let pop = self.first_population(rng);
            let costs = evaluate(objective, &pop);
            GaSearch {
                ga: self,
                pop,
                costs,
                order: Vec::new(),
                step: 0.1,
            }
        })
    }
}

impl Ga {
    /// A fifth of the population around the seed point (when there is one),
    /// the rest uniform within the bounds.
    fn first_population(&self, rng: &mut ChaCha8Rng) -> Vec<(f64, f64)> {
        let cfg = &self.cfg;
        let (kl, kh) = cfg.kp_bounds;
        let (il, ih) = cfg.ki_bounds;
        let n = cfg.population;
        (0..n)
            .map(|i| match cfg.seed_point {
                Some((kp, ki)) if i < n / 5 => self.clamp((
                    kp + (rng.random::<f64>() - 0.5) * 0.2 * (kh - kl),
                    ki + (rng.random::<f64>() - 0.5) * 0.2 * (ih - il),
                )),
                _ => (
                    kl + rng.random::<f64>() * (kh - kl),
                    il + rng.random::<f64>() * (ih - il),
                ),
            })
            .collect()
    }
}

fn evaluate(objective: &Objective, pop: &[(f64, f64)]) -> Vec<f64> {
    pop.iter().map(|&(kp, ki)| objective.cost(kp, ki)).collect()
}

/// The GA's state between generations.
struct GaSearch<'g> {
    ga: &'g Ga,
    pop: Vec<(f64, f64)>,
    costs: Vec<f64>,
    /// Indices of `pop` by cost, best first (set by `best`).
    order: Vec<usize>,
    /// Adaptive-feasible mutation: a step size that shrinks while the best
    /// stops improving and grows when it improves.
    step: f64,
}

impl Search for GaSearch<'_> {
    fn best(&mut self) -> ((f64, f64), f64) {
        let costs = &self.costs;
        self.order = (0..self.pop.len()).collect();
        self.order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
        let i = self.order[0];
        (self.pop[i], self.costs[i])
    }

    fn step(&mut self, at: Iteration, objective: &Objective, rng: &mut ChaCha8Rng) {
        let cfg = &self.ga.cfg;
        let (kl, kh) = cfg.kp_bounds;
        let (il, ih) = cfg.ki_bounds;
        let n = cfg.population;
        let (pop, order) = (&self.pop, &self.order);
        self.step = if at.improved {
            (self.step * 1.5).min(0.5)
        } else {
            (self.step * 0.8).max(1e-4)
        };
        let step = self.step;
        // Rank scaling: fitness 1/sqrt(rank).
        let fit: Vec<f64> = (0..n).map(|r| 1.0 / ((r + 1) as f64).sqrt()).collect();
        let total: f64 = fit.iter().sum();
        // Stochastic universal sampling of parents (in rank order).
        let n_parents = 2 * n;
        let spacing = total / n_parents as f64;
        let start = rng.random::<f64>() * spacing;
        let mut parents = Vec::with_capacity(n_parents);
        let (mut acc, mut r) = (fit[0], 0usize);
        for k in 0..n_parents {
            let ptr = start + k as f64 * spacing;
            while ptr > acc && r + 1 < n {
                r += 1;
                acc += fit[r];
            }
            parents.push(pop[order[r]]);
        }
        // Shuffle the parents so that pairs are random.
        for i in (1..parents.len()).rev() {
            let j = rng.random_range(0..=i);
            parents.swap(i, j);
        }
        let mut next: Vec<(f64, f64)> = order.iter().take(cfg.elite).map(|&i| pop[i]).collect();
        let n_cross = ((n - next.len()) as f64 * cfg.crossover_fraction).round() as usize;
        let mut p = 0;
        while next.len() < n {
            let a = parents[p % parents.len()];
            let b = parents[(p + 1) % parents.len()];
            p += 2;
            let child = if next.len() < cfg.elite + n_cross {
                // Intermediate crossover, ratio 1.
                let (ra, rb) = (rng.random::<f64>(), rng.random::<f64>());
                (a.0 + ra * (b.0 - a.0), a.1 + rb * (b.1 - a.1))
            } else {
                // Mutation: a random direction scaled to the bounds and the step.
                let ang = rng.random::<f64>() * std::f64::consts::TAU;
                (
                    a.0 + step * (kh - kl) * ang.cos(),
                    a.1 + step * (ih - il) * ang.sin(),
                )
            };
            next.push(self.ga.clamp(child));
        }
        self.costs = evaluate(objective, &next);
        self.pop = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::PlantSpec;
    use crate::tune::cost::{CostConfig, Evaluator};
    use crate::tune::tuner::{Progress, Quiet, Termination};

    fn problem() -> Problem<'static> {
        Problem::new(PlantSpec::default(), CostConfig::default()).unwrap()
    }

    fn run(cfg: GaConfig, seed: u64) -> Outcome {
        Ga::new(cfg)
            .unwrap()
            .tune(&problem(), seed, &mut Quiet)
            .unwrap()
    }

    #[test]
    fn same_seed_same_result_and_within_bounds() {
        let cfg = GaConfig {
            max_generations: 30,
            ..GaConfig::default()
        };
        let a = run(cfg.clone(), 7);
        let b = run(cfg, 7);
        assert_eq!(a, b);
        let (kp, ki) = a.gains.pi().unwrap();
        assert!((50.0..=300.0).contains(&kp) && (0.0..=200.0).contains(&ki));
    }

    #[test]
    fn lands_at_the_grid_optimum_of_the_cost() {
        let cfg = GaConfig::default();
        let r = run(cfg.clone(), 1);
        // Brute force on a grid: the GA must do at least as well to within 1 %.
        let ev = Evaluator::new(&PlantSpec::default(), &CostConfig::default()).unwrap();
        let mut best = f64::INFINITY;
        for i in 0..=50 {
            for j in 0..=40 {
                let c = ev.cost(50.0 + 5.0 * i as f64, 5.0 * j as f64);
                best = best.min(c);
            }
        }
        assert!(r.cost <= best * 1.01, "GA {} vs grid {best}", r.cost);
        assert!(r.iterations <= cfg.max_generations);
        assert_eq!(r.termination, Termination::Stall);
    }

    #[test]
    fn observer_sees_every_generation_and_a_target_stops_early() {
        let mut seen = Vec::new();
        let ga = Ga::new(GaConfig {
            max_generations: 12,
            stall_generations: 100,
            ..GaConfig::default()
        })
        .unwrap();
        let r = ga
            .tune(&problem(), 3, &mut |p: &Progress| seen.push(*p))
            .unwrap();
        assert_eq!(r.termination, Termination::MaxIterations);
        assert_eq!(seen.len(), 12);
        assert_eq!(seen[0].evaluations, 50);
        assert!(seen.windows(2).all(|w| w[1].best_cost <= w[0].best_cost));
        let ga = Ga::new(GaConfig {
            target_cost: Some(0.5),
            ..GaConfig::default()
        })
        .unwrap();
        let r = ga.tune(&problem(), 3, &mut Quiet).unwrap();
        assert_eq!(r.termination, Termination::TargetCost);
        assert!(r.cost <= 0.5 && r.iterations < 50, "{r:?}");
    }

    #[test]
    fn defaults_are_table_4_and_bad_settings_are_refused() {
        let d = GaConfig::default();
        assert_eq!((d.kp_bounds, d.ki_bounds), ((50.0, 300.0), (0.0, 200.0)));
        assert_eq!(
            (
                d.population,
                d.max_generations,
                d.stall_generations,
                d.elite
            ),
            (50, 200, 50, 2)
        );
        assert_eq!((d.tolerance, d.crossover_fraction), (1e-3, 0.8));
        assert_eq!(Ga::new(d.clone()).unwrap().name(), "ga");
        let refused = |c: GaConfig| Ga::new(c).unwrap_err().to_string();
        let cases = [
            (
                GaConfig {
                    population: 3,
                    ..d.clone()
                },
                "population must be at least 4, got 3",
            ),
            (
                GaConfig {
                    max_generations: 0,
                    ..d.clone()
                },
                "max_generations must be at least 1",
            ),
            (
                GaConfig {
                    stall_generations: 0,
                    ..d.clone()
                },
                "stall_generations must be at least 1",
            ),
            (
                GaConfig {
                    kp_bounds: (300.0, 50.0),
                    ..d.clone()
                },
                "kp_bounds must be finite (lower, upper) with lower < upper",
            ),
            (
                GaConfig {
                    ki_bounds: (0.0, f64::NAN),
                    ..d.clone()
                },
                "ki_bounds",
            ),
            (
                GaConfig {
                    elite: 50,
                    ..d.clone()
                },
                "elite must be below the population (50), got 50",
            ),
            (
                GaConfig {
                    crossover_fraction: 1.5,
                    ..d.clone()
                },
                "crossover_fraction must be within 0..=1",
            ),
            (
                GaConfig {
                    tolerance: -1.0,
                    ..d.clone()
                },
                "tolerance",
            ),
            (
                GaConfig {
                    seed_point: Some((400.0, 90.0)),
                    ..d.clone()
                },
                "seed_point must be within kp_bounds and ki_bounds",
            ),
            (
                GaConfig {
                    target_cost: Some(f64::NAN),
                    ..d.clone()
                },
                "target_cost must be finite",
            ),
        ];
        for (cfg, want) in cases {
            let e = refused(cfg);
            assert!(e.contains(want), "{e} lacks {want}");
        }
    }
}
