//! The marine predators algorithm (Faramarzi et al. 2020) for the PI gains,
//! with the paper's table 5 settings: bounds 50..300 for both gains, 50
//! agents, 300 iterations, ITAE. Three phases by iteration (Brownian prey,
//! then half Levy / half Brownian, then Levy predators), marine memory
//! (an agent keeps its better position), and the FADs effect (probability
//! 0.2). Levy steps by Mantegna's method, beta 1.5.
//!
//! In: [`MpaConfig`] (validated by [`Mpa::new`]) and a [`Problem`] (its cost,
//! penalties included, from [`super::cost`]). Out: an [`Outcome`] with PI
//! gains, stopping on the iteration budget or a target cost. Seeded
//! (ChaCha8): the same seed gives the same run.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

use super::cost::Objective;
use super::search::{self, Iteration, Limits, Search};
use super::tuner::{check, check_bounds, Observer, Outcome, Problem, TuneError, Tuner};

/// MPA settings (table 5).
#[derive(Debug, Clone, PartialEq)]
pub struct MpaConfig {
    /// (lower, upper), the same for both gains.
    pub bounds: (f64, f64),
    pub agents: usize,
    pub iterations: usize,
    /// Stop as soon as the best cost is at or below this.
    pub target_cost: Option<f64>,
}

impl Default for MpaConfig {
    fn default() -> Self {
        MpaConfig {
            bounds: (50.0, 300.0),
            agents: 50,
            iterations: 300,
            target_cost: None,
        }
    }
}

/// The MPA, with settings checked.
#[derive(Debug, Clone)]
pub struct Mpa {
    cfg: MpaConfig,
}

impl Mpa {
    /// Refuses settings the algorithm cannot use as given.
    pub fn new(cfg: MpaConfig) -> Result<Mpa, TuneError> {
        check_bounds("bounds", cfg.bounds)?;
        check(cfg.agents >= 4, "agents", "at least 4", cfg.agents)?;
        check(
            cfg.iterations >= 1,
            "iterations",
            "at least 1",
            cfg.iterations,
        )?;
        if let Some(t) = cfg.target_cost {
            check(t.is_finite(), "target_cost", "finite", t)?;
        }
        Ok(Mpa { cfg })
    }

    pub fn config(&self) -> &MpaConfig {
        &self.cfg
    }
}

const P: f64 = 0.5;
const FADS: f64 = 0.2;

/// Mantegna's Levy step, beta = 1.5.
fn levy(rng: &mut ChaCha8Rng) -> f64 {
    let beta: f64 = 1.5;
    // sigma_u = (Gamma(1+b) sin(pi b/2) / (Gamma((1+b)/2) b 2^((b-1)/2)))^(1/b)
    let sigma_u = 0.696_574_502_557_055_4; // for beta = 1.5
    let u: f64 = Normal::new(0.0, sigma_u)
        .map(|n| n.sample(rng))
        .unwrap_or(0.0);
    let v: f64 = StandardNormal.sample(rng);
    u / v.abs().powf(1.0 / beta)
}

impl Tuner for Mpa {
    fn name(&self) -> &'static str {
        "mpa"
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
            max_iterations: cfg.iterations,
            target_cost: cfg.target_cost,
            stall: None,
        };
        search::run(problem, seed, limits, observer, |objective, rng| {
            let (lo, hi) = cfg.bounds;
            let prey: Vec<[f64; 2]> = (0..cfg.agents)
                .map(|_| {
                    [
                        lo + rng.random::<f64>() * (hi - lo),
                        lo + rng.random::<f64>() * (hi - lo),
                    ]
                })
                .collect();
            let fit = evaluate(objective, &prey);
            MpaSearch {
                bounds: cfg.bounds,
                top: prey[0],
                top_fit: f64::INFINITY,
                prey,
                fit,
            }
        })
    }
}

fn evaluate(objective: &Objective, prey: &[[f64; 2]]) -> Vec<f64> {
    prey.iter().map(|x| objective.cost(x[0], x[1])).collect()
}

/// The MPA's state between iterations.
struct MpaSearch {
    bounds: (f64, f64),
    prey: Vec<[f64; 2]>,
    fit: Vec<f64>,
    /// The top predator: the best position ever found, and its cost.
    top: [f64; 2],
    top_fit: f64,
}

impl MpaSearch {
    /// Marine memory: an agent keeps its old position where that was better.
    fn remember(&mut self, old: &[[f64; 2]], old_fit: &[f64]) {
        for i in 0..self.prey.len() {
            if old_fit[i] < self.fit[i] {
                self.prey[i] = old[i];
                self.fit[i] = old_fit[i];
            }
        }
    }
}

impl Search for MpaSearch {
    fn best(&mut self) -> ((f64, f64), f64) {
        for (i, f) in self.fit.iter().enumerate() {
            if *f < self.top_fit {
                self.top_fit = *f;
                self.top = self.prey[i];
            }
        }
        ((self.top[0], self.top[1]), self.top_fit)
    }

    fn step(&mut self, at: Iteration, objective: &Objective, rng: &mut ChaCha8Rng) {
        let (lo, hi) = self.bounds;
        let n = self.prey.len();
        let clamp = |x: f64| x.clamp(lo, hi);
        let top = self.top;
        let max_it = at.max as f64;
        let old = self.prey.clone();
        let old_fit = self.fit.clone();
        let t = (at.index - 1) as f64;
        let cf = (1.0 - t / max_it).powf(2.0 * t / max_it);
        for (i, x) in self.prey.iter_mut().enumerate() {
            for d in 0..2 {
                let r: f64 = rng.random();
                let rb: f64 = StandardNormal.sample(rng);
                let rl = levy(rng);
                x[d] = if t < max_it / 3.0 {
                    let step = rb * (top[d] - rb * x[d]);
                    x[d] + P * r * step
                } else if t < 2.0 * max_it / 3.0 {
                    if i < n / 2 {
                        let step = rl * (top[d] - rl * x[d]);
                        x[d] + P * r * step
                    } else {
                        let step = rb * (rb * top[d] - x[d]);
                        top[d] + P * cf * step
                    }
                } else {
                    let step = rl * (rl * top[d] - x[d]);
                    top[d] + P * cf * step
                };
                x[d] = clamp(x[d]);
            }
        }
        self.fit = evaluate(objective, &self.prey);
        self.remember(&old, &old_fit);
        // FADs effect.
        let old = self.prey.clone();
        let old_fit = self.fit.clone();
        if rng.random::<f64>() < FADS {
            for x in self.prey.iter_mut() {
                for xd in x.iter_mut() {
                    if rng.random::<f64>() < FADS {
                        *xd = clamp(*xd + cf * (lo + rng.random::<f64>() * (hi - lo)));
                    }
                }
            }
        } else {
            let r: f64 = rng.random();
            let perm1: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            let perm2: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            for (i, x) in self.prey.iter_mut().enumerate() {
                for (d, xd) in x.iter_mut().enumerate() {
                    let s = (FADS * (1.0 - r) + r) * (old[perm1[i]][d] - old[perm2[i]][d]);
                    *xd = clamp(old[i][d] + s);
                }
            }
        }
        self.fit = evaluate(objective, &self.prey);
        self.remember(&old, &old_fit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::PlantSpec;
    use crate::tune::cost::CostConfig;
    use crate::tune::tuner::{Progress, Quiet, Termination};
    use rand::SeedableRng;

    #[test]
    fn levy_steps_are_heavy_tailed() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let v: Vec<f64> = (0..20_000).map(|_| levy(&mut rng)).collect();
        let big = v.iter().filter(|x| x.abs() > 5.0).count();
        assert!(big > 50, "{big}");
        assert!(v.iter().all(|x| x.is_finite()));
    }

    fn run(cfg: MpaConfig, seed: u64) -> Outcome {
        let p = Problem::new(PlantSpec::default(), CostConfig::default()).unwrap();
        Mpa::new(cfg).unwrap().tune(&p, seed, &mut Quiet).unwrap()
    }

    #[test]
    fn seeded_and_finds_the_itae_optimum() {
        let cfg = MpaConfig {
            iterations: 60,
            agents: 20,
            ..MpaConfig::default()
        };
        let a = run(cfg.clone(), 5);
        assert_eq!(a, run(cfg, 5));
        // The ITAE optimum on eq 18 within these bounds is at kp 300, ki ~77
        // (cost 0.4420; see the GA).
        let (kp, ki) = a.gains.pi().unwrap();
        assert!(a.cost < 0.4431, "{a:?}");
        assert!((kp - 300.0).abs() < 2.0 && (ki - 77.0).abs() < 4.0, "{a:?}");
        assert_eq!(
            (a.iterations, a.termination),
            (60, Termination::MaxIterations)
        );
    }

    #[test]
    fn observer_and_target_cost() {
        let p = Problem::new(PlantSpec::default(), CostConfig::default()).unwrap();
        let mpa = Mpa::new(MpaConfig {
            iterations: 10,
            agents: 8,
            target_cost: Some(0.6),
            ..MpaConfig::default()
        })
        .unwrap();
        let mut seen = Vec::new();
        let r = mpa.tune(&p, 2, &mut |p: &Progress| seen.push(*p)).unwrap();
        assert_eq!(r.termination, Termination::TargetCost, "{r:?}");
        assert!(
            r.cost <= 0.6 && seen.len() == r.iterations,
            "{r:?} {seen:?}"
        );
        assert_eq!(seen[0].evaluations, 8);
    }

    #[test]
    fn defaults_are_table_5_and_bad_settings_are_refused() {
        let d = MpaConfig::default();
        assert_eq!((d.bounds, d.agents, d.iterations), ((50.0, 300.0), 50, 300));
        assert_eq!(d.target_cost, None);
        let refused = |c: MpaConfig| Mpa::new(c).unwrap_err().to_string();
        let e = refused(MpaConfig {
            agents: 2,
            ..d.clone()
        });
        assert_eq!(e, "agents must be at least 4, got 2");
        let e = refused(MpaConfig {
            iterations: 0,
            ..d.clone()
        });
        assert_eq!(e, "iterations must be at least 1, got 0");
        let e = refused(MpaConfig {
            bounds: (300.0, 300.0),
            ..d.clone()
        });
        assert!(e.starts_with("bounds must be finite (lower, upper)"), "{e}");
        let e = refused(MpaConfig {
            target_cost: Some(f64::INFINITY),
            ..d
        });
        assert!(e.starts_with("target_cost must be finite"), "{e}");
    }
}
