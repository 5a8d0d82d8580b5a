//! The web server as a hub link, through the real binary: a browser cannot
//! get past signing, a network-facing server needs signing or a word, a
//! taken port is told, and a page that stops reading costs drops on its
//! own link only.

mod common;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use common::{free_tcp_port, free_udp_port, temp_dir, wait_tcp, Daemon};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::Message;

const KEY_HEX: &str = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

fn arm_json() -> String {
    json!({"header": {"system_id": 255, "component_id": 240, "sequence": 1},
           "message": {"type": "COMMAND_LONG", "target_system": 1, "target_component": 1,
                       "command": {"type": "MAV_CMD_COMPONENT_ARM_DISARM"},
                       "param1": 1.0, "confirmation": 0}})
    .to_string()
}

/// Sends an arm command from a page and returns what came back within
/// `wait`: the `Ok(N)` reply and the COMMAND_ACK's result, if any.
async fn arm_from_page(port: u16, wait: Duration) -> (String, Option<String>) {
    let url = format!("ws://127.0.0.1:{port}/v1/ws/mavlink");
    let (mut ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
    ws.send(Message::text(arm_json())).await.unwrap();
    let (mut reply, mut ack) = (String::new(), None);
    let end = tokio::time::Instant::now() + wait;
    while let Ok(Some(Ok(m))) = tokio::time::timeout_at(end, ws.next()).await {
        let Message::Text(t) = m else { continue };
        if !t.starts_with('{') {
            reply = t.to_string();
            continue;
        }
        let v: Value = serde_json::from_str(&t).unwrap();
        if v["message"]["type"] == "COMMAND_ACK" {
            ack = v["message"]["result"]["type"].as_str().map(String::from);
            break;
        }
    }
    (reply, ack)
}

fn start(dir: &std::path::Path, web: &str, extra: &[&str]) -> Daemon {
    let gcs = format!("udpin:127.0.0.1:{}", free_udp_port());
    let mut args = vec![
        "run", "--sitl", "--gcs", &gcs, "--params", "p.parm", "--web", web,
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--status", "status.json"]);
    Daemon::start(&args, dir)
}

#[test]
fn a_signing_vehicle_takes_no_unsigned_command_from_a_page() {
    let dir = temp_dir("web-signing");
    std::fs::write(dir.join("signing.key"), KEY_HEX).unwrap();
    let port = free_tcp_port();
    let mut d = start(&dir, &port.to_string(), &["--signing-key", "signing.key"]);
    assert!(wait_tcp(port), "no web server");
    let (reply, ack) = runtime().block_on(arm_from_page(port, Duration::from_secs(2)));
    assert!(reply.starts_with("Ok("), "{reply}");
    assert_eq!(ack, None, "an unsigned command was answered");
    assert!(common::eventually(Duration::from_secs(3), || {
        common::status_counter(&dir, "gcs", "unsigned") >= 1
    }));
    let status: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("status.json")).unwrap()).unwrap();
    assert_eq!(status["armed"], false);
    assert!(d.alive());

    // The page's links take the URL options an endpoint takes: told to,
    // they take unsigned frames.
    drop(d);
    let port = free_tcp_port();
    let web = format!("127.0.0.1:{port},sign=optional");
    let _d = start(&dir, &web, &["--signing-key", "signing.key"]);
    assert!(wait_tcp(port));
    let (_, ack) = runtime().block_on(async {
        // The vehicle needs its attitude before it arms.
        tokio::time::sleep(Duration::from_millis(500)).await;
        arm_from_page(port, Duration::from_secs(3)).await
    });
    assert_eq!(ack.as_deref(), Some("MAV_RESULT_ACCEPTED"));
}

#[test]
fn the_network_needs_signing_or_a_word() {
    let dir = temp_dir("web-insecure");
    let port = free_tcp_port();
    let web = format!("0.0.0.0:{port}");
    let out = common::rovpilot(
        &["run", "--sitl", "--params", "p.parm", "--web", &web],
        &dir,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--web-insecure") && err.contains("signing"),
        "{err}"
    );

    let mut d = start(&dir, &web, &["--web-insecure"]);
    assert!(wait_tcp(port));
    assert!(d.alive());
    drop(d);
    let log = std::fs::read_to_string(dir.join("daemon.log")).unwrap();
    assert!(log.contains("without signing"), "{log}");
}

#[test]
fn a_taken_port_is_an_error_when_asked_for_and_a_warning_by_default() {
    let dir = temp_dir("web-taken");
    let held = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = held.local_addr().unwrap().port();
    let web = port.to_string();
    let out = common::rovpilot(
        &["run", "--sitl", "--params", "p.parm", "--web", &web],
        &dir,
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&format!("--web 127.0.0.1:{port}")), "{err}");

    // The default port: taken by this test if it can, else by someone
    // else already; either way the daemon runs on without its page.
    let _default = std::net::TcpListener::bind("127.0.0.1:6040");
    let gcs = format!("udpin:127.0.0.1:{}", free_udp_port());
    let mut d = Daemon::start(
        &["run", "--sitl", "--gcs", &gcs, "--params", "p.parm"],
        &dir,
    );
    assert!(common::eventually(Duration::from_secs(5), || {
        std::fs::read_to_string(dir.join("daemon.log")).is_ok_and(|l| l.contains("API off"))
    }));
    assert!(d.alive());
}

/// A page that stops reading while another station floods the links:
/// its queue drops and counts, and a ground station on UDP still gets
/// the vehicle's ATTITUDE at its full rate (10 Hz unless asked otherwise).
#[test]
fn a_page_that_stops_reading_costs_its_own_link_only() {
    let dir = temp_dir("web-slow");
    let port = free_tcp_port();
    let udp = free_udp_port();
    let gcs = format!("udpin:127.0.0.1:{udp}");
    let web = port.to_string();
    let _d = Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--web",
            &web,
            "--status",
            "status.json",
        ],
        &dir,
    );
    assert!(wait_tcp(port));
    let rt = runtime();
    // A small receive window: the page's socket fills in moments.
    let _stuck = rt.block_on(async {
        let sock = tokio::net::TcpSocket::new_v4().unwrap();
        sock.set_recv_buffer_size(4096).unwrap();
        let tcp = sock
            .connect(format!("127.0.0.1:{port}").parse().unwrap())
            .await
            .unwrap();
        let url = format!("ws://127.0.0.1:{port}/v1/ws/mavlink");
        tokio_tungstenite::client_async(url, tcp).await.unwrap().0
    });
    let station = UdpSocket::bind("127.0.0.1:0").unwrap();
    station.connect(("127.0.0.1", udp)).unwrap();
    station
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut enc = rovpilot::mav::Encoder::new(200, 1);
    let mut splitter = rovpilot::mav::Splitter::new();
    let mut buf = [0u8; 65536];
    let (mut attitudes, mut since) = (0u32, None::<Instant>);
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(6) {
        // Telemetry of another vehicle (system 200): routed to every
        // ground-station link, the page's too, about 20,000 frames/s.
        for i in 0..200u32 {
            let m = mavlink::dialects::ardupilotmega::MavMessage::NAMED_VALUE_FLOAT(
                mavlink::dialects::ardupilotmega::NAMED_VALUE_FLOAT_DATA {
                    time_boot_ms: i,
                    value: i as f32,
                    name: (*b"FLOODING__").into(),
                },
            );
            let _ = station.send(enc.encode(&m).bytes());
        }
        while let Ok(n) = station.recv(&mut buf) {
            splitter.push(&buf[..n], |f| {
                if f.sys_id() == 1 && f.msg_id() == 30 && since.is_some() {
                    attitudes += 1;
                }
            });
        }
        if since.is_none() && start.elapsed() > Duration::from_secs(2) {
            since = Some(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let secs = since.unwrap().elapsed().as_secs_f64();
    let rate = attitudes as f64 / secs;
    std::thread::sleep(Duration::from_millis(1200));
    let status: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("status.json")).unwrap()).unwrap();
    let page = status["links"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"].as_str().unwrap().starts_with("web:ws"))
        .unwrap()
        .clone();
    println!("ATTITUDE at the station {rate:.1}/s; the page's link: {page}");
    assert!(page["drops"].as_u64().unwrap() > 1000, "{page}");
    assert!(
        rate > 9.5,
        "ATTITUDE at {rate:.1}/s while the page was stuck"
    );
}
