//! A broken parameter file: the daemon still starts (on defaults), says
//! where the file is wrong, refuses to arm and to change parameters, and
//! leaves the file exactly as it was.

mod common;

use std::net::UdpSocket;
use std::time::Duration;

use common::*;
use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::vehicle::commands::command_long;

#[test]
fn broken_params_file_blocks_arming_and_is_never_overwritten() {
    let dir = temp_dir("bad-params");
    let text = "YAW_KP 300\nYAW_KI seventy\n";
    std::fs::write(dir.join("bad.parm"), text).unwrap();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = sock.local_addr().unwrap().port();
    let mut d = Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            &format!("udpout:127.0.0.1:{port}"),
            "--params",
            "bad.parm",
        ],
        &dir,
    );
    let mut split = Splitter::new();
    let mut buf = [0u8; 2048];
    sock.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let (_, daemon) = sock.recv_from(&mut buf).expect("the daemon runs");
    let mut enc = Encoder::new(255, 190);
    std::thread::sleep(Duration::from_millis(500));
    let send = |m: &MavMessage, enc: &mut Encoder| {
        sock.send_to(enc.encode(m).bytes(), daemon).unwrap();
    };
    send(
        &command_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 2989.0, 0.0, 0.0],
        ),
        &mut enc,
    );
    let mut texts = Vec::new();
    let ack = wait_for(
        &mut sock.try_clone().unwrap(),
        &mut split,
        Duration::from_secs(3),
        |f| {
            if let Ok(MavMessage::STATUSTEXT(t)) = f.decode() {
                texts.push(t.text.to_str().unwrap_or("").to_string());
            }
            f.msg_id() == 77
        },
    )
    .expect("an ack");
    assert_eq!(
        ack.payload()[2],
        MavResult::MAV_RESULT_FAILED as u8,
        "armed on defaults"
    );
    assert!(texts.iter().any(|t| t.contains("bad.parm:2")), "{texts:?}");
    send(
        &MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: 1,
            target_component: 1,
            param_id: "YAW_KP".into(),
            param_value: 100.0,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        &mut enc,
    );
    let echo = wait_for(
        &mut sock.try_clone().unwrap(),
        &mut split,
        Duration::from_secs(3),
        |f| f.msg_id() == 22,
    )
    .expect("an echo");
    match echo.decode().unwrap() {
        MavMessage::PARAM_VALUE(p) => assert_eq!(p.param_value, 260.0, "the default, unchanged"),
        m => panic!("{m:?}"),
    }
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(std::fs::read_to_string(dir.join("bad.parm")).unwrap(), text);
    assert!(d.alive());
}

#[test]
fn a_broken_or_missing_signing_key_stops_the_daemon_with_its_name() {
    // Running unsigned because a key file was unreadable would open the
    // vehicle to anyone; the daemon refuses to start instead.
    let dir = common::temp_dir("bad-key");
    std::fs::create_dir_all(dir.join("params")).unwrap();
    std::fs::write(dir.join("params/signing.key"), "\n").unwrap();
    let out = common::rovpilot(&["run", "--sitl", "--params", "params/rovpilot.parm"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("signing.key:1"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("params/signing.key")).unwrap(),
        "\n"
    );

    let out = common::rovpilot(
        &[
            "run",
            "--sitl",
            "--params",
            "p.parm",
            "--signing-key",
            "nope.key",
        ],
        &dir,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("nope.key"), "{err}");

    std::fs::write(dir.join("params/signing.timestamp"), "later\n").unwrap();
    std::fs::write(dir.join("params/signing.key"), "passphrase\n").unwrap();
    let out = common::rovpilot(&["run", "--sitl", "--params", "params/rovpilot.parm"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("signing.timestamp:1"), "{err}");
}
