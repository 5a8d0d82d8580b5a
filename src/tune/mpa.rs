//! The marine predators algorithm (Faramarzi et al. 2020) for the PI gains,
//! with the paper's table 5 settings: bounds 50..300 for both gains, 50
//! agents, 300 iterations, ITAE. Three phases by iteration (Brownian prey,
//! then half Levy / half Brownian, then Levy predators), marine memory
//! (an agent keeps its better position), and the FADs effect (probability
//! 0.2). Levy steps by Mantegna's method, beta 1.5. Seeded.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

use super::ga::{Evaluator, GaConfig};
use crate::model::plants::PlantSpec;

/// MPA settings (table 5).
#[derive(Debug, Clone)]
pub struct MpaConfig {
    pub lower: f64,
    pub upper: f64,
    pub agents: usize,
    pub iterations: usize,
    /// Cost simulation settings (cost function, horizon, limits).
    pub sim: GaConfig,
}

impl Default for MpaConfig {
    fn default() -> Self {
        MpaConfig {
            lower: 50.0,
            upper: 300.0,
            agents: 50,
            iterations: 300,
            sim: GaConfig::default(),
        }
    }
}

/// What a run found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MpaResult {
    pub kp: f64,
    pub ki: f64,
    pub cost: f64,
    pub evaluations: usize,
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

/// Runs the MPA.
pub fn run(plant: &PlantSpec, cfg: &MpaConfig, seed: u64) -> MpaResult {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = (cfg.lower, cfg.upper);
    let n = cfg.agents.max(4);
    let clamp = |x: f64| x.clamp(lo, hi);
    let mut prey: Vec<[f64; 2]> = (0..n)
        .map(|_| {
            [
                lo + rng.random::<f64>() * (hi - lo),
                lo + rng.random::<f64>() * (hi - lo),
            ]
        })
        .collect();
    let mut evaluations = 0usize;
    let evaluator = Evaluator::new(plant, &cfg.sim);
    let mut eval = |x: &[f64; 2]| {
        evaluations += 1;
        evaluator.cost(x[0], x[1])
    };
    let mut fit: Vec<f64> = prey.iter().map(&mut eval).collect();
    let (mut top, mut top_fit) = (prey[0], f64::INFINITY);
    let max_it = cfg.iterations.max(1) as f64;
    for it in 0..cfg.iterations {
        for (i, f) in fit.iter().enumerate() {
            if *f < top_fit {
                top_fit = *f;
                top = prey[i];
            }
        }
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
        fit = prey.iter().map(&mut eval).collect();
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
        fit = prey.iter().map(&mut eval).collect();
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
    MpaResult {
        kp: top[0],
        ki: top[1],
        cost: top_fit,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levy_steps_are_heavy_tailed() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let v: Vec<f64> = (0..20_000).map(|_| levy(&mut rng)).collect();
        let big = v.iter().filter(|x| x.abs() > 5.0).count();
        assert!(big > 50, "{big}");
        assert!(v.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn seeded_and_finds_the_itae_optimum() {
        let cfg = MpaConfig {
            iterations: 60,
            agents: 20,
            ..MpaConfig::default()
        };
        let p = PlantSpec::default();
        let a = run(&p, &cfg, 5);
        assert_eq!(a, run(&p, &cfg, 5));
        // The ITAE optimum on eq 18 within these bounds is at kp 300, ki ~77
        // (cost 0.4420; see the GA).
        assert!(a.cost < 0.4431, "{a:?}");
        assert!(
            (a.kp - 300.0).abs() < 2.0 && (a.ki - 77.0).abs() < 4.0,
            "{a:?}"
        );
    }
}
