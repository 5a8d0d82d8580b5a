//! The depth cascade on the heave model, sensed perfectly, at the
//! vehicle's 50 Hz.

use super::*;
use crate::model::heave::{Heave, HeaveSpec, TRIM_BUOYANCY_N};

const DT: f64 = 0.02;

fn lim() -> PscLimits {
    PscLimits::from_pilot_cm(15.0, 15.0, 25.0)
}

/// Flies `secs` with the climb command `climb(t)` and buoyancy `b(t)`;
/// returns the depth every sample and the controller.
fn fly(
    g: &PscGains,
    start_m: f64,
    secs: f64,
    climb: impl Fn(f64) -> f64,
    b: impl Fn(f64) -> f64,
) -> (Vec<f64>, DepthController, Vec<f64>) {
    let mut h = Heave::new(HeaveSpec::default(), start_m);
    let mut c = DepthController::new(-start_m, 0.0, 0.0);
    let mut depth = Vec::new();
    let mut pwm = Vec::new();
    let mut u = 0.0;
    for i in 0..(secs / DT) as usize {
        let t = i as f64 * DT;
        h.step(u, b(t), 10.0, DT);
        c.set_climb_rate(climb(t), &lim(), DT);
        u = c.update(
            -h.depth_m(),
            -h.speed_down_m_s(),
            -h.accel_down_m_s2(),
            g,
            &lim(),
            DT,
        );
        depth.push(h.depth_m());
        pwm.push(u);
    }
    (depth, c, pwm)
}

fn max_dev(v: &[f64], around: f64) -> f64 {
    v.iter().map(|d| (d - around).abs()).fold(0.0, f64::max)
}

#[test]
fn holds_depth_against_its_trim_and_a_one_newton_change() {
    let g = PscGains::default();
    for b in [
        TRIM_BUOYANCY_N,
        TRIM_BUOYANCY_N + 1.0,
        TRIM_BUOYANCY_N - 1.0,
    ] {
        // The buoyancy changes 5 s in; the hold is judged from 20 s on.
        let (d, c, _) = fly(
            &g,
            2.0,
            40.0,
            |_| 0.0,
            |t| if t < 5.0 { TRIM_BUOYANCY_N } else { b },
        );
        let dev = max_dev(&d[1000..], 2.0);
        assert!(dev < 0.02, "buoyancy {b}: {dev} m");
        // The integrator carries the buoyancy: b N is b / 0.006 us beyond
        // the dead zone.
        let expect = -(b / 0.006 + 25.0 * b.signum());
        assert!(
            (c.integ_pwm() - expect).abs() < 10.0,
            "{} vs {expect}",
            c.integ_pwm()
        );
    }
}

#[test]
fn a_released_stick_stops_without_bounce() {
    let g = PscGains::default();
    // Down at full rate for 10 s, then released.
    let (d, _, _) = fly(
        &g,
        1.0,
        40.0,
        |t| if t < 10.0 { -0.15 } else { 0.0 },
        |_| TRIM_BUOYANCY_N,
    );
    let at_release = d[(10.0 / DT) as usize];
    let deepest = d.iter().cloned().fold(0.0, f64::max);
    let end = *d.last().unwrap();
    assert!(at_release > 2.3, "{at_release}");
    // It coasts on to its stopping point, and does not come back up.
    assert!(deepest - end < 0.01, "bounce {} m", deepest - end);
    assert!(
        deepest - at_release < 0.15,
        "overran {} m",
        deepest - at_release
    );
}

#[test]
fn sqrt_controller_and_pilot_rate_as_ardusub() {
    assert_eq!(sqrt_controller(0.1, 2.0, 1.0), 0.2);
    // Beyond the linear zone: the speed that stops in the distance.
    let v = sqrt_controller(2.0, 2.0, 1.0);
    assert!((v - (2.0f64 * (2.0 - 0.125)).sqrt()).abs() < 1e-12);
    assert_eq!(sqrt_controller(-0.1, 2.0, 0.0), -0.2);
    let l = PscLimits::from_pilot_cm(50.0, 0.0, 100.0);
    assert_eq!(l.speed_dn_m_s, 0.5, "0 down means the up speed");
    assert_eq!(pilot_climb_rate_m_s(0.05, 0.1, &l), 0.0);
    assert_eq!(pilot_climb_rate_m_s(1.0, 0.1, &l), 0.5);
    assert!((pilot_climb_rate_m_s(-0.55, 0.1, &l) + 0.25).abs() < 1e-12);
    assert_eq!(pilot_climb_rate_m_s(f64::NAN, 0.1, &l), 0.0);
}

#[test]
fn bad_input_gives_the_integrators_thrust_and_no_panic() {
    let mut c = DepthController::new(-1.0, 0.0, 100.0);
    let u = c.update(f64::NAN, 0.0, 0.0, &PscGains::default(), &lim(), DT);
    assert!((u - 100.0).abs() < 1e-9);
    c.set_climb_rate(f64::INFINITY, &lim(), DT);
    assert!(c.target_alt_m.is_finite());
}

/// Not a check: prints the hold and step figures over a grid of gains,
/// the search behind the defaults (`cargo test --lib gain_grid -- --ignored --nocapture`).
#[test]
#[ignore]
fn gain_grid() {
    for pos_p in [1.0, 1.5, 2.0, 3.0] {
        for vel_p in [5.0, 8.0] {
            for acc_p in [8.0, 10.0] {
                for acc_i in [3.0, 6.0] {
                    let g = PscGains {
                        pos_p,
                        vel_p,
                        acc_p,
                        acc_i,
                        ..Default::default()
                    };
                    let (d, _, u) =
                        fly(&g, 2.0, 40.0, |_| 0.0, |t| if t < 5.0 { 0.2 } else { 1.2 });
                    let hold = max_dev(&d[250..], 2.0);
                    let (s, _, _) = fly(
                        &g,
                        1.0,
                        40.0,
                        |t| if t < 10.0 { -0.15 } else { 0.0 },
                        |_| 0.2,
                    );
                    let deepest = s.iter().cloned().fold(0.0, f64::max);
                    let bounce = deepest - s.last().unwrap();
                    let osc = u[1500..]
                        .windows(2)
                        .map(|w| (w[1] - w[0]).abs())
                        .sum::<f64>();
                    println!(
                        "pos {pos_p} vel {vel_p} acc {acc_p}/{acc_i}: hold {hold:.4} bounce {bounce:.4} effort-var {osc:.1}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_stopping_distance_inverts_the_sqrt_controller() {
    for e in [0.01, 0.05, 0.1, 0.5, 2.0] {
        let v = sqrt_controller(e, 1.5, 0.25);
        assert!((stopping_distance_m(v, 1.5, 0.25) - e).abs() < 1e-9, "{e}");
    }
}

#[test]
fn a_saturated_dive_does_not_leave_the_target_behind() {
    // Floating at 1.2 N the thruster's 2.25 N dives slower than asked.
    let g = PscGains::default();
    let b = TRIM_BUOYANCY_N + 1.0;
    let (d, c, _) = fly(&g, 1.0, 20.0, |_| -0.15, |_| b);
    let depth = *d.last().unwrap();
    // The target stays within the leash (10 cm at the defaults), not the
    // metres a free-running target would be ahead after 20 s.
    let leash = stopping_distance_m(0.15, g.pos_p, lim().accel_m_s2);
    assert!((leash - 0.1).abs() < 0.01, "{leash}");
    let gap = -c.target_alt_m - depth;
    assert!(gap.abs() <= leash + 1e-9, "target {gap} m ahead");
}
