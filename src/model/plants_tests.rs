//! Tests of the plant models against their analytic responses.
use super::*;

/// Step response of k / (s (s + c)).
fn ramp_step(t: f64, k: f64, c: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else {
        k / c * (t - (1.0 - (-c * t).exp()) / c)
    }
}

/// Response to a doublet: +a on [0, T), -a on [T, 2T), then 0.
fn doublet(t: f64, a: f64, period: f64, k: f64, c: f64) -> f64 {
    a * (ramp_step(t, k, c) - 2.0 * ramp_step(t - period, k, c) + ramp_step(t - 2.0 * period, k, c))
}

fn run(spec: &PlantSpec, dt: f64, secs: f64, u: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let mut p = spec.build(dt, 1).unwrap();
    let mut out = vec![(0.0, p.yaw_rad())];
    for k in 0..(secs / dt).round() as usize {
        p.step(u(k as f64 * dt));
        out.push(((k + 1) as f64 * dt, p.yaw_rad()));
    }
    out
}

#[test]
fn plants_by_name_and_by_coefficients() {
    assert_eq!("tf".parse::<Model>(), Ok(Model::Tf));
    assert_eq!(
        "tf:0.01394/1,2.08,0.4681".parse::<Model>(),
        Ok(Model::Custom(TransferFunction::paper_tf()))
    );
    for bad in ["nope", "tf:1/0", "tf:1,2,3/1,1", "tf:a/1,1", "tf:1"] {
        assert!(bad.parse::<Model>().is_err(), "{bad}");
    }
}

#[test]
fn first_principles_doublet_is_equation_17() {
    // With l = 0.10 m, the first-principles model is equation 17 up to the
    // printed digits; its own analytic response to 1e-9.
    let spec = PlantSpec {
        model: Model::FirstPrinciples,
        thruster_lag: Some(false),
        physical: Physical {
            arm_m: 0.10,
            ..Physical::default()
        },
        ..PlantSpec::default()
    };
    let tf = spec.transfer_function();
    let k = tf.num[0] / tf.den[0];
    let c = tf.den[1] / tf.den[0];
    assert!(
        (k - 0.0632).abs() < 5e-5 && (c - 17.37).abs() < 5e-3,
        "{k} {c}"
    );
    let (a, period) = (100.0, 2.0);
    let u = |t: f64| {
        if t < period {
            a
        } else if t < 2.0 * period {
            -a
        } else {
            0.0
        }
    };
    for (t, y) in run(&spec, 0.02, 8.0, u) {
        assert!((y - doublet(t, a, period, k, c)).abs() < 1e-9, "t {t}");
        let printed = doublet(t, a, period, 0.0632, 17.37);
        assert!(
            (y - printed).abs() <= 1e-3 * printed.abs().max(1e-3),
            "t {t}: {y} vs {printed}"
        );
    }
}

#[test]
fn tf_and_armax_match_their_analytic_step_responses() {
    for (model, tf) in [
        (Model::Tf, TransferFunction::paper_tf()),
        (Model::Armax, TransferFunction::paper_armax()),
    ] {
        let (b1, b0) = if tf.num.len() == 2 {
            (tf.num[0], tf.num[1])
        } else {
            (0.0, tf.num[0])
        };
        let (a1, a0) = (tf.den[1], tf.den[2]);
        let d = (a1 * a1 - 4.0 * a0).sqrt();
        let (p1, p2) = ((-a1 + d) / 2.0, (-a1 - d) / 2.0);
        let step = |t: f64| {
            b0 / a0
                + (b1 * p1 + b0) / (p1 * (p1 - p2)) * (p1 * t).exp()
                + (b1 * p2 + b0) / (p2 * (p2 - p1)) * (p2 * t).exp()
        };
        let spec = PlantSpec {
            model: model.clone(),
            ..PlantSpec::default()
        };
        for (t, y) in run(&spec, 0.02, 20.0, |_| 1.0) {
            assert!((y - step(t)).abs() < 1e-6, "{model:?} t {t}");
        }
    }
}

#[test]
fn inertia_tether_dead_zone_and_lag() {
    let base = PlantSpec::default();
    let heavy = PlantSpec {
        inertia_scale: 1.5,
        ..base.clone()
    };
    assert_eq!(heavy.transfer_function().den[0], 1.5);
    // A tether spring makes the steady state smaller.
    let tethered = PlantSpec {
        tether_pwm_per_rad: 10.0,
        ..base.clone()
    };
    let dc = |s: &PlantSpec| s.transfer_function().dc_gain();
    assert!(dc(&tethered) < dc(&base));
    // Inside the dead zone nothing moves.
    let dz = PlantSpec {
        dead_zone_pwm: 30.0,
        ..base.clone()
    };
    assert!(run(&dz, 0.02, 5.0, |_| 25.0).iter().all(|(_, y)| *y == 0.0));
    // The lag is on by default only for first-principles.
    assert!(!base.lag_on());
    assert!(PlantSpec {
        model: Model::FirstPrinciples,
        ..base.clone()
    }
    .lag_on());
    assert_eq!(
        PlantSpec {
            thruster_lag: Some(true),
            ..base
        }
        .transfer_function()
        .den
        .len(),
        4
    );
}

#[test]
fn quadratic_drag_reaches_its_analytic_terminal_rate() {
    // Iz r' = 2 l k_t u - c r|r|: at rest r = sqrt(2 l k_t u / c).
    let c = 3.0;
    let spec = PlantSpec {
        model: Model::FirstPrinciples,
        thruster_lag: Some(false),
        quadratic_drag: Some(c),
        ..PlantSpec::default()
    };
    let u = 50.0;
    let y = run(&spec, 0.02, 20.0, |_| u);
    let n = y.len();
    let rate = (y[n - 1].1 - y[n - 2].1) / 0.02;
    let p = Physical::default();
    let expected = (2.0 * p.arm_m * p.thrust_n_per_pwm * u / c).sqrt();
    assert!(
        (rate - expected).abs() < 1e-3 * expected,
        "{rate} vs {expected}"
    );
}

#[test]
fn armax_noise_is_coloured_seeded_and_off_for_other_models() {
    let spec = PlantSpec {
        model: Model::Armax,
        noise_sd_rad: 1e-3,
        ..PlantSpec::default()
    };
    let a = run(&spec, 0.02, 10.0, |_| 0.0);
    let b = run(&spec, 0.02, 10.0, |_| 0.0);
    assert_eq!(a, b, "same seed, same noise");
    assert!(a.iter().any(|(_, y)| y.abs() > 1e-4));
    // Lag-one autocorrelation of a coloured process is high.
    let v: Vec<f64> = a.iter().map(|p| p.1).collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let num: f64 = v.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    let den: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
    assert!(num / den > 0.5, "lag-1 autocorrelation {}", num / den);
    let tf = PlantSpec {
        noise_sd_rad: 1e-3,
        ..PlantSpec::default()
    };
    assert!(run(&tf, 0.02, 2.0, |_| 0.0).iter().all(|(_, y)| *y == 0.0));
}
