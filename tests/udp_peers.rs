//! A UDP server's peers over real loopback sockets: a ground station that
//! closes its socket (a restart: it comes back from another port) is
//! silenced at once and forgotten within seconds, not after the 30 s
//! silence; `peer_timeout=S` forgets a silent one sooner; a bad
//! `peer_timeout` is refused with the reason.

mod common;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use common::{eventually, free_udp_port, temp_dir, Daemon};
use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::Encoder;

fn status(d: &Daemon) -> serde_json::Value {
    let text = std::fs::read_to_string(d.dir.join("status.json")).unwrap_or_default();
    serde_json::from_str(&text).unwrap_or_default()
}

/// The status entry of the link from local port `port`, if it exists.
fn link_from(d: &Daemon, port: u16) -> Option<serde_json::Value> {
    let want = format!("<-127.0.0.1:{port}");
    status(d)["links"]
        .as_array()?
        .iter()
        .find(|l| l["name"].as_str().is_some_and(|n| n.ends_with(&want)))
        .cloned()
}

fn station(udp: u16, sys: u8) -> (UdpSocket, Encoder, u16) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(("127.0.0.1", udp)).unwrap();
    let port = s.local_addr().unwrap().port();
    (s, Encoder::new(sys, 190), port)
}

fn heartbeat(enc: &mut Encoder) -> Vec<u8> {
    enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..Default::default()
    }))
    .bytes()
    .to_vec()
}

fn start(name: &str, udpin: &str) -> Daemon {
    let dir = temp_dir(name);
    Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            udpin,
            "--params",
            "p.parm",
            "--status",
            "status.json",
        ],
        &dir,
    )
}

#[test]
fn a_station_that_closes_its_socket_is_forgotten_within_seconds() {
    let udp = free_udp_port();
    let d = start("udp-closed", &format!("udpin:127.0.0.1:{udp}"));
    let (a, mut ea, a_port) = station(udp, 201);
    let (b, mut eb, b_port) = station(udp, 202);
    assert!(
        eventually(Duration::from_secs(5), || {
            let _ = a.send(&heartbeat(&mut ea));
            let _ = b.send(&heartbeat(&mut eb));
            std::thread::sleep(Duration::from_millis(50));
            link_from(&d, a_port).is_some() && link_from(&d, b_port).is_some()
        }),
        "both stations became links: {}",
        status(&d)
    );
    // A restarts: its socket closes, the vehicle's frames for it bounce.
    drop(a);
    let closed = Instant::now();
    let forgotten = eventually(Duration::from_secs(8), || {
        let _ = b.send(&heartbeat(&mut eb));
        std::thread::sleep(Duration::from_millis(50));
        link_from(&d, a_port).is_none()
    });
    let after = closed.elapsed();
    assert!(forgotten, "still a link after {after:?}: {}", status(&d));
    assert!(after < Duration::from_secs(8), "{after:?}");
    assert!(link_from(&d, b_port).is_some(), "b is kept");
    let log = std::fs::read_to_string(d.dir.join("daemon.log")).unwrap_or_default();
    assert!(
        log.contains(&format!(
            "127.0.0.1:{a_port} on 127.0.0.1:{udp} unreachable"
        )),
        "the reason is logged: {log}"
    );
    eprintln!("closed station forgotten {after:?} after its socket closed");
}

#[test]
fn peer_timeout_forgets_a_silent_station_sooner() {
    let udp = free_udp_port();
    let d = start(
        "udp-timeout",
        &format!("udpin:127.0.0.1:{udp},peer_timeout=1"),
    );
    let (a, mut ea, a_port) = station(udp, 201);
    assert!(eventually(Duration::from_secs(5), || {
        let _ = a.send(&heartbeat(&mut ea));
        std::thread::sleep(Duration::from_millis(50));
        link_from(&d, a_port).is_some()
    }));
    // Silent, its socket still open: no ICMP, only the timeout.
    let quiet = Instant::now();
    assert!(
        eventually(Duration::from_secs(4), || link_from(&d, a_port).is_none()),
        "a silent station kept for {:?}",
        quiet.elapsed()
    );
    assert!(quiet.elapsed() >= Duration::from_millis(900));
    drop(a);
}

#[test]
fn a_bad_peer_timeout_is_refused_with_the_reason() {
    let dir = temp_dir("udp-bad-timeout");
    for (url, why) in [
        ("udpin:127.0.0.1:1,peer_timeout=0", "outside"),
        ("udpin:127.0.0.1:1,peer_timeout=soon", "not a number"),
        ("udpout:127.0.0.1:1,peer_timeout=5", "only a udpin"),
    ] {
        let out = common::rovpilot(&["run", "--gcs", url, "--params", "p.parm"], &dir);
        assert!(!out.status.success(), "{url} was taken");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("peer_timeout") && err.contains(why),
            "{url}: {err}"
        );
    }
}
