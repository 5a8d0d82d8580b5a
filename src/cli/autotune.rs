//! `rovpilot autotune` (binary only): experiment, identification (ARMAX),
//! tuning (the GA on the identified model, with the requirements and the
//! analysis' phase-margin and inertia checks as penalties), verification in
//! lock-step SITL on the identified model, and, once confirmed, the gains
//! set on the vehicle with the old ones kept in `restore.parm`. Every stage
//! goes into the report folder (text, JSON, plots).

use std::io::{BufRead, Write};
use std::path::Path;

use anyhow::{bail, Context};

use super::args::AutotuneArgs;
use rovpilot::control::sim::simulate_step;
use rovpilot::control::PiConfig;
use rovpilot::gcs_client::Client;
use rovpilot::ident::{self, data, Kind, Options};
use rovpilot::model::lti::TransferFunction;
use rovpilot::model::plants::{Model, PlantSpec};
use rovpilot::plot::{figures, render};
use rovpilot::tune::ga::{Ga, GaConfig};
use rovpilot::tune::robust::{Controller, SimSettings};
use rovpilot::tune::{CostConfig, Problem, Quiet, Tuner};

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
    let pm = rovpilot::tune::analyze(tf, kp, ki)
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

fn restore(file: &Path, url: &str) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(file).with_context(|| file.display().to_string())?;
    let lines = rovpilot::params::file::parse_pairs(&text, file)?;
    let mut c = Client::connect(url)?;
    for l in lines {
        let (name, v) = (l.name, l.value);
        c.set_param(name, v)?;
        println!("{name} = {v} (set and echoed)");
    }
    Ok(())
}

pub fn autotune(a: AutotuneArgs) -> anyhow::Result<()> {
    if let Some(file) = &a.restore {
        return restore(file, &a.experiment.connect);
    }
    let dir = &a.report;
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let mut text = String::new();
    let mut say = |s: String| {
        println!("{s}");
        text.push_str(&s);
        text.push('\n');
    };
    // 1. The experiment, recorded by this client (the board's frames reach
    // it through the daemon, on an endpoint that says `board=forward`).
    let mut exp = a.experiment.clone();
    let tlog = exp
        .tlog
        .clone()
        .unwrap_or_else(|| dir.join("experiment.tlog"));
    exp.tlog = Some(tlog.clone());
    let old = {
        let mut c = Client::connect(&exp.connect)?;
        // Identification needs the board's samples on its own clock (a SITL
        // board at --speed N runs N times faster than the host's stamps).
        if !super::ident::board_frames_reach(&mut c)? {
            bail!(
                "the board's frames do not reach {}: autotune identifies from this client's own \
                 log, so the daemon's endpoint for it needs ,board=forward (docs/running.md, Endpoints)",
                exp.connect
            );
        }
        (c.get_param("YAW_KP")? as f64, c.get_param("YAW_KI")? as f64)
    };
    say(format!(
        "1. experiment: {:?}, {} PWM, period {} s, {} s; gains now kp {} ki {}",
        exp.signal, exp.amplitude, exp.period, exp.duration, old.0, old.1
    ));
    super::ident::experiment(exp)?;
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
    say(format!(
        "2. identified (ARMAX, {} samples): {}, poles {:?}, DC gain {:.5}, fit {:.1} %, residual tests ACF {} CCF {}",
        id.samples, id.plant, id.poles, id.dc_gain, id.fit_pct,
        if id.acf_pass { "pass" } else { "fail" }, if id.ccf_pass { "pass" } else { "fail" }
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
        tp_s: 0.95 * a.max_peak_time,
        overshoot_pct: 0.9 * a.max_overshoot,
        ts2_s: 0.95 * a.max_settling,
        pm_deg: a.min_phase_margin,
        overshoot_heavy_pct: a.max_overshoot_heavy,
    };
    let penalty = |kp: f64, ki: f64| 10.0 * violation(&plant, &tf, kp, ki, &limits).0;
    let problem = Problem::new(plant.clone(), CostConfig::default())?.with_penalty(&penalty);
    let r = Ga::new(GaConfig::default())?.tune(&problem, a.ga_seed, &mut Quiet)?;
    let (kp, ki) = r.gains.pi().context("the GA gives PI gains")?;
    let (v, fig) = violation(&plant, &tf, kp, ki, &limits);
    let (_, fig_old) = violation(&plant, &tf, old.0, old.1, &limits);
    say(format!(
        "3. GA (ITAE, table 4 settings; requirements with a margin, phase margin >= {} deg, overshoot at 1.5x inertia <= {} % as penalties): kp {:.1} ki {:.2}; on the model: {fig}",
        a.min_phase_margin, a.max_overshoot_heavy, kp, ki
    ));
    say(format!("   the current gains on the model: {fig_old}"));
    if v > 0.0 {
        bail!("no gains within the bounds meet the requirements on this model (violation {v:.3}); nothing set");
    }
    // 4. Verification through the whole daemon in lock-step SITL.
    let scn = rovpilot::scenario::Scenario::parse(
        &format!(
            "plant {}\nseed 1\ngains {} {}\nduration 16\nat 0.5 mode GUIDED\nat 1 step 0.5\n",
            id.plant, kp as f32, ki as f32
        ),
        "autotune.scn",
    )?;
    let out = rovpilot::scenario::run::run(
        &scn,
        &dir.join("verify"),
        rovpilot::scenario::run::RunOptions::default(),
    )?;
    let step = out
        .report
        .steps
        .first()
        .context("the verification made no step")?;
    let s = serde_json::to_value(step)?;
    let num = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let meets = num("tp_s") <= a.max_peak_time
        && num("overshoot_pct") <= a.max_overshoot
        && num("ts2_s") < a.max_settling;
    say(format!(
        "4. SITL through the daemon (lock-step, identified plant): peak time {:.2} s, overshoot {:.1} %, settling (2 %) {:.2} s: requirements {}",
        num("tp_s"), num("overshoot_pct"), num("ts2_s"), if meets { "met" } else { "NOT met" }
    ));
    // Plots of the stages.
    let ctrls = [
        Controller::Pi {
            name: "current".into(),
            kp: old.0,
            ki: old.1,
        },
        Controller::Pi {
            name: "autotuned".into(),
            kp: (kp * 10.0).round() / 10.0,
            ki: (ki * 100.0).round() / 100.0,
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
        "verification": s, "requirements_met": meets,
    });
    std::fs::write(
        dir.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    if !meets {
        std::fs::write(dir.join("report.txt"), &text)?;
        bail!(
            "the SITL verification missed the requirements; nothing set (report in {})",
            dir.display()
        );
    }
    // 5. Confirmation, then the gains on the vehicle.
    if !a.yes {
        print!(
            "set YAW_KP {:.1} and YAW_KI {:.2} on the vehicle? [y/N] ",
            kp, ki
        );
        std::io::stdout().flush()?;
        let mut line = String::new();
        std::io::stdin().lock().read_line(&mut line)?;
        if !line.trim().eq_ignore_ascii_case("y") {
            say("5. not set (not confirmed)".into());
            std::fs::write(dir.join("report.txt"), &text)?;
            return Ok(());
        }
    }
    let restore_file = dir.join("restore.parm");
    std::fs::write(
        &restore_file,
        rovpilot::params::file::render_pairs(
            "gains before rovpilot autotune",
            [("YAW_KP", old.0 as f32), ("YAW_KI", old.1 as f32)],
            0,
        ),
    )?;
    let mut c = Client::connect(&a.experiment.connect)?;
    let kp_echo = c.set_param("YAW_KP", (kp * 10.0).round() as f32 / 10.0)?;
    let ki_echo = c.set_param("YAW_KI", (ki * 100.0).round() as f32 / 100.0)?;
    say(format!(
        "5. set YAW_KP {kp_echo} and YAW_KI {ki_echo} (echoed); the old gains are in {}: rovpilot autotune --restore {} --connect {}",
        restore_file.display(), restore_file.display(), a.experiment.connect
    ));
    std::fs::write(dir.join("report.txt"), &text)?;
    Ok(())
}
