//! The messages clients wait for (GPS_RAW_INT, the mission protocol,
//! SYS_STATUS's health bits, the supply in SYS_STATUS and BATTERY_STATUS),
//! with the simulated board in lock-step as in `hold_tests`; its [`Rig`]
//! also serves `failsafe_tests`.
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::*;

use super::*;
use crate::mav::Encoder;
use crate::sitl::board::{BoardConfig, SitlBoard};
use mavlink::MessageData;

pub(super) struct Rig {
    pub(super) v: Vehicle,
    pub(super) board: SitlBoard,
    pub(super) gcs: Encoder,
    pub(super) now_us: u64,
    pub(super) seen: Vec<MavMessage>,
}

impl Rig {
    pub(super) fn new(params: ParamStore, cfg: BoardConfig) -> Rig {
        Rig {
            v: Vehicle::new(params),
            board: SitlBoard::new(cfg).unwrap(),
            gcs: Encoder::new(255, 190),
            now_us: 0,
            seen: Vec::new(),
        }
    }

    pub(super) fn default() -> Rig {
        Rig::new(ParamStore::default(), BoardConfig::default())
    }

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
                self.seen.push(m);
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

    /// Runs `s` seconds with the pilot holding `r` on the yaw stick (25 Hz).
    pub(super) fn fly_s(&mut self, s: f64, r: i16) {
        for i in 0..(s * 50.0).round() as usize {
            if i % 2 == 0 {
                self.stick(r);
            }
            self.step();
        }
    }

    pub(super) fn send(&mut self, m: MavMessage) -> Vec<MavMessage> {
        let f = self.gcs.encode(&m);
        self.send_frame(&f)
    }

    pub(super) fn send_frame(&mut self, f: &Frame) -> Vec<MavMessage> {
        let start = self.seen.len();
        self.v.handle_frame(f, false, self.now_us);
        self.pump();
        self.seen[start..].to_vec()
    }

    pub(super) fn arm(&mut self) -> MavResult {
        let out = self.send(super::commands::command_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0],
        ));
        out.iter()
            .find_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some(a.result),
                _ => None,
            })
            .expect("acked")
    }

    pub(super) fn stick(&mut self, r: i16) {
        self.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            target: 1,
            r,
            z: 500,
            ..Default::default()
        }));
    }

    pub(super) fn texts(&self) -> Vec<String> {
        self.seen
            .iter()
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(s) => s.text.to_str().ok().map(str::to_string),
                _ => None,
            })
            .collect()
    }

    pub(super) fn last_sys_status(&self) -> SYS_STATUS_DATA {
        self.seen
            .iter()
            .rev()
            .find_map(|m| match m {
                MavMessage::SYS_STATUS(s) => Some(s.clone()),
                _ => None,
            })
            .expect("SYS_STATUS streamed")
    }
}

pub(super) fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..Default::default()
    })
}

#[test]
fn prearm_bit_is_healthy_exactly_when_arming_passes() {
    use MavSysStatusSensor as S;
    let mut r = Rig::default();
    r.v.tick(r.now_us);
    r.pump();
    let s = r.last_sys_status();
    assert!(s
        .onboard_control_sensors_present
        .contains(S::MAV_SYS_STATUS_PREARM_CHECK));
    assert!(!s
        .onboard_control_sensors_health
        .contains(S::MAV_SYS_STATUS_PREARM_CHECK));
    assert_eq!(r.arm(), MavResult::MAV_RESULT_FAILED);
    r.run_s(1.5);
    let s = r.last_sys_status();
    assert!(s
        .onboard_control_sensors_health
        .contains(S::MAV_SYS_STATUS_PREARM_CHECK));
    let imu = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S::MAV_SYS_STATUS_SENSOR_3D_MAG;
    assert!(s.onboard_control_sensors_present.contains(imu));
    assert!(s.onboard_control_sensors_health.contains(imu));
    // Healthy fence bit, fence absent: MAVProxy says nothing of a breach.
    assert!(s
        .onboard_control_sensors_health
        .contains(S::MAV_SYS_STATUS_GEOFENCE));
    assert!(!s
        .onboard_control_sensors_present
        .contains(S::MAV_SYS_STATUS_GEOFENCE));
    assert_eq!(r.v.prearm_failure(r.now_us), None);
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    // A broken parameter file refuses arming, and the bit says so.
    let mut r = Rig::default();
    r.v.set_params_problem("line 3: bad value".into());
    r.run_s(1.5);
    let s = r.last_sys_status();
    assert!(!s
        .onboard_control_sensors_health
        .contains(S::MAV_SYS_STATUS_PREARM_CHECK));
    assert_eq!(r.arm(), MavResult::MAV_RESULT_FAILED);
}

#[test]
fn gps_raw_int_and_battery_status_are_streamed_with_the_supply() {
    let mut r = Rig::default();
    r.run_s(2.0);
    let gps = r.seen.iter().find_map(|m| match m {
        MavMessage::GPS_RAW_INT(g) => Some(g.clone()),
        _ => None,
    });
    let g = gps.expect("GPS_RAW_INT at 1 Hz");
    assert_eq!(g.fix_type, GpsFixType::GPS_FIX_TYPE_NO_GPS);
    assert_eq!(
        (g.satellites_visible, g.eph, g.epv),
        (0, u16::MAX, u16::MAX)
    );
    let s = r.last_sys_status();
    assert_eq!(s.voltage_battery, 11_970);
    assert_eq!((s.current_battery, s.battery_remaining), (-1, -1));
    assert!(s
        .onboard_control_sensors_health
        .contains(MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY));
    let b = r
        .seen
        .iter()
        .rev()
        .find_map(|m| match m {
            MavMessage::BATTERY_STATUS(b) => Some(b.clone()),
            _ => None,
        })
        .expect("BATTERY_STATUS at 1 Hz");
    assert_eq!((b.id, b.voltages[0], b.voltages[1]), (0, 11_970, u16::MAX));
    // Armed with the yaw stick over: the rear thrusters draw, the supply sags.
    assert_eq!(r.arm(), MavResult::MAV_RESULT_ACCEPTED);
    r.fly_s(2.0, 1000);
    let s = r.last_sys_status();
    assert!(s.voltage_battery < 11_500, "{}", s.voltage_battery);
    // The board silent: the voltage is unknown again.
    for _ in 0..40 {
        r.now_us += 100_000;
        r.v.tick(r.now_us);
        r.pump();
    }
    assert_eq!(r.last_sys_status().voltage_battery, u16::MAX);
}

fn mission_reply(out: &[MavMessage]) -> Option<&MavMessage> {
    out.iter().find(|m| {
        matches!(
            m,
            MavMessage::MISSION_COUNT(_)
                | MavMessage::MISSION_ITEM(_)
                | MavMessage::MISSION_ITEM_INT(_)
                | MavMessage::MISSION_ACK(_)
        )
    })
}

#[test]
fn mission_has_home_and_empty_fence_and_rally() {
    use MavMissionType as T;
    let mut r = Rig::default();
    let list = |t| {
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: t,
        })
    };
    for (t, n) in [
        (T::MAV_MISSION_TYPE_MISSION, 1),
        (T::MAV_MISSION_TYPE_FENCE, 0),
        (T::MAV_MISSION_TYPE_RALLY, 0),
    ] {
        let out = r.send(list(t));
        assert!(
            matches!(mission_reply(&out), Some(MavMessage::MISSION_COUNT(c)) if c.count == n && c.mission_type == t && c.target_system == 255),
            "{out:?}"
        );
    }
    let out = r.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 0,
        target_system: 1,
        target_component: 1,
        mission_type: T::MAV_MISSION_TYPE_MISSION,
    }));
    match mission_reply(&out) {
        Some(MavMessage::MISSION_ITEM_INT(i)) => {
            assert_eq!(
                (i.seq, i.command, i.frame),
                (0, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL)
            );
            assert_eq!((i.x, i.y), (0, 0));
        }
        other => panic!("{other:?}"),
    }
    // dronekit's MISSION_REQUEST gets a MISSION_ITEM.
    let out = r.send(MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq: 0,
        target_system: 1,
        target_component: 0,
        mission_type: T::MAV_MISSION_TYPE_MISSION,
    }));
    assert!(matches!(mission_reply(&out), Some(MavMessage::MISSION_ITEM(i)) if i.seq == 0));
    // Past the end, or any fence item: INVALID_SEQUENCE.
    for (seq, t) in [
        (1, T::MAV_MISSION_TYPE_MISSION),
        (0, T::MAV_MISSION_TYPE_FENCE),
    ] {
        let out = r.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: t,
        }));
        assert!(
            matches!(mission_reply(&out), Some(MavMessage::MISSION_ACK(a))
            if a.mavtype == MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)
        );
    }
    // Uploads: empty accepted, a real mission refused, clearing acked.
    let count = |n| {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: n,
            target_system: 1,
            target_component: 1,
            mission_type: T::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        })
    };
    let ack = |out: &[MavMessage]| match mission_reply(out) {
        Some(MavMessage::MISSION_ACK(a)) => a.mavtype,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        ack(&r.send(count(0))),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    assert_eq!(
        ack(&r.send(count(3))),
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    let out = r.send(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: T::MAV_MISSION_TYPE_ALL,
    }));
    assert_eq!(ack(&out), MavMissionResult::MAV_MISSION_ACCEPTED);
    let out = r.send(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }));
    assert_eq!(ack(&out), MavMissionResult::MAV_MISSION_ERROR);
}

#[test]
fn undecodable_mission_frames_get_an_error_ack() {
    let mut r = Rig::default();
    // MISSION_REQUEST_INT with mission type 77 (no such type): UNSUPPORTED,
    // the type echoed as ArduPilot does (so this ack is undecodable to a
    // strict decoder like ours; read it raw).
    let f = r
        .gcs
        .encode_raw(MISSION_REQUEST_INT_DATA::ID, &[0, 0, 1, 1, 77]);
    r.v.handle_frame(&f, false, r.now_us);
    let acks: Vec<Frame> =
        r.v.take_frames()
            .filter(|f| f.msg_id() == MISSION_ACK_DATA::ID)
            .collect();
    assert_eq!(acks.len(), 1);
    let p = acks[0].payload();
    assert_eq!(
        (p[0], p[1], p[2], p[3]),
        (
            255,
            190,
            MavMissionResult::MAV_MISSION_UNSUPPORTED as u8,
            77
        )
    );
    // MISSION_ITEM_INT with an unknown frame number.
    let mut p = [0u8; 38];
    p[30..32].copy_from_slice(&16u16.to_le_bytes());
    p[32] = 1;
    p[34] = 250;
    let f = r.gcs.encode_raw(MISSION_ITEM_INT_DATA::ID, &p);
    let out = r.send_frame(&f);
    assert!(
        matches!(mission_reply(&out), Some(MavMessage::MISSION_ACK(a))
        if a.mavtype == MavMissionResult::MAV_MISSION_ERROR)
    );
    // Addressed to another system: silence.
    p[32] = 9;
    let f = r.gcs.encode_raw(MISSION_ITEM_INT_DATA::ID, &p);
    assert!(mission_reply(&r.send_frame(&f)).is_none());
}

#[test]
fn autopilot_version_advertises_the_mission_protocols() {
    let r = Rig::default();
    let MavMessage::AUTOPILOT_VERSION(a) = r.v.autopilot_version() else {
        panic!()
    };
    use MavProtocolCapability as C;
    assert!(a.capabilities.contains(
        C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | C::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | C::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    ));
}

#[test]
fn turbidity_reaches_ground_stations_from_the_vehicle_once_a_second() {
    let mut r = Rig::default();
    r.run_s(5.0);
    let mv = r.board.turbidity_mv() as f32;
    let got: Vec<(String, f32)> = r
        .seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::NAMED_VALUE_FLOAT(n) => {
                Some((n.name.to_str().unwrap_or("").to_string(), n.value))
            }
            _ => None,
        })
        .filter(|(n, _)| n.starts_with("TURB"))
        .collect();
    let volts: Vec<f32> = got
        .iter()
        .filter(|g| g.0 == "TURB_V")
        .map(|g| g.1)
        .collect();
    let ntus: Vec<f32> = got
        .iter()
        .filter(|g| g.0 == "TURB_NTU")
        .map(|g| g.1)
        .collect();
    assert!((4..=6).contains(&volts.len()), "{got:?}");
    assert_eq!(volts.len(), ntus.len());
    let last_v = *volts.last().unwrap();
    assert!(
        (last_v * 1000.0 - mv).abs() < 40.0,
        "{last_v} V vs the board's {mv} mV"
    );
    let want_ntu = payload::ntu(last_v, r.v.params());
    assert_eq!(*ntus.last().unwrap(), want_ntu);
    assert!(want_ntu > 0.0 && want_ntu < 3000.0, "{want_ntu}");
    assert_eq!(r.v.turbidity().map(|t| t.volts), Some(last_v));
    // A new calibration applies to the next report.
    r.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 0.0,
        target_system: 1,
        target_component: 1,
        param_id: "TURB_NTU_A2".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    r.run_s(1.1);
    let v = r.v.turbidity().unwrap().volts;
    assert_eq!(r.v.turbidity().unwrap().ntu, (5742.3 * v - 4352.9).max(0.0));
}

#[test]
fn the_boards_statustexts_are_relayed_with_a_prefix_and_their_severity() {
    let mut r = Rig::default();
    r.run_s(0.5);
    let mut board = Encoder::new(1, crate::mav::BOARD_COMP_ID);
    let f = board.encode(&MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: MavSeverity::MAV_SEVERITY_ERROR,
        text: "IMU: no MPU-9250".into(),
        ..Default::default()
    }));
    r.v.handle_frame(&f, true, r.now_us);
    r.pump();
    let relayed: Vec<&STATUSTEXT_DATA> = r
        .seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(t) => Some(t),
            _ => None,
        })
        .collect();
    let t = relayed.last().expect("a STATUSTEXT");
    assert_eq!(t.text.to_str().unwrap(), "board: IMU: no MPU-9250");
    assert_eq!(t.severity, MavSeverity::MAV_SEVERITY_ERROR);
    // A board that sends its buffer's stale bytes after the text's zero:
    // only the text is relayed, and the rest of the field is zeros.
    let mut stale = [b'#'; 50];
    stale[..7].copy_from_slice(b"IMU: ok");
    stale[7] = 0;
    let f = board.encode(&MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: MavSeverity::MAV_SEVERITY_INFO,
        text: stale.into(),
        ..Default::default()
    }));
    let start = r.seen.len();
    r.v.handle_frame(&f, true, r.now_us);
    r.pump();
    let t = r.seen[start..]
        .iter()
        .find_map(|m| match m {
            MavMessage::STATUSTEXT(t) => Some(t),
            _ => None,
        })
        .expect("relayed");
    assert_eq!(t.text.to_str().unwrap(), "board: IMU: ok");
    assert!(t.text[14..].iter().all(|&b| b == 0), "{:?}", &t.text[..]);
}
