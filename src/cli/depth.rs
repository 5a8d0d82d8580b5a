//! `rovpilot analyze depth` (binary only): the depth benchmark's table,
//! offline on the heave model (the defaults or one identified from a dive)
//! and, with `--daemon`, through the whole daemon in lock-step SITL.

use anyhow::{bail, Context};

/// `analyze depth`: the depth benchmark's table.
pub fn depth(a: super::args_design::DepthArgs) -> anyhow::Result<()> {
    use rovpilot::control::depth::{PscGains, PscLimits};
    use rovpilot::control::depth_sim::{ardusub_gains, fly_law, search_on, Law};
    let lim = PscLimits::from_pilot_cm(15.0, 15.0, 25.0);
    let plant = rovpilot::workflow::identify_heave::load_plant(a.heave.as_deref())?;
    let mut rows: Vec<(String, PscGains)> = vec![
        ("ArduSub's defaults".into(), ardusub_gains()),
        ("rovpilot's defaults".into(), PscGains::default()),
    ];
    for spec in &a.psc {
        let (name, v) = spec
            .split_once('=')
            .with_context(|| format!("--psc `{spec}`: expected NAME=POS/VEL/ACCP/ACCI"))?;
        let n: Vec<f64> = v
            .split('/')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("--psc `{spec}`: the gains must be numbers"))?;
        if n.len() != 4 || n.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            bail!("--psc `{spec}`: expected four gains >= 0, POS/VEL/ACCP/ACCI");
        }
        rows.push((
            name.to_string(),
            PscGains {
                pos_p: n[0],
                vel_p: n[1],
                acc_p: n[2],
                acc_i: n[3],
                ..PscGains::default()
            },
        ));
    }
    let mut out: Vec<(String, Law, rovpilot::control::depth_sim::DepthFigures)> = rows
        .into_iter()
        .map(|(n, g)| {
            let f = fly_law(&plant, &Law::Psc(g), &lim, a.seed);
            (n, Law::Psc(g), f)
        })
        .collect();
    if a.search {
        let (g, f) = search_on(&plant, &lim, a.seed);
        out.push(("searched".into(), Law::Psc(g), f));
    }
    // The stacked LQI's depth row, with DEPTH_LQI_*'s defaults (the design
    // of tune::mimo's depth weights).
    let lqi = rovpilot::tune::mimo::default_depth_gains();
    let f = fly_law(&plant, &Law::Lqi(lqi), &lim, a.seed);
    out.push(("stacked LQI, depth row".into(), Law::Lqi(lqi), f));
    let daemon_rows = if a.daemon {
        let work =
            std::env::temp_dir().join(format!("rovpilot-depth-bench-{}", std::process::id()));
        let flights: Vec<(String, Law)> = out.iter().map(|(n, g, _)| (n.clone(), *g)).collect();
        let rows = rovpilot::benchmark::depth::run_all(&flights, a.seed, &work);
        let _ = std::fs::remove_dir_all(&work);
        rows?
    } else {
        Vec::new()
    };
    let coupled_rows = if a.coupled {
        let work =
            std::env::temp_dir().join(format!("rovpilot-coupled-bench-{}", std::process::id()));
        let laws: Vec<(String, Law)> = out.iter().map(|(n, g, _)| (n.clone(), *g)).collect();
        let rows = rovpilot::benchmark::coupled::run_all(&laws, a.seed, &work);
        let _ = std::fs::remove_dir_all(&work);
        rows?
    } else {
        Vec::new()
    };
    if a.json {
        let v: Vec<_> = out
            .iter()
            .map(|(n, g, f)| {
                serde_json::json!({
                    "name": n,
                    "gains": gains_json(g),
                    "figures": f,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "seed": a.seed,
                "heave": a.heave.as_ref().map(|p| p.display().to_string()),
                "inertia_kg": plant.spec.inertia_kg(),
                "trim_buoyancy_n": plant.trim_buoyancy_n,
                "controllers": v,
                "through_the_daemon": daemon_rows,
                "coupled": coupled_rows,
            })
        );
        return Ok(());
    }
    println!(
        "heave model: {} (inertia {:.2} kg, trimmed at {:+.2} N, drag {:.2} N s/m + {:.1} N s^2/m^2)",
        a.heave
            .as_ref()
            .map_or("the defaults".to_string(), |p| p.display().to_string()),
        plant.spec.inertia_kg(),
        plant.trim_buoyancy_n,
        plant.spec.drag_lin_n_s_m,
        plant.spec.drag_quad_n_s2_m2
    );
    println!(
        "{:<22} {:>16} {:>10} {:>9} {:>9} {:>10} {:>11} {:>11}",
        "controller",
        "POS/VEL/ACCP/ACCI",
        "overrun m",
        "bounce m",
        "hold m",
        "est err m",
        "effort rms",
        "effort tv"
    );
    for (n, g, f) in &out {
        println!(
            "{:<22} {:>16} {:>10.4} {:>9.4} {:>9.4} {:>10.4} {:>11.1} {:>11.0}",
            n,
            label(g),
            f.overrun_m,
            f.bounce_m,
            f.hold_dev_m,
            f.est_err_m,
            f.effort_rms_pwm,
            f.effort_tv_pwm
        );
    }
    if !daemon_rows.is_empty() {
        println!("\nthrough the daemon, lock-step SITL (the built-in board's heave model):");
        for (r, (_, g, _)) in daemon_rows.iter().zip(&out) {
            println!(
                "{:<22} {:>16} {:>10.4} {:>9.4} {:>9.4} {:>10.4} {:>11.1} {:>11.0}",
                r.name,
                label(g),
                r.figures.overrun_m,
                r.figures.bounce_m,
                r.figures.hold_dev_m,
                r.figures.est_err_m,
                r.figures.effort_rms_pwm,
                r.figures.effort_tv_pwm
            );
        }
    }
    if !coupled_rows.is_empty() {
        println!(
            "\ncoupled, through the daemon (surge steps at full stick, then yaw turns at half, in ALT_HOLD):"
        );
        println!(
            "{:<22} {:>16} {:>13} {:>13} {:>11} {:>11} {:>9} {:>9}",
            "controller",
            "gains",
            "heading max",
            "heading rms",
            "depth surge",
            "depth turn",
            "rear tv",
            "vert tv"
        );
        for (r, (_, g, _)) in coupled_rows.iter().zip(&out) {
            println!(
                "{:<22} {:>16} {:>9.3} deg {:>9.3} deg {:>9.4} m {:>9.4} m {:>9.0} {:>9.0}",
                r.name,
                label(g),
                r.surge_heading_max_deg,
                r.surge_heading_rms_deg,
                r.surge_depth_max_m,
                r.turns_depth_max_m,
                r.rear_tv_pwm,
                r.vertical_tv_pwm
            );
        }
    }
    Ok(())
}

/// A law's gains as the table shows them: the cascade's POS/VEL/ACCP/ACCI,
/// the LQI's P/D/I in us per m, m/s and m s.
fn label(law: &rovpilot::control::depth_sim::Law) -> String {
    use rovpilot::control::depth_sim::Law;
    match law {
        Law::Psc(g) => format!("{}/{}/{}/{}", g.pos_p, g.vel_p, g.acc_p, g.acc_i),
        Law::Lqi(k) => format!(
            "{:.0}/{:.0}/{:.0}",
            k.pos_pwm_m, k.vel_pwm_m_s, k.int_pwm_m_s
        ),
    }
}

fn gains_json(law: &rovpilot::control::depth_sim::Law) -> serde_json::Value {
    use rovpilot::control::depth_sim::Law;
    match law {
        Law::Psc(g) => {
            serde_json::json!({"pos_p": g.pos_p, "vel_p": g.vel_p, "acc_p": g.acc_p, "acc_i": g.acc_i})
        }
        Law::Lqi(k) => serde_json::to_value(k).unwrap_or_default(),
    }
}
