//! ACRO, MOTOR_DETECT and the gamepad, through the vehicle with the
//! simulated board in lock-step (as [`super::hold_tests`]).

use mavlink::dialects::ardupilotmega::*;

use super::hold_tests::Loop;
use super::*;
use crate::sitl::board::BoardConfig;
use mavlink::MessageData;

fn quiet_board() -> BoardConfig {
    BoardConfig {
        gyro_noise_rad_s: 0.0,
        accel_noise_mg: 0.0,
        mag_noise_mgauss: 0.0,
        ..BoardConfig::default()
    }
}

fn arm(l: &mut Loop) {
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
}

/// The board's true yaw rate over the last `secs`, rad/s.
fn rate_over(l: &mut Loop, secs: f64, r: i16) -> f64 {
    let y0 = l.yaw();
    for _ in 0..(secs * 50.0) as usize {
        l.stick(r);
        l.step();
    }
    (l.yaw() - y0) / secs
}

#[test]
fn acro_holds_the_commanded_yaw_rate_and_zero_when_centred() {
    let mut l = Loop::new(true);
    l.run_s(1.0);
    arm(&mut l);
    assert_eq!(l.mode(1.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(l.v.mode(), Mode::ACRO);
    // Half stick: (0.5 - dz) / (1 - dz) of ACRO_YAW_P x 45 deg/s.
    let dz = l.v.params().value(Param::YAW_DZ) as f64;
    let want = ((0.5 - dz) / (1.0 - dz) * 45.0f64).to_radians();
    rate_over(&mut l, 3.0, 500);
    let got = rate_over(&mut l, 4.0, 500);
    assert!(
        (got - want).abs() < 0.05 * want,
        "rate {got:.3} rad/s, commanded {want:.3}"
    );
    // Against a disturbance the integrator still holds the rate.
    l.board.config.disturbance_pwm = 40.0;
    rate_over(&mut l, 3.0, 500);
    let got = rate_over(&mut l, 4.0, 500);
    assert!(
        (got - want).abs() < 0.05 * want,
        "with disturbance: {got:.3}"
    );
    // Centred: the turn stops (a rate of zero, not a heading).
    rate_over(&mut l, 3.0, 0);
    let still = rate_over(&mut l, 3.0, 0);
    assert!(still.abs() < 0.01, "still turning at {still:.3} rad/s");
    // And on to STABILIZE without a jump of the thrusters.
    let before = l.board.differential_pwm();
    l.mode(0.0);
    l.stick(0);
    l.step();
    assert!((l.board.differential_pwm() - before).abs() < 10.0);
}

#[test]
fn acro_streams_its_rate_loop_not_a_stale_heading() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    arm(&mut l);
    assert_eq!(l.mode(1.0), MavResult::MAV_RESULT_ACCEPTED);
    rate_over(&mut l, 3.0, 500);
    let from = l.now_us;
    rate_over(&mut l, 1.0, 500);
    let dz = l.v.params().value(Param::YAW_DZ);
    let want_deg_s = (0.5 - dz) / (1.0 - dz) * 45.0;
    let mut tunings = 0;
    for (t, m) in &l.seen {
        if *t < from {
            continue;
        }
        match m {
            MavMessage::PID_TUNING(p) => {
                tunings += 1;
                // The rate loop, in deg/s: commanded and achieved.
                assert!((p.desired - want_deg_s).abs() < 0.01, "{p:?}");
                assert!((p.achieved - want_deg_s).abs() < 0.1 * want_deg_s, "{p:?}");
            }
            MavMessage::NAMED_VALUE_FLOAT(n) => {
                assert!(
                    !n.name.to_str().unwrap_or("").starts_with("HDG_TGT"),
                    "{n:?}"
                );
            }
            _ => {}
        }
    }
    assert!(tunings >= 8, "{tunings} PID_TUNING in 1 s");
}

#[test]
fn system_time_is_the_wall_time_the_vehicle_is_told() {
    let mut l = Loop::new(false);
    let id = SYSTEM_TIME_DATA::ID as f32;
    let asked = l.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [id, 200_000.0, 0.0, 0.0],
    );
    assert_eq!(asked, MavResult::MAV_RESULT_ACCEPTED);
    l.run_s(1.0);
    let told_at = l.now_us;
    l.v.set_wall_clock(1_700_000_000_000_000, told_at);
    l.run_s(2.0);
    let times: Vec<(u64, u64)> = l
        .seen
        .iter()
        .filter_map(|(t, m)| match m {
            MavMessage::SYSTEM_TIME(s) => Some((*t, s.time_unix_usec)),
            _ => None,
        })
        .collect();
    assert!(times.len() >= 10, "{} SYSTEM_TIME in 3 s", times.len());
    for (t, unix) in times {
        if t > told_at {
            assert_eq!(unix, 1_700_000_000_000_000 + (t - told_at));
        } else {
            assert_eq!(unix, 0, "before the daemon told the time");
        }
    }
}

fn motor_detect(reversed: [bool; 3]) -> Loop {
    let mut l = Loop::with_board(BoardConfig {
        reversed,
        ..quiet_board()
    });
    l.run_s(1.0);
    arm(&mut l);
    assert_eq!(l.mode(20.0), MavResult::MAV_RESULT_ACCEPTED);
    for _ in 0..(20.0 * 50.0) as usize {
        l.step();
        if !l.v.armed() {
            break;
        }
    }
    // The echo of the saved direction goes out once its write has landed.
    l.step();
    l
}

#[test]
fn motor_detect_finds_a_reversed_thruster_and_saves_it() {
    let mut l = motor_detect([false, true, false]);
    assert!(!l.v.armed(), "did not finish and disarm");
    assert_eq!(l.v.mode(), Mode::MANUAL);
    let texts = l.texts();
    assert!(texts.iter().any(|t| t == "Thruster 1 is ok!"), "{texts:?}");
    assert!(texts
        .iter()
        .any(|t| t == "Thruster 2 is reversed! Saving it!"));
    assert!(texts
        .iter()
        .any(|t| t.contains("Thruster 3 (vertical) is not detectable")));
    assert!(texts
        .iter()
        .any(|t| t == "Motor direction detection is complete."));
    let p = l.v.params();
    assert_eq!(p.value(Param::MOT_1_DIRECTION), 1.0);
    assert_eq!(p.value(Param::MOT_2_DIRECTION), -1.0);
    assert_eq!(p.value(Param::MOT_3_DIRECTION), 1.0);
    // Persisted and echoed, as a PARAM_SET.
    assert!(l.seen.iter().any(|(_, m)| matches!(m,
        MavMessage::PARAM_VALUE(v) if v.param_id.to_str().ok() == Some("MOT_2_DIRECTION")
            && v.param_value == -1.0)));
    // With the direction saved, stick yaw turns the vehicle the right way.
    arm(&mut l);
    for _ in 0..50 {
        l.stick(600);
        l.step();
    }
    assert!(l.board.differential_pwm() > 100.0);
}

#[test]
fn motor_detect_puts_a_wrong_setting_right_and_returns_to_the_old_mode() {
    let mut l = Loop::with_board(quiet_board());
    l.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "MOT_1_DIRECTION".into(),
        param_value: -1.0,
        param_type: MavParamType::MAV_PARAM_TYPE_INT8,
    }));
    l.run_s(1.0);
    arm(&mut l);
    l.mode(0.0);
    l.mode(20.0);
    for _ in 0..1000 {
        l.step();
        if !l.v.armed() {
            break;
        }
    }
    assert_eq!(l.v.params().value(Param::MOT_1_DIRECTION), 1.0);
    assert_eq!(l.v.mode(), Mode::STABILIZE);
    assert!(l.texts().iter().any(|t| t == "Thruster 1 is ok!"));
}

#[test]
fn refused_modes_give_ardusubs_reason_and_available_modes_only_enterable_ones() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    for (n, why) in [
        (16.0, "Mode change failed: POSHOLD requires position"),
        (21.0, "Mode change failed: SURFTRAK need alt estimate"),
    ] {
        assert_eq!(l.mode(n), MavResult::MAV_RESULT_DENIED);
        assert!(l.texts().iter().any(|t| t == why), "{why}");
        assert_eq!(l.v.mode(), Mode::MANUAL);
    }
    let out = l.send(commands::command_long(
        1,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [435.0, 0.0, 0.0, 0.0],
    ));
    let numbers: Vec<u32> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::AVAILABLE_MODES(a) => Some(a.custom_mode),
            _ => None,
        })
        .collect();
    for n in &numbers {
        assert!(l.mode(*n as f32) == MavResult::MAV_RESULT_ACCEPTED, "{n}");
    }
    assert_eq!(numbers, [19, 0, 1, 2, 4, 9, 20]);
}

fn buttons(l: &mut Loop, bits: u16, x: i16) {
    l.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x,
        z: 500,
        buttons: bits,
        ..Default::default()
    }));
}

#[test]
fn gamepad_buttons_arm_switch_modes_and_scale_the_thrust() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    // ArduSub's layout: 6 arm, 3 stabilize, 4 disarm, 11/12 gain, 14 lights.
    buttons(&mut l, 1 << 6, 0);
    assert!(l.v.armed());
    buttons(&mut l, 0, 0);
    buttons(&mut l, 1 << 3, 0);
    assert_eq!(l.v.mode(), Mode::STABILIZE);
    buttons(&mut l, 0, 500);
    l.step();
    // Half stick at gain 0.5 of 400 PWM: 100 PWM of surge.
    assert_eq!(l.board.pulses()[0], 1600);
    buttons(&mut l, 1 << 11, 500);
    buttons(&mut l, 0, 500);
    l.step();
    assert_eq!(l.board.pulses()[0], 1650);
    assert!(l.texts().iter().any(|t| t == "#Gain is 75%"));
    buttons(&mut l, 1 << 14, 0);
    l.step();
    assert_eq!(l.board.lights_pwm(), 1200);
    buttons(&mut l, 1 << 4, 0);
    assert!(!l.v.armed());
}

/// `reads` lists every message a ground station's frame is decoded for: each
/// `MavMessage::X(..) =>` arm of `handle_frame`, `handle_service` and
/// `handle_mission` names a message it reads, so no arm is starved of frames.
#[test]
fn every_message_the_vehicle_matches_on_is_read() {
    // The bodies of the three functions (each ends at its first line `    }`).
    let body = |src: &'static str, f: &str| -> &'static str {
        let start = src.find(f).unwrap_or_else(|| panic!("{f} not found"));
        let len = src[start..].find("\n    }\n").expect("end of function");
        &src[start..start + len]
    };
    let sources = [
        body(include_str!("mod.rs"), "fn handle_frame("),
        body(include_str!("services.rs"), "fn handle_service("),
        body(include_str!("mission.rs"), "fn handle_mission("),
    ];
    let mut arms = Vec::new();
    for src in sources {
        for line in src.lines() {
            let t = line.trim_start();
            let Some(rest) = t.strip_prefix("MavMessage::") else {
                continue;
            };
            if !t.contains("=>") && !t.ends_with("(f)") {
                continue;
            }
            let name: String = rest
                .chars()
                .take_while(|c| *c == '_' || c.is_ascii_alphanumeric())
                .collect();
            arms.push(name);
        }
    }
    // The board's frames (SCALED_IMU, ATTITUDE, POWER_STATUS) are decoded on
    // their own path, whatever `reads` says.
    let board_only = ["SCALED_IMU", "ATTITUDE", "POWER_STATUS"];
    let arms: Vec<String> = arms
        .into_iter()
        .filter(|n| !board_only.contains(&n.as_str()))
        .collect();
    assert!(arms.len() >= 15, "found only {arms:?}");
    for name in &arms {
        let id = <MavMessage as mavlink::Message>::message_id_from_name(name)
            .unwrap_or_else(|| panic!("{name} is not a message"));
        assert!(super::reads(id), "{name} is matched on but not in reads()");
    }
    // And what it does not read, it does not decode or answer.
    let mut v = Vehicle::new(ParamStore::default());
    let f = crate::mav::Encoder::new(255, 190).encode(&MavMessage::NAMED_VALUE_INT(
        NAMED_VALUE_INT_DATA {
            time_boot_ms: 1,
            name: "x".into(),
            value: 3,
        },
    ));
    v.handle_frame(&f, false, 1_000);
    assert_eq!(v.take_frames().count(), 0);
    assert_eq!(v.rejected_frames, 0);
}
