//! What each subcommand does (binary only): start the daemon or the
//! simulated board, play a scenario, analyse gains, edit parameter files.
//! Errors become `anyhow` here, at the binary's edge.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};

use super::args::{AnalyzeArgs, CostArg, ParamsCmd, RunArgs, SitlArgs, TuneArgs, TuneMethod};
use rovpilot::daemon::{self, BoardSpec, RunConfig};
use rovpilot::endpoint::EndpointSpec;
use rovpilot::params::file as param_file;
use rovpilot::sitl::board::SitlBoard;
use rovpilot::sitl::Pace;

/// One thread runs every task: the daemon's work per frame is small, and
/// keeping the hub, the endpoints and the control loop on one thread avoids
/// cross-thread wake-ups on the IMU-to-thruster path. Parameter writes have a
/// thread of their own.
fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")
}

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let board = match (a.sitl, a.board.as_deref()) {
        (true, _) | (false, Some("sitl")) => BoardSpec::Sitl(
            Box::new(a.sim.board_config()?),
            a.sim.speed.unwrap_or(Pace::Times(1.0)),
        ),
        (false, Some(url)) => {
            BoardSpec::Endpoint(url.parse().with_context(|| "--board".to_string())?)
        }
        (false, None) => BoardSpec::None,
    };
    let cfg = RunConfig {
        gcs: if a.gcs.is_empty() {
            daemon::default_gcs()
        } else {
            a.gcs
        },
        board,
        params_path: a.params,
        log_dir: a.log,
        status_path: a.status,
        stats_interval: Duration::from_secs(a.stats_interval.max(1)),
    };
    runtime()?.block_on(async {
        tokio::select! {
            r = daemon::run(cfg) => r.map_err(anyhow::Error::from),
            _ = tokio::signal::ctrl_c() => Ok(()),
        }
    })
}

fn scenario(a: &SitlArgs, file: &std::path::Path) -> anyhow::Result<()> {
    use rovpilot::scenario::{run, Scenario};
    let scn = Scenario::load(file)?;
    let speed = match a.sim.speed {
        None | Some(Pace::LockStep) => None,
        Some(Pace::Times(x)) => Some(x),
    };
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("logs").join(format!("scenario-{name}")));
    let link = match a.link.as_str() {
        "pty" => run::BoardLink::Pty,
        "unix" => run::BoardLink::Unix,
        l => bail!("--link {l}: with --scenario, expected pty or unix"),
    };
    let out = run::run(&scn, &dir, run::RunOptions { speed, link })?;
    if a.report || !a.check {
        if a.json {
            println!("{}", serde_json::to_string(&out.report)?);
        } else {
            print!("{}", out.report.text());
            println!("recorded in {}", out.dir.display());
        }
    }
    if let Some(j) = &a.junit {
        std::fs::write(j, out.report.junit(&name, &scn.checks, scn.no_failsafe))
            .with_context(|| j.display().to_string())?;
    }
    if a.check && !out.report.failures.is_empty() {
        let names: Vec<String> = out
            .report
            .failures
            .iter()
            .map(|f| {
                format!(
                    "step {}: {} = {:.4} (needs {})",
                    f.step, f.metric, f.value, f.limit
                )
            })
            .collect();
        bail!("{} check(s) failed: {}", names.len(), names.join("; "));
    }
    Ok(())
}

pub fn sitl(a: SitlArgs) -> anyhow::Result<()> {
    if let Some(file) = a.scenario.clone() {
        return scenario(&a, &file);
    }
    let board = SitlBoard::new(a.sim.board_config()?)?;
    let pace = a.sim.speed.unwrap_or(Pace::Times(1.0));
    if pace == Pace::LockStep {
        bail!(
            "--speed max (lock-step) needs the daemon in the same process: \
             use `run --sitl --speed max` or `sitl --scenario`; here give N times real time"
        );
    }
    runtime()?.block_on(async {
        if a.link == "pty" || a.link.starts_with("pty:") {
            let path = a.link.strip_prefix("pty:").map(PathBuf::from);
            tokio::select! {
                r = rovpilot::sitl::run_pty(board, path, pace) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        } else {
            let spec: EndpointSpec = a.link.parse().context("--link")?;
            tokio::select! {
                r = rovpilot::sitl::run_over_endpoint(board, spec, pace) => r.map_err(anyhow::Error::from),
                _ = tokio::signal::ctrl_c() => Ok(()),
            }
        }
    })
}

pub fn analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    use rovpilot::control::{sim::simulate_step, PiConfig};
    let plant = a.plant.spec()?;
    for (name, v) in [
        ("--kp", a.kp),
        ("--ki", a.ki),
        ("--limit", a.limit),
        ("--imax", a.imax),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{name} must be a finite number >= 0, got {v}");
        }
    }
    if !(a.dt.is_finite()
        && a.dt > 0.0
        && a.horizon.is_finite()
        && a.horizon > a.dt
        && a.horizon / a.dt <= 1e7)
    {
        bail!("--dt and --horizon must be positive with horizon/dt at most 1e7");
    }
    if !(a.step.is_finite() && a.step != 0.0) {
        bail!("--step must be a non-zero number of radians");
    }
    let cfg = PiConfig {
        kp: a.kp,
        ki: a.ki,
        imax_pwm: a.imax,
        limit_pwm: a.limit,
    };
    let m = simulate_step(&plant, &cfg, a.step, a.dt, a.horizon)?.metrics();
    let tf = plant.transfer_function();
    let an = rovpilot::tune::analyze(&tf, a.kp as f64, a.ki as f64);
    if a.json {
        // One flat object: the step figures and the loop analysis.
        let mut v = serde_json::to_value(m)?;
        if let (Some(o), serde_json::Value::Object(extra)) =
            (v.as_object_mut(), serde_json::to_value(&an)?)
        {
            o.extend(extra);
        }
        println!("{v}");
    } else {
        println!(
            "plant {:?}: linear part num {:?} den {:?}; kp {} ki {}; step {} rad",
            plant.model, tf.num, tf.den, a.kp, a.ki, a.step
        );
        println!("  peak time        {:.3} s", m.tp_s);
        println!("  settling (2 %)   {:.3} s", m.ts2_s);
        println!("  settling (5 %)   {:.3} s", m.ts5_s);
        println!("  overshoot        {:.2} %", m.overshoot_pct);
        println!("  rise (10-90 %)   {:.3} s", m.rise_s);
        println!("  steady error     {:.2e} rad", m.ss_error);
        println!("  peak effort      {:.1} PWM", m.peak_effort_pwm);
        println!("  ITAE {:.4}  ISE {:.4}  IAE {:.4}", m.itae, m.ise, m.iae);
        let fmt_gm = |g: Option<f64>| g.map_or("infinite".to_string(), |g| format!("{g:.2} dB"));
        let fmt_pm = |p: Option<f64>| p.map_or("none".to_string(), |p| format!("{p:.1} deg"));
        println!("  closed-loop poles {:?}", an.poles);
        println!(
            "  loop gain C(s)G(s): gain margin {}, phase margin {}",
            fmt_gm(an.gain_margin_db),
            fmt_pm(an.phase_margin_deg)
        );
        println!(
            "  closed loop read as a loop gain (the paper's table 7): gain margin {}, phase margin {}",
            fmt_gm(an.cl_gain_margin_db),
            fmt_pm(an.cl_phase_margin_deg)
        );
    }
    Ok(())
}

pub fn tune(a: TuneArgs) -> anyhow::Result<()> {
    use rovpilot::sitl::models::PlantSpec;
    use rovpilot::tune::lqr;
    for (name, v) in [("--q-yaw", a.q_yaw), ("--q-rate", a.q_rate), ("--r", a.r)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name} must be a positive number, got {v}");
        }
    }
    match a.method {
        TuneMethod::RootLocus => {
            use rovpilot::tune::root_locus;
            if !(a.overshoot > 0.0
                && a.overshoot < 100.0
                && a.settling > 0.0
                && a.settling.is_finite())
            {
                bail!("--overshoot must be within 0..100 % and --settling positive");
            }
            if a.kp_set.is_empty() || a.kp_set.iter().any(|k| !(k.is_finite() && *k >= 0.0)) {
                bail!("--kp-set needs finite gains >= 0");
            }
            let zeta = root_locus::zeta_for_overshoot(a.overshoot);
            let wn = match a.wn {
                Some(w) if w.is_finite() && w > 0.0 => w,
                Some(w) => bail!("--wn must be positive, got {w}"),
                None => root_locus::wn_for_settling(zeta, a.settling),
            };
            let plant = PlantSpec {
                model: a.plant.clone(),
                ..PlantSpec::default()
            }
            .transfer_function();
            let c = root_locus::design(&plant, zeta, wn, &a.kp_set, 1000.0);
            let best = c.first().context("no candidate")?;
            if a.json {
                println!(
                    "{}",
                    serde_json::json!({
                        "method": "root-locus", "kp": best.kp, "ki": best.ki, "cost": best.distance,
                        "zeta": zeta, "wn": wn, "predicted_overshoot_pct": best.predicted_overshoot_pct,
                        "candidates": c,
                    })
                );
            } else {
                println!(
                    "root locus on {:?}: desired zeta {zeta:.3}, wn {wn:.3} rad/s",
                    a.plant
                );
                for x in &c {
                    println!(
                        "  kp {:>7.1}: ki {:>7.2}, nearest pole {:.4} away (zeta {:.3}, wn {:.3}, overshoot {:.1} %)",
                        x.kp, x.ki, x.distance, x.zeta, x.wn, x.predicted_overshoot_pct
                    );
                }
                println!("chosen: kp {:.1}, ki {:.2}", best.kp, best.ki);
            }
            apply(&a, best.kp, best.ki)?;
        }
        TuneMethod::Ga | TuneMethod::Mpa => {
            use rovpilot::tune::{ga, mpa};
            if !(a.horizon.is_finite() && (1.0..=600.0).contains(&a.horizon)) {
                bail!("--horizon must be within 1..600 s");
            }
            let plant = PlantSpec {
                model: a.plant.clone(),
                ..PlantSpec::default()
            };
            let cfg = ga::GaConfig {
                cost: match a.cost {
                    CostArg::Itae => ga::Cost::Itae,
                    CostArg::Ise => ga::Cost::Ise,
                    CostArg::Iae => ga::Cost::Iae,
                },
                horizon_s: a.horizon,
                ..ga::GaConfig::default()
            };
            let is_ga = matches!(a.method, TuneMethod::Ga);
            let name = if is_ga { "ga" } else { "mpa" };
            let t0 = std::time::Instant::now();
            // (kp, ki, cost, evaluations) of each seed's run.
            let runs: Vec<(f64, f64, f64, usize)> = (0..a.runs as u64)
                .map(|k| {
                    if is_ga {
                        let r = ga::run(&plant, &cfg, a.seed + k);
                        (r.kp, r.ki, r.cost, r.evaluations)
                    } else {
                        let m = mpa::MpaConfig {
                            sim: cfg.clone(),
                            ..mpa::MpaConfig::default()
                        };
                        let r = mpa::run(&plant, &m, a.seed + k);
                        (r.kp, r.ki, r.cost, r.evaluations)
                    }
                })
                .collect();
            let wall = t0.elapsed().as_secs_f64();
            let best = runs
                .iter()
                .min_by(|x, y| x.2.total_cmp(&y.2))
                .context("no run")?;
            if a.json {
                let list: Vec<_> = runs
                    .iter()
                    .enumerate()
                    .map(|(k, r)| serde_json::json!({"seed": a.seed + k as u64, "kp": r.0, "ki": r.1, "cost": r.2, "evaluations": r.3}))
                    .collect();
                println!(
                    "{}",
                    serde_json::json!({
                        "method": name, "kp": best.0, "ki": best.1, "cost": best.2,
                        "cost_function": cfg.cost, "runs": list, "wall_seconds": wall,
                    })
                );
            } else {
                println!(
                    "{} on {:?}, cost {:?} over {} s:",
                    name.to_uppercase(),
                    a.plant,
                    cfg.cost,
                    cfg.horizon_s
                );
                for (k, r) in runs.iter().enumerate() {
                    println!(
                        "  seed {:>4}: kp {:>7.2}, ki {:>7.2}, cost {:.5} ({} evaluations)",
                        a.seed + k as u64,
                        r.0,
                        r.1,
                        r.2,
                        r.3
                    );
                }
                println!("best: kp {:.2}, ki {:.2} ({:.2} s)", best.0, best.1, wall);
            }
            apply(&a, best.0, best.1)?;
        }
        TuneMethod::Lqr => {
            if a.apply.is_some() {
                bail!("--apply sets YAW_KP and YAW_KI; an LQR design has no PI gains to apply");
            }
            let plant = PlantSpec {
                model: a.plant.clone(),
                ..PlantSpec::default()
            }
            .transfer_function();
            let d = lqr::design(&plant, a.q_yaw, a.q_rate, a.r)
                .with_context(|| format!("LQR on {:?}", a.plant))?;
            let m = lqr::step_metrics(&d, &plant, 0.5, 0.02, 30.0)?;
            if a.json {
                let mut v = serde_json::to_value(&d)?;
                if let Some(o) = v.as_object_mut() {
                    o.insert("method".into(), serde_json::json!("lqr"));
                    o.insert("cost".into(), serde_json::json!(m.itae));
                    o.insert("step".into(), serde_json::to_value(m)?);
                }
                println!("{v}");
            } else {
                println!(
                    "LQR on {:?}, Q = diag({}, {}), R = {}",
                    a.plant, a.q_yaw, a.q_rate, a.r
                );
                println!("  K = [{:.2} {:.2}], N = {:.2}", d.k[0], d.k[1], d.n_bar);
                println!(
                    "  Riccati residual {:.1e}, the two solvers agree to {:.1e}",
                    d.residual, d.solver_gap
                );
                println!("  closed-loop poles {:?}", d.poles);
                println!(
                    "  0.5 rad step: tp {:.2} s, ts2 {:.2} s, overshoot {:.2} %, peak effort {:.0} PWM, ITAE {:.4}",
                    m.tp_s, m.ts2_s, m.overshoot_pct, m.peak_effort_pwm, m.itae
                );
            }
        }
    }
    Ok(())
}

/// `--apply URL`: sets YAW_KP and YAW_KI on the vehicle and checks the echoes.
fn apply(a: &TuneArgs, kp: f64, ki: f64) -> anyhow::Result<()> {
    let Some(url) = &a.apply else {
        return Ok(());
    };
    let mut c = rovpilot::gcs_client::Client::connect(url)?;
    // The parameters hold single-precision values; round to what they can keep.
    let kp = c.set_param("YAW_KP", kp as f32)?;
    let ki = c.set_param("YAW_KI", ki as f32)?;
    eprintln!(
        "applied to system {} on {url}: YAW_KP {kp}, YAW_KI {ki} (echo confirmed)",
        c.sys_id
    );
    Ok(())
}

pub fn params(cmd: ParamsCmd) -> anyhow::Result<()> {
    match cmd {
        ParamsCmd::List { params } => {
            let store = param_file::load(&params)?;
            println!("| name | value | range | units | description |");
            println!("| --- | --- | --- | --- | --- |");
            for (d, v) in store.iter() {
                println!(
                    "| `{}` | {} | {} .. {} | {} | {} |",
                    d.name, v, d.min, d.max, d.units, d.description
                );
            }
        }
        ParamsCmd::Export { file, params } => {
            let store = param_file::load(&params)?;
            param_file::save(&store, &file)?;
            println!("wrote {} parameters to {}", store.len(), file.display());
        }
        ParamsCmd::Import { file, params } => {
            let mut store = param_file::load(&params)?;
            let text =
                std::fs::read_to_string(&file).with_context(|| file.display().to_string())?;
            let mut incoming = store.clone();
            let n = param_file::parse_into(&mut incoming, &text, &file)?;
            let changed = store
                .iter()
                .zip(incoming.iter())
                .filter(|(a, b)| a.1.to_bits() != b.1.to_bits())
                .count();
            store = incoming;
            param_file::save(&store, &params)?;
            println!(
                "imported {n} values from {} ({changed} changed) into {}",
                file.display(),
                params.display()
            );
        }
    }
    Ok(())
}
