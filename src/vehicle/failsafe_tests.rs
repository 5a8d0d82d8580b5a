//! The failsafes (GCS contact, pilot input, low supply voltage) with the
//! simulated board in lock-step, on [`super::msgs_tests`]'s rig: each acts
//! once when it trips, says so, and acts again on the next arming.

use mavlink::dialects::ardupilotmega::*;

use super::msgs_tests::{gcs_heartbeat, Rig};
use super::*;
use crate::sitl::board::BoardConfig;

#[test]
fn a_station_that_arms_before_its_heartbeat_after_a_silence_stays_armed() {
    let mut r = Rig::default();
    r.send(gcs_heartbeat());
    r.run_s(1.0);
    // The first station leaves; much longer than FS_GCS_TIMEOUT passes.
    r.run_s(8.0);
    // A second one arms and flies at once, its first HEARTBEAT not yet sent.
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    r.fly_s(3.0, 0);
    assert!(r.v.armed(), "{:?}", r.texts());
    assert!(!r.texts().iter().any(|t| t.contains("GCS failsafe")));
    // Pilot input is contact too: the station never sends a HEARTBEAT.
    r.fly_s(6.0, 0);
    assert!(r.v.armed());
    // When everything stops, the failsafe still acts (the pilot's first).
    r.run_s(6.0);
    assert!(!r.v.armed());
}

#[test]
fn gcs_failsafe_still_trips_when_all_contact_stops() {
    let mut p = ParamStore::default();
    p.set("FS_PILOT_INPUT", 0.0).unwrap();
    let mut r = Rig::new(p, BoardConfig::default());
    r.run_s(1.0);
    r.send(gcs_heartbeat());
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    r.run_s(4.5);
    assert!(r.v.armed());
    r.run_s(1.0);
    assert!(!r.v.armed());
    assert!(r.texts().iter().any(|t| t == "GCS failsafe: disarming"));
}

#[test]
fn low_supply_warns_once_then_acts_and_clears_with_hysteresis() {
    // A weak supply: 11 V at rest, a hard turn takes it below 10.5 V.
    let cfg = BoardConfig {
        supply_v: 11.0,
        gyro_noise_rad_s: 0.0,
        ..BoardConfig::default()
    };
    let mut p = ParamStore::default();
    p.set("BATT_LOW_TIMER", 2.0).unwrap();
    let mut r = Rig::new(p.clone(), cfg.clone());
    r.run_s(1.0);
    r.send(gcs_heartbeat());
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    // A short dip (less than BATT_LOW_TIMER) is not a failsafe.
    r.fly_s(1.0, 1000);
    r.fly_s(0.5, 0);
    assert!(!r.v.failsafes().battery);
    r.fly_s(3.0, 1000);
    assert!(r.v.failsafes().battery);
    assert!(r.v.armed(), "warn only by default");
    r.fly_s(3.0, 1000);
    let warnings = r
        .texts()
        .iter()
        .filter(|t| t.starts_with("Battery low"))
        .count();
    assert_eq!(warnings, 1);
    // Back at rest (10.97 V, within the hysteresis of 10.5 + 0.5): still low.
    r.fly_s(3.0, 0);
    assert!(r.v.failsafes().battery);
    // Unhealthy battery bit and LOW charge state while tripped.
    let s = r.last_sys_status();
    assert!(!s
        .onboard_control_sensors_health
        .contains(MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY));
    // A lower threshold: the supply is well above it, the failsafe clears.
    r.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "BATT_LOW_VOLT".into(),
        param_value: 10.0,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    r.fly_s(3.0, 0);
    assert!(!r.v.failsafes().battery);
    assert!(r
        .texts()
        .iter()
        .any(|t| t.starts_with("Supply voltage back")));

    // BATT_FS_LOW_ACT 2 disarms, 3 surfaces.
    for (act, check) in [(2.0, "disarming"), (3.0, "surfacing")] {
        let mut p = p.clone();
        p.set("BATT_FS_LOW_ACT", act).unwrap();
        let mut r = Rig::new(p, cfg.clone());
        r.run_s(1.0);
        assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
        r.fly_s(3.0, 1000);
        assert!(
            r.texts().iter().any(|t| t.contains(check)),
            "{:?}",
            r.texts()
        );
        if act == 2.0 {
            assert!(!r.v.armed());
        } else {
            // At the surface already: SURFACE hands over to ALT_HOLD there.
            assert!(r.texts().iter().any(|t| t == "Mode SURFACE"));
            assert!([Mode::SURFACE, Mode::ALT_HOLD].contains(&r.v.mode()));
        }
    }
}

#[test]
fn the_pilot_failsafe_acts_on_every_arming() {
    // A browser without a joystick: armed five times, never a MANUAL_CONTROL.
    let mut r = Rig::default();
    r.run_s(1.0);
    for n in 1..=5 {
        assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED, "arming {n}");
        r.run_s(2.9);
        assert!(r.v.armed(), "arming {n}: disarmed before FS_PILOT_TIMEOUT");
        r.run_s(0.3);
        assert!(
            !r.v.armed(),
            "arming {n}: not disarmed after FS_PILOT_TIMEOUT"
        );
    }
    let lost = r
        .texts()
        .iter()
        .filter(|t| *t == "Pilot input lost: disarming")
        .count();
    assert_eq!(lost, 5);
}

#[test]
fn the_gcs_failsafe_acts_on_every_arming() {
    let mut p = ParamStore::default();
    p.set("FS_PILOT_INPUT", 0.0).unwrap();
    let mut r = Rig::new(p, BoardConfig::default());
    r.run_s(1.0);
    r.send(gcs_heartbeat());
    for n in 1..=3 {
        // The arming command is contact; then the station falls silent.
        assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED, "arming {n}");
        r.run_s(6.0);
        assert!(!r.v.armed(), "arming {n}: the GCS failsafe did not act");
    }
    let n = r
        .texts()
        .iter()
        .filter(|t| *t == "GCS failsafe: disarming")
        .count();
    assert_eq!(n, 3);
}
