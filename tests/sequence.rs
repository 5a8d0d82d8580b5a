//! Sequence numbers per link: the vehicle's frames to a ground station count
//! up without gaps, idle and armed, although the vehicle also sends 50
//! thruster commands a second to the board on another link (ArduPilot keeps
//! one counter per channel; a shared counter made every station see about
//! 67 % loss).

mod common;

use std::collections::HashMap;
use std::net::UdpSocket;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Frame, Splitter};

/// Frames the sequence numbers say were lost, per (system, component).
fn gaps(frames: &[Frame]) -> HashMap<(u8, u8), (u64, u64)> {
    let mut last: HashMap<(u8, u8), u8> = HashMap::new();
    let mut out: HashMap<(u8, u8), (u64, u64)> = HashMap::new();
    for f in frames {
        let src = (f.sys_id(), f.comp_id());
        let e = out.entry(src).or_default();
        e.0 += 1;
        if let Some(prev) = last.insert(src, f.seq()) {
            e.1 += f.seq().wrapping_sub(prev).wrapping_sub(1) as u64;
        }
    }
    out
}

#[test]
fn a_ground_station_sees_no_gaps_in_the_vehicles_sequence_idle_or_armed() {
    let dir = common::temp_dir("sequence");
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = sock.local_addr().unwrap().port();
    let gcs = format!("udpout:127.0.0.1:{port}");
    let _d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let mut split = Splitter::new();
    let mut buf = [0u8; 65536];
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let (_, daemon) = sock.recv_from(&mut buf).expect("the vehicle sends to us");
    let mut enc = Encoder::new(255, 190);
    let mut send = |m: &MavMessage| {
        sock.send_to(enc.encode(m).bytes(), daemon).unwrap();
    };
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    });
    send(&hb);
    // Let the estimator align, then count 2 s idle.
    std::thread::sleep(Duration::from_millis(1500));
    let mut src = sock.try_clone().unwrap();
    let idle = common::collect(&mut src, &mut split, Duration::from_secs(2));
    send(&hb);
    send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }));
    send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        r: 300,
        z: 500,
        ..Default::default()
    }));
    let armed = common::collect(&mut src, &mut split, Duration::from_secs(2));
    let was_armed = armed.iter().any(|f| {
        f.comp_id() == 1
            && matches!(f.decode(), Ok(MavMessage::HEARTBEAT(h))
                if h.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED))
    });
    assert!(was_armed, "the vehicle armed");
    for (what, frames) in [("idle", &idle), ("armed", &armed)] {
        let g = gaps(frames);
        let (n, lost) = g[&(1, 1)];
        assert!(n > 50, "{what}: only {n} frames from 1/1");
        assert_eq!(
            lost, 0,
            "{what}: {lost} of {n} frames from 1/1 missing by sequence"
        );
    }
}
