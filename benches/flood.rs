//! Heading hold under a ground-station flood: the real daemon with the SITL
//! board (the paper's plant, the MPU-9250 model) played over a pseudo-
//! terminal in lock-step by this benchmark: each sample goes out when the
//! thruster command for the previous one has come back. Side by side in one
//! run:
//! - idle: only the board and one quiet ground station;
//! - flood: a second ground station sends 50,000 frames per second over UDP
//!   (PARAM_REQUEST_READ, HEARTBEAT and neutral MANUAL_CONTROL, one frame per
//!   datagram), the load of a misbehaving script or a hostile peer.
//!
//! Reported: IMU-to-thruster latency (p50, p99, max), control cycles missed
//! (a sample whose command did not come back within 100 ms), the daemon's
//! resident memory before and after and its peak, the flood frames the daemon
//! took in, and the heading error of the hold.
//!
//! `cargo bench --bench flood`

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};

mod lockstep;
use lockstep::{pct, proc_kb, Rig};

/// How long each load runs.
const RUN: Duration = Duration::from_secs(5);
const FLOOD_FPS: u64 = 50_000;

/// The STATUSTEXTs the quiet ground station has queued (some may have been
/// lost to its full socket buffer under the flood).
fn said(sock: &std::net::UdpSocket) -> Vec<String> {
    let mut split = Splitter::new();
    let mut buf = [0u8; 65536];
    let mut texts = Vec::new();
    sock.set_nonblocking(true).unwrap();
    while let Ok(n) = sock.recv(&mut buf) {
        split.push(&buf[..n], |f| {
            if let (1, Ok(MavMessage::STATUSTEXT(t))) = (f.comp_id(), f.decode()) {
                texts.push(t.text.to_str().unwrap_or("?").to_string());
            }
        });
    }
    sock.set_nonblocking(false).unwrap();
    texts
}

/// The flood: one frame per datagram, paced to `fps`, until `stop`.
fn flood(port: u16, fps: u64, stop: Arc<AtomicBool>, sent: Arc<AtomicU64>) {
    let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut enc = Encoder::new(254, 190);
    let frames: Vec<Vec<u8>> = (0..3)
        .map(|i| {
            let m = match i {
                0 => MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    target_system: 1,
                    target_component: 1,
                    param_index: 4,
                    ..Default::default()
                }),
                1 => MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_GCS,
                    mavlink_version: 3,
                    ..Default::default()
                }),
                _ => MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                    target: 1,
                    z: 500,
                    ..Default::default()
                }),
            };
            enc.encode(&m).bytes().to_vec()
        })
        .collect();
    let t0 = Instant::now();
    let mut n = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let due = (t0.elapsed().as_secs_f64() * fps as f64) as u64;
        while n < due {
            let _ = s.send_to(&frames[(n % 3) as usize], ("127.0.0.1", port));
            n += 1;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    sent.store(n, Ordering::Relaxed);
    let rate = n as f64 / t0.elapsed().as_secs_f64();
    eprintln!("flood: {n} frames at {rate:.0} frames/s");
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rovpilot-flood-{}", std::process::id()));
    let flood_port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let status = dir.join("status.json");
    let flood_url = format!("udpin:127.0.0.1:{flood_port}");
    let status_arg = status.display().to_string();
    let mut rig = Rig::start(&dir, &["--gcs", &flood_url, "--status", &status_arg]);
    let pid = rig.pid();
    let mut rows = Vec::new();
    let rss0 = proc_kb(pid, "VmRSS:");
    for (name, fps) in [("idle", 0), ("flood, 50,000 frames/s", FLOOD_FPS)] {
        let stop = Arc::new(AtomicBool::new(false));
        let sent = Arc::new(AtomicU64::new(0));
        let th = (fps > 0).then(|| {
            let (stop, sent) = (stop.clone(), sent.clone());
            std::thread::spawn(move || flood(flood_port, fps, stop, sent))
        });
        // Engage heading hold (again), with the board stepping meanwhile.
        rig.hold();
        let t = Instant::now();
        let (mut lat, cycles, missed, err) = rig.steps(RUN);
        let secs = t.elapsed().as_secs_f64();
        stop.store(true, Ordering::Relaxed);
        if let Some(th) = th {
            th.join().unwrap();
        }
        let rss = proc_kb(pid, "VmRSS:");
        // The status file is at most a second old: still in the run.
        let st = std::fs::read_to_string(&status).unwrap_or_default();
        let st: serde_json::Value = serde_json::from_str(&st).unwrap_or_default();
        let held = st["mode"] == "STABILIZE" && st["armed"] == true;
        let texts = said(&rig.quiet);
        eprintln!("{name}: the vehicle said {texts:?}");
        rows.push((
            name,
            pct(&mut lat, 0.5),
            pct(&mut lat, 0.99),
            pct(&mut lat, 1.0),
            missed,
            cycles,
            secs,
            err,
            rss,
            sent.load(Ordering::Relaxed),
            held,
        ));
    }
    std::thread::sleep(Duration::from_millis(1200));
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&status).unwrap_or_default())
            .unwrap_or_default();
    let took: u64 = st["links"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|l| l["name"].as_str().is_some_and(|n| n.starts_with("udpin")))
        .map(|l| l["frames_in"].as_u64().unwrap_or(0))
        .sum();
    let peak = proc_kb(pid, "VmHWM:");
    println!(
        "\n{} s of lock-step cycles each (SITL board over a pty, STABILIZE heading hold)\n",
        RUN.as_secs()
    );
    println!(
        "| load | IMU-to-thruster p50 | p99 | max | cycles | missed | cycles/s | still holding | worst heading error | daemon RSS after |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |");
    for (name, p50, p99, max, missed, cycles, secs, err, rss, _, held) in &rows {
        println!(
            "| {name} | {p50:.0} µs | {p99:.0} µs | {max:.0} µs | {cycles} | {missed} | {:.0} | {} | {:.4} rad | {:.1} MB |",
            *cycles as f64 / secs,
            if *held { "yes" } else { "NO" },
            err,
            rss / 1024.0
        );
    }
    let (idle99, flood99) = (rows[0].2, rows[1].2);
    println!(
        "\np99 under flood / idle: {:.2}x; flood frames sent {}, taken in by the daemon {took}; RSS before {:.1} MB, peak {:.1} MB",
        flood99 / idle99,
        rows[1].9,
        rss0 / 1024.0,
        peak / 1024.0
    );
    let _ = std::fs::remove_dir_all(&dir);
}
