//! The robust PI tuner (`rovpilot tune --method robust`, issue 25 item 3):
//! the paper's cost (ITAE of the 0.5 rad step, nominal inertia) minimised
//! subject to the paper's step requirements (section 5: overshoot at most
//! 20 %, 2 % settling under 5 s, peak time at most 3 s) and loop-gain margins
//! (phase margin at least 60 deg, gain margin at least 10 dB) at every
//! inertia scale of the sweep (0.5 to 1.5).
//!
//! The search is deterministic: a grid over (kp, ki), then a pattern search
//! (compass steps halved on failure) run by the shared [`super::search`]
//! loop. Candidates rank by total constraint violation first (each
//! requirement's shortfall relative to its threshold, summed over inertias),
//! then by cost; when no candidate is feasible the best trade-off comes back
//! with `feasible: false` and its violations (which requirement, at which
//! inertia, by how much).
//!
//! In: [`RobustConfig`] (checked by [`RobustPi::new`]), a [`Problem`]. Out:
//! an [`Outcome`] whose figures hold `feasible`, `violations` and the
//! per-inertia step figures and margins. Step figures come from
//! [`super::robust::inertia_sweep`], margins from [`super::margins`].

use rand_chacha::ChaCha8Rng;

use super::cost::Objective;
use super::error::{check, check_bounds};
use super::margins::margins;
use super::robust::{inertia_sweep, SimSettings};
use super::search::{self, Iteration, Limits, Search};
use super::tuner::{Observer, Outcome, Problem, TuneError, Tuner};
use crate::control::PiConfig;
use crate::model::plants::PlantSpec;

/// The requirements and the search box.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustConfig {
    /// Inertia scales every requirement must hold at.
    pub inertia_scales: Vec<f64>,
    /// Loop-gain phase margin, at least, deg.
    pub pm_min_deg: f64,
    /// Loop-gain gain margin, at least, dB (infinite passes).
    pub gm_min_db: f64,
    /// Step overshoot, at most, percent (the paper's 20 %).
    pub overshoot_max_pct: f64,
    /// 2 % settling time, at most, s (the paper's 5 s).
    pub settling2_max_s: f64,
    /// Peak time, at most, s (the paper's 3 s).
    pub peak_max_s: f64,
    /// Search box for kp, PWM/rad.
    pub kp_bounds_pwm_per_rad: (f64, f64),
    /// Search box for ki, PWM/(rad s).
    pub ki_bounds_pwm_per_rad_s: (f64, f64),
    /// Grid points per axis.
    pub grid_points: usize,
    /// Pattern-search iterations after the grid.
    pub refine_iterations: usize,
}

impl Default for RobustConfig {
    fn default() -> Self {
        RobustConfig {
            inertia_scales: vec![0.5, 0.75, 1.0, 1.25, 1.5],
            pm_min_deg: 60.0,
            gm_min_db: 10.0,
            overshoot_max_pct: 20.0,
            settling2_max_s: 5.0,
            peak_max_s: 3.0,
            kp_bounds_pwm_per_rad: (10.0, 600.0),
            ki_bounds_pwm_per_rad_s: (1.0, 300.0),
            grid_points: 16,
            refine_iterations: 40,
        }
    }
}

/// One requirement missed at one inertia.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Violation {
    pub inertia_scale: f64,
    /// `overshoot_pct`, `settling2_s`, `peak_s`, `phase_margin_deg`,
    /// `gain_margin_db` or `stable`.
    pub requirement: &'static str,
    /// The figure found (NaN, shown as null: never settled or unstable).
    pub value: f64,
    /// The threshold it had to meet.
    pub limit: f64,
    /// How far past the threshold, in the requirement's unit.
    pub by: f64,
}

/// The figures of gains at one inertia.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InertiaCheck {
    pub inertia_scale: f64,
    pub overshoot_pct: f64,
    pub settling2_s: f64,
    pub peak_s: f64,
    pub phase_margin_deg: Option<f64>,
    /// `None`: infinite.
    pub gain_margin_db: Option<f64>,
}

/// The check of gains at every inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    pub points: Vec<InertiaCheck>,
    pub violations: Vec<Violation>,
    /// Sum of shortfalls, each relative to its threshold (0: feasible).
    pub total_violation: f64,
}

impl RobustConfig {
    /// Checks (kp, ki) on `plant` at every inertia scale.
    pub fn assess(&self, plant: &PlantSpec, kp: f64, ki: f64, limit_pwm: f32) -> Assessment {
        let cfg = PiConfig {
            kp: kp as f32,
            ki: ki as f32,
            imax_pwm: limit_pwm,
            limit_pwm,
        };
        let sweep = inertia_sweep(plant, &cfg, &SimSettings::default(), &self.inertia_scales);
        let mut out = Assessment {
            points: Vec::new(),
            violations: Vec::new(),
            total_violation: 0.0,
        };
        for (i, &k) in self.inertia_scales.iter().enumerate() {
            let p = PlantSpec {
                inertia_scale: plant.inertia_scale * k,
                ..plant.clone()
            };
            let tf = p.transfer_function();
            let cl = super::closed_loop(&tf, kp, ki);
            let stable = crate::model::poly::roots(&cl.den)
                .iter()
                .all(|r| r.re < 0.0);
            let m = margins(&super::loop_gain(&tf, kp, ki));
            let (os, ts, tp) = match sweep.as_ref().ok().and_then(|s| s.get(i)) {
                Some(pt) => (pt.metrics.overshoot_pct, pt.metrics.ts2_s, pt.metrics.tp_s),
                None => (f64::NAN, f64::NAN, f64::NAN),
            };
            let mut miss = |requirement, value: f64, limit: f64, by: f64, rel: f64| {
                out.violations.push(Violation {
                    inertia_scale: k,
                    requirement,
                    value,
                    limit,
                    by,
                });
                out.total_violation += rel;
            };
            if !stable {
                miss("stable", f64::NAN, 0.0, f64::NAN, 10.0);
            }
            let upper = |v: f64, lim: f64| if v.is_nan() { f64::INFINITY } else { v - lim };
            for (name, v, lim) in [
                ("overshoot_pct", os, self.overshoot_max_pct),
                ("settling2_s", ts, self.settling2_max_s),
                ("peak_s", tp, self.peak_max_s),
            ] {
                let by = upper(v, lim);
                if by > 0.0 {
                    miss(name, v, lim, by, (by / lim).min(5.0));
                }
            }
            let pm = m.phase_margin_deg.unwrap_or(f64::NAN);
            let by = upper(self.pm_min_deg, pm.min(180.0));
            if pm.is_nan() || by > 0.0 {
                miss(
                    "phase_margin_deg",
                    pm,
                    self.pm_min_deg,
                    by,
                    (by / self.pm_min_deg).min(5.0),
                );
            }
            if let Some(gm) = m.gain_margin_db {
                let by = self.gm_min_db - gm;
                if by > 0.0 {
                    miss(
                        "gain_margin_db",
                        gm,
                        self.gm_min_db,
                        by,
                        (by / self.gm_min_db).min(5.0),
                    );
                }
            }
            out.points.push(InertiaCheck {
                inertia_scale: k,
                overshoot_pct: os,
                settling2_s: ts,
                peak_s: tp,
                phase_margin_deg: m.phase_margin_deg,
                gain_margin_db: m.gain_margin_db,
            });
        }
        out
    }
}

/// The robust tuner.
#[derive(Debug, Clone)]
pub struct RobustPi {
    cfg: RobustConfig,
}

impl RobustPi {
    /// Refuses settings the search cannot use.
    pub fn new(cfg: RobustConfig) -> Result<Self, TuneError> {
        check(
            !cfg.inertia_scales.is_empty()
                && cfg.inertia_scales.iter().all(|k| k.is_finite() && *k > 0.0),
            "inertia_scales",
            "positive finite scales, at least one",
            format!("{:?}", cfg.inertia_scales),
        )?;
        check(
            cfg.pm_min_deg.is_finite() && (0.0..180.0).contains(&cfg.pm_min_deg),
            "pm_deg",
            "within 0..180 deg",
            cfg.pm_min_deg,
        )?;
        check(
            cfg.gm_min_db.is_finite() && cfg.gm_min_db >= 0.0,
            "gm_db",
            "a finite non-negative dB",
            cfg.gm_min_db,
        )?;
        for (name, v) in [
            ("overshoot_max_pct", cfg.overshoot_max_pct),
            ("settling2_max_s", cfg.settling2_max_s),
            ("peak_max_s", cfg.peak_max_s),
        ] {
            check(v.is_finite() && v > 0.0, name, "positive and finite", v)?;
        }
        check_bounds("kp_bounds_pwm_per_rad", cfg.kp_bounds_pwm_per_rad)?;
        check_bounds("ki_bounds_pwm_per_rad_s", cfg.ki_bounds_pwm_per_rad_s)?;
        check(
            cfg.grid_points >= 2,
            "grid_points",
            "at least 2",
            cfg.grid_points,
        )?;
        check(
            cfg.refine_iterations >= 1,
            "refine_iterations",
            "at least 1",
            cfg.refine_iterations,
        )?;
        Ok(RobustPi { cfg })
    }

    pub fn config(&self) -> &RobustConfig {
        &self.cfg
    }
}

/// Violation first, then cost, as one number for the search loop.
fn score(violation: f64, cost: f64) -> f64 {
    if violation > 0.0 {
        1e6 * (1.0 + violation) + cost.min(1e5)
    } else {
        cost
    }
}

/// The grid then the compass search.
struct Pattern<'c> {
    cfg: &'c RobustConfig,
    plant: PlantSpec,
    limit_pwm: f32,
    best: ((f64, f64), f64),
    step: (f64, f64),
}

impl Pattern<'_> {
    fn eval(&self, o: &Objective, kp: f64, ki: f64) -> f64 {
        let a = self.cfg.assess(&self.plant, kp, ki, self.limit_pwm);
        score(a.total_violation, o.cost(kp, ki))
    }
}

impl Search for Pattern<'_> {
    fn best(&mut self) -> ((f64, f64), f64) {
        self.best
    }

    fn step(&mut self, _: Iteration, o: &Objective, _: &mut ChaCha8Rng) {
        let ((kp, ki), _) = self.best;
        let (lo_p, hi_p) = self.cfg.kp_bounds_pwm_per_rad;
        let (lo_i, hi_i) = self.cfg.ki_bounds_pwm_per_rad_s;
        let mut moved = false;
        for (dp, di) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let c = (
                (kp + dp * self.step.0).clamp(lo_p, hi_p),
                (ki + di * self.step.1).clamp(lo_i, hi_i),
            );
            let s = self.eval(o, c.0, c.1);
            if s < self.best.1 {
                self.best = (c, s);
                moved = true;
            }
        }
        if !moved {
            self.step = (self.step.0 / 2.0, self.step.1 / 2.0);
        }
    }
}

impl Tuner for RobustPi {
    fn name(&self) -> &'static str {
        "robust"
    }

    fn tune(
        &self,
        problem: &Problem,
        seed: u64,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, TuneError> {
        let cfg = &self.cfg;
        let plant = problem.plant().clone();
        let limit_pwm = problem.cost_config().limit_pwm;
        let limits = Limits {
            max_iterations: cfg.refine_iterations,
            target_cost: None,
            stall: None,
        };
        let n = cfg.grid_points;
        let at = |(lo, hi): (f64, f64), i: usize| lo + (hi - lo) * i as f64 / (n - 1) as f64;
        let mut o = search::run(problem, seed, limits, observer, |o, _| {
            let mut p = Pattern {
                cfg,
                plant: plant.clone(),
                limit_pwm,
                best: ((f64::NAN, f64::NAN), f64::INFINITY),
                step: (
                    (cfg.kp_bounds_pwm_per_rad.1 - cfg.kp_bounds_pwm_per_rad.0) / (n - 1) as f64,
                    (cfg.ki_bounds_pwm_per_rad_s.1 - cfg.ki_bounds_pwm_per_rad_s.0)
                        / (n - 1) as f64,
                ),
            };
            for i in 0..n {
                for j in 0..n {
                    let (kp, ki) = (
                        at(cfg.kp_bounds_pwm_per_rad, i),
                        at(cfg.ki_bounds_pwm_per_rad_s, j),
                    );
                    let s = p.eval(o, kp, ki);
                    if s < p.best.1 {
                        p.best = ((kp, ki), s);
                    }
                }
            }
            p
        })?;
        let (kp, ki) = o.gains.pi().unwrap_or((f64::NAN, f64::NAN));
        let a = cfg.assess(&plant, kp, ki, limit_pwm);
        o.cost = problem.objective()?.cost(kp, ki);
        o.figures.extend(report(cfg, &a)?);
        o.lines.extend(lines(cfg, &a));
        Ok(o)
    }
}

/// The JSON figures: `feasible`, `violations`, `inertia`, the thresholds.
fn report(
    cfg: &RobustConfig,
    a: &Assessment,
) -> Result<serde_json::Map<String, serde_json::Value>, TuneError> {
    let v = serde_json::json!({
        "feasible": a.violations.is_empty(),
        "total_violation": a.total_violation,
        "violations": a.violations,
        "inertia": a.points,
        "requirements": {
            "overshoot_max_pct": cfg.overshoot_max_pct,
            "settling2_max_s": cfg.settling2_max_s,
            "peak_max_s": cfg.peak_max_s,
            "pm_min_deg": cfg.pm_min_deg,
            "gm_min_db": cfg.gm_min_db,
            "inertia_scales": cfg.inertia_scales,
        },
    });
    Ok(v.as_object().cloned().unwrap_or_default())
}

/// The same as text.
fn lines(cfg: &RobustConfig, a: &Assessment) -> Vec<String> {
    let f = |v: Option<f64>| v.map_or("inf".to_string(), |v| format!("{v:.1}"));
    let mut out = vec![format!(
        "requirements at inertia {:?}: overshoot <= {} %, 2 % settling <= {} s, peak <= {} s, PM >= {} deg, GM >= {} dB",
        cfg.inertia_scales, cfg.overshoot_max_pct, cfg.settling2_max_s, cfg.peak_max_s, cfg.pm_min_deg, cfg.gm_min_db
    )];
    for p in &a.points {
        out.push(format!(
            "inertia x{:.2}: overshoot {:.1} %, ts2 {:.2} s, tp {:.2} s, PM {} deg, GM {} dB",
            p.inertia_scale,
            p.overshoot_pct,
            p.settling2_s,
            p.peak_s,
            f(p.phase_margin_deg),
            f(p.gain_margin_db)
        ));
    }
    if a.violations.is_empty() {
        out.push("feasible: every requirement met at every inertia".into());
    } else {
        out.push("infeasible: best trade-off (least violation, then cost); missed:".into());
        for v in &a.violations {
            out.push(format!(
                "  {} at inertia x{:.2}: {:.2} against {:.2} (by {:.2})",
                v.requirement, v.inertia_scale, v.value, v.limit, v.by
            ));
        }
    }
    out
}

#[cfg(test)]
#[path = "robust_pi_tests.rs"]
mod tests;
