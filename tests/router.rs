//! The daemon as a router, over real loopback sockets: three UDP ground
//! stations and one TCP client at once.

mod common;

use std::io::Write;
use std::net::{TcpStream, UdpSocket};
use std::time::Duration;

use common::*;
use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{crc_x25, Encoder, Frame, Splitter};

struct Gcs<S: FrameSource> {
    sock: S,
    split: Splitter,
    enc: Encoder,
}

fn heartbeat(enc: &mut Encoder) -> Frame {
    enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    }))
}

/// True when `frames` holds a frame with exactly these bytes.
fn has(frames: &[Frame], f: &Frame) -> bool {
    frames.iter().any(|g| g.bytes() == f.bytes())
}

#[test]
fn routes_by_target_broadcasts_to_all_but_sender_and_forwards_unknown_ids() {
    let dir = temp_dir("router");
    let udp = free_udp_port();
    let tcp = free_tcp_port();
    let _d = Daemon::start(
        &[
            "run",
            "--gcs",
            &format!("udpin:127.0.0.1:{udp}"),
            "--gcs",
            &format!("tcpin:127.0.0.1:{tcp}"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let mk_udp = |sys: u8| {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        s.connect(("127.0.0.1", udp)).unwrap();
        Gcs {
            sock: s,
            split: Splitter::new(),
            enc: Encoder::new(sys, 190),
        }
    };
    let mut a = mk_udp(201);
    let mut b = mk_udp(202);
    let mut c = mk_udp(203);
    let stream = (0..100)
        .find_map(|_| {
            TcpStream::connect(("127.0.0.1", tcp)).ok().or_else(|| {
                std::thread::sleep(Duration::from_millis(50));
                None
            })
        })
        .expect("daemon's TCP server");
    let mut d = Gcs {
        sock: stream,
        split: Splitter::new(),
        enc: Encoder::new(204, 190),
    };
    // Every station introduces itself, so the router learns where it lives.
    for g in [&mut a, &mut b, &mut c] {
        let hb = heartbeat(&mut g.enc);
        g.sock.send(hb.bytes()).unwrap();
    }
    let hb = heartbeat(&mut d.enc);
    d.sock.write_all(hb.bytes()).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let settle = Duration::from_millis(100);
    for g in [&mut a, &mut b, &mut c] {
        collect(&mut g.sock, &mut g.split, settle);
    }
    collect(&mut d.sock, &mut d.split, settle);

    // A command from A to B reaches B only.
    let to_b = a.enc.encode(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 202,
        target_component: 190,
        command: MavCmd::MAV_CMD_DO_SET_SERVO,
        param1: 3.0,
        ..Default::default()
    }));
    a.sock.send(to_b.bytes()).unwrap();
    // A broadcast from A reaches B, C and D, not A.
    let bcast = a
        .enc
        .encode(&MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
            time_boot_ms: 7,
            name: "probe".into(),
            value: 1.5,
        }));
    a.sock.send(bcast.bytes()).unwrap();
    // A frame whose id no dialect knows, from C: forwarded byte for byte.
    let mut raw = vec![0xFD, 3, 0, 0, 9, 203, 190, 0xEF, 0xCD, 0xAB, 1, 2, 3];
    let crc = crc_x25(0xFFFF, &raw[1..]);
    raw.extend_from_slice(&crc.to_le_bytes());
    let mut s = Splitter::new();
    let mut unknown = None;
    s.push(&raw, |f| unknown = Some(f));
    let unknown = unknown.unwrap();
    c.sock.send(&raw).unwrap();
    // A MAVLink 1 frame from D stays MAVLink 1.
    let mut v1 = vec![0xFE, 9, 42, 204, 190, 0, 0, 0, 0, 0, 6, 8, 0, 0, 3];
    let crc = crc_x25(crc_x25(0xFFFF, &v1[1..]), &[50]);
    v1.extend_from_slice(&crc.to_le_bytes());
    let mut v1f = None;
    Splitter::new().push(&v1, |f| v1f = Some(f));
    let v1f = v1f.unwrap();
    d.sock.write_all(&v1).unwrap();

    let window = Duration::from_millis(700);
    let got_a = collect(&mut a.sock, &mut a.split, window);
    let got_b = collect(&mut b.sock, &mut b.split, Duration::from_millis(50));
    let got_c = collect(&mut c.sock, &mut c.split, Duration::from_millis(50));
    let got_d = collect(&mut d.sock, &mut d.split, Duration::from_millis(50));

    assert!(has(&got_b, &to_b), "B did not get its command");
    assert!(!has(&got_a, &to_b) && !has(&got_c, &to_b) && !has(&got_d, &to_b));

    assert!(has(&got_b, &bcast) && has(&got_c, &bcast) && has(&got_d, &bcast));
    assert!(!has(&got_a, &bcast), "broadcast echoed to its sender");

    assert!(has(&got_a, &unknown) && has(&got_b, &unknown) && has(&got_d, &unknown));
    assert!(!has(&got_c, &unknown));

    assert!(has(&got_a, &v1f) && has(&got_b, &v1f) && has(&got_c, &v1f));
    assert!(!has(&got_d, &v1f));
    assert!(got_a
        .iter()
        .any(|f| f.bytes() == v1f.bytes() && f.version() == rovpilot::mav::Version::V1));

    // And every station sees the vehicle.
    for got in [&got_a, &got_b, &got_c, &got_d] {
        assert!(got
            .iter()
            .any(|f| f.msg_id() == 0 && f.sys_id() == 1 && f.comp_id() == 1));
    }
}

/// The vehicle answers a parameter list or read on the link that asked, as
/// ArduPilot answers on the channel that asked; a change made by PARAM_SET
/// is announced to every station.
#[test]
fn parameter_answers_go_to_the_asker_and_changes_to_everyone() {
    let dir = temp_dir("router-params");
    let udp = free_udp_port();
    let _d = Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            &format!("udpin:127.0.0.1:{udp}"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let mk = |sys: u8| {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        s.connect(("127.0.0.1", udp)).unwrap();
        (s, Encoder::new(sys, 190))
    };
    let (a, mut ea) = mk(201);
    let (b, mut eb) = mk(202);
    for _ in 0..20 {
        let _ = a.send(heartbeat(&mut ea).bytes());
        let _ = b.send(heartbeat(&mut eb).bytes());
        std::thread::sleep(Duration::from_millis(50));
    }
    let values = |frames: &[Frame]| -> Vec<PARAM_VALUE_DATA> {
        frames
            .iter()
            .filter_map(|f| match f.decode() {
                Ok(MavMessage::PARAM_VALUE(p)) => Some(p),
                _ => None,
            })
            .collect()
    };
    let list = ea.encode(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
    a.send(list.bytes()).unwrap();
    let (mut sa, mut sb) = (Splitter::new(), Splitter::new());
    let (mut ra, mut rb) = (a.try_clone().unwrap(), b.try_clone().unwrap());
    let got_b = std::thread::spawn(move || {
        let f = collect(&mut rb, &mut sb, Duration::from_secs(2));
        (f, rb, sb)
    });
    let got_a = values(&collect(&mut ra, &mut sa, Duration::from_secs(2)));
    let (frames_b, mut rb, mut sb) = got_b.join().unwrap();
    let got_b = values(&frames_b);
    let count = got_a.first().map(|p| p.param_count as usize).unwrap_or(0);
    assert!(count > 20, "a got {} values", got_a.len());
    assert_eq!(got_a.len(), count, "the asker gets the whole list");
    assert!(
        got_b.is_empty(),
        "b got {} values it did not ask for",
        got_b.len()
    );

    let set = eb.encode(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "YAW_KP".into(),
        param_value: 123.0,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    b.send(set.bytes()).unwrap();
    let got_b = std::thread::spawn(move || collect(&mut rb, &mut sb, Duration::from_secs(1)));
    let got_a = values(&collect(&mut ra, &mut sa, Duration::from_secs(1)));
    let got_b = values(&got_b.join().unwrap());
    for (who, got) in [("a", &got_a), ("b", &got_b)] {
        assert!(
            got.iter()
                .any(|p| p.param_id.to_str().unwrap_or("") == "YAW_KP" && p.param_value == 123.0),
            "{who} was not told of the change"
        );
    }
}
