//! ArduSub's AltitudeHold autotest (Tools/autotest/ardusub.py), scaled to
//! this vehicle and flown in lock-step with the simulated board, its
//! sensors noisy: dive on the stick to 2 m and 4 m, climb to 1 m, each held
//! for 10 s; under +-1 N of buoyancy change; through a full yaw turn; and
//! SURFACE from depth. Figures: `cargo test --lib vehicle::depth_tests -- --nocapture`.

use mavlink::dialects::ardupilotmega::*;

use super::hold_tests::Loop;
use super::modes::Mode;
use crate::model::heave::TRIM_BUOYANCY_N;

/// The sticks: yaw `r` (-1000..1000) and throttle `z` (0..1000, 500 centre).
fn sticks(l: &mut Loop, r: i16, z: u16) {
    l.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        r,
        z: z as i16,
        ..Default::default()
    }));
}

fn true_depth(l: &Loop) -> f64 {
    l.board.water().depth_m()
}

fn est_depth(l: &Loop) -> f64 {
    l.v.depth_status(l.now_us)
        .estimate
        .map_or(f64::NAN, |e| e.depth_m())
}

/// One step with the sticks held (the pilot's input stays fresh).
fn step_with(l: &mut Loop, r: i16, z: u16) {
    sticks(l, r, z);
    l.step();
}

/// Figures of one held depth.
#[derive(Debug)]
struct Held {
    captured_m: f64,
    hold_dev_m: f64,
    est_err_m: f64,
}

/// Drives on the stick until the estimate passes `depth_m`, releases it,
/// lets the capture settle for 2 s and holds for 10 s with the yaw stick
/// at `r` (0: still).
fn go_and_hold(l: &mut Loop, depth_m: f64, r: i16) -> Held {
    let down = depth_m > est_depth(l);
    let z = if down { 0 } else { 1000 };
    for _ in 0..(120 * 50) {
        if (est_depth(l) >= depth_m) == down {
            break;
        }
        step_with(l, 0, z);
    }
    assert_eq!((est_depth(l) >= depth_m), down, "never reached {depth_m} m");
    for _ in 0..(2 * 50) {
        step_with(l, 0, 500);
    }
    let captured_m = true_depth(l);
    let (mut hold_dev_m, mut est_err_m) = (0.0f64, 0.0f64);
    for _ in 0..(10 * 50) {
        step_with(l, r, 500);
        hold_dev_m = hold_dev_m.max((true_depth(l) - captured_m).abs());
        est_err_m = est_err_m.max((est_depth(l) - true_depth(l)).abs());
    }
    assert_eq!(l.v.mode(), Mode::ALT_HOLD);
    Held {
        captured_m,
        hold_dev_m,
        est_err_m,
    }
}

/// Armed in ALT_HOLD at the surface, with the simulated buoyancy `b_n`.
fn ready(b_n: f32) -> Loop {
    let mut l = Loop::new(true);
    l.set_param("SIM_BUOYANCY", b_n);
    l.run_s(2.0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    sticks(&mut l, 0, 500);
    assert_eq!(
        l.mode(2.0),
        MavResult::MAV_RESULT_ACCEPTED,
        "{:?}",
        l.texts()
    );
    l
}

fn check(label: &str, h: &Held) {
    println!(
        "{label}: captured at {:.3} m, held within {:.4} m, estimate within {:.4} m",
        h.captured_m, h.hold_dev_m, h.est_err_m
    );
    assert!(h.hold_dev_m < 0.05, "{label}: {h:?}");
    assert!(h.est_err_m < 0.05, "{label}: {h:?}");
}

#[test]
fn altitude_hold_dives_holds_and_climbs_as_ardusubs_autotest() {
    for (b, name) in [
        (TRIM_BUOYANCY_N, "trim"),
        (TRIM_BUOYANCY_N + 1.0, "+1 N"),
        (TRIM_BUOYANCY_N - 1.0, "-1 N"),
    ] {
        let mut l = ready(b as f32);
        for target in [2.0, 4.0, 1.0] {
            let h = go_and_hold(&mut l, target, 0);
            check(&format!("{name}, {target} m"), &h);
            // A released stick stops within its stopping distance.
            assert!((h.captured_m - target).abs() < 0.15, "{h:?}");
        }
    }
}

#[test]
fn altitude_hold_keeps_depth_through_a_full_yaw_turn() {
    let mut l = ready(TRIM_BUOYANCY_N as f32);
    go_and_hold(&mut l, 2.0, 0);
    let start_yaw = l.yaw();
    let captured = true_depth(&l);
    let mut dev = 0.0f64;
    // The yaw stick at full until a whole turn is made.
    for _ in 0..(60 * 50) {
        if (l.yaw() - start_yaw).abs() >= std::f64::consts::TAU {
            break;
        }
        step_with(&mut l, 1000, 500);
        dev = dev.max((true_depth(&l) - captured).abs());
    }
    assert!(
        (l.yaw() - start_yaw).abs() >= std::f64::consts::TAU,
        "no full turn"
    );
    let after = go_and_hold(&mut l, 2.0, 0);
    println!("full turn: depth within {dev:.4} m during it");
    check("after a full turn", &after);
    assert!(dev < 0.05, "{dev}");
}

#[test]
fn surface_climbs_to_the_surface_and_stays() {
    let mut l = ready(TRIM_BUOYANCY_N as f32);
    go_and_hold(&mut l, 3.0, 0);
    assert_eq!(l.mode(9.0), MavResult::MAV_RESULT_ACCEPTED);
    let mut secs = 0.0;
    while l.v.mode() == Mode::SURFACE && secs < 60.0 {
        step_with(&mut l, 0, 500);
        secs += 0.02;
    }
    println!(
        "SURFACE: from 3 m in {secs:.1} s, then {}",
        l.v.mode().name()
    );
    assert_eq!(l.v.mode(), Mode::ALT_HOLD, "{:?}", l.texts());
    for _ in 0..(10 * 50) {
        step_with(&mut l, 0, 500);
    }
    // ALT_HOLD holds it at SURFACE_DEPTH (10 cm) or above.
    assert!(true_depth(&l) < 0.15, "{}", true_depth(&l));
}

#[test]
fn alt_hold_is_refused_without_a_depth_sensor_and_baro_calibration_zeroes() {
    let mut l = Loop::with_board(crate::sitl::board::BoardConfig {
        depth_sensor: false,
        ..Default::default()
    });
    l.run_s(1.0);
    assert_eq!(l.mode(2.0), MavResult::MAV_RESULT_TEMPORARILY_REJECTED);
    assert!(l
        .texts()
        .iter()
        .any(|t| t.contains("Depth sensor is not connected.")));
    assert_eq!(l.v.mode(), Mode::MANUAL);
    let cal = [0.0, 0.0, 1.0, 0.0];
    assert_eq!(
        l.command(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, cal),
        MavResult::MAV_RESULT_FAILED
    );

    // With one: zeroed at 1 m (disarmed), depth reads from there.
    let mut l = Loop::with_board(crate::sitl::board::BoardConfig {
        initial_depth_m: 1.0,
        ..Default::default()
    });
    l.set_param("SIM_BUOYANCY", 0.0);
    l.run_s(1.0);
    assert!(
        (est_depth(&l) - 0.0).abs() < 0.01,
        "zeroed where it started"
    );
    assert_eq!(
        l.command(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, cal),
        MavResult::MAV_RESULT_ACCEPTED
    );
    l.run_s(1.0);
    assert!(l
        .texts()
        .iter()
        .any(|t| t == "Barometer calibration complete"));
    let g = l.v.params().value(crate::params::Param::BARO1_GND_PRESS) as f64;
    assert!((g - (101_325.0 + 9806.65)).abs() < 20.0, "{g}");
    // Armed, the calibration is refused.
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, cal),
        MavResult::MAV_RESULT_FAILED
    );
}

#[test]
fn depth_reaches_every_report() {
    let mut l = ready(TRIM_BUOYANCY_N as f32);
    go_and_hold(&mut l, 1.0, 0);
    let truth = true_depth(&l);
    let last = |pick: &dyn Fn(&MavMessage) -> Option<f64>| {
        l.seen
            .iter()
            .rev()
            .find_map(|(_, m)| pick(m))
            .expect("sent")
    };
    let ahrs2 = last(&|m| match m {
        MavMessage::AHRS2(a) => Some(-a.altitude as f64),
        _ => None,
    });
    let vfr = last(&|m| match m {
        MavMessage::VFR_HUD(v) => Some(-v.alt as f64),
        _ => None,
    });
    let gpi = last(&|m| match m {
        MavMessage::GLOBAL_POSITION_INT(g) => Some(-g.relative_alt as f64 / 1000.0),
        _ => None,
    });
    let press = last(&|m| match m {
        MavMessage::SCALED_PRESSURE2(p) => Some((p.press_abs as f64 * 100.0 - 101_325.0) / 9806.65),
        _ => None,
    });
    for (name, d) in [
        ("AHRS2", ahrs2),
        ("VFR_HUD", vfr),
        ("GLOBAL_POSITION_INT", gpi),
        ("SCALED_PRESSURE2", press),
    ] {
        assert!((d - truth).abs() < 0.05, "{name}: {d} vs {truth}");
    }
}

#[test]
fn the_lqi_defaults_are_the_designs_gains_and_alt_hold_flies_on_them() {
    use crate::params::Param;
    let k = crate::tune::mimo::default_depth_gains();
    let p = crate::params::ParamStore::default();
    for (param, want) in [
        (Param::DEPTH_LQI_P, k.pos_pwm_m),
        (Param::DEPTH_LQI_D, k.vel_pwm_m_s),
        (Param::DEPTH_LQI_I, k.int_pwm_m_s),
    ] {
        let got = p.value(param) as f64;
        assert!(
            (got / want - 1.0).abs() < 0.01,
            "{param:?} {got} vs the design's {want}"
        );
    }
    // ArduSub's AltitudeHold, scaled, on DEPTH_CTRL 1: a dive to 2 m held
    // within 5 cm, under +1 N too.
    for b in [0.2f32, 1.2] {
        let mut l = ready(b);
        l.set_param("DEPTH_CTRL", 1.0);
        let h = go_and_hold(&mut l, 2.0, 0);
        eprintln!(
            "LQI, buoyancy {b} N: captured {:.3} m, held within {:.4} m",
            h.captured_m, h.hold_dev_m
        );
        assert!(h.hold_dev_m < 0.05, "{b} N: {:?}", h.hold_dev_m);
    }
}
