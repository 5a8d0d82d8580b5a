//! A genetic algorithm for the PI gains with the paper's table 4 settings:
//! bounds kp 50..300 and ki 0..200, uniform creation (seeded around the
//! root-locus gains, as the paper suggests), stochastic-uniform selection on
//! rank-scaled fitness, intermediate crossover, adaptive-feasible mutation,
//! elitism, and a stop after 50 stall generations with a function tolerance
//! of 1e-3 (MATLAB's `ga` semantics: relative change of the best cost).
//!
//! The cost is the ITAE, ISE or IAE (equations 29 to 31) of the closed-loop
//! step simulated by [`crate::control::sim`], with the actuator limit.
//! Seeded: the same seed gives the same run.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[cfg(test)]
use crate::control::sim::simulate_step;
use crate::control::{PiConfig, YawPi};
use crate::model::plants::{Plant, PlantSpec};

/// Which integral of the error is minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Cost {
    Itae,
    Ise,
    Iae,
}

/// GA settings (defaults: table 4, MATLAB's defaults elsewhere).
#[derive(Debug, Clone)]
pub struct GaConfig {
    pub kp_bounds: (f64, f64),
    pub ki_bounds: (f64, f64),
    pub population: usize,
    pub max_generations: usize,
    pub stall_generations: usize,
    pub tolerance: f64,
    pub crossover_fraction: f64,
    pub elite: usize,
    /// Individuals created around this point (the root-locus gains), the rest uniform.
    pub seed_point: Option<(f64, f64)>,
    pub cost: Cost,
    /// Step size, rad; horizon and sample period of the cost simulation.
    pub step_rad: f64,
    pub horizon_s: f64,
    pub dt_s: f64,
    /// Actuator limit, PWM.
    pub limit_pwm: f32,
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
            cost: Cost::Itae,
            step_rad: 0.5,
            horizon_s: 20.0,
            dt_s: 0.02,
            limit_pwm: 400.0,
        }
    }
}

/// What a run found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GaResult {
    pub kp: f64,
    pub ki: f64,
    pub cost: f64,
    pub generations: usize,
    pub evaluations: usize,
}

/// Evaluates the cost of gains: the plant is discretised once, then every
/// evaluation runs the same closed loop as [`simulate_step`] and integrates
/// the cost on the fly, with no allocation.
pub struct Evaluator {
    /// The plant at rest, cloned for each evaluation (`None`: it could not be built).
    base: Option<Plant>,
    cfg: GaConfig,
}

impl Evaluator {
    pub fn new(plant: &PlantSpec, cfg: &GaConfig) -> Evaluator {
        Evaluator {
            base: plant.build(cfg.dt_s, 1).ok(),
            cfg: cfg.clone(),
        }
    }

    /// The cost of (kp, ki); infinite when it cannot be computed.
    pub fn cost(&self, kp: f64, ki: f64) -> f64 {
        let Some(base) = &self.base else {
            return f64::INFINITY;
        };
        let c = &self.cfg;
        let pi_cfg = PiConfig {
            kp: kp as f32,
            ki: ki as f32,
            imax_pwm: c.limit_pwm,
            limit_pwm: c.limit_pwm,
        };
        let mut p = base.clone();
        let mut pi = YawPi::new();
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
pub fn cost_of(plant: &PlantSpec, cfg: &GaConfig, kp: f64, ki: f64) -> f64 {
    Evaluator::new(plant, cfg).cost(kp, ki)
}

fn clamp(x: (f64, f64), cfg: &GaConfig) -> (f64, f64) {
    (
        x.0.clamp(cfg.kp_bounds.0, cfg.kp_bounds.1),
        x.1.clamp(cfg.ki_bounds.0, cfg.ki_bounds.1),
    )
}

/// Runs the GA.
pub fn run(plant: &PlantSpec, cfg: &GaConfig, seed: u64) -> GaResult {
    run_constrained(plant, cfg, seed, &|_, _| 0.0)
}

/// Runs the GA with `penalty(kp, ki)` added to every cost: constraints as
/// penalties (0 where they hold), as MATLAB's `ga` treats nonlinear ones.
pub fn run_constrained(
    plant: &PlantSpec,
    cfg: &GaConfig,
    seed: u64,
    penalty: &dyn Fn(f64, f64) -> f64,
) -> GaResult {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (kl, kh) = cfg.kp_bounds;
    let (il, ih) = cfg.ki_bounds;
    let n = cfg.population.max(4);
    let mut pop: Vec<(f64, f64)> = (0..n)
        .map(|i| match cfg.seed_point {
            Some((kp, ki)) if i < n / 5 => clamp(
                (
                    kp + (rng.random::<f64>() - 0.5) * 0.2 * (kh - kl),
                    ki + (rng.random::<f64>() - 0.5) * 0.2 * (ih - il),
                ),
                cfg,
            ),
            _ => (
                kl + rng.random::<f64>() * (kh - kl),
                il + rng.random::<f64>() * (ih - il),
            ),
        })
        .collect();
    let mut evaluations = 0;
    let evaluator = Evaluator::new(plant, cfg);
    let mut eval = |pop: &[(f64, f64)]| -> Vec<f64> {
        evaluations += pop.len();
        pop.iter()
            .map(|&(kp, ki)| evaluator.cost(kp, ki) + penalty(kp, ki))
            .collect()
    };
    let mut costs = eval(&pop);
    // Adaptive-feasible mutation: a step size that shrinks while the best
    // stops improving and grows when it improves.
    let mut step: f64 = 0.1;
    let mut best_hist: Vec<f64> = Vec::new();
    let mut generation = 0;
    while generation < cfg.max_generations {
        generation += 1;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
        let best = costs[order[0]];
        best_hist.push(best);
        if best_hist.len() > cfg.stall_generations {
            let old = best_hist[best_hist.len() - 1 - cfg.stall_generations];
            if (old - best).abs() <= cfg.tolerance * old.abs().max(1e-12) {
                break;
            }
        }
        if best_hist.len() >= 2 && best < best_hist[best_hist.len() - 2] {
            step = (step * 1.5).min(0.5);
        } else {
            step = (step * 0.8).max(1e-4);
        }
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
        let mut next: Vec<(f64, f64)> = order
            .iter()
            .take(cfg.elite.min(n))
            .map(|&i| pop[i])
            .collect();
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
            next.push(clamp(child, cfg));
        }
        pop = next;
        costs = eval(&pop);
    }
    let (i, &c) = costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap_or((0, &f64::INFINITY));
    GaResult {
        kp: pop[i].0,
        ki: pop[i].1,
        cost: c,
        generations: generation,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_cost_equals_the_simulated_step_figures() {
        let p = PlantSpec::default();
        for cost in [Cost::Itae, Cost::Ise, Cost::Iae] {
            let cfg = GaConfig {
                cost,
                ..GaConfig::default()
            };
            let pi = PiConfig {
                kp: 240.0,
                ki: 80.0,
                imax_pwm: 400.0,
                limit_pwm: 400.0,
            };
            let m = simulate_step(&p, &pi, 0.5, 0.02, 20.0).unwrap().metrics();
            let want = match cost {
                Cost::Itae => m.itae,
                Cost::Ise => m.ise,
                Cost::Iae => m.iae,
            };
            let got = cost_of(&p, &cfg, 240.0, 80.0);
            assert!(
                (got - want).abs() < 1e-12 * want.max(1.0),
                "{cost:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn same_seed_same_result_and_within_bounds() {
        let cfg = GaConfig {
            max_generations: 30,
            ..GaConfig::default()
        };
        let p = PlantSpec::default();
        let a = run(&p, &cfg, 7);
        let b = run(&p, &cfg, 7);
        assert_eq!(a, b);
        assert!((50.0..=300.0).contains(&a.kp) && (0.0..=200.0).contains(&a.ki));
    }

    #[test]
    fn lands_at_the_grid_optimum_of_the_cost() {
        let cfg = GaConfig::default();
        let p = PlantSpec::default();
        let r = run(&p, &cfg, 1);
        // Brute force on a grid: the GA must do at least as well to within 1 %.
        let ev = Evaluator::new(&p, &cfg);
        let mut best = f64::INFINITY;
        for i in 0..=50 {
            for j in 0..=40 {
                let c = ev.cost(50.0 + 5.0 * i as f64, 5.0 * j as f64);
                best = best.min(c);
            }
        }
        assert!(r.cost <= best * 1.01, "GA {} vs grid {best}", r.cost);
        assert!(r.generations <= cfg.max_generations);
    }
}
