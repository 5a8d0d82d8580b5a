//! Autotuning on the vehicle: `rovpilot autotune`.
//!
//! In: [`AutotuneSettings`] (the experiment, the report folder, the
//! requirements and robustness limits, the GA seed) and an [`Observer`]
//! that shows the stages and answers the confirmation. The stages: the
//! experiment ([`super::experiment`], recorded by this client), the ARMAX
//! identification ([`crate::ident`]), the GA on the identified model with the
//! requirements and the phase-margin and 1.5x-inertia checks as penalties
//! ([`crate::tune`]), the verification through the whole daemon in lock-step
//! SITL on the identified model ([`crate::scenario`]), and, once confirmed,
//! the gains set on the vehicle ([`crate::gcs_client`]) with the old ones
//! kept in `restore.parm`. Out: an [`Autotuned`] summary, and in the report
//! folder `experiment.tlog`, `model.plant`, `verify/`, `steps.svg`,
//! `bode.svg`, `report.json` and `report.txt` (the stage lines). [`restore`]
//! puts a `restore.parm` back.

use std::path::{Path, PathBuf};

use super::experiment::{self, ExperimentError, ExperimentSettings, Note, Outcome};
use crate::control::sim::simulate_step;
use crate::control::PiConfig;
use crate::gcs_client::{Client, ClientError};
use crate::ident::{self, data, IdentError, Identified, Kind, Options};
use crate::model::lti::TransferFunction;
use crate::model::plants::{Model, PlantSpec};
use crate::plot::{figures, render, PlotError};
use crate::tune::ga::{Ga, GaConfig};
use crate::tune::robust::{Controller, SimSettings};
use crate::tune::{CostConfig, Problem, Quiet, TuneError, Tuner};

/// What to tune against what.
#[derive(Debug, Clone)]
pub struct AutotuneSettings {
    /// The experiment (its `tlog`, if `None`, is `experiment.tlog` in the
    /// report folder).
    pub experiment: ExperimentSettings,
    /// Folder for the report, the experiment's log, the plots and restore.parm.
    pub report_dir: PathBuf,
    /// Requirements (the paper's): largest peak time...
    pub max_peak_time_s: f64,
    /// ...largest overshoot...
    pub max_overshoot_pct: f64,
    /// ...largest 2 % settling time.
    pub max_settling_s: f64,
    /// Robustness: smallest phase margin of the loop...
    pub min_phase_margin_deg: f64,
    /// ...and largest overshoot with 1.5 times the inertia.
    pub max_overshoot_heavy_pct: f64,
    /// The GA's settings (the command line's: table 4's, the default).
    pub ga: GaConfig,
    pub ga_seed: u64,
}

impl AutotuneSettings {
    /// The command line's defaults (the paper's requirements).
    pub fn new(experiment: ExperimentSettings, report_dir: impl Into<PathBuf>) -> Self {
        AutotuneSettings {
            experiment,
            report_dir: report_dir.into(),
            max_peak_time_s: 3.0,
            max_overshoot_pct: 20.0,
            max_settling_s: 5.0,
            min_phase_margin_deg: 40.0,
            max_overshoot_heavy_pct: 35.0,
            ga: GaConfig::default(),
            ga_seed: 1,
        }
    }
}

/// Who watches the autotune (the CLI: stdout, stderr and a prompt).
pub trait Observer {
    /// A stage's report line (also kept in `report.txt`).
    fn stage(&mut self, line: &str);
    /// A note of the experiment while it runs.
    fn experiment_note(&mut self, note: &Note);
    /// The experiment finished.
    fn experiment_done(&mut self, outcome: &Outcome);
    /// Whether to set YAW_KP `kp` and YAW_KI `ki` on the vehicle.
    fn confirm(&mut self, kp: f64, ki: f64) -> std::io::Result<bool>;
    /// Whether to set the parameters `what` (`NAME value, ...`) on the
    /// vehicle (the depth autotune's question).
    fn confirm_set(&mut self, what: &str) -> std::io::Result<bool>;
}

/// What the autotune found and did.
#[derive(Debug, Clone)]
pub struct Autotuned {
    pub identified: Identified,
    /// YAW_KP and YAW_KI before.
    pub previous: (f64, f64),
    /// The GA's gains, unrounded.
    pub tuned: (f64, f64),
    /// The SITL verification's step figures.
    pub verification: serde_json::Value,
    /// YAW_KP and YAW_KI as the vehicle echoed them, if they were set.
    pub set: Option<(f32, f32)>,
    /// Where the old gains are, if new ones were set.
    pub restore_file: Option<PathBuf>,
}

/// Why the autotune stopped (nothing is set on the vehicle then).
#[derive(Debug, thiserror::Error)]
pub enum AutotuneError {
    #[error("{path}")]
    Path {
        path: String,
        #[source]
        err: std::io::Error,
    },
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(
        "the board's frames do not reach {0}: autotune identifies from this client's own \
         log, so the daemon's endpoint for it needs ,board=forward (docs/running.md, Endpoints)"
    )]
    NoBoardFrames(String),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Ident(#[from] IdentError),
    /// The depth autotune's identification or verification.
    #[error("{0}")]
    Heave(String),
    #[error(transparent)]
    Tune(#[from] TuneError),
    #[error("the GA gives PI gains")]
    NotPi,
    #[error("no gains within the bounds meet the requirements on this model (violation {0:.3}); nothing set")]
    NoGains(f64),
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Run(#[from] crate::scenario::run::RunError),
    #[error("the verification made no step")]
    NoStep,
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("the SITL verification missed the requirements; nothing set (report in {0})")]
    NotMet(String),
    #[error(transparent)]
    ParamFile(#[from] crate::params::file::ParamFileError),
}

/// The requirements and robustness limits.
struct Limits {
    tp_s: f64,
    overshoot_pct: f64,
    ts2_s: f64,
    pm_deg: f64,
    overshoot_heavy_pct: f64,
}

/// How far gains miss the limits on `plant` (0 where all hold), and the
/// figures behind it.
fn violation(
    plant: &PlantSpec,
    tf: &TransferFunction,
    kp: f64,
    ki: f64,
    l: &Limits,
) -> (f64, serde_json::Value) {
    let cfg = PiConfig {
        kp: kp as f32,
        ki: ki as f32,
        imax_pwm: 400.0,
        limit_pwm: 400.0,
    };
    let Ok(nominal) = simulate_step(plant, &cfg, 0.5, 0.02, 20.0) else {
        return (f64::INFINITY, serde_json::Value::Null);
    };
    let heavy_plant = PlantSpec {
        inertia_scale: plant.inertia_scale * 1.5,
        ..plant.clone()
    };
    let Ok(heavy) = simulate_step(&heavy_plant, &cfg, 0.5, 0.02, 20.0) else {
        return (f64::INFINITY, serde_json::Value::Null);
    };
    let (m, h) = (nominal.metrics(), heavy.metrics());
    let pm = crate::tune::analyze(tf, kp, ki)
        .phase_margin_deg
        .unwrap_or(180.0);
    let over = |v: f64, lim: f64| {
        if v.is_finite() {
            ((v - lim) / lim).max(0.0)
        } else {
            1.0
        }
    };
    let v = over(m.tp_s, l.tp_s)
        + over(m.overshoot_pct, l.overshoot_pct)
        + over(m.ts2_s, l.ts2_s * 0.999)
        + over(h.overshoot_pct, l.overshoot_heavy_pct)
        + ((l.pm_deg - pm) / l.pm_deg).max(0.0);
    let fig = serde_json::json!({
        "tp_s": m.tp_s, "ts2_s": m.ts2_s, "overshoot_pct": m.overshoot_pct,
        "peak_effort_pwm": m.peak_effort_pwm, "itae": m.itae,
        "phase_margin_deg": pm, "overshoot_at_1_5_inertia_pct": h.overshoot_pct,
    });
    (v, fig)
}

/// Sets the parameters of `file` (a `restore.parm`) on the vehicle at
/// `connect`, calling `on_set` with each once the vehicle has echoed it.
pub fn restore(
    file: &Path,
    connect: &str,
    on_set: &mut dyn FnMut(&str, f32),
) -> Result<Vec<(String, f32)>, AutotuneError> {
    let text = std::fs::read_to_string(file).map_err(|err| AutotuneError::Path {
        path: file.display().to_string(),
        err,
    })?;
    let lines = crate::params::file::parse_pairs(&text, file)?;
    let mut c = Client::connect(connect)?;
    let mut set = Vec::new();
    for l in lines {
        let (name, v) = (l.name, l.value);
        c.set_param(name, v)?;
        on_set(name, v);
        set.push((name.to_string(), v));
    }
    Ok(set)
}

/// The whole autotune; see the module's documentation.
pub fn autotune(s: &AutotuneSettings, obs: &mut dyn Observer) -> Result<Autotuned, AutotuneError> {
    let dir = &s.report_dir;
    std::fs::create_dir_all(dir).map_err(|err| AutotuneError::Path {
        path: dir.display().to_string(),
        err,
    })?;
    let mut text = String::new();
    let mut say = |obs: &mut dyn Observer, line: String| {
        obs.stage(&line);
        text.push_str(&line);
        text.push('\n');
    };
    // 1. The experiment, recorded by this client (the board's frames reach
    // it through the daemon, on an endpoint that says `board=forward`).
    let mut exp = s.experiment.clone();
    let tlog = exp
        .tlog
        .clone()
        .unwrap_or_else(|| dir.join("experiment.tlog"));
    exp.tlog = Some(tlog.clone());
    let old = {
        let mut c = Client::connect(&exp.connect)?;
        // Identification needs the board's samples on its own clock (a SITL
        // board at --speed N runs N times faster than the host's stamps).
        if !experiment::board_frames_reach(&mut c)? {
            return Err(AutotuneError::NoBoardFrames(exp.connect.clone()));
        }
        (c.get_param("YAW_KP")? as f64, c.get_param("YAW_KI")? as f64)
    };
    say(
        obs,
        format!(
            "1. experiment: {:?}, {} PWM, period {} s, {} s; gains now kp {} ki {}",
            exp.signal, exp.amplitude_pwm, exp.period_s, exp.duration_s, old.0, old.1
        ),
    );
    let done = experiment::experiment(&exp, &mut |n| obs.experiment_note(n))?;
    obs.experiment_done(&done);
    // 2. Identification.
    let rec = data::from_tlog_file(&tlog, 0.02)?;
    let id = ident::identify(
        &rec,
        Kind::Armax,
        &Options {
            nb: 2,
            ..Options::default()
        },
    )?;
    say(obs, format!(
        "2. identified (ARMAX, {} samples): {}, poles {:?}, DC gain {:.5}, fit {:.1} %, residual tests ACF {} CCF {}",
        id.samples, id.plant, id.poles, id.dc_gain, id.fit_pct,
        super::pass_fail(id.acf_pass), super::pass_fail(id.ccf_pass)
    ));
    std::fs::write(
        dir.join("model.plant"),
        format!("# rovpilot autotune\n{}\n", id.plant),
    )?;
    let tf = TransferFunction {
        num: id.num.clone(),
        den: id.den.clone(),
    };
    let plant = PlantSpec {
        model: Model::Custom(tf.clone()),
        ..PlantSpec::default()
    };
    // 3. Tuning with the constraints.
    // Designed with a margin (10 % on the overshoot, 5 % on the times), so
    // that the vehicle, with its sensors' noise, still meets the requirements.
    let limits = Limits {
        tp_s: 0.95 * s.max_peak_time_s,
        overshoot_pct: 0.9 * s.max_overshoot_pct,
        ts2_s: 0.95 * s.max_settling_s,
        pm_deg: s.min_phase_margin_deg,
        overshoot_heavy_pct: s.max_overshoot_heavy_pct,
    };
    let penalty = |kp: f64, ki: f64| 10.0 * violation(&plant, &tf, kp, ki, &limits).0;
    let problem = Problem::new(plant.clone(), CostConfig::default())?.with_penalty(&penalty);
    let r = Ga::new(s.ga.clone())?.tune(&problem, s.ga_seed, &mut Quiet)?;
    let (kp, ki) = r.gains.pi().ok_or(AutotuneError::NotPi)?;
    let (v, fig) = violation(&plant, &tf, kp, ki, &limits);
    let (_, fig_old) = violation(&plant, &tf, old.0, old.1, &limits);
    say(obs, format!(
        "3. GA (ITAE, table 4 settings; requirements with a margin, phase margin >= {} deg, overshoot at 1.5x inertia <= {} % as penalties): kp {:.1} ki {:.2}; on the model: {fig}",
        s.min_phase_margin_deg, s.max_overshoot_heavy_pct, kp, ki
    ));
    say(obs, format!("   the current gains on the model: {fig_old}"));
    if v > 0.0 {
        return Err(AutotuneError::NoGains(v));
    }
    // 4. Verification through the whole daemon in lock-step SITL, of the
    // loop the requirements are on: the step unshaped (YAW_INPUT_TC 0).
    let scn = crate::scenario::Scenario::parse(
        &format!(
            "plant {}\nseed 1\ngains {} {}\nparam YAW_INPUT_TC 0\nduration 16\nat 0.5 mode GUIDED\nat 1 step 0.5\n",
            id.plant, kp as f32, ki as f32
        ),
        "autotune.scn",
    )?;
    let out = crate::scenario::run::run(
        &scn,
        &dir.join("verify"),
        crate::scenario::run::RunOptions::default(),
    )?;
    let step = out.report.steps.first().ok_or(AutotuneError::NoStep)?;
    let verification = serde_json::to_value(step)?;
    let num = |k: &str| verification[k].as_f64().unwrap_or(f64::NAN);
    let meets = num("tp_s") <= s.max_peak_time_s
        && num("overshoot_pct") <= s.max_overshoot_pct
        && num("ts2_s") < s.max_settling_s;
    say(obs, format!(
        "4. SITL through the daemon (lock-step, identified plant, the step unshaped: YAW_INPUT_TC 0): peak time {:.2} s, overshoot {:.1} %, settling (2 %) {:.2} s: requirements {}",
        num("tp_s"), num("overshoot_pct"), num("ts2_s"), if meets { "met" } else { "NOT met" }
    ));
    // Plots of the stages.
    let (kp_set, ki_set) = ((kp * 10.0).round() / 10.0, (ki * 100.0).round() / 100.0);
    let ctrls = [
        Controller::Pi {
            name: "current".into(),
            kp: old.0,
            ki: old.1,
        },
        Controller::Pi {
            name: "autotuned".into(),
            kp: kp_set,
            ki: ki_set,
        },
    ];
    let sim = SimSettings {
        horizon_s: 12.0,
        ..SimSettings::default()
    };
    render(
        &dir.join("steps.svg"),
        "Current and autotuned gains on the identified model",
        &figures::step_responses(&plant, &ctrls, &sim, 400.0)?,
    )?;
    render(
        &dir.join("bode.svg"),
        "Bode plots on the identified model",
        &figures::bode(&plant, &ctrls),
    )?;
    let report = serde_json::json!({
        "identified": id, "previous": {"kp": old.0, "ki": old.1},
        "tuned": {"kp": kp, "ki": ki, "cost": r.cost, "on_model": fig},
        "verification": verification, "requirements_met": meets,
    });
    std::fs::write(
        dir.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    let mut result = Autotuned {
        identified: id,
        previous: old,
        tuned: (kp, ki),
        verification,
        set: None,
        restore_file: None,
    };
    if !meets {
        std::fs::write(dir.join("report.txt"), &text)?;
        return Err(AutotuneError::NotMet(dir.display().to_string()));
    }
    // 5. Confirmation, then the gains on the vehicle.
    if !obs.confirm(kp, ki)? {
        say(obs, "5. not set (not confirmed)".into());
        std::fs::write(dir.join("report.txt"), &text)?;
        return Ok(result);
    }
    let restore_file = dir.join("restore.parm");
    std::fs::write(
        &restore_file,
        crate::params::file::render_pairs(
            "gains before rovpilot autotune",
            [("YAW_KP", old.0 as f32), ("YAW_KI", old.1 as f32)],
            0,
        ),
    )?;
    let mut c = Client::connect(&s.experiment.connect)?;
    let kp_echo = c.set_param("YAW_KP", (kp * 10.0).round() as f32 / 10.0)?;
    let ki_echo = c.set_param("YAW_KI", (ki * 100.0).round() as f32 / 100.0)?;
    say(obs, format!(
        "5. set YAW_KP {kp_echo} and YAW_KI {ki_echo} (echoed); the old gains are in {}: rovpilot autotune --restore {} --connect {}",
        restore_file.display(), restore_file.display(), s.experiment.connect
    ));
    std::fs::write(dir.join("report.txt"), &text)?;
    result.set = Some((kp_echo, ki_echo));
    result.restore_file = Some(restore_file);
    Ok(result)
}
