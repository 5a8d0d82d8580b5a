//! Identification on data whose truth is known: the paper's models simulated
//! with a seeded doublet / PRBS input and (coloured) noise.

use super::*;
use crate::model::plants::{Model, PlantSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A PRBS-like input (hold 1 s, amplitude 60 PWM) through `spec`, sampled
/// at 50 Hz, with the plant's own (seeded) noise.
fn record(spec: &PlantSpec, seconds: f64, seed: u64) -> Record {
    record_hold(spec, seconds, seed, 50)
}

fn record_hold(spec: &PlantSpec, seconds: f64, seed: u64, hold: usize) -> Record {
    let dt = 0.02;
    let mut p = spec.build(dt, seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = (seconds / dt) as usize;
    let mut u = 60.0;
    let (mut us, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        if k % hold == 0 && rng.random::<bool>() {
            u = -u;
        }
        ys.push(p.yaw_rad());
        us.push(u);
        p.step(u);
    }
    Record {
        dt_s: dt,
        u_pwm: us,
        yaw_rad: ys,
    }
}

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

fn poles_close(id: &Identified, truth: &TransferFunction, rel: f64) -> bool {
    let t: Vec<_> = crate::model::poly::roots(&truth.den);
    id.poles.len() == t.len()
        && id
            .poles
            .iter()
            .zip(&t)
            .all(|(a, b)| ((a.0 - b.re).powi(2) + (a.1 - b.im).powi(2)).sqrt() <= rel * b.norm())
}

#[test]
fn tf_model_recovers_equation_18_without_noise() {
    let spec = PlantSpec::default();
    let rec = record(&spec, 300.0, 1);
    let id = identify(&rec, Kind::Tf, &Options::default()).unwrap();
    let truth = spec.transfer_function();
    assert!(
        poles_close(&id, &truth, 1e-3),
        "{:?} vs {truth:?}",
        id.poles
    );
    assert!(close(id.dc_gain, truth.dc_gain(), 1e-3), "{}", id.dc_gain);
    assert!(id.fit_pct > 99.0, "{}", id.fit_pct);
}

#[test]
fn armax_passes_the_residual_tests_where_the_plain_tf_fails() {
    // Equation 20 with its coloured output noise, and a tether spring.
    let spec = PlantSpec {
        model: Model::Armax,
        noise_sd_rad: 0.0005,
        tether_pwm_per_rad: 5.0,
        ..PlantSpec::default()
    };
    let truth = spec.transfer_function();
    for seed in [1, 2, 3] {
        let rec = record(&spec, 600.0, seed);
        let opts = Options {
            nb: 2,
            ..Options::default()
        };
        let ax = identify(&rec, Kind::Armax, &opts).unwrap();
        assert!(
            poles_close(&ax, &truth, 0.05),
            "{:?} vs {truth:?}",
            ax.poles
        );
        assert!(
            close(ax.dc_gain, truth.dc_gain(), 0.05),
            "{} vs {}",
            ax.dc_gain,
            truth.dc_gain()
        );
        assert!(ax.acf_pass && ax.ccf_pass, "{:?}", ax.residuals);
        assert!(
            (ax.discrete_c[1] + 0.5).abs() < 0.05,
            "C {:?}",
            ax.discrete_c
        );
        // The plain transfer function leaves the coloured noise in its
        // residuals: the autocorrelation test fails, as in the paper.
        let tf = identify(&rec, Kind::Tf, &Options::default()).unwrap();
        assert!(!tf.acf_pass, "{:?}", tf.residuals.acf_q);
        assert!(tf.fit_pct > 70.0 && ax.fit_pct > 70.0);
    }
    // Every model string is a plant the other commands take.
}

#[test]
fn model_strings_are_plants_the_other_commands_take() {
    let rec = record(&PlantSpec::default(), 120.0, 1);
    let id = identify(&rec, Kind::Arx, &Options::default()).unwrap();
    let m: Model = id.plant.parse().unwrap();
    let Model::Custom(tf) = m else {
        panic!("{}", id.plant)
    };
    assert!((tf.dc_gain() - id.dc_gain).abs() < 1e-6 * id.dc_gain.abs());
}

#[test]
fn refuses_bad_orders_and_flat_input() {
    let rec = record(&PlantSpec::default(), 30.0, 1);
    let bad = Options {
        nb: 3,
        ..Options::default()
    };
    assert!(matches!(
        identify(&rec, Kind::Arx, &bad),
        Err(IdentError::Orders(_))
    ));
    let flat = Record {
        dt_s: 0.02,
        u_pwm: vec![0.0; 1000],
        yaw_rad: vec![0.0; 1000],
    };
    assert!(identify(&flat, Kind::Arx, &Options::default()).is_err());
}
