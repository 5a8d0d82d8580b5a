//! Unit tests of the robust PI tuner (`robust_pi.rs`).

use super::*;
use crate::model::plants::Model;
use crate::tune::{CostConfig, Quiet};

fn problem(model: Model) -> Problem<'static> {
    let plant = PlantSpec {
        model,
        ..PlantSpec::default()
    };
    Problem::new(plant, CostConfig::default()).unwrap()
}

/// A small search, for speed.
fn small() -> RobustConfig {
    RobustConfig {
        grid_points: 6,
        refine_iterations: 8,
        ..RobustConfig::default()
    }
}

#[test]
fn bad_settings_are_refused_by_name() {
    for (cfg, name) in [
        (
            RobustConfig {
                pm_min_deg: 200.0,
                ..small()
            },
            "pm_deg",
        ),
        (
            RobustConfig {
                gm_min_db: -1.0,
                ..small()
            },
            "gm_db",
        ),
        (
            RobustConfig {
                inertia_scales: vec![],
                ..small()
            },
            "inertia_scales",
        ),
        (
            RobustConfig {
                grid_points: 1,
                ..small()
            },
            "grid_points",
        ),
    ] {
        let e = RobustPi::new(cfg).unwrap_err();
        assert!(e.to_string().starts_with(name), "{e}");
    }
}

#[test]
fn the_papers_ga_gains_miss_the_60_deg_margin_and_say_where() {
    let pm_at_nominal = |cfg: &RobustConfig| {
        let a = cfg.assess(&PlantSpec::default(), 260.0, 70.0, 400.0);
        assert!(a.total_violation > 0.0 && a.margin_violation > 0.0);
        a.violations
            .iter()
            .find(|v| v.requirement == "phase_margin_deg" && v.inertia_scale == 1.0)
            .map(|v| (v.value, v.by))
            .expect("a PM shortfall at nominal inertia")
    };
    // The continuous loop: table 7's loop gain, 49.6 deg.
    let continuous = RobustConfig {
        sample_period_s: 0.0,
        ..RobustConfig::default()
    };
    let (pm, by) = pm_at_nominal(&continuous);
    assert!(
        (pm - 49.6).abs() < 0.1 && (by - 10.4).abs() < 0.1,
        "{pm} {by}"
    );
    // As it runs at 50 Hz the hold's half period takes about wc dt / 2
    // more: the margin is less, and the shortfall more.
    let (pm_s, by_s) = pm_at_nominal(&RobustConfig::default());
    assert!(pm_s < pm - 0.5 && pm_s > pm - 5.0, "{pm_s} against {pm}");
    assert!((by_s - (60.0 - pm_s)).abs() < 1e-9);
    // Relaxed to what 260/70 achieves, nothing is missed on the margins.
    let easy = RobustConfig {
        pm_min_deg: 30.0,
        overshoot_max_pct: 50.0,
        settling2_max_s: 30.0,
        ..RobustConfig::default()
    };
    let a = easy.assess(&PlantSpec::default(), 260.0, 70.0, 400.0);
    assert!(a.violations.is_empty(), "{:?}", a.violations);
    assert_eq!(a.points.len(), 5);
}

#[test]
fn the_search_is_deterministic_and_reports_feasibility_in_its_figures() {
    let t = RobustPi::new(small()).unwrap();
    let p = problem(Model::Tf);
    let a = t.tune(&p, 1, &mut Quiet).unwrap();
    let b = t.tune(&p, 99, &mut Quiet).unwrap();
    assert_eq!(a, b, "a grid and pattern search: the seed does not matter");
    let feasible = a.figures["feasible"].as_bool().unwrap();
    let n = a.figures["violations"].as_array().unwrap().len();
    assert_eq!(feasible, n == 0);
    assert_eq!(a.figures["inertia"].as_array().unwrap().len(), 5);
    assert_eq!(
        a.figures["margins_met"].as_bool().unwrap(),
        !a.figures["violations"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v["requirement"].as_str().unwrap().contains("margin"))
    );
    assert!(
        a.lines
            .iter()
            .any(|l| l.contains("feasible") || l.contains("margins met")),
        "{:?}",
        a.lines
    );
    // The returned gains are no worse (violation, then cost) than the grid's
    // corners.
    let cfg = small();
    let best = cfg.assess(
        p.plant(),
        a.gains.pi().unwrap().0,
        a.gains.pi().unwrap().1,
        400.0,
    );
    for (kp, ki) in [(10.0, 1.0), (600.0, 300.0), (10.0, 300.0), (600.0, 1.0)] {
        let c = cfg.assess(p.plant(), kp, ki, 400.0);
        assert!(
            c.margin_violation > best.margin_violation
                || (c.margin_violation == best.margin_violation
                    && c.total_violation >= best.total_violation),
            "({kp}, {ki}) beats the result"
        );
    }
}

#[test]
fn the_margins_are_hard_and_the_time_requirements_said_where_missed() {
    // The default search on equation 18: the sampled loop's margins hold
    // at every inertia, and what cannot be met with them is named.
    let o = RobustPi::new(RobustConfig::default())
        .unwrap()
        .tune(&problem(Model::Tf), 1, &mut Quiet)
        .unwrap();
    assert_eq!(o.figures["margins_met"], true, "{:?}", o.lines);
    for p in o.figures["inertia"].as_array().unwrap() {
        assert!(
            p["phase_margin_deg"].as_f64().unwrap() >= 60.0 - 1e-6,
            "{p}"
        );
        assert!(
            p["gain_margin_db"].as_f64().is_none_or(|g| g >= 10.0),
            "{p}"
        );
    }
    for v in o.figures["violations"].as_array().unwrap() {
        let r = v["requirement"].as_str().unwrap();
        assert!(
            ["overshoot_pct", "settling2_s", "peak_s"].contains(&r),
            "{v}"
        );
        assert!(v["by"].as_f64().unwrap() > 0.0, "{v}");
    }
    assert!(o
        .lines
        .iter()
        .any(|l| l.contains("margins met at every inertia")));
}

#[test]
fn relaxed_requirements_are_met_with_the_least_cost() {
    let cfg = RobustConfig {
        pm_min_deg: 45.0,
        overshoot_max_pct: 30.0,
        settling2_max_s: 8.0,
        peak_max_s: 4.0,
        ..small()
    };
    let o = RobustPi::new(cfg)
        .unwrap()
        .tune(&problem(Model::Tf), 1, &mut Quiet)
        .unwrap();
    assert_eq!(o.figures["feasible"], true, "{:?}", o.lines);
    assert!(o.cost.is_finite() && o.cost < 2.0, "{}", o.cost);
}
