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

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

use super::tuner::{
    check, check_bounds, Gains, Observer, Outcome, Problem, Progress, Termination, TuneError, Tuner,
};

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
        let objective = problem.objective()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = cfg.bounds;
        let n = cfg.agents;
        let clamp = |x: f64| x.clamp(lo, hi);
        let mut prey: Vec<[f64; 2]> = (0..n)
            .map(|_| {
                [
                    lo + rng.random::<f64>() * (hi - lo),
                    lo + rng.random::<f64>() * (hi - lo),
                ]
            })
            .collect();
        let eval = |x: &[f64; 2]| objective.cost(x[0], x[1]);
        let mut fit: Vec<f64> = prey.iter().map(eval).collect();
        let (mut top, mut top_fit) = (prey[0], f64::INFINITY);
        let max_it = cfg.iterations as f64;
        let (mut iterations, mut termination) = (0, Termination::MaxIterations);
        for it in 0..cfg.iterations {
            for (i, f) in fit.iter().enumerate() {
                if *f < top_fit {
                    top_fit = *f;
                    top = prey[i];
                }
            }
            observer.observe(&Progress {
                iteration: it + 1,
                max_iterations: cfg.iterations,
                best_cost: top_fit,
                evaluations: objective.evaluations(),
            });
            if cfg.target_cost.is_some_and(|t| top_fit <= t) {
                termination = Termination::TargetCost;
                break;
            }
            iterations = it + 1;
            let old = prey.clone();
            let old_fit = fit.clone();
            let t = it as f64;
            let cf = (1.0 - t / max_it).powf(2.0 * t / max_it);
            for (i, x) in prey.iter_mut().enumerate() {
                for d in 0..2 {
                    let r: f64 = rng.random();
                    let rb: f64 = StandardNormal.sample(&mut rng);
                    let rl = levy(&mut rng);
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
            fit = prey.iter().map(eval).collect();
            // Marine memory.
            for i in 0..n {
                if old_fit[i] < fit[i] {
                    prey[i] = old[i];
                    fit[i] = old_fit[i];
                }
            }
            // FADs effect.
            let old = prey.clone();
            let old_fit = fit.clone();
            if rng.random::<f64>() < FADS {
                for x in prey.iter_mut() {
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
                for i in 0..n {
                    for d in 0..2 {
                        let s = (FADS * (1.0 - r) + r) * (old[perm1[i]][d] - old[perm2[i]][d]);
                        prey[i][d] = clamp(old[i][d] + s);
                    }
                }
            }
            fit = prey.iter().map(eval).collect();
            for i in 0..n {
                if old_fit[i] < fit[i] {
                    prey[i] = old[i];
                    fit[i] = old_fit[i];
                }
            }
        }
        for (i, f) in fit.iter().enumerate() {
            if *f < top_fit {
                top_fit = *f;
                top = prey[i];
            }
        }
        Ok(Outcome {
            gains: Gains::Pi {
                kp: top[0],
                ki: top[1],
            },
            cost: top_fit,
            iterations,
            evaluations: objective.evaluations(),
            termination,
            figures: [(
                "cost_function".to_string(),
                serde_json::json!(problem.cost_config().cost),
            )]
            .into_iter()
            .collect(),
            lines: vec![format!(
                "cost {:?} over {} s",
                problem.cost_config().cost,
                problem.cost_config().horizon_s
            )],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plants::PlantSpec;
    use crate::tune::cost::CostConfig;
    use crate::tune::tuner::Quiet;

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
            r.cost <= 0.6 && seen.len() == r.iterations + 1,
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
