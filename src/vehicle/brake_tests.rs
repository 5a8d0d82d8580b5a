//! STABILIZE's stick release on the vehicle with the simulated board in
//! lock-step: the paper's PI with its brake (YAW_CTRL 0) and ArduSub's
//! cascade (YAW_CTRL 1), after a full-rate yaw.

use mavlink::dialects::ardupilotmega::*;

use super::hold_tests::Loop;
use crate::model::plants::PlantSpec;
use crate::sitl::board::BoardConfig;

/// Full yaw stick for 3 s in STABILIZE, released; the heading's largest
/// reversal after the release (as `criteria::releases` measures it), deg,
/// and the heading held 5 s later minus where the vehicle is, deg.
fn bounce_after_full_rate_yaw(l: &mut Loop) -> (f64, f64) {
    l.run_s(5.0);
    l.stick(0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(l.mode(0.0), MavResult::MAV_RESULT_ACCEPTED);
    for _ in 0..150 {
        l.stick(1000);
        l.step();
    }
    let (mut furthest, mut reversal) = (f64::NEG_INFINITY, 0.0f64);
    for _ in 0..250 {
        l.stick(0);
        l.step();
        let y = l.yaw().to_degrees();
        furthest = furthest.max(y);
        reversal = reversal.max(furthest - y);
    }
    let held = (l.v.hold.target_rad as f64).to_degrees();
    (
        reversal,
        crate::model::wrap_pi((held - l.yaw().to_degrees()).to_radians() as f32).to_degrees()
            as f64,
    )
}

#[test]
fn the_brake_stops_a_full_rate_yaw_without_bounce_back() {
    // The hardest case of the benchmark: ARMAX at +50 % inertia with the
    // tether and a dead zone (it bounced back 3.9 deg with YAW_BRK_P 600).
    for (model, inertia) in [
        (crate::model::plants::Model::Armax, 1.5),
        (crate::model::plants::Model::Tf, 1.5),
        (crate::model::plants::Model::Tf, 1.0),
    ] {
        let mut cfg = BoardConfig {
            plant: PlantSpec {
                model: model.clone(),
                inertia_scale: inertia,
                tether_pwm_per_rad: 20.0,
                dead_zone_pwm: 10.0,
                ..PlantSpec::default()
            },
            ..BoardConfig::default()
        };
        cfg.gyro_noise_rad_s = 0.0;
        let mut l = Loop::with_board(cfg);
        let (bounce, off) = bounce_after_full_rate_yaw(&mut l);
        assert!(
            bounce < 2.0,
            "{model:?} x{inertia}: bounced back {bounce:.2} deg"
        );
        assert!(
            off.abs() < 0.5,
            "{model:?} x{inertia}: {off:.2} deg off the heading held"
        );
        assert!(!l.v.hold.braking(), "the brake ends with a capture");
    }
}

#[test]
fn ardusubs_cascade_holds_in_stabilize_and_bounces_back_with_sub_defaults() {
    // YAW_CTRL 1 with ArduSub's Sub defaults scaled to PWM: it holds, and
    // it bounces back after a fast yaw (the complaint the brake answers).
    let mut l = Loop::with_board(BoardConfig {
        gyro_noise_rad_s: 0.0,
        ..BoardConfig::default()
    });
    let d = crate::control::ardusub_yaw::YawConfig::sub_defaults();
    for (n, v) in [
        ("YAW_CTRL", 1.0),
        ("ATC_RAT_YAW_P", d.rate_p_pwm),
        ("ATC_RAT_YAW_I", d.rate_i_pwm),
        ("ATC_RAT_YAW_IMAX", d.imax_pwm),
    ] {
        l.v.params.set(n, v).unwrap();
    }
    let (bounce, off) = bounce_after_full_rate_yaw(&mut l);
    assert!(bounce > 5.0, "bounced back only {bounce:.2} deg");
    // Sub defaults come back slowly (the benchmark's release settling: 7 s).
    assert!(
        off.abs() < 5.0,
        "{off:.2} deg off the captured heading after 5 s"
    );
    assert!(l.v.hold.ardusub.output_pwm().abs() < 100.0);
}
