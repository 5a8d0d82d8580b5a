//! The design subcommands (binary only): `analyze` (a controller's figures
//! on a plant, its inertia sweep and disturbance rejection), `analyze
//! compare` (the paper's table 6 layout, from
//! [`rovpilot::workflow::compare`]) and `tune` (a table from
//! `--method` to a [`Tuner`] through the tuner registry, then one report, JSON and
//! `--apply` for all; the progress bar is an observer attached here).

use anyhow::{bail, Context};
use rovpilot::tune::{Cost, CostConfig, Outcome, Problem, Progress, TuneError, Tuner};

use super::args::{AnalyzeArgs, AnalyzeCmd, BenchmarkArgs, CompareArgs, CostArg, TuneArgs};

pub fn analyze(a: AnalyzeArgs) -> anyhow::Result<()> {
    use rovpilot::control::PiConfig;
    use rovpilot::tune::robust::{self, SimSettings, PAPER_INERTIA_SCALES};
    match a.cmd {
        Some(AnalyzeCmd::Compare(c)) => return compare(c),
        Some(AnalyzeCmd::Benchmark(b)) => return benchmark(b),
        Some(AnalyzeCmd::Depth(d)) => return super::depth::depth(d),
        None => {}
    }
    let plant = a.plant.spec()?;
    if !a.disturbance_test.is_finite() {
        bail!("--disturbance-test must be a finite number of PWM");
    }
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
    let tc = rovpilot::params::Param::YAW_INPUT_TC.def();
    if !(a.input_tc.is_finite() && (tc.min as f64..=tc.max as f64).contains(&a.input_tc)) {
        bail!(
            "--input-tc must be within {}..{} s (YAW_INPUT_TC's range), got {}",
            tc.min,
            tc.max,
            a.input_tc
        );
    }
    let cfg = PiConfig {
        kp: a.kp,
        ki: a.ki,
        imax_pwm: a.imax,
        limit_pwm: a.limit,
    };
    let sim = SimSettings {
        step_rad: a.step,
        dt_s: a.dt,
        horizon_s: a.horizon,
        input_tc_s: a.input_tc,
    };
    let m = sim.step(&plant, &cfg)?.metrics();
    let tf = plant.transfer_function();
    let an = rovpilot::tune::analyze(&tf, a.kp as f64, a.ki as f64);
    let sweep = robust::inertia_sweep(&plant, &cfg, &sim, &PAPER_INERTIA_SCALES)?;
    let rej = robust::disturbance_rejection(&plant, &cfg, &sim, a.disturbance_test)?;
    if a.json {
        // One flat object: the step figures and the loop analysis, then the
        // robustness studies.
        let mut v = serde_json::to_value(m)?;
        if let (Some(o), serde_json::Value::Object(extra)) =
            (v.as_object_mut(), serde_json::to_value(&an)?)
        {
            o.extend(extra);
            o.insert("input_tc_s".into(), a.input_tc.into());
            o.insert("inertia_sweep".into(), serde_json::to_value(&sweep)?);
            o.insert("disturbance".into(), serde_json::to_value(rej)?);
        }
        println!("{v}");
    } else {
        println!(
            "plant {:?}: linear part num {:?} den {:?}; kp {} ki {}; step {} rad",
            plant.model, tf.num, tf.den, a.kp, a.ki, a.step
        );
        if a.input_tc > 0.0 {
            println!(
                "  step shaped by 1/({0} s + 1)^2 (YAW_INPUT_TC {0}); the margins are the loop's",
                a.input_tc
            );
        } else {
            println!(
                "  step unshaped (the paper's loop; the vehicle's YAW_INPUT_TC {0} shapes a GUIDED step: --input-tc {0} to predict it)",
                tc.default
            );
        }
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
        println!("  inertia sweep (the paper's figures 15 and 21):");
        for p in &sweep {
            println!(
                "    x{:.1}: peak time {:.2} s, settling (2 %) {:.2} s, overshoot {:.1} %, peak effort {:.0} PWM",
                p.inertia_scale,
                p.metrics.tp_s,
                p.metrics.ts2_s,
                p.metrics.overshoot_pct,
                p.metrics.peak_effort_pwm
            );
        }
        println!(
            "  disturbance of {} PWM holding heading: peak error {:.4} rad at {:.2} s, back within 5 % of it after {}, final error {:.1e} rad",
            rej.disturbance_pwm,
            rej.peak_deviation_rad,
            rej.t_peak_s,
            rej.recovery5_s.map_or("never (horizon too short)".to_string(), |t| format!("{t:.2} s")),
            rej.final_error_rad
        );
    }
    Ok(())
}

/// `NAME=KP/KI`.
pub fn parse_pi(s: &str) -> anyhow::Result<rovpilot::tune::robust::Controller> {
    let bad = || anyhow::anyhow!("--pi {s}: expected NAME=KP/KI, e.g. GA=260/70");
    let (name, gains) = s.split_once('=').ok_or_else(bad)?;
    let (kp, ki) = gains.split_once('/').ok_or_else(bad)?;
    let (kp, ki): (f64, f64) = (kp.trim().parse()?, ki.trim().parse()?);
    if name.is_empty() || !(kp.is_finite() && ki.is_finite() && kp >= 0.0 && ki >= 0.0) {
        return Err(bad());
    }
    Ok(rovpilot::tune::robust::Controller::Pi {
        name: name.to_string(),
        kp,
        ki,
    })
}

fn compare(c: CompareArgs) -> anyhow::Result<()> {
    use rovpilot::workflow::compare::{compare, CompareSettings};
    let s = CompareSettings {
        plant: c.plant.spec()?,
        controllers: c.pi.iter().map(|s| parse_pi(s)).collect::<Result<_, _>>()?,
        paper_lqr: c.lqr,
        ..CompareSettings::default()
    };
    let cmp = compare(&s)?;
    if c.json {
        println!("{}", serde_json::to_value(&cmp)?);
    } else {
        print!("{}", cmp.table());
    }
    Ok(())
}

/// The tuner `--method` names, from the registry, with the settings the
/// command line gathers.
fn tuner(a: &TuneArgs) -> Result<Box<dyn Tuner>, TuneError> {
    use rovpilot::tune::registry::{build, DesignSettings};
    let settings = DesignSettings {
        overshoot_pct: a.overshoot.unwrap_or(20.0),
        settling_s: a.settling.unwrap_or(5.0),
        wn_rad_s: a.wn,
        kp_set: a.kp_set.clone(),
        q_yaw: a.q_yaw,
        q_rate: a.q_rate,
        r: a.r,
        pm_min_deg: a.pm_deg.unwrap_or(60.0),
        gm_min_db: a.gm_db.unwrap_or(10.0),
        sample_hz: a.sample_hz,
        depth_q: (a.q_depth, a.q_climb, a.q_depth_int),
    };
    build(&a.method, &settings)
}

pub fn tune(a: TuneArgs) -> anyhow::Result<()> {
    use rovpilot::model::plants::PlantSpec;
    if a.axis == super::args_design::TuneAxis::Depth {
        return super::tune_depth::tune_depth(a);
    }
    let tuner = tuner(&a).context("tune settings")?;
    let name = tuner.name();
    if !tuner.seeded() && a.runs > 1 {
        bail!("--runs repeats seeded searches (ga, mpa); {name} is a closed-form design");
    }
    let cost = CostConfig {
        cost: match a.cost {
            CostArg::Itae => Cost::Itae,
            CostArg::Ise => Cost::Ise,
            CostArg::Iae => Cost::Iae,
        },
        horizon_s: a.horizon,
        ..CostConfig::default()
    };
    let plant = PlantSpec {
        model: a.plant.clone(),
        ..PlantSpec::default()
    };
    let problem = Problem::new(plant, cost).context("--horizon")?;
    let t0 = std::time::Instant::now();
    // On a terminal only (indicatif hides it otherwise): a bar of the runs,
    // its message the current run's progress.
    let bar = indicatif::ProgressBar::new(a.runs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{} runs {{bar:30}} {{pos}}/{{len}} {{elapsed}} (eta {{eta}}) {{msg}}",
            name.to_uppercase()
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut show = |p: &Progress| {
        bar.set_message(format!(
            "iteration {}/{}, best {:.5}",
            p.iteration, p.max_iterations, p.best_cost
        ))
    };
    let mut runs: Vec<(u64, Outcome)> = Vec::new();
    for seed in a.seed..a.seed + a.runs as u64 {
        let o = tuner
            .tune(&problem, seed, &mut show)
            .with_context(|| format!("{name} on {:?}", a.plant))?;
        runs.push((seed, o));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let (_, best) = runs
        .iter()
        .min_by(|x, y| x.1.cost.total_cmp(&y.1.cost))
        .context("no run")?;
    let pi = best.gains.pi();
    if a.apply.is_some() && pi.is_none() {
        bail!("--apply sets YAW_KP and YAW_KI; the {name} design has no PI gains to apply");
    }
    if a.json {
        let list: Vec<_> = runs
            .iter()
            .map(|(seed, o)| {
                let mut r = serde_json::json!({
                    "seed": seed, "cost": o.cost, "evaluations": o.evaluations,
                    "iterations": o.iterations, "termination": o.termination,
                });
                if let (Some(m), serde_json::Value::Object(g)) =
                    (r.as_object_mut(), serde_json::to_value(&o.gains)?)
                {
                    m.extend(g);
                }
                Ok(r)
            })
            .collect::<anyhow::Result<_>>()?;
        let mut v = serde_json::to_value(best)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("method".into(), serde_json::json!(name));
            o.insert("runs".into(), serde_json::json!(list));
            o.insert("wall_seconds".into(), serde_json::json!(wall));
        }
        println!("{v}");
    } else {
        println!("{name} on {:?}:", a.plant);
        for line in &best.lines {
            println!("  {line}");
        }
        if tuner.seeded() {
            for (seed, o) in &runs {
                println!(
                    "  seed {seed:>4}: {}, cost {:.5} ({} evaluations, {} iterations, {})",
                    o.gains, o.cost, o.evaluations, o.iterations, o.termination
                );
            }
        }
        println!("best: {}, cost {:.5} ({wall:.2} s)", best.gains, best.cost);
    }
    if let Some((kp, ki)) = pi {
        apply(&a, kp, ki)?;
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

/// `analyze benchmark`: the table (or JSON) on stdout, the figure to a
/// file, the time taken on stderr.
fn benchmark(b: BenchmarkArgs) -> anyhow::Result<()> {
    use rovpilot::benchmark::{self, report, Settings};
    let mut models = Vec::new();
    for p in &b.plants {
        let m: rovpilot::model::plants::Model = p
            .parse()
            .map_err(|e: String| anyhow::anyhow!("--plants: {e}"))?;
        models.push(m);
    }
    if let Some(p) = &b.plot {
        if !matches!(p.extension().and_then(|e| e.to_str()), Some("svg" | "png")) {
            bail!("--plot {}: a plot is written as .svg or .png", p.display());
        }
    }
    let work_dir = std::env::temp_dir().join(format!("rovpilot-benchmark-{}", std::process::id()));
    // On a terminal only (indicatif draws nothing otherwise): the phase and
    // its flights.
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>22} {bar:30} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let shown = bar.clone();
    let progress = benchmark::Progress::new(move |phase, done, total| {
        shown.set_message(phase.to_string());
        shown.set_length(total as u64);
        shown.set_position(done as u64);
    });
    let set = Settings {
        models,
        inertia_scales: b.inertia.clone(),
        seed: b.seed,
        station_s: b.station_s,
        drift_s: b.drift_s,
        tune_candidates: b.tune,
        threads: b.threads,
        work_dir,
        progress,
    };
    let t0 = std::time::Instant::now();
    let res = benchmark::benchmark(&set).context("benchmark");
    bar.finish_and_clear();
    let res = res?;
    if b.json {
        println!("{}", report::json(&res));
    } else {
        print!("{}", report::markdown(&res));
    }
    if let Some(path) = &b.plot {
        report::plot(
            &res,
            path,
            &format!(
                "Heading hold on {} at nominal inertia",
                b.plants.first().map_or("tf", |p| p.as_str())
            ),
        )
        .with_context(|| format!("--plot {}", path.display()))?;
    }
    eprintln!(
        "benchmark: {} rows in {:.1} s on {} thread(s)",
        res.rows.len(),
        t0.elapsed().as_secs_f64(),
        set.threads
    );
    Ok(())
}
