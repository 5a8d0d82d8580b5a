//! What the browser end costs the heading hold: the real daemon with the
//! SITL board over a pty in lock-step (as `benches/flood.rs`), STABILIZE
//! armed, side by side in one run:
//! - the web server off (`--web off`);
//! - on, no page open;
//! - on, five pages open on the WebSocket at the vehicle's default message
//!   rates, each sending a heartbeat at 1 Hz as the page does;
//! - the same, while a ground station downloads a 4 MB log over MAVLink.
//!
//! Reported: IMU-to-thruster latency (p50, p99, max), cycles missed, the
//! daemon's CPU per control cycle and per frame the hub moved (every
//! link's frames in and out), its resident memory, what the pages and the
//! download received.
//!
//! `cargo bench --bench web_cost`

mod lockstep;

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use lockstep::{cpu_s, pct, proc_kb, Rig};
use mavlink::dialects::ardupilotmega::*;
use rovpilot::mav::{Encoder, Splitter};
use tokio_tungstenite::tungstenite::Message;

const RUN: Duration = Duration::from_secs(5);
const PAGES: usize = 5;
const LOG_BYTES: usize = 4 << 20;

/// Frames in and out over every link, from the status file.
fn hub_frames(status: &std::path::Path) -> u64 {
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(status).unwrap_or_default())
            .unwrap_or_default();
    st["links"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|l| l["frames_in"].as_u64().unwrap_or(0) + l["frames_out"].as_u64().unwrap_or(0))
        .sum()
}

/// `n` pages on the WebSocket until `stop`: frames and bytes received.
fn pages(port: u16, n: usize, stop: Arc<AtomicBool>, got: Arc<AtomicU64>, bytes: Arc<AtomicU64>) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async move {
        let mut tasks = Vec::new();
        for _ in 0..n {
            let (stop, got, bytes) = (stop.clone(), got.clone(), bytes.clone());
            tasks.push(tokio::spawn(async move {
                let url = format!("ws://127.0.0.1:{port}/v1/ws/mavlink");
                let (ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
                let (mut tx, mut rx) = ws.split();
                let hb = r#"{"header":{"system_id":255,"component_id":190,"sequence":0},"message":{"type":"HEARTBEAT","mavtype":{"type":"MAV_TYPE_GCS"},"autopilot":{"type":"MAV_AUTOPILOT_INVALID"},"base_mode":{"bits":0},"custom_mode":0,"system_status":{"type":"MAV_STATE_ACTIVE"},"mavlink_version":3}}"#;
                let mut tick = tokio::time::interval(Duration::from_secs(1));
                while !stop.load(Ordering::Relaxed) {
                    tokio::select! {
                        _ = tick.tick() => { let _ = tx.send(Message::text(hb)).await; }
                        m = rx.next() => match m {
                            Some(Ok(Message::Text(t))) => {
                                got.fetch_add(1, Ordering::Relaxed);
                                bytes.fetch_add(t.len() as u64, Ordering::Relaxed);
                            }
                            Some(Ok(_)) => {}
                            _ => break,
                        },
                    }
                }
            }));
        }
        for t in tasks {
            let _ = t.await;
        }
    });
}

/// Reads the station's socket until `stop`: LOG_DATA bytes received.
fn download_reader(sock: UdpSocket, stop: Arc<AtomicBool>, got: Arc<AtomicU64>) {
    sock.set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut split = Splitter::new();
    let mut buf = [0u8; 65536];
    while !stop.load(Ordering::Relaxed) {
        if let Ok(n) = sock.recv(&mut buf) {
            split.push(&buf[..n], |f| {
                if let Ok(MavMessage::LOG_DATA(d)) = f.decode() {
                    got.fetch_add(u64::from(d.count), Ordering::Relaxed);
                }
            });
        }
    }
}

struct Row {
    name: &'static str,
    p50: f64,
    p99: f64,
    max: f64,
    cycles: usize,
    missed: usize,
    cpu_us_cycle: f64,
    cpu_ns_frame: f64,
    rss_mb: f64,
    note: String,
}

fn measure(
    rig: &mut Rig,
    status: &std::path::Path,
    name: &'static str,
    note: impl Fn() -> String,
) -> Row {
    let pid = rig.pid();
    rig.steps(Duration::from_millis(1100));
    let (cpu0, f0) = (cpu_s(pid), hub_frames(status));
    let (mut lat, cycles, missed, _) = rig.steps(RUN);
    let (cpu1, f1) = (cpu_s(pid), hub_frames(status));
    let cpu = cpu1 - cpu0;
    Row {
        name,
        p50: pct(&mut lat, 0.5),
        p99: pct(&mut lat, 0.99),
        max: pct(&mut lat, 1.0),
        cycles,
        missed,
        cpu_us_cycle: cpu * 1e6 / cycles as f64,
        cpu_ns_frame: cpu * 1e9 / (f1.saturating_sub(f0)).max(1) as f64,
        rss_mb: proc_kb(pid, "VmRSS:") / 1024.0,
        note: note(),
    }
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rovpilot-webcost-{}", std::process::id()));
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    // An earlier dive's recording to download: 4 MB of frames.
    let mut old = Vec::with_capacity(LOG_BYTES + 256);
    let mut enc = Encoder::new(1, 1);
    let mut i = 0u32;
    while old.len() < LOG_BYTES {
        old.extend_from_slice(&(u64::from(i) * 20_000).to_be_bytes());
        let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: i * 20,
            yaw: (i as f32 * 0.001).sin(),
            ..Default::default()
        });
        old.extend_from_slice(enc.encode(&att).bytes());
        i += 1;
    }
    std::fs::write(logs.join("rovpilot-20261219-120000.tlog"), &old).unwrap();
    let status = dir.join("status.json");
    let st = status.display().to_string();
    let mut rows = Vec::new();

    let mut off = Rig::start(&dir, &["--web", "off", "--status", &st]);
    off.hold();
    rows.push(measure(&mut off, &status, "web server off", String::new));
    drop(off);

    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let web = port.to_string();
    let log_dir = logs.display().to_string();
    let mut on = Rig::start(&dir, &["--web", &web, "--status", &st, "--log", &log_dir]);
    on.hold();
    rows.push(measure(
        &mut on,
        &status,
        "web server on, no page",
        String::new,
    ));

    let stop = Arc::new(AtomicBool::new(false));
    let (got, bytes) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let th = {
        let (s, g, b) = (stop.clone(), got.clone(), bytes.clone());
        std::thread::spawn(move || pages(port, PAGES, s, g, b))
    };
    std::thread::sleep(Duration::from_millis(300));
    let g0 = got.load(Ordering::Relaxed);
    let b0 = bytes.load(Ordering::Relaxed);
    let secs = RUN.as_secs_f64() + 1.1;
    rows.push(measure(&mut on, &status, "5 pages open", || {
        let g = got.load(Ordering::Relaxed) - g0;
        let b = bytes.load(Ordering::Relaxed) - b0;
        format!(
            "pages got {:.0} frames/s, {:.0} kB/s in all",
            g as f64 / secs,
            b as f64 / secs / 1e3
        )
    }));

    // The download: the quiet station asks for the old log, whole.
    let dl_stop = Arc::new(AtomicBool::new(false));
    let dl_got = Arc::new(AtomicU64::new(0));
    let reader = {
        let (sock, s, g) = (
            on.quiet.try_clone().unwrap(),
            dl_stop.clone(),
            dl_got.clone(),
        );
        std::thread::spawn(move || download_reader(sock, s, g))
    };
    let mut station = Encoder::new(255, 190);
    let list = MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        start: 0,
        end: 0xffff,
    });
    on.send(station.encode(&list).bytes());
    on.steps(Duration::from_millis(300));
    let data = MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        target_system: 1,
        target_component: 1,
        id: 1,
        ofs: 0,
        count: 0xffff_ffff,
    });
    on.send(station.encode(&data).bytes());
    let d0 = dl_got.load(Ordering::Relaxed);
    rows.push(measure(
        &mut on,
        &status,
        "5 pages and a log download",
        || {
            let d = dl_got.load(Ordering::Relaxed) - d0;
            format!("download at {:.0} kB/s", d as f64 / secs / 1e3)
        },
    ));
    stop.store(true, Ordering::Relaxed);
    dl_stop.store(true, Ordering::Relaxed);
    let _ = th.join();
    let _ = reader.join();
    let peak = proc_kb(on.pid(), "VmHWM:") / 1024.0;
    drop(on);

    println!(
        "\n{} s of lock-step cycles each (SITL board over a pty, STABILIZE heading hold)\n",
        RUN.as_secs()
    );
    println!("| load | IMU-to-thruster p50 | p99 | max | cycles | missed | daemon CPU per cycle | per frame moved | RSS | |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |");
    for r in &rows {
        println!(
            "| {} | {:.0} µs | {:.0} µs | {:.0} µs | {} | {} | {:.1} µs | {:.0} ns | {:.1} MB | {} |",
            r.name, r.p50, r.p99, r.max, r.cycles, r.missed, r.cpu_us_cycle, r.cpu_ns_frame, r.rss_mb, r.note
        );
    }
    println!("\npeak RSS with the web server on: {peak:.1} MB");
    let _ = std::fs::remove_dir_all(&dir);
}
