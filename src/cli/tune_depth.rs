//! `rovpilot tune --axis depth` (binary only): a registry method on the
//! depth loop, its law printed as the vehicle's parameters with the
//! benchmark's figures and the loop's margins, and with `--apply URL` set on
//! a running vehicle (each echo checked).

use anyhow::{bail, Context};

use super::args_design::TuneArgs;
use rovpilot::control::depth::{PscGains, PscLimits};
use rovpilot::tune::depth::DepthProblem;
use rovpilot::tune::registry::{method, DesignSettings};
use rovpilot::tune::Progress;

pub fn tune_depth(a: TuneArgs) -> anyhow::Result<()> {
    let m = method(&a.method).context("--method")?;
    if a.runs > 1 {
        bail!("--runs repeats the heading's searches; on the depth loop use --seed");
    }
    let plant = rovpilot::workflow::identify_heave::load_plant(a.heave.as_deref())?;
    let settings = DesignSettings {
        overshoot_pct: a.overshoot.unwrap_or(5.0),
        settling_s: a.settling.unwrap_or(2.0),
        wn_rad_s: a.wn,
        r: a.r,
        pm_min_deg: a.pm_deg.unwrap_or(30.0),
        gm_min_db: a.gm_db.unwrap_or(6.0),
        sample_hz: a.sample_hz,
        depth_q: (a.q_depth, a.q_climb, a.q_depth_int),
        ..DesignSettings::default()
    };
    let problem = DepthProblem {
        plant,
        base: PscGains::default(),
        lim: PscLimits::from_pilot_cm(15.0, 15.0, 25.0),
        seed: a.seed,
        population: a.population as usize,
        iterations: a.iterations as usize,
    };
    let bar = indicatif::ProgressBar::new(problem.iterations as u64);
    let mut show = |p: &Progress| {
        bar.set_length(p.max_iterations as u64);
        bar.set_position(p.iteration as u64);
        bar.set_message(format!("best {:.3}", p.best_cost));
    };
    let t0 = std::time::Instant::now();
    let d = (m.depth)(&settings, &problem, &mut show)
        .with_context(|| format!("{} on the depth loop", m.name))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if a.json {
        let mut v = serde_json::to_value(&d)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("axis".into(), serde_json::json!("depth"));
            o.insert(
                "params".into(),
                serde_json::Value::Object(
                    d.params
                        .iter()
                        .map(|(n, v)| (n.to_string(), serde_json::json!(v)))
                        .collect(),
                ),
            );
            o.insert("wall_seconds".into(), serde_json::json!(wall));
        }
        println!("{v}");
    } else {
        println!(
            "{} on the depth loop (heave model {}):",
            m.name,
            a.heave
                .as_ref()
                .map_or("the defaults".to_string(), |p| p.display().to_string())
        );
        for line in &d.lines {
            println!("  {line}");
        }
        println!("  {}", d.linear.line());
        let f = &d.figures;
        println!(
            "  benchmark: overrun {:.4} m, bounce {:.4} m, hold {:.4} m, est err {:.4} m, effort rms {:.1} us, tv {:.0} us; cost {:.2} ({} flights, {wall:.2} s)",
            f.overrun_m, f.bounce_m, f.hold_dev_m, f.est_err_m, f.effort_rms_pwm, f.effort_tv_pwm, d.cost, d.evaluations
        );
        let params: Vec<String> = d
            .params
            .iter()
            .map(|(n, v)| format!("{n} {v:.4}"))
            .collect();
        println!("params: {}", params.join(", "));
    }
    if let Some(url) = &a.apply {
        let mut c = rovpilot::gcs_client::Client::connect(url)?;
        let mut set = Vec::new();
        for (n, v) in &d.params {
            let echo = c.set_param(n, *v as f32)?;
            set.push(format!("{n} {echo}"));
        }
        eprintln!(
            "applied to system {} on {url}: {} (echoes confirmed)",
            c.sys_id,
            set.join(", ")
        );
    }
    Ok(())
}
