//! The calibrations and the heading against the simulated truth
//! (SIM_STATE), with the simulated board in lock-step.

use mavlink::dialects::ardupilotmega::*;

use super::hold_tests::Loop;
use super::*;
use crate::sensors::estimator::wrap_pi;

/// The simulated board's distortion these tests calibrate away.
const DISTORTION: &[(&str, f32)] = &[
    ("SIM_MAG1_OFS_X", 130.0),
    ("SIM_MAG1_OFS_Y", -90.0),
    ("SIM_MAG1_OFS_Z", 50.0),
    ("SIM_MAG1_DIA_X", 1.05),
    ("SIM_MAG1_DIA_Y", 0.97),
    ("SIM_MAG1_ODI_X", 0.02),
    ("SIM_MAG1_ODI_Z", -0.03),
];

impl Loop {
    /// The estimated heading less the true one, rad (the truth of this
    /// very sample: SIM_STATE, at 10 Hz, lags it by up to 100 ms).
    fn heading_error(&self) -> f32 {
        assert!(
            self.v.sense.sim_state.is_some(),
            "SIM_STATE reached the vehicle"
        );
        let truth = self.board.attitude_rad().2 as f32;
        wrap_pi(self.v.attitude().unwrap().yaw_rad - truth)
    }

    /// Sends a command and steps until its ack comes (at most `s` seconds).
    fn command_waiting(&mut self, cmd: MavCmd, p: [f32; 7], s: f64) -> MavResult {
        let m = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: cmd,
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            confirmation: 0,
        });
        let start = self.seen.len();
        self.send(m);
        for _ in 0..(s * 50.0) as usize {
            if let Some(r) = self.seen[start..].iter().find_map(|(_, m)| match m {
                MavMessage::COMMAND_ACK(a) if a.command == cmd => Some(a.result),
                _ => None,
            }) {
                return r;
            }
            self.step();
        }
        panic!("no ack for {cmd:?} in {s} s");
    }

    fn texts_since(&self, start: usize) -> Vec<String> {
        self.seen[start..]
            .iter()
            .filter_map(|(_, m)| match m {
                MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_string()),
                _ => None,
            })
            .collect()
    }

    /// Turns the vehicle, armed in MANUAL on a slow yaw stick, through a
    /// full turn; returns the heading error's (max, RMS) against the
    /// truth, deg.
    fn full_turn_error_deg(&mut self) -> (f32, f32) {
        self.set_param("FS_PILOT_INPUT", 0.0);
        assert_eq!(self.mode(19.0), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            self.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let (mut turned, mut last) = (0.0f32, self.board.attitude_rad().2 as f32);
        let (mut worst, mut ss, mut n) = (0.0f32, 0.0f32, 0);
        while turned.abs() < std::f32::consts::TAU {
            self.stick(250);
            self.run_s(0.1);
            let yaw = self.board.attitude_rad().2 as f32;
            turned += wrap_pi(yaw - last);
            last = yaw;
            let e = self.heading_error().to_degrees();
            worst = worst.max(e.abs());
            ss += e * e;
            n += 1;
            assert!(n < 3000, "the turn took over 300 s");
        }
        self.stick(0);
        self.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 0.0, 0.0, 0.0]);
        (worst, (ss / n as f32).sqrt())
    }
}

fn sim_loop() -> Loop {
    // The first-principles plant: it turns on as long as it is pushed (the
    // paper's fitted transfer function settles at an angle for a constant
    // push, so it never makes a full turn).
    let mut cfg = crate::sitl::board::BoardConfig::default();
    cfg.plant.model = crate::model::plants::Model::FirstPrinciples;
    let mut l = Loop::with_board(cfg);
    // The first SIM_STATE calibrates the compass to the clean world, as
    // ArduPilot's SITL starts.
    l.run_s(1.0);
    assert_eq!(
        l.v.params.value(Param::COMPASS_DEV_ID),
        calibration::BOARD_MAG_DEV_ID
    );
    l
}

#[test]
fn the_bench_calibration_finds_the_simulated_distortion() {
    let mut l = sim_loop();
    for (n, v) in DISTORTION {
        l.set_param(n, *v);
    }
    l.run_s(12.0);
    let before = l.full_turn_error_deg();
    l.set_param("SIM_TUMBLE_RATE", 60.0);
    let start = l.seen.len();
    assert_eq!(
        l.command_waiting(
            MavCmd::MAV_CMD_DO_START_MAG_CAL,
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            1.0
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let mut report = None;
    for _ in 0..(600 * 50) {
        l.step();
        if let Some(r) = l.seen[start..].iter().find_map(|(_, m)| match m {
            MavMessage::MAG_CAL_REPORT(r) => Some(r.clone()),
            _ => None,
        }) {
            report = Some(r);
            break;
        }
    }
    let took_s = (l.now_us - l.seen[start].0) as f64 * 1e-6;
    let r = report.expect("a MAG_CAL_REPORT within 10 minutes of tumbling");
    assert_eq!(r.cal_status, MagCalStatus::MAG_CAL_SUCCESS, "{r:?}");
    assert_eq!(r.autosaved, 1);
    let progress = l.seen[start..]
        .iter()
        .filter(|(_, m)| matches!(m, MavMessage::MAG_CAL_PROGRESS(_)))
        .count();
    assert!(
        progress as f64 >= took_s * 3.0,
        "{progress} progress reports in {took_s} s"
    );
    let ofs = [
        Param::COMPASS_OFS_X,
        Param::COMPASS_OFS_Y,
        Param::COMPASS_OFS_Z,
    ]
    .map(|p| l.v.params.value(p));
    for (got, want) in ofs.iter().zip([130.0, -90.0, 50.0]) {
        assert!((got - want).abs() < 10.0, "COMPASS_OFS {ofs:?}");
    }
    // Back in the water: the heading settles on the calibrated compass.
    l.set_param("SIM_TUMBLE_RATE", 0.0);
    l.run_s(90.0);
    let after = l.full_turn_error_deg();
    eprintln!(
        "bench calibration: {took_s:.0} s tumbling, fitness {:.2} mGauss, offsets {ofs:?}; full turn error max/RMS before {:.1}/{:.1} deg, after {:.2}/{:.2} deg",
        r.fitness, before.0, before.1, after.0, after.1
    );
    assert!(before.0 > 10.0, "the distortion shows before: {before:?}");
    assert!(after.0 < 4.0 && after.1 < 2.0, "after: {after:?}");
}

#[test]
fn a_still_vehicle_passes_the_gyro_calibration_whatever_its_hard_iron() {
    // The offsets cancel the raw horizontal field, so the raw reading's
    // angle is noise alone (CI once failed MAVProxy's gyrocal so: "turned
    // 4.4 deg"); the compass is calibrated for them, as after a magcal.
    let mut l = sim_loop();
    let raw = l.v.sense.raw.as_ref().unwrap().mag_mgauss;
    for (axis, v) in ["X", "Y"].iter().zip(raw) {
        l.set_param(&format!("SIM_MAG1_OFS_{axis}"), v);
        l.set_param(&format!("COMPASS_OFS_{axis}"), v);
    }
    l.run_s(1.0);
    let now = l.v.sense.raw.as_ref().unwrap().mag_mgauss;
    assert!(now[0].hypot(now[1]) < 10.0, "raw horizontal {now:?}");
    let gyro = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..10 {
        assert_eq!(
            l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
            MavResult::MAV_RESULT_ACCEPTED
        );
    }
    // And a turn is still seen: the bench tumble refused.
    l.set_param("SIM_TUMBLE_RATE", 30.0);
    l.run_s(1.0);
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
        MavResult::MAV_RESULT_FAILED
    );
}

#[test]
fn gyro_calibration_saves_the_offsets_still_and_refuses_a_moving_vehicle() {
    let mut l = sim_loop();
    l.set_param("SIM_GYR1_BIAS_Z", 0.02);
    l.run_s(1.0);
    let start = l.seen.len();
    let gyro = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let z = l.v.params.value(Param::INS_GYROFFS_Z);
    assert!((z - 0.02).abs() < 0.002, "INS_GYROFFS_Z {z}");
    assert!(l.v.prearm_failure(l.now_us).is_none());
    // Turning on the bench: refused, with the reason, and arming with it.
    l.set_param("SIM_TUMBLE_RATE", 30.0);
    l.run_s(1.0);
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
        MavResult::MAV_RESULT_FAILED
    );
    assert!(l
        .texts_since(start)
        .iter()
        .any(|t| t.contains("vehicle moving")));
    assert_eq!(
        (l.v.params.value(Param::INS_GYROFFS_Z) - z).abs(),
        0.0,
        "kept"
    );
    assert_eq!(l.v.prearm_failure(l.now_us), Some("Gyros not calibrated"));
    // Level: the SITL is level.
    l.set_param("SIM_TUMBLE_RATE", 0.0);
    l.run_s(2.0);
    let level = [0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0];
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, level, 0.5),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert!(l.v.params.value(Param::AHRS_TRIM_X).abs() < 0.01);
    assert!(
        l.texts_since(start)
            .iter()
            .any(|t| t.starts_with("Trim OK")),
        "{:?}",
        l.texts_since(start)
    );
    // Armed: refused (a good gyro calibration first: the failed one keeps
    // the vehicle from arming).
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
        MavResult::MAV_RESULT_ACCEPTED
    );
    l.set_param("FS_PILOT_INPUT", 0.0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, gyro, 0.5),
        MavResult::MAV_RESULT_FAILED
    );
}

#[test]
fn a_gyro_bias_that_appears_while_holding_leaves_no_standing_error() {
    let mut l = sim_loop();
    l.set_param("FS_PILOT_INPUT", 0.0);
    assert_eq!(l.mode(0.0), MavResult::MAV_RESULT_ACCEPTED, "STABILIZE");
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let held = l.board.yaw_rad();
    l.set_param("SIM_GYR1_BIAS_Z", 1f32.to_radians());
    let mut worst_true_deg: f64 = 0.0;
    for _ in 0..600 {
        l.run_s(1.0);
        worst_true_deg = worst_true_deg.max((l.board.yaw_rad() - held).to_degrees().abs());
    }
    let est = l.heading_error().to_degrees();
    let drift = (l.board.yaw_rad() - held).to_degrees();
    eprintln!(
        "gyro bias step 1 deg/s: after 600 s heading error {est:.2} deg, true drift {drift:.2} deg (worst {worst_true_deg:.1}), bias learnt {:.3} deg/s",
        l.v.estimator.yaw_bias_rad_s().to_degrees()
    );
    assert!(est.abs() < 2.0 && drift.abs() < 2.0, "{est} {drift}");
    assert!((l.v.estimator.yaw_bias_rad_s().to_degrees() - 1.0).abs() < 0.1);
}

#[test]
fn a_disturbed_field_is_not_fused_and_the_pilot_is_told() {
    let mut l = sim_loop();
    l.set_param("COMPASS_FLD_STR", 447.2);
    l.set_param("COMPASS_FLD_INC", 63.4);
    l.run_s(2.0);
    let start = l.seen.len();
    l.set_param("SIM_MAG_STRENGTH", 700.0);
    l.run_s(1.0);
    assert!(
        l.texts_since(start)
            .iter()
            .any(|t| t.starts_with("Compass disturbed (field strength)")),
        "{:?}",
        l.texts_since(start)
    );
    assert_eq!(
        l.v.prearm_failure(l.now_us),
        Some("Compass field inconsistent with calibration")
    );
    l.set_param("SIM_MAG_STRENGTH", 447.2);
    l.run_s(3.0);
    assert!(l
        .texts_since(start)
        .iter()
        .any(|t| t == "Compass field good again"));
    assert_eq!(l.v.prearm_failure(l.now_us), None);
}

#[test]
fn the_pre_arm_checks_refuse_an_uncalibrated_compass() {
    let mut l = sim_loop();
    let start = l.seen.len();
    l.set_param("COMPASS_DEV_ID", 0.0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_FAILED
    );
    assert!(l
        .texts_since(start)
        .iter()
        .any(|t| t == "PreArm: Compass not calibrated"));
    l.set_param("COMPASS_DEV_ID", calibration::BOARD_MAG_DEV_ID);
    l.set_param("COMPASS_OFS_X", 1900.0);
    assert_eq!(
        l.v.prearm_failure(l.now_us),
        Some("Compass offsets too high")
    );
    l.set_param("COMPASS_USE", 0.0);
    assert_eq!(
        l.v.prearm_failure(l.now_us),
        None,
        "no compass, no compass checks"
    );
    l.set_param("COMPASS_USE", 1.0);
    l.set_param("ARMING_CHECK", 0.0);
    assert_eq!(l.v.prearm_failure(l.now_us), None);
}

#[test]
fn attitude_yaw_is_the_true_heading_with_the_declination_applied() {
    let mut l = sim_loop();
    l.set_param("SIM_MAG_DEC", 20.0);
    l.run_s(120.0);
    let magnetic = l.heading_error().to_degrees();
    l.set_param("COMPASS_DEC", 20f32.to_radians());
    l.run_s(120.0);
    let true_heading = l.heading_error().to_degrees();
    assert!((magnetic + 20.0).abs() < 2.0, "{magnetic}");
    assert!(true_heading.abs() < 1.0, "{true_heading}");
}

/// Turns the vehicle in MANUAL and fits the turn as `rovpilot calibrate
/// compass` does (the board's raw SCALED_IMU), then saves the result.
fn water_calibration(l: &mut Loop) -> crate::sensors::water_cal::WaterFit {
    use crate::sensors::water_cal::{fit_turn, TurnSample, WaterLimits};
    l.set_param("FS_PILOT_INPUT", 0.0);
    assert_eq!(l.mode(19.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let mut samples: Vec<TurnSample> = Vec::new();
    let mut turned = 0.0;
    while turned < 4.0 * std::f64::consts::PI + 0.3 {
        l.stick(600);
        l.step();
        let m = l.v.board_imu.clone().unwrap();
        let s = TurnSample {
            time_s: m.time_boot_ms as f64 * 1e-3,
            mag_mgauss: [m.xmag, m.ymag, m.zmag].map(|v| v as f64),
            yaw_rate_rad_s: m.zgyro as f64 * 1e-3,
            accel_mg: [m.xacc, m.yacc, m.zacc].map(|v| v as f64),
        };
        if let Some(p) = samples.last() {
            turned += s.yaw_rate_rad_s * (s.time_s - p.time_s);
        }
        samples.push(s);
        assert!(samples.len() < 50 * 600, "two turns took over 10 minutes");
    }
    l.stick(0);
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 0.0, 0.0, 0.0]);
    let f = fit_turn(&samples, &l.v.mag_correction(), &WaterLimits::default()).unwrap();
    for (n, v) in [
        ("COMPASS_OFS_X", f.offsets_mgauss[0]),
        ("COMPASS_OFS_Y", f.offsets_mgauss[1]),
        ("COMPASS_DIA_X", f.diag[0]),
        ("COMPASS_DIA_Y", f.diag[1]),
        ("COMPASS_ODI_X", f.offdiag_xy),
        ("COMPASS_ODI_Y", 0.0),
        ("COMPASS_ODI_Z", 0.0),
    ] {
        l.set_param(n, v as f32);
    }
    f
}

#[test]
fn the_water_calibration_fixes_the_heading_of_a_level_turn() {
    let mut l = sim_loop();
    for (n, v) in DISTORTION {
        l.set_param(n, *v);
    }
    l.run_s(30.0);
    let before = l.full_turn_error_deg();
    let f = water_calibration(&mut l);
    l.run_s(90.0);
    let after = l.full_turn_error_deg();
    eprintln!(
        "water calibration: turned {:.0} deg, offsets {:.1}/{:.1} mGauss, residual {:.2} mGauss, gyro {:.2} deg RMS; full turn error max/RMS before {:.1}/{:.1} deg, after {:.2}/{:.2} deg",
        f.turned_rad.to_degrees(), f.offsets_mgauss[0], f.offsets_mgauss[1], f.fitness_mgauss,
        f.gyro_rms_rad.to_degrees(), before.0, before.1, after.0, after.1
    );
    // The xz and yz soft iron of DISTORTION show as horizontal offset in a
    // level turn (their product with the vertical field), which is what the
    // heading needs.
    assert!(
        (f.offsets_mgauss[0] - 130.0).abs() < 15.0 && (f.offsets_mgauss[1] + 90.0).abs() < 15.0,
        "{f:?}"
    );
    assert!(after.0 <= 4.0 && after.1 <= 2.0, "after {after:?}");
}

impl Loop {
    /// STABILIZE, then surge 0 -> 70 % -> 0 (30 s each): how far the true
    /// heading moved from where it was held, deg.
    fn surge_step_heading_deg(&mut self) -> f64 {
        self.set_param("FS_PILOT_INPUT", 0.0);
        self.set_param("JS_GAIN_DEFAULT", 1.0);
        assert_eq!(self.mode(0.0), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            self.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        self.run_s(5.0);
        let held = self.board.yaw_rad();
        let mut worst: f64 = 0.0;
        for (x, secs) in [(0i16, 5.0), (700, 30.0), (0, 30.0)] {
            for _ in 0..(secs * 10.0) as usize {
                self.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                    target: 1,
                    x,
                    z: 500,
                    ..Default::default()
                }));
                self.run_s(0.1);
                worst = worst.max((self.board.yaw_rad() - held).to_degrees().abs());
            }
        }
        self.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 0.0, 0.0, 0.0]);
        worst
    }
}

#[test]
fn compassmot_finds_each_thrusters_field_and_surge_no_longer_turns_the_vehicle() {
    let mut l = sim_loop();
    for (n, v) in [
        ("SIM_MAG_MOT_X", 10.0),
        ("SIM_MAG_MOT_Y", -8.0),
        ("SIM_MAG_MOT_Z", 5.0),
    ] {
        l.set_param(n, v);
    }
    l.run_s(5.0);
    let before = l.surge_step_heading_deg();
    l.run_s(2.0);
    let start = l.seen.len();
    let motors = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    assert_eq!(
        l.command_waiting(MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, motors, 1.0),
        MavResult::MAV_RESULT_ACCEPTED
    );
    l.run_s(45.0);
    assert!(
        l.texts_since(start)
            .iter()
            .any(|t| t.starts_with("Calibration successful")),
        "{:?}",
        l.texts_since(start)
    );
    let status = l.seen[start..]
        .iter()
        .filter(|(_, m)| matches!(m, MavMessage::COMPASSMOT_STATUS(_)))
        .count();
    assert!(status >= 80, "COMPASSMOT_STATUS at 2 Hz: {status}");
    assert_eq!(l.v.params.value(Param::COMPASS_PMOT_EN), 1.0);
    // Each thruster's compensation is the negative of its weighted field.
    let weights = crate::sitl::world::MOTOR_WEIGHTS;
    let mot = [10.0, -8.0, 5.0];
    let got = [
        [
            Param::COMPASS_PMOT1_X,
            Param::COMPASS_PMOT1_Y,
            Param::COMPASS_PMOT1_Z,
        ],
        [
            Param::COMPASS_PMOT2_X,
            Param::COMPASS_PMOT2_Y,
            Param::COMPASS_PMOT2_Z,
        ],
        [
            Param::COMPASS_PMOT3_X,
            Param::COMPASS_PMOT3_Y,
            Param::COMPASS_PMOT3_Z,
        ],
    ]
    .map(|t| t.map(|p| l.v.params.value(p) as f64));
    for t in 0..3 {
        for a in 0..3 {
            let want = -weights[t][a] * mot[a];
            assert!(
                (got[t][a] - want).abs() < 0.5,
                "thruster {t}: {:?} want {want}",
                got[t]
            );
        }
    }
    l.run_s(30.0);
    let after = l.surge_step_heading_deg();
    eprintln!("compassmot: {got:?}; surge steps 0 -> 70 % -> 0 in STABILIZE move the true heading {before:.1} deg before, {after:.2} deg after");
    assert!(before > 3.0, "the interference shows before: {before}");
    assert!(after <= 1.5, "after: {after}");
}
