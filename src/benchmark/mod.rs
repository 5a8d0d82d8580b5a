//! The heading benchmark (`rovpilot analyze benchmark`): every heading
//! controller flown through the whole daemon in lock-step SITL (the
//! scenario runner of [`crate::scenario::run`]: 50 Hz, the plant's
//! thruster limits, dead zone, tether spring and the board's sensor noise),
//! on each plant case, measured with the scenario criteria
//! ([`crate::scenario::criteria`]) so the benchmark and a user's scenario
//! checks agree.
//!
//! In: [`Settings`] (plants, inertias, seed, durations). Out: one
//! [`Row`] per controller and plant case, and the traces the figure draws;
//! [`report`] formats them. Deterministic: a run depends only on its
//! scenario and seed; runs go on `threads` worker threads and are put back
//! in order.

pub mod coupled;
pub mod depth;
pub mod report;
pub mod scenarios;
pub mod search;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::model::plants::Model;
use crate::scenario::criteria;
use crate::scenario::run::{run, RunOptions};
use crate::scenario::Scenario;

pub use crate::scenario::run::Progress;
pub use scenarios::Case;

/// Why a benchmark could not be made.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{0}")]
    Settings(String),
    #[error("{case}: {err}")]
    Run { case: String, err: String },
}

/// What to fly.
#[derive(Debug, Clone)]
pub struct Settings {
    pub models: Vec<Model>,
    pub inertia_scales: Vec<f64>,
    pub seed: u64,
    /// Station keeping, s.
    pub station_s: f64,
    /// Drift hold (gyro bias 1 deg/s), s.
    pub drift_s: f64,
    /// Candidates the tuner tries per structure and model (0: no tuned rows).
    pub tune_candidates: usize,
    /// Worker threads.
    pub threads: usize,
    /// Folder for the runs' logs (removed afterwards).
    pub work_dir: PathBuf,
    /// Told of each flight done, `(phase, flights done, flights in the
    /// phase)`, from whichever worker flew it; by default nobody.
    pub progress: Progress,
}

impl Settings {
    /// The full benchmark of issue 25.
    pub fn full(work_dir: PathBuf) -> Settings {
        Settings {
            models: vec![Model::Tf, Model::Armax],
            inertia_scales: vec![0.5, 1.0, 1.5],
            seed: 1,
            station_s: 120.0,
            drift_s: 600.0,
            tune_candidates: 120,
            threads: 2,
            work_dir,
            progress: Progress::default(),
        }
    }

    fn check(&self) -> Result<(), BenchError> {
        let bad = |w: &str| Err(BenchError::Settings(w.to_string()));
        if self.models.is_empty() || self.inertia_scales.is_empty() {
            return bad("needs at least one model and one inertia scale");
        }
        if self
            .inertia_scales
            .iter()
            .any(|s| !(s.is_finite() && (0.1..=5.0).contains(s)))
        {
            return bad("inertia scales must be within 0.1..5");
        }
        for (name, v) in [("station", self.station_s), ("drift", self.drift_s)] {
            if !(v.is_finite() && (20.0..=3600.0).contains(&v)) {
                return Err(BenchError::Settings(format!(
                    "{name} duration must be within 20..3600 s, got {v}"
                )));
            }
        }
        if self.threads == 0 || self.threads > 64 {
            return bad("threads must be within 1..64");
        }
        if self.tune_candidates > 1000 {
            return bad("tune candidates must be at most 1000");
        }
        Ok(())
    }
}

/// A heading controller as the parameters that select and tune it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Controller {
    pub name: String,
    /// YAW_KP and YAW_KI (the scenario's `gains`).
    pub kp: f32,
    pub ki: f32,
    /// Every other parameter set (YAW_CTRL, ATC_*).
    pub params: Vec<(String, f32)>,
}

/// One controller on one plant case: every figure of the benchmark.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub model: String,
    pub inertia_scale: f64,
    pub controller: String,
    pub station_rms_deg: f64,
    pub station_p95_deg: f64,
    pub step30_rise_s: f64,
    pub step30_overshoot_pct: f64,
    pub step30_ts2_s: f64,
    pub step90_rise_s: f64,
    pub step90_overshoot_pct: f64,
    pub step90_ts2_s: f64,
    pub bounce_back_deg: f64,
    pub release_settle_s: f64,
    pub drift_deg: f64,
    pub drift_max_err_deg: f64,
    pub effort_rms_pwm: f64,
    pub effort_tv_pwm: f64,
    pub saturation_s: f64,
}

/// A trace for the figure: heading against time, deg.
#[derive(Debug, Clone)]
pub struct Trace {
    pub controller: String,
    pub case: Case,
    pub points: Vec<(f64, f64)>,
}

/// The benchmark's result.
#[derive(Debug, Clone)]
pub struct Benchmark {
    pub settings_seed: u64,
    pub controllers: Vec<(String, Vec<Controller>)>,
    pub rows: Vec<Row>,
    /// Nominal inertia, first model: each controller's 90 deg step and bounce-back.
    pub traces: Vec<Trace>,
    /// What the tuning could not find (a search with no candidate within its cap).
    pub notes: Vec<String>,
}

/// A model's name as `--plants` spells it.
pub fn model_name(m: &Model) -> String {
    match m {
        Model::FirstPrinciples => "first-principles".into(),
        Model::Tf => "tf (eq 18)".into(),
        Model::Armax => "armax (eq 20)".into(),
        Model::Custom(_) => "custom".into(),
    }
}

/// Flies one scenario; its samples.
pub(crate) fn fly(
    scn: &Scenario,
    dir: &Path,
) -> Result<
    (
        crate::scenario::report::Report,
        Vec<crate::scenario::report::Sample>,
    ),
    String,
> {
    let out = run(scn, dir, RunOptions::default()).map_err(|e| e.to_string())?;
    let r = (out.report.clone(), out.samples.clone());
    drop(out);
    let _ = std::fs::remove_dir_all(dir);
    Ok(r)
}

/// Runs `jobs` on the settings' threads, telling its progress of each done
/// under `phase`; results in the jobs' order.
pub(crate) fn parallel<J: Sync, R: Send>(
    jobs: &[J],
    set: &Settings,
    phase: &str,
    f: impl Fn(usize, &J) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let mut out: Vec<(usize, R)> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..set.threads.min(jobs.len()).max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= jobs.len() {
                            break;
                        }
                        mine.push((i, f(i, &jobs[i])));
                        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                        set.progress.report(phase, n, jobs.len());
                    }
                    mine
                })
            })
            .collect();
        hs.into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, r)| r).collect()
}

/// One case's heading against time, deg.
type CaseTrace = (Case, Vec<(f64, f64)>);

/// The figures of one controller on one plant case.
fn measure(
    set: &Settings,
    model: &Model,
    inertia: f64,
    c: &Controller,
    dir: &Path,
) -> Result<(Row, Vec<CaseTrace>), String> {
    let mut row = Row {
        model: model_name(model),
        inertia_scale: inertia,
        controller: c.name.clone(),
        station_rms_deg: f64::NAN,
        station_p95_deg: f64::NAN,
        step30_rise_s: f64::NAN,
        step30_overshoot_pct: f64::NAN,
        step30_ts2_s: f64::NAN,
        step90_rise_s: f64::NAN,
        step90_overshoot_pct: f64::NAN,
        step90_ts2_s: f64::NAN,
        bounce_back_deg: f64::NAN,
        release_settle_s: f64::NAN,
        drift_deg: f64::NAN,
        drift_max_err_deg: f64::NAN,
        effort_rms_pwm: f64::NAN,
        effort_tv_pwm: f64::NAN,
        saturation_s: f64::NAN,
    };
    let mut traces = Vec::new();
    for case in Case::ALL {
        let scn = case.scenario(set, model.clone(), inertia, c);
        let (rep, samples) = fly(&scn, &dir.join(case.name()))?;
        let nan = f64::NAN;
        let win = |from: f64, name: &str| {
            criteria::window(&samples, from, f64::INFINITY, name).unwrap_or(nan)
        };
        match case {
            Case::Station => {
                let from = scenarios::STATION_FROM_S;
                row.station_rms_deg = win(from, "heading_rms_deg");
                row.station_p95_deg = win(from, "heading_p95_deg");
                row.effort_rms_pwm = win(from, "effort_rms_pwm");
                row.effort_tv_pwm = win(from, "effort_tv_pwm");
                row.saturation_s = win(from, "saturation_s");
            }
            Case::Step30 | Case::Step90 => {
                let m = rep.steps.first().map(|s| s.metrics);
                let f = |g: fn(&crate::control::StepMetrics) -> f64| m.as_ref().map_or(nan, g);
                let (rise, os, ts) = (f(|m| m.rise_s), f(|m| m.overshoot_pct), f(|m| m.ts2_s));
                if case == Case::Step30 {
                    (
                        row.step30_rise_s,
                        row.step30_overshoot_pct,
                        row.step30_ts2_s,
                    ) = (rise, os, ts);
                } else {
                    (
                        row.step90_rise_s,
                        row.step90_overshoot_pct,
                        row.step90_ts2_s,
                    ) = (rise, os, ts);
                }
            }
            Case::Bounce => {
                if let Some(r) = criteria::releases(&samples).first() {
                    row.bounce_back_deg = r.bounce_back_deg;
                    row.release_settle_s = r.release_settle_s;
                }
            }
            Case::Drift => {
                row.drift_deg = win(scenarios::DRIFT_FROM_S, "drift_deg");
                row.drift_max_err_deg = win(scenarios::DRIFT_FROM_S, "heading_max_deg");
            }
        }
        if matches!(case, Case::Step90 | Case::Bounce) {
            traces.push((
                case,
                samples
                    .iter()
                    .map(|s| (s.t_s, s.yaw_rad.to_degrees()))
                    .collect(),
            ));
        }
    }
    Ok((row, traces))
}

/// Flies the whole benchmark.
pub fn benchmark(set: &Settings) -> Result<Benchmark, BenchError> {
    set.check()?;
    let mut controllers = Vec::new();
    let mut notes = Vec::new();
    for model in &set.models {
        let (cs, n) = search::controllers(set, model.clone())?;
        controllers.push((model_name(model), cs));
        notes.extend(n);
    }
    let mut jobs = Vec::new();
    for (mi, model) in set.models.iter().enumerate() {
        for &inertia in &set.inertia_scales {
            for c in &controllers[mi].1 {
                jobs.push((model.clone(), inertia, c.clone()));
            }
        }
    }
    let results = parallel(&jobs, set, "flights", |i, (model, inertia, c)| {
        measure(
            set,
            model,
            *inertia,
            c,
            &set.work_dir.join(format!("run{i}")),
        )
        .map_err(|err| BenchError::Run {
            case: format!("{} x{inertia} {}", model_name(model), c.name),
            err,
        })
    });
    let mut rows = Vec::new();
    let mut traces = Vec::new();
    let nominal = set
        .inertia_scales
        .iter()
        .copied()
        .min_by(|a, b| (a - 1.0).abs().total_cmp(&(b - 1.0).abs()))
        .unwrap_or(1.0);
    for (r, (model, inertia, c)) in results.into_iter().zip(&jobs) {
        let (row, tr) = r?;
        if *model == set.models[0] && *inertia == nominal {
            for (case, points) in tr {
                traces.push(Trace {
                    controller: c.name.clone(),
                    case,
                    points,
                });
            }
        }
        rows.push(row);
    }
    let _ = std::fs::remove_dir_all(&set.work_dir);
    Ok(Benchmark {
        settings_seed: set.seed,
        controllers,
        rows,
        traces,
        notes,
    })
}
