use super::design::*;
use super::linear::*;
use crate::control::depth::PscGains;
use crate::control::depth_sim::{ardusub_gains, fly_law, Law, DT_S};
use crate::model::heave::HeaveSpec;
use crate::model::lti::TransferFunction;
use crate::tune::margins::margins;
use crate::tune::registry::{build, DesignSettings, TUNERS};
use crate::tune::{Custom, Problem, Quiet, TuneError};

fn small() -> DepthProblem {
    DepthProblem {
        population: 12,
        iterations: 12,
        ..DepthProblem::default()
    }
}

#[test]
fn a_loop_with_two_integrators_has_its_textbook_margins() {
    // L = (s + 1) / s^2: |L| = 1 at w^4 = w^2 + 1 (w = 1.272), phase
    // -180 + atan(w) = -128.2 deg: PM 51.8 deg, no -180 crossing above.
    let l = TransferFunction {
        num: vec![1.0, 1.0],
        den: vec![1.0, 0.0, 0.0],
    };
    let m = margins(&l);
    assert!((m.phase_margin_deg.unwrap() - 51.827).abs() < 0.01, "{m:?}");
    assert!(m.gain_margin_db.is_none(), "{m:?}");
}

#[test]
fn the_linear_loop_agrees_with_the_flight_on_which_gains_are_stable() {
    let spec = HeaveSpec::default();
    let ours = analyse(&spec, &Law::Psc(PscGains::default()), DT_S);
    assert!(ours.stable, "{ours:?}");
    // The acceleration loop's P too weak for its I: a 0.4 Hz mode grows in
    // the linear loop, and the flight shows it as a limit cycle (the hold
    // three times worse than ours).
    let weak = PscGains {
        acc_p: 1.0,
        acc_i: 4.5,
        ..PscGains::default()
    };
    let lin = analyse(&spec, &Law::Psc(weak), DT_S);
    assert!(
        !lin.stable && lin.phase_margin_deg.unwrap() < 0.0,
        "{lin:?}"
    );
    let p = DepthProblem::default();
    let f_weak = fly_law(&p.plant, &Law::Psc(weak), &p.lim, 1);
    let f_ours = fly_law(&p.plant, &Law::Psc(PscGains::default()), &p.lim, 1);
    assert!(
        f_weak.hold_dev_m > 2.0 * f_ours.hold_dev_m,
        "{f_weak:?} {f_ours:?}"
    );
    // ArduSub's BlueROV2 gains: stable, slow, 10 deg of phase margin.
    let theirs = analyse(&spec, &Law::Psc(ardusub_gains()), DT_S);
    assert!(
        theirs.stable && theirs.phase_margin_deg.unwrap() < 15.0,
        "{theirs:?}"
    );
    // The sampler's delay only takes phase away.
    for l in [&ours, &theirs] {
        assert!(l.sampled_phase_margin_deg.unwrap() < l.phase_margin_deg.unwrap());
    }
}

#[test]
fn every_method_designs_the_depth_loop_and_the_searches_hold_within_5_cm() {
    let s = DesignSettings {
        overshoot_pct: 5.0,
        settling_s: 2.0,
        pm_min_deg: 30.0,
        gm_min_db: 6.0,
        ..DesignSettings::default()
    };
    let p = small();
    for m in TUNERS {
        let d = (m.depth)(&s, &p, &mut Quiet).unwrap();
        println!(
            "{:<10} {:?}\n           hold {:.4} bounce {:.4} overrun {:.4} tv {:.0} cost {:.1}; {}",
            m.name,
            d.params,
            d.figures.hold_dev_m,
            d.figures.bounce_m,
            d.figures.overrun_m,
            d.figures.effort_tv_pwm,
            d.cost,
            d.linear.line()
        );
        assert_eq!(d.method, m.name);
        assert!(d.linear.stable, "{}: {:?}", m.name, d.linear);
        assert!(d.figures.hold_dev_m < 0.1, "{}: {:?}", m.name, d.figures);
        if matches!(m.name, "ga" | "mpa" | "robust") {
            assert!(
                d.figures.hold_dev_m <= HOLD_MAX_M && d.figures.bounce_m <= BOUNCE_MAX_M,
                "{}: {:?}",
                m.name,
                d.figures
            );
            assert!(d.evaluations > 20, "{}", d.evaluations);
            assert!(d.linear.sampled_phase_margin_deg.unwrap() >= SEARCH_PM_MIN_DEG);
        }
    }
}

#[test]
fn the_searches_are_seeded_and_beat_their_starting_point() {
    let s = DesignSettings::default();
    let p = small();
    let a = ga(&s, &p, &mut Quiet).unwrap();
    assert_eq!(ga(&s, &p, &mut Quiet).unwrap(), a, "same seed, same design");
    let start = fly_law(&p.plant, &Law::Psc(p.base), &p.lim, p.seed);
    assert!(
        a.cost <= design_cost(&start),
        "{} vs {}",
        a.cost,
        design_cost(&start)
    );
    let other = ga(&s, &DepthProblem { seed: 2, ..small() }, &mut Quiet).unwrap();
    assert_ne!(other.params, a.params);
}

#[test]
fn root_locus_places_the_outer_pair_and_lqr_gives_the_lqi_defaults() {
    let s = DesignSettings {
        overshoot_pct: 5.0,
        settling_s: 2.0,
        ..DesignSettings::default()
    };
    let d = root_locus(&s, &DepthProblem::default(), &mut Quiet).unwrap();
    let Law::Psc(g) = d.law else {
        panic!("{:?}", d.law)
    };
    // s^2 + Kv s + Kv Kp = s^2 + 2 zeta wn s + wn^2.
    let zeta = crate::tune::root_locus::zeta_for_overshoot(5.0);
    let wn = crate::tune::root_locus::wn_for_settling(zeta, 2.0);
    assert!((g.vel_p - 2.0 * zeta * wn).abs() < 1e-9 && (g.vel_p * g.pos_p - wn * wn).abs() < 1e-9);
    // With the acceleration loop made fast (stiff, unfiltered), the full
    // loop's pair comes to the target.
    let fast = PscGains {
        acc_p: 200.0,
        acc_i: 0.0,
        acc_filt_hz: 0.0,
        ..g
    };
    let lin = analyse(&HeaveSpec::default(), &Law::Psc(fast), DT_S);
    let target = (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    let near = lin
        .poles
        .iter()
        .map(|q| (q.0 - target.0).hypot(q.1.abs() - target.1))
        .fold(f64::INFINITY, f64::min);
    assert!(near < 0.1 * wn, "{:?} vs {target:?}", lin.poles);
    let l = lqr(
        &DesignSettings::default(),
        &DepthProblem::default(),
        &mut Quiet,
    )
    .unwrap();
    let k = crate::tune::mimo::default_depth_gains();
    assert_eq!(l.law, Law::Lqi(k));
    assert_eq!(l.params[0], ("DEPTH_CTRL", 1.0));
}

#[test]
fn the_robust_design_keeps_its_margins_at_every_inertia_or_says_it_missed() {
    let s = DesignSettings {
        pm_min_deg: 30.0,
        gm_min_db: 6.0,
        ..DesignSettings::default()
    };
    let d = robust(&s, &small(), &mut Quiet).unwrap();
    let Law::Psc(g) = d.law else { panic!() };
    for k in INERTIA_SCALES {
        let mut spec = HeaveSpec::default();
        spec.mass_kg *= k;
        spec.added_mass_kg *= k;
        let lin = analyse(&spec, &Law::Psc(g), DT_S);
        assert!(
            lin.sampled_phase_margin_deg.unwrap() >= 30.0,
            "x{k}: {lin:?}"
        );
        assert!(
            lin.sampled_gain_margin_db.unwrap_or(f64::INFINITY) >= 6.0,
            "x{k}: {lin:?}"
        );
    }
    assert!(d.lines.iter().any(|l| l.contains("met")), "{:?}", d.lines);
    // 80 deg cannot be had: the design says so.
    let strict = DesignSettings {
        pm_min_deg: 80.0,
        ..s
    };
    let d = robust(&strict, &small(), &mut Quiet).unwrap();
    assert!(
        d.lines.iter().any(|l| l.contains("MISSED")),
        "{:?}",
        d.lines
    );
}

#[test]
fn bad_settings_are_refused_and_the_headings_analytic_tuners_refuse_a_custom_cost() {
    let bad = DesignSettings {
        overshoot_pct: 0.0,
        ..DesignSettings::default()
    };
    assert!(root_locus(&bad, &DepthProblem::default(), &mut Quiet).is_err());
    let bad = DesignSettings {
        depth_q: (1.0, -1.0, 1.0),
        ..DesignSettings::default()
    };
    assert!(lqr(&bad, &DepthProblem::default(), &mut Quiet).is_err());
    let tiny = DepthProblem {
        population: 2,
        ..DepthProblem::default()
    };
    assert!(ga(&DesignSettings::default(), &tiny, &mut Quiet).is_err());
    let f = |_: f64, _: f64| 1.0;
    let p = Problem::custom(Custom {
        name: "depth benchmark",
        cost: &f,
    });
    for name in ["root-locus", "lqr", "robust"] {
        let t = build(name, &DesignSettings::default()).unwrap();
        assert!(
            matches!(
                t.tune(&p, 1, &mut Quiet),
                Err(TuneError::CustomUnsupported(..))
            ),
            "{name}"
        );
    }
}
