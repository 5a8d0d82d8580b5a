//! Ground-station link faults against `rovpilot run --sitl`, over real
//! loopback sockets: a TCP client that stops reading, ground stations that
//! vanish mid-stream, and a UDP flood from one and from many source ports.
//! In every case a healthy ground station keeps getting its COMMAND_ACKs
//! promptly, the control loop keeps running, the faulty link's losses are
//! counted, and the daemon's memory stays bounded.

mod common;

use std::io::Write;
use std::net::{TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use rovpilot::gcs_client::Client;
use rovpilot::mav::{Encoder, Frame};

fn status(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
    serde_json::from_str(&text).unwrap_or_default()
}

fn links<'a>(s: &'a serde_json::Value, prefix: &str) -> Vec<&'a serde_json::Value> {
    s["links"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|l| l["name"].as_str().is_some_and(|n| n.starts_with(prefix)))
        .collect()
}

/// Resident memory of a process, in MB.
fn rss_mb(pid: u32) -> f64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

fn start(name: &str, gcs: &[String]) -> common::Daemon {
    let dir = common::temp_dir(name);
    let mut args = vec!["--log-level", "warn", "run", "--sitl"];
    for g in gcs {
        args.extend(["--gcs", g.as_str()]);
    }
    args.extend(["--params", "p.parm", "--status", "status.json"]);
    common::Daemon::start(&args, &dir)
}

/// The healthy ground station: COMMAND_ACK round trips, the slowest one.
fn ack_round_trips(c: &mut Client, n: usize) -> Duration {
    let mut worst = Duration::ZERO;
    for _ in 0..n {
        let t = Instant::now();
        let r = c.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, [148.0, 0.0, 0.0, 0.0]);
        assert!(r.is_ok(), "no COMMAND_ACK after {:?}: {r:?}", t.elapsed());
        worst = worst.max(t.elapsed());
        std::thread::sleep(Duration::from_millis(20));
    }
    worst
}

/// Board frames still flow to a ground station: the control loop runs.
/// (The healthy station's endpoint says `board=forward`, so it sees them.)
fn board_frames_per_s(c: &mut Client) -> f64 {
    let mut n = 0;
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(1) {
        let _ = c.wait(Duration::from_millis(50), |f| {
            if f.msg_id() == 26 && f.comp_id() == 158 {
                n += 1;
            }
            false
        });
    }
    n as f64 / t.elapsed().as_secs_f64()
}

fn frame(enc: &mut Encoder, m: &MavMessage) -> Frame {
    enc.encode(m)
}

#[test]
fn a_tcp_client_that_stops_reading_stalls_no_one() {
    let tcp = common::free_tcp_port();
    let mut d = start(
        "slow-tcp",
        &[format!("tcpin:127.0.0.1:{tcp},board=forward")],
    );
    assert!(common::wait_tcp(tcp));
    // The healthy ground station is on TCP too, so that the flood of
    // PARAM_VALUEs it also receives is not lost in its own socket buffer.
    let mut healthy = Client::connect(&format!("tcp:127.0.0.1:{tcp}")).unwrap();
    let idle = ack_round_trips(&mut healthy, 10);

    // The slow client asks for the parameter list again and again (20
    // PARAM_VALUEs each) and never reads a byte.
    let mut slow = TcpStream::connect(("127.0.0.1", tcp)).unwrap();
    nix::sys::socket::setsockopt(&slow, nix::sys::socket::sockopt::RcvBuf, &4096).unwrap();
    let mut enc = Encoder::new(254, 190);
    let list = frame(
        &mut enc,
        &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
    );
    let t = Instant::now();
    let mut worst = Duration::ZERO;
    while t.elapsed() < Duration::from_secs(4) {
        for _ in 0..20 {
            slow.write_all(list.bytes()).unwrap();
        }
        healthy.drain();
        worst = worst.max(ack_round_trips(&mut healthy, 1));
    }
    let rate = board_frames_per_s(&mut healthy);
    assert!(d.alive());
    assert!(
        common::eventually(Duration::from_secs(3), || {
            // The slow client is the one that sent the most.
            let s = status(&d.dir);
            links(&s, "tcp:")
                .iter()
                .max_by_key(|l| l["frames_in"].as_u64().unwrap_or(0))
                .is_some_and(|l| l["drops"].as_u64().unwrap_or(0) > 0)
        }),
        "the slow link's queue never overflowed: {}",
        status(&d.dir)
    );
    let mem = rss_mb(d.child.id());
    eprintln!(
        "slow TCP client: ack idle {idle:?}, worst under load {worst:?}; board SCALED_IMU {rate:.0}/s; RSS {mem:.1} MB; {}",
        status(&d.dir)
    );
    let s = status(&d.dir);
    let board = links(&s, "sitl");
    assert_eq!(
        board[0]["drops"].as_u64(),
        Some(0),
        "the board link lost frames"
    );
    assert!(
        worst < Duration::from_millis(500),
        "acks slowed to {worst:?}"
    );
    assert!(rate > 40.0, "the board's 50 Hz fell to {rate:.0}/s");
    assert!(mem < 100.0, "RSS {mem:.1} MB");
    drop(slow);
}

#[test]
fn ground_stations_that_vanish_mid_stream_leave_no_trace() {
    let tcp = common::free_tcp_port();
    let udp = common::free_udp_port();
    let dead = common::free_udp_port();
    let mut d = start(
        "vanish",
        &[
            format!("tcpin:127.0.0.1:{tcp}"),
            format!("udpin:127.0.0.1:{udp},board=forward"),
            // Nobody listens here: every datagram draws an ICMP error.
            format!("udpout:127.0.0.1:{dead}"),
        ],
    );
    assert!(common::wait_tcp(tcp));
    let mut healthy = Client::open(&format!("udpout:127.0.0.1:{udp}")).unwrap();
    assert!((0..10).any(|_| healthy.wait_vehicle(Duration::from_secs(1)).is_ok()));
    let mut enc = Encoder::new(253, 190);
    let list = frame(
        &mut enc,
        &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
    );
    for round in 0..20 {
        // A TCP ground station asks for a stream and is gone before it is
        // sent (unread data makes the close a reset).
        let mut s = TcpStream::connect(("127.0.0.1", tcp)).unwrap();
        for _ in 0..10 {
            s.write_all(list.bytes()).unwrap();
        }
        drop(s);
        // A UDP ground station does the same and closes its socket.
        let u = UdpSocket::bind("127.0.0.1:0").unwrap();
        u.send_to(list.bytes(), ("127.0.0.1", udp)).unwrap();
        drop(u);
        if round % 5 == 0 {
            ack_round_trips(&mut healthy, 1);
        }
    }
    let worst = ack_round_trips(&mut healthy, 10);
    assert!(d.alive());
    assert!(
        worst < Duration::from_millis(500),
        "acks slowed to {worst:?}"
    );
    // The TCP links are gone from the hub; the UDP ones linger until their
    // 30 s silence, as MAVProxy's do.
    assert!(
        common::eventually(Duration::from_secs(5), || links(&status(&d.dir), "tcp:")
            .is_empty()),
        "TCP links left behind: {}",
        status(&d.dir)
    );
    let s = status(&d.dir);
    let dead_link = links(&s, &format!("udpout:127.0.0.1:{dead}"));
    assert_eq!(dead_link.len(), 1);
    assert!(board_frames_per_s(&mut healthy) > 40.0);
}

#[test]
fn a_udp_flood_from_one_port_and_from_many_is_absorbed() {
    let tcp = common::free_tcp_port();
    let udp = common::free_udp_port();
    let mut d = start(
        "udp-flood",
        &[
            format!("tcpin:127.0.0.1:{tcp},board=forward"),
            format!("udpin:127.0.0.1:{udp}"),
        ],
    );
    assert!(common::wait_tcp(tcp));
    let mut healthy = Client::connect(&format!("tcp:127.0.0.1:{tcp}")).unwrap();
    let idle = ack_round_trips(&mut healthy, 10);

    // One peer: valid heartbeats, parameter reads and sticks, and garbage,
    // as fast as one thread can send them.
    let mut enc = Encoder::new(252, 190);
    let mut burst = Vec::new();
    for m in [
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_GCS,
            ..Default::default()
        }),
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            target_system: 1,
            target_component: 1,
            param_index: 3,
            ..Default::default()
        }),
        MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            target: 1,
            z: 500,
            ..Default::default()
        }),
    ] {
        burst.extend_from_slice(frame(&mut enc, &m).bytes());
    }
    burst.extend_from_slice(b"\xfd\x09\x00garbage\xfe\x00");
    let flood = std::thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        let t = Instant::now();
        let mut sent = 0u64;
        while t.elapsed() < Duration::from_secs(3) {
            if s.send_to(&burst, ("127.0.0.1", udp)).is_ok() {
                sent += 1;
            }
        }
        sent
    });
    let mut worst = Duration::ZERO;
    while !flood.is_finished() {
        worst = worst.max(ack_round_trips(&mut healthy, 1));
    }
    let sent = flood.join().unwrap();

    // Many peers: 300 source ports, more than a server keeps.
    let socks: Vec<UdpSocket> = (0..300)
        .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    for _ in 0..3 {
        for s in &socks {
            let _ = s.send_to(&[0xfd, 0x01, 0x00], ("127.0.0.1", udp));
        }
        worst = worst.max(ack_round_trips(&mut healthy, 3));
    }
    assert!(d.alive());
    let peers = common::eventually(Duration::from_secs(3), || {
        links(&status(&d.dir), "udpin:").len() == rovpilot::endpoint::MAX_UDP_PEERS
    });
    let s = status(&d.dir);
    let mem = rss_mb(d.child.id());
    let garbage: u64 = links(&s, "udpin:")
        .iter()
        .map(|l| l["garbage_bytes"].as_u64().unwrap_or(0))
        .sum();
    eprintln!(
        "UDP flood: {sent} datagrams of 4 frames in 3 s ({:.0} frames/s); ack idle {idle:?}, worst {worst:?}; garbage bytes counted {garbage}; RSS {mem:.1} MB",
        sent as f64 * 4.0 / 3.0
    );
    assert!(peers, "peers kept: {}", links(&s, "udpin:").len());
    assert!(garbage > 0);
    assert!(
        worst < Duration::from_millis(500),
        "acks slowed to {worst:?}"
    );
    assert!(mem < 100.0, "RSS {mem:.1} MB");
    assert!(board_frames_per_s(&mut healthy) > 40.0);
}
