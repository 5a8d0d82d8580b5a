//! Heading hold, modes and failsafes, with the simulated board in lock-step
//! (no sockets, no clocks: every sample is answered before the next).

use mavlink::dialects::ardupilotmega::*;

use super::*;
use crate::control::metrics::step_metrics;
use crate::control::sim::simulate_shaped_step;
use crate::mav::Encoder;
use crate::model::plants::PlantSpec;
use crate::sitl::board::{BoardConfig, SitlBoard};

/// A vehicle wired to a simulated board, frame for frame.
pub(super) struct Loop {
    pub(super) v: Vehicle,
    pub(super) board: SitlBoard,
    gcs: Encoder,
    pub(super) now_us: u64,
    /// Every message the vehicle sent, with the daemon time.
    pub(super) seen: Vec<(u64, MavMessage)>,
}

impl Loop {
    pub(super) fn new(noise: bool) -> Loop {
        let mut cfg = BoardConfig::default();
        if !noise {
            cfg.gyro_noise_rad_s = 0.0;
            cfg.accel_noise_mg = 0.0;
            cfg.mag_noise_mgauss = 0.0;
        }
        Loop::with_board(cfg)
    }

    /// A loop around a board with these settings.
    pub(super) fn with_board(cfg: BoardConfig) -> Loop {
        Loop {
            v: Vehicle::new(ParamStore::default()),
            board: SitlBoard::new(cfg).unwrap(),
            gcs: Encoder::new(255, 190),
            now_us: 0,
            seen: Vec::new(),
        }
    }

    /// Advances one board sample (20 ms): board frames to the vehicle, the
    /// vehicle's thruster command back to the board before the next sample.
    pub(super) fn step(&mut self) {
        self.now_us += self.board.period_us();
        for f in self.board.step() {
            self.v.handle_frame(&f, true, self.now_us);
        }
        self.v.tick(self.now_us);
        self.pump();
    }

    pub(super) fn pump(&mut self) {
        let frames: Vec<Frame> = self.v.take_frames().collect();
        for f in frames {
            self.board.handle(&f);
            if let Ok(m) = f.decode() {
                self.seen.push((self.now_us, m));
            }
        }
        for p in self.v.take_persist().collect::<Vec<_>>() {
            self.v.persisted(p.seq, Ok(()));
        }
    }

    pub(super) fn run_s(&mut self, s: f64) {
        for _ in 0..(s * 50.0).round() as usize {
            self.step();
        }
    }

    pub(super) fn send(&mut self, m: MavMessage) -> Vec<MavMessage> {
        let f = self.gcs.encode(&m);
        let start = self.seen.len();
        self.v.handle_frame(&f, false, self.now_us);
        self.pump();
        self.seen[start..].iter().map(|(_, m)| m.clone()).collect()
    }

    pub(super) fn command(&mut self, cmd: MavCmd, p: [f32; 4]) -> MavResult {
        let out = self.send(super::commands::command_long(1, cmd, p));
        out.iter()
            .find_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some(a.result),
                _ => None,
            })
            .expect("every command is acked")
    }

    /// Sets a parameter as a ground station does.
    pub(super) fn set_param(&mut self, name: &str, value: f32) {
        self.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_value: value,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }));
    }

    pub(super) fn mode(&mut self, n: f32) -> MavResult {
        self.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, n, 0.0, 0.0])
    }

    pub(super) fn stick(&mut self, r: i16) {
        self.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            target: 1,
            r,
            z: 500,
            ..Default::default()
        }));
    }

    pub(super) fn yaw(&self) -> f64 {
        self.board.yaw_rad()
    }

    pub(super) fn texts(&self) -> Vec<String> {
        self.seen
            .iter()
            .filter_map(|(_, m)| match m {
                MavMessage::STATUSTEXT(s) => s.text.to_str().ok().map(str::to_string),
                _ => None,
            })
            .collect()
    }
}

/// Arms, enters GUIDED and steps the heading by 0.5 rad at once; returns the
/// true yaw and the differential PWM every sample from the step on.
fn guided_step(l: &mut Loop, secs: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    l.run_s(1.0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    assert_eq!(l.mode(4.0), MavResult::MAV_RESULT_ACCEPTED);
    let y0 = l.yaw();
    let deg = (y0.to_degrees() + 0.5f64.to_degrees()).rem_euclid(360.0) as f32;
    assert_eq!(
        l.command(MavCmd::MAV_CMD_CONDITION_YAW, [deg, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let (mut t, mut y, mut u) = (vec![0.0], vec![l.yaw() - y0], vec![0.0]);
    for k in 1..=(secs * 50.0) as usize {
        l.step();
        t.push(k as f64 * 0.02);
        y.push(l.yaw() - y0);
        u.push(l.board.differential_pwm());
    }
    (t, y, u)
}

#[test]
fn guided_step_through_the_vehicle_matches_the_offline_simulation() {
    // The default (the step shaped by YAW_INPUT_TC), then the paper's loop.
    let default_tc = Param::YAW_INPUT_TC.def().default;
    assert!(default_tc > 0.0);
    for tc in [default_tc, 0.0] {
        let mut l = Loop::new(false);
        l.set_param("YAW_INPUT_TC", tc);
        assert_eq!(l.v.params().value(Param::YAW_INPUT_TC), tc);
        let (t, y, u) = guided_step(&mut l, 30.0);
        // The board applies the command from the sample after the step was
        // set: the loop's response is the offline one delayed by one sample.
        let sim = simulate_shaped_step(
            &PlantSpec::default(),
            &crate::vehicle::heading::pi_config(l.v.params()),
            tc as f64,
            0.5,
            0.02,
            30.0,
        )
        .unwrap();
        let m_sim = sim.metrics();
        let m = step_metrics(&t, &y, &u, 0.02, 0.0, 0.5);
        let close = |a: f64, b: f64| (a - b).abs() <= 0.05 * b.abs().max(1e-9);
        let what = format!("YAW_INPUT_TC {tc}: {m:?} against {m_sim:?}");
        assert!(close(m.tp_s, m_sim.tp_s), "tp: {what}");
        assert!(close(m.overshoot_pct, m_sim.overshoot_pct), "os: {what}");
        assert!(close(m.ts2_s, m_sim.ts2_s), "ts2: {what}");
        if tc > 0.0 {
            // The default meets the paper's table 6 (peak within 3 s,
            // overshoot at most 20 %, 2 % settling under 5 s), with less
            // overshoot than the paper's loop.
            assert!(
                m.tp_s <= 3.0 && m.overshoot_pct <= 20.0 && m.ts2_s < 5.0,
                "{what}"
            );
            assert!(m.overshoot_pct < 15.0, "{what}");
        }
        assert!(m.ss_error < 0.005, "{what}");
    }
}

#[test]
fn a_larger_kp_set_during_the_hold_changes_the_response_without_a_bump() {
    // The loop's own speed, without the step's shaping.
    let mut base = Loop::new(false);
    base.set_param("YAW_INPUT_TC", 0.0);
    let (_, y_base, _) = guided_step(&mut base, 10.0);
    let mut l = Loop::new(false);
    l.set_param("YAW_INPUT_TC", 0.0);
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.mode(4.0);
    l.run_s(1.0);
    let before = l.board.differential_pwm();
    l.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "YAW_KP".into(),
        param_value: 600.0,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    l.step();
    assert!(
        (l.board.differential_pwm() - before).abs() < 5.0,
        "gain change bumped the thrusters"
    );
    let y0 = l.yaw();
    let deg = (y0.to_degrees() + 0.5f64.to_degrees()).rem_euclid(360.0) as f32;
    l.command(MavCmd::MAV_CMD_CONDITION_YAW, [deg, 0.0, 0.0, 0.0]);
    let y_fast: Vec<f64> = (0..500)
        .map(|_| {
            l.step();
            l.yaw() - y0
        })
        .collect();
    let peak = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max);
    let first_above = |v: &[f64]| v.iter().position(|&x| x > 0.45).unwrap();
    assert!(
        first_above(&y_fast) < first_above(&y_base),
        "kp 600 is not faster"
    );
    assert!(peak(&y_fast) != peak(&y_base));
}

#[test]
fn stabilize_latches_heading_follows_the_stick_and_relatches_after_release() {
    let mut l = Loop::new(true);
    l.run_s(1.0);
    l.stick(0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(l.mode(0.0), MavResult::MAV_RESULT_ACCEPTED);
    let start = l.yaw();
    for _ in 0..100 {
        l.stick(0);
        l.step();
    }
    assert!(
        (l.yaw() - start).abs() < 0.02,
        "drifted off the latched heading"
    );
    for _ in 0..100 {
        l.stick(800);
        l.step();
    }
    let turned = l.yaw() - start;
    assert!(turned > 0.3, "stick did not turn the vehicle: {turned}");
    for _ in 0..300 {
        l.stick(0);
        l.step();
    }
    // Held where it settled after the release, not dragged back to the start.
    let held = l.v.hold.target_rad as f64;
    assert!((crate::model::wrap_pi((held - start) as f32)).abs() > 0.3);
    assert!((crate::model::wrap_pi((l.yaw() - held) as f32)).abs() < 0.03);
}

#[test]
fn step_disturbance_is_rejected_with_no_steady_state_error() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    l.stick(0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.mode(4.0);
    let target = l.yaw();
    l.board.config.disturbance_pwm = 40.0;
    l.run_s(40.0);
    assert!(
        (l.yaw() - target).abs() < 2e-3,
        "error {}",
        l.yaw() - target
    );
    assert!(
        l.v.hold.pi.integral_pwm() < -30.0,
        "integrator did not take up the disturbance"
    );
}

#[test]
fn modes_need_attitude_and_entry_is_bumpless() {
    let mut l = Loop::new(false);
    assert_eq!(l.mode(0.0), MavResult::MAV_RESULT_TEMPORARILY_REJECTED);
    assert!(l
        .texts()
        .iter()
        .any(|t| t.contains("needs a fresh attitude")));
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    for _ in 0..10 {
        l.stick(400);
        l.step();
    }
    let manual = l.board.differential_pwm();
    assert!(manual > 50.0);
    l.stick(400);
    l.mode(4.0);
    l.step();
    assert!(
        (l.board.differential_pwm() - manual).abs() < 10.0,
        "jump on entering GUIDED"
    );
    let out = l.send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 1,
        target_component: 1,
        command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
        param1: 435.0,
        ..Default::default()
    }));
    let names: Vec<String> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::AVAILABLE_MODES(a) => a.mode_name.to_str().ok().map(str::to_string),
            _ => None,
        })
        .collect();
    assert_eq!(
        names,
        [
            "MANUAL",
            "STABILIZE",
            "ACRO",
            "ALT_HOLD",
            "GUIDED",
            "SURFACE",
            "MOTOR_DETECT"
        ]
    );
}

#[test]
fn surface_without_a_depth_sensor_drives_the_vertical_thruster_up() {
    let mut l = Loop::with_board(BoardConfig {
        depth_sensor: false,
        ..BoardConfig::default()
    });
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.mode(9.0);
    l.step();
    assert_eq!(l.board.pulses()[2], 1700);
}

#[test]
fn gcs_failsafe_disarms_after_the_timeout() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    l.send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..Default::default()
    }));
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.mode(4.0);
    l.run_s(4.5);
    assert!(l.v.armed());
    l.run_s(1.0);
    assert!(!l.v.armed());
    assert!(l.texts().iter().any(|t| t.contains("GCS failsafe")));
}

#[test]
fn pilot_failsafe_goes_neutral_then_disarms_in_manual() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.stick(600);
    l.run_s(2.0);
    assert!(l.v.armed());
    l.run_s(1.5);
    assert!(!l.v.armed());
    assert_eq!(l.board.pulses(), crate::mixer::NEUTRAL);
    assert!(l.texts().iter().any(|t| t.contains("Pilot input lost")));
}

#[test]
fn board_silence_drops_heading_hold_to_manual_and_recovers() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    l.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0]);
    l.mode(4.0);
    // The board stops talking for a second.
    for _ in 0..100 {
        l.now_us += 10_000;
        l.v.tick(l.now_us);
        l.pump();
    }
    assert_eq!(l.v.mode(), Mode::MANUAL);
    assert_eq!(l.v.outputs(), crate::mixer::NEUTRAL);
    assert!(l.texts().iter().any(|t| t.contains("Board silent")));
    l.run_s(0.5);
    assert!(l.texts().iter().any(|t| t.contains("Board back")));
    l.stick(0);
    assert_eq!(l.mode(0.0), MavResult::MAV_RESULT_ACCEPTED);
}

#[test]
fn unusable_heading_commands_are_refused() {
    let mut l = Loop::new(false);
    l.run_s(1.0);
    assert_eq!(
        l.command(MavCmd::MAV_CMD_CONDITION_YAW, [90.0, 0.0, 0.0, 0.0]),
        MavResult::MAV_RESULT_DENIED
    );
    l.mode(4.0);
    for bad in [
        [f32::NAN, 0.0, 0.0, 0.0],
        [400.0, 0.0, 0.0, 0.0],
        [90.0, -1.0, 0.0, 0.0],
        [90.0, 0.0, 2.0, 0.0],
    ] {
        assert_eq!(
            l.command(MavCmd::MAV_CMD_CONDITION_YAW, bad),
            MavResult::MAV_RESULT_DENIED
        );
    }
    l.send(MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
        target_system: 1,
        target_component: 1,
        q: [f32::NAN, 0.0, 0.0, 0.0],
        ..Default::default()
    }));
    assert!(l.texts().iter().any(|t| t.contains("bad quaternion")));
    // A good one sets the target.
    let half = 0.25f32;
    l.send(MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
        target_system: 1,
        target_component: 1,
        q: [half.cos(), 0.0, 0.0, half.sin()],
        ..Default::default()
    }));
    assert!((l.v.hold.target_rad - 0.5).abs() < 1e-5);
}
