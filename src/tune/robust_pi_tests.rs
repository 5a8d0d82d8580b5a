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
    let a = RobustConfig::default().assess(&PlantSpec::default(), 260.0, 70.0, 400.0);
    assert!(a.total_violation > 0.0);
    let nominal = a
        .violations
        .iter()
        .find(|v| v.requirement == "phase_margin_deg" && v.inertia_scale == 1.0)
        .expect("PM 49.6 deg at nominal inertia");
    assert!((nominal.value - 49.6).abs() < 0.1 && (nominal.by - 10.4).abs() < 0.1);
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
    assert!(a.lines.iter().any(|l| l.contains("feasible")));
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
        assert!(cfg.assess(p.plant(), kp, ki, 400.0).total_violation >= best.total_violation);
    }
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
