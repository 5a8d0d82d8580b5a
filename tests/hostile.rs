//! Hostile and broken input from a ground station, over real UDP against
//! `rovpilot run --sitl`: garbage and truncated frames are counted and
//! skipped without losing the good frame after them; impossible values
//! (NaN attitude targets, unknown modes, parameter names without a
//! terminator, extreme sticks) are refused or ignored; the daemon keeps
//! answering throughout.

mod common;

use std::time::Duration;

use mavlink::dialects::ardupilotmega::*;
use rovpilot::gcs_client::Client;
use rovpilot::mav::Encoder;

fn status_counter(path: &std::path::Path, link_prefix: &str, field: &str) -> u64 {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["links"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|l| {
            l["name"]
                .as_str()
                .is_some_and(|n| n.starts_with(link_prefix))
        })
        .map(|l| l[field].as_u64().unwrap_or(0))
        .sum()
}

#[test]
fn garbage_and_impossible_values_are_refused_and_the_daemon_keeps_answering() {
    let dir = common::temp_dir("hostile");
    let port = common::free_udp_port();
    let gcs = format!("udpin:127.0.0.1:{port}");
    let mut d = common::Daemon::start(
        &[
            "--log-level",
            "warn",
            "run",
            "--sitl",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--status",
            "status.json",
        ],
        &dir,
    );
    let mut c = Client::open(&format!("udpout:127.0.0.1:{port}")).unwrap();
    // The daemon may still be binding: say hello until it answers.
    assert!((0..10).any(|_| c.wait_vehicle(Duration::from_secs(1)).is_ok()));

    // Garbage, then a frame cut short, then a good PARAM_REQUEST_READ, in
    // one datagram: the good frame is answered, the rest counted.
    let mut enc = Encoder::new(255, 190);
    let good = enc.encode(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "YAW_KP".into(),
        param_index: -1,
    }));
    let cut = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
    let mut bytes = b"\x00\x13garbage\xfe\x01\xfd\xff\xff".to_vec();
    bytes.extend_from_slice(&cut.bytes()[..cut.bytes().len() - 4]);
    bytes.extend_from_slice(good.bytes());
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.send_to(&bytes, ("127.0.0.1", port)).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut split = rovpilot::mav::Splitter::new();
    let mut answered = false;
    let mut buf = [0u8; 65536];
    for _ in 0..30 {
        if let Ok(n) = sock.recv(&mut buf) {
            split.push(&buf[..n], |f| {
                answered |= matches!(f.decode(), Ok(MavMessage::PARAM_VALUE(p)) if p.param_id.to_str() == Ok("YAW_KP"));
            });
        }
        if answered {
            break;
        }
    }
    assert!(answered, "the good frame after the garbage was lost");
    assert!(common::eventually(Duration::from_secs(3), || {
        status_counter(&dir.join("status.json"), "udpin", "garbage_bytes") > 0
    }));

    // An unknown mode number is refused with a COMMAND_ACK, the mode unchanged.
    let r = c
        .command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 99.0, 0.0, 0.0])
        .unwrap();
    assert_ne!(r, 0, "mode 99 accepted");
    let r = c
        .command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, f32::NAN, 0.0, 0.0])
        .unwrap();
    assert_ne!(r, 0, "a NaN mode accepted");

    // NaN attitude target, extreme sticks, a name with no terminator: no
    // crash, and the name is refused with an unchanged value or a reason.
    c.send(&MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
        q: [f32::NAN; 4],
        body_yaw_rate: f32::NAN,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }))
    .unwrap();
    c.send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x: i16::MIN,
        y: i16::MAX,
        z: i16::MIN,
        r: i16::MIN,
        ..Default::default()
    }))
    .unwrap();
    c.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        target_system: 1,
        target_component: 1,
        param_id: "YAW_KPXXXXXXXXXX".into(),
        param_value: 1.0,
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
    .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    assert!(d.alive(), "the daemon died");
    // Still answering, and YAW_KP untouched.
    assert_eq!(c.get_param("YAW_KP").unwrap(), 260.0);
    let r = c
        .command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(r, 0, "arming after the storm of nonsense");
    // The refusals are counted in the status file.
    let top = |field: &str| -> u64 {
        let text = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        v[field].as_u64().unwrap_or(0)
    };
    assert!(
        common::eventually(Duration::from_secs(3), || top("refused_commands") >= 2
            && top("rejected_frames") >= 1),
        "refused {} rejected {}",
        top("refused_commands"),
        top("rejected_frames")
    );
}
