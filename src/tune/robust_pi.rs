//! The robust PI tuner (`rovpilot tune --method robust`): the paper's cost
//! (ITAE of the 0.5 rad step, nominal inertia) minimised subject to the
//! loop's margins (phase margin at least 60 deg, gain margin at least 10 dB)
//! and the paper's step requirements (section 5: overshoot at most 20 %, 2 %
//! settling under 5 s, peak time at most 3 s) at every inertia scale of the
//! sweep (0.5 to 1.5).
//!
//! The margins are those of the loop as it runs: the discrete PI on the
//! plant seen through the board's 50 Hz sampler and the thrusters' hold
//! ([`super::margins::sampled_margins`]; `sample_period_s` 0 is the
//! continuous loop of the paper). They are hard: a candidate that misses a
//! margin anywhere ranks below every candidate that meets them all. The
//! time requirements come next, then the cost.
//!
//! The search is deterministic: a grid over (kp, ki), then a pattern search
//! (compass steps halved on failure) run by the shared [`super::search`]
//! loop. Within each tier candidates rank by their shortfall (each
//! requirement's, relative to its threshold, summed over inertias). The
//! outcome says whether the margins were met, and which time requirements
//! were missed, at which inertia and by how much.
//!
//! In: [`RobustConfig`] (checked by [`RobustPi::new`]), a [`Problem`]. Out:
//! an [`Outcome`] whose figures hold `feasible`, `violations` and the
//! per-inertia step figures and margins. Step figures come from
//! [`super::robust::inertia_sweep`], margins from [`super::margins`].

use rand_chacha::ChaCha8Rng;

use super::cost::Objective;
use super::error::{check, check_bounds};
use super::margins::{margins, sampled_margins, Margins};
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
    /// The loop's sample period for its margins, s (0: the continuous loop).
    pub sample_period_s: f64,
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
            grid_points: 20,
            refine_iterations: 40,
            // The board's IMU at 50 Hz, answered each sample.
            sample_period_s: 0.02,
        }
    }
}

/// The relative shortfall a step figure counts for when it never came (a
/// step that never settled): more than any measured within the run.
const NEVER: f64 = 20.0;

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
    /// The margins' share of it (0: the margins hold at every inertia).
    pub margin_violation: f64,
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
            margin_violation: 0.0,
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
            let m = self.loop_margins(&tf, kp, ki);
            let (os, ts, tp) = match sweep.as_ref().ok().and_then(|s| s.get(i)) {
                Some(pt) => (pt.metrics.overshoot_pct, pt.metrics.ts2_s, pt.metrics.tp_s),
                None => (f64::NAN, f64::NAN, f64::NAN),
            };
            let mut miss =
                |requirement: &'static str, value: f64, limit: f64, by: f64, rel: f64| {
                    out.violations.push(Violation {
                        inertia_scale: k,
                        requirement,
                        value,
                        limit,
                        by,
                    });
                    out.total_violation += rel;
                    if requirement.ends_with("margin_deg")
                        || requirement.ends_with("margin_db")
                        || requirement == "stable"
                    {
                        out.margin_violation += rel;
                    }
                };
            if !stable {
                miss("stable", f64::NAN, 0.0, f64::NAN, 10.0);
            }
            let upper = |v: f64, lim: f64| if v.is_nan() { f64::INFINITY } else { v - lim };
            // A step that never settles (or never peaks) within the run
            // counts more than any that does, late.
            for (name, v, lim) in [
                ("overshoot_pct", os, self.overshoot_max_pct),
                ("settling2_s", ts, self.settling2_max_s),
                ("peak_s", tp, self.peak_max_s),
            ] {
                let by = upper(v, lim);
                if by > 0.0 {
                    miss(name, v, lim, by, (by / lim).min(NEVER));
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
            if let Some(gm) = m
                .gain_margin_db
                .map(|g| if g.is_nan() { f64::NEG_INFINITY } else { g })
            {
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

    /// The loop's margins: sampled at `sample_period_s`, or continuous.
    fn loop_margins(&self, tf: &crate::model::lti::TransferFunction, kp: f64, ki: f64) -> Margins {
        let continuous = || margins(&super::loop_gain(tf, kp, ki));
        if self.sample_period_s > 0.0 {
            sampled_margins(tf, kp, ki, self.sample_period_s).unwrap_or_else(|_| continuous())
        } else {
            continuous()
        }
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
        // The grid is log-spaced.
        for (name, b) in [
            ("kp_bounds_pwm_per_rad", cfg.kp_bounds_pwm_per_rad),
            ("ki_bounds_pwm_per_rad_s", cfg.ki_bounds_pwm_per_rad_s),
        ] {
            check(
                b.0 > 0.0,
                name,
                "a positive lower bound (the grid is log-spaced)",
                b.0,
            )?;
        }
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
        check(
            cfg.sample_period_s.is_finite() && (0.0..=1.0).contains(&cfg.sample_period_s),
            "sample_period_s",
            "0 (continuous) up to 1 s",
            cfg.sample_period_s,
        )?;
        Ok(RobustPi { cfg })
    }

    pub fn config(&self) -> &RobustConfig {
        &self.cfg
    }
}

/// The margins first (hard), then the time requirements, then the cost, as
/// one number for the search loop.
fn score(a: &Assessment, cost: f64) -> f64 {
    let time = a.total_violation - a.margin_violation;
    let cost = cost.min(1e5);
    if a.margin_violation > 0.0 {
        1e12 * (1.0 + a.margin_violation) + 1e6 * time.min(1e5)
    } else if time > 0.0 {
        1e6 * (1.0 + time) + cost
    } else {
        cost
    }
}

/// The grid then the compass search, both on the gains' logarithms: a
/// margin that holds at kp 60 may fail at 100, and a step of a tenth of the
/// box would jump over the only gains that meet it.
struct Pattern<'c> {
    cfg: &'c RobustConfig,
    plant: PlantSpec,
    limit_pwm: f32,
    best: ((f64, f64), f64),
    /// Factors each gain is multiplied and divided by; square-rooted when
    /// no move helps.
    step: (f64, f64),
}

impl Pattern<'_> {
    fn eval(&self, o: &Objective, kp: f64, ki: f64) -> f64 {
        let a = self.cfg.assess(&self.plant, kp, ki, self.limit_pwm);
        score(&a, o.cost(kp, ki))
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
        for (dp, di) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let c = (
                (kp * self.step.0.powi(dp)).clamp(lo_p, hi_p),
                (ki * self.step.1.powi(di)).clamp(lo_i, hi_i),
            );
            let s = self.eval(o, c.0, c.1);
            if s < self.best.1 {
                self.best = (c, s);
                moved = true;
            }
        }
        if !moved {
            self.step = (self.step.0.sqrt(), self.step.1.sqrt());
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
        problem.refuse_custom(self.name())?;
        let cfg = &self.cfg;
        let plant = problem.plant().clone();
        let limit_pwm = problem.cost_config().limit_pwm;
        let limits = Limits {
            max_iterations: cfg.refine_iterations,
            target_cost: None,
            stall: None,
        };
        let n = cfg.grid_points;
        // Log-spaced: lo, lo r, lo r^2, ... hi.
        let ratio = |(lo, hi): (f64, f64)| (hi / lo).powf(1.0 / (n - 1) as f64);
        let at = |b: (f64, f64), i: usize| b.0 * ratio(b).powi(i as i32);
        let mut o = search::run(problem, seed, limits, observer, |o, _| {
            let mut p = Pattern {
                cfg,
                plant: plant.clone(),
                limit_pwm,
                best: ((f64::NAN, f64::NAN), f64::INFINITY),
                step: (
                    ratio(cfg.kp_bounds_pwm_per_rad),
                    ratio(cfg.ki_bounds_pwm_per_rad_s),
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
        "margins_met": a.margin_violation == 0.0,
        "sample_period_s": cfg.sample_period_s,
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
    let sampler = if cfg.sample_period_s > 0.0 {
        format!("the loop sampled at {:.0} Hz", 1.0 / cfg.sample_period_s)
    } else {
        "the continuous loop".to_string()
    };
    let mut out = vec![format!(
        "requirements at inertia {:?}: PM >= {} deg and GM >= {} dB ({sampler}; hard), then overshoot <= {} %, 2 % settling <= {} s, peak <= {} s",
        cfg.inertia_scales, cfg.pm_min_deg, cfg.gm_min_db, cfg.overshoot_max_pct, cfg.settling2_max_s, cfg.peak_max_s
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
        out.push(if a.margin_violation == 0.0 {
            "margins met at every inertia; the time requirements that cannot be met with them:"
                .into()
        } else {
            "infeasible: no gains met the margins; the least violation, then cost; missed:".into()
        });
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
