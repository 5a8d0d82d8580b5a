//! IMU-to-thruster latency of heading hold, and the daemon's CPU use.
//!
//! Side by side in one run:
//! - in-process: IMU frame bytes through the splitter, the vehicle's control
//!   cycle (estimator, PI, mixer) and the encoder, no OS I/O;
//! - rovpilot over a pseudo-terminal: the benchmark plays the board on the
//!   master side, `rovpilot run --board serial:...` is on the slave side; time
//!   from writing SCALED_IMU to reading the RC_CHANNELS_OVERRIDE it caused;
//! - the same PI loop as a pymavlink script (`scripts/bench/pymavlink_pi_loop.py`)
//!   on the same kind of pseudo-terminal, measured the same way;
//! - in-process through the hub: the daemon's hub task and vehicle on tokio
//!   channels, as with `--sitl`;
//! - the pty transport alone: an echo thread on the slave side, the floor
//!   under both pty rows;
//! - CPU: `rovpilot run` with its board on a pty at 50 Hz in GUIDED heading
//!   hold and one UDP ground station, for 30 s, from /proc.
//!
//! `cargo bench --bench control_loop`; the pymavlink row needs `.venv`
//! (scripts/setup-venv.sh).

use std::io::{Read, Write};
use std::os::fd::{AsFd, AsRawFd};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use rovpilot::mav::{Encoder, Frame, Splitter};
use rovpilot::params::ParamStore;
use rovpilot::sitl::pty::{open_pty, Pty};
use rovpilot::vehicle::Vehicle;

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn imu(enc: &mut Encoder, ms: u32, zgyro: i16) -> Frame {
    enc.encode(&MavMessage::SCALED_IMU(SCALED_IMU_DATA {
        time_boot_ms: ms,
        zacc: -1000,
        zgyro,
        ..Default::default()
    }))
}

fn command(enc: &mut Encoder, cmd: MavCmd, p1: f32, p2: f32) -> Frame {
    enc.encode(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 1,
        target_component: 1,
        command: cmd,
        param1: p1,
        param2: p2,
        ..Default::default()
    }))
}

/// The control cycle with no I/O: bytes in, thruster frame bytes out.
fn in_process(n: usize) -> Vec<f64> {
    let mut v = Vehicle::new(ParamStore::default());
    let mut board = Encoder::new(1, 158);
    let mut gcs = Encoder::new(255, 190);
    let mut split = Splitter::new();
    let mut now = 0u64;
    for k in 0..10u32 {
        now += 20_000;
        v.handle_frame(&imu(&mut board, k * 20, 0), true, now);
    }
    v.handle_frame(
        &command(&mut gcs, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0),
        false,
        now,
    );
    v.handle_frame(
        &command(&mut gcs, MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 4.0),
        false,
        now,
    );
    v.take_frames().for_each(drop);
    let mut lat = Vec::with_capacity(n);
    let mut out = Vec::with_capacity(512);
    for k in 0..n as u32 {
        now += 20_000;
        let bytes = imu(&mut board, 200 + k * 20, ((k % 50) as i16) - 25);
        let t0 = Instant::now();
        let mut got = None;
        split.push(bytes.bytes(), |f| got = Some(f));
        if let Some(f) = got {
            v.handle_frame(&f, true, now);
        }
        out.clear();
        for f in v.take_frames() {
            if f.msg_id() == 70 {
                out.extend_from_slice(f.bytes());
            }
        }
        lat.push(t0.elapsed().as_nanos() as f64 / 1000.0);
        assert!(!out.is_empty(), "no thruster command");
    }
    lat
}

fn nonblocking(p: &Pty) {
    let fd = p.master.as_raw_fd();
    let fl = fcntl(fd, FcntlArg::F_GETFL).unwrap();
    fcntl(
        fd,
        FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
    )
    .unwrap();
}

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Plays the board on `pty` at `rate_hz`: returns write-to-override latencies
/// of `n` samples after a warm-up.
fn over_pty(pty: &mut Pty, n: usize, rate_hz: f64, warmup: usize) -> Vec<f64> {
    nonblocking(pty);
    let mut enc = Encoder::new(1, 158);
    let mut split = Splitter::new();
    let mut buf = [0u8; 4096];
    let mut lat = Vec::with_capacity(n);
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let start = Instant::now();
    for k in 0..(n + warmup) {
        let ms = 1000 + (k as f64 * 1000.0 / rate_hz) as u32;
        if k % 50 == 0 {
            let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                ..Default::default()
            }));
            let _ = pty.master.write_all(hb.bytes());
        }
        let f = imu(&mut enc, ms, 0);
        // Drain anything older first.
        while let Ok(n) = pty.master.read(&mut buf) {
            if n == 0 {
                break;
            }
            split.push(&buf[..n], |_| {});
        }
        let t0 = Instant::now();
        let _ = pty.master.write_all(f.bytes());
        let deadline = t0 + Duration::from_millis(200);
        let mut seen = false;
        while !seen && Instant::now() < deadline {
            match pty.master.read(&mut buf) {
                Ok(n) if n > 0 => split.push(&buf[..n], |g| seen |= g.msg_id() == 70),
                _ => {
                    // Wait for the reply in poll(), not by spinning: on two
                    // cores a spinning reader takes the CPU the loop needs.
                    let mut fds = [PollFd::new(pty.master.as_fd(), PollFlags::POLLIN)];
                    let _ = poll(&mut fds, PollTimeout::from(200u16));
                }
            }
        }
        if seen && k >= warmup {
            lat.push(t0.elapsed().as_nanos() as f64 / 1000.0);
        }
        let next = start + period * (k as u32 + 1);
        if let Some(w) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
    }
    lat
}

fn rovpilot(pty: &Pty, dir: &std::path::Path, gcs_port: u16) -> Killed {
    Killed(
        Command::new(env!("CARGO_BIN_EXE_rovpilot"))
            .args([
                "run",
                "--board",
                &format!("serial:{}:115200", pty.slave_path.display()),
                "--gcs",
                &format!("udpout:127.0.0.1:{gcs_port}"),
                "--params",
                &dir.join("b.parm").display().to_string(),
                "--log-level",
                "warn",
                "--no-config",
                "--log",
                "off",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start rovpilot"),
    )
}

/// Arms and enters GUIDED through the daemon's UDP endpoint.
fn engage(sock: &std::net::UdpSocket) {
    let mut gcs = Encoder::new(255, 190);
    let mut buf = [0u8; 2048];
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    // Learn the daemon's address from its first frame.
    let peer = loop {
        if let Ok((_, a)) = sock.recv_from(&mut buf) {
            break a;
        }
    };
    for f in [
        command(&mut gcs, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 2989.0),
        command(&mut gcs, MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 4.0),
    ] {
        sock.send_to(f.bytes(), peer).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The transport alone: a thread on the slave side answers every frame with a
/// ready-made RC_CHANNELS_OVERRIDE, doing no other work.
fn pty_floor(n: usize) -> Vec<f64> {
    let mut pty = open_pty().unwrap();
    let mut slave = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&pty.slave_path)
        .unwrap();
    let reply = Encoder::new(1, 1)
        .encode(&MavMessage::RC_CHANNELS_OVERRIDE(
            RC_CHANNELS_OVERRIDE_DATA {
                chan1_raw: 1500,
                target_system: 1,
                target_component: 158,
                ..Default::default()
            },
        ))
        .bytes()
        .to_vec();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        let mut split = Splitter::new();
        while let Ok(k) = slave.read(&mut buf) {
            if k == 0 {
                return;
            }
            let mut imu = false;
            split.push(&buf[..k], |f| imu |= f.msg_id() == 26);
            if imu && slave.write_all(&reply).is_err() {
                return;
            }
        }
    });
    over_pty(&mut pty, n, 200.0, 50)
}

/// In-process through the daemon's own hub (tokio channels, no OS I/O): the
/// path of `rovpilot run --sitl`.
fn through_hub(n: usize) -> Vec<f64> {
    use rovpilot::hub::{Hub, HubConfig};
    use rovpilot::link::{HubEvent, LinkCounters, LinkTx, Role};
    use std::sync::Arc;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let dir = std::env::temp_dir().join(format!("rovpilot-hub-bench-{}", std::process::id()));
        let (tx, rx) = tokio::sync::mpsc::channel(4096);
        let hub = Hub::new(
            Vehicle::new(ParamStore::default()),
            HubConfig {
                recorder: None,
                log_dir: None,
                status_path: None,
                stats_interval: Duration::from_secs(3600),
                signer: rovpilot::signing::Signer::new(None, 0),
                signing_files: rovpilot::hub::SigningFiles {
                    key: dir.join("signing.key"),
                    reservation: dir.join("signing.timestamp"),
                },
            },
            rovpilot::params::persist::Persister::start(dir.join("p.parm")).unwrap(),
        )
        .unwrap();
        tokio::spawn(hub.run(rx, std::future::pending()));
        let (btx, mut brx) = tokio::sync::mpsc::channel(1024);
        let (gtx, _grx) = tokio::sync::mpsc::channel(1024);
        let board_id = 1_000_001;
        let gcs_id = 1_000_002;
        for (id, role, q) in [(board_id, Role::Board, btx), (gcs_id, Role::Gcs, gtx)] {
            tx.send(HubEvent::LinkUp {
                id,
                name: "bench".into(),
                cfg: role.into(),
                tx: LinkTx::Queue(q),
                counters: Arc::new(LinkCounters::default()),
            })
            .await
            .unwrap();
        }
        let mut board = Encoder::new(1, 158);
        let mut gcs = Encoder::new(255, 190);
        for k in 0..10u32 {
            tx.send(HubEvent::Frame {
                id: board_id,
                frame: imu(&mut board, k * 20, 0),
            })
            .await
            .unwrap();
        }
        for f in [
            command(&mut gcs, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0),
            command(&mut gcs, MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 4.0),
        ] {
            tx.send(HubEvent::Frame {
                id: gcs_id,
                frame: f,
            })
            .await
            .unwrap();
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
        while brx.try_recv().is_ok() {}
        let mut lat = Vec::with_capacity(n);
        for k in 0..n as u32 {
            let f = imu(&mut board, 200 + k * 20, 0);
            let t0 = Instant::now();
            tx.send(HubEvent::Frame {
                id: board_id,
                frame: f,
            })
            .await
            .unwrap();
            loop {
                match brx.recv().await {
                    Some(g) if g.msg_id() == 70 => break,
                    Some(_) => continue,
                    None => return lat,
                }
            }
            lat.push(t0.elapsed().as_nanos() as f64 / 1000.0);
            while brx.try_recv().is_ok() {}
        }
        let _ = std::fs::remove_dir_all(&dir);
        lat
    })
}

fn cpu_ticks(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

type Row = (String, f64, f64, usize);

fn row(name: &str, mut lat: Vec<f64>) -> Row {
    (
        name.into(),
        pct(&mut lat, 0.5),
        pct(&mut lat, 0.99),
        lat.len(),
    )
}

/// A daemon on a fresh pty, armed in GUIDED, warmed up.
fn engaged_daemon(dir: &std::path::Path) -> (Pty, Killed, std::net::UdpSocket) {
    let mut pty = open_pty().unwrap();
    let gcs = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let d = rovpilot(&pty, dir, gcs.local_addr().unwrap().port());
    std::thread::sleep(Duration::from_millis(300));
    over_pty(&mut pty, 0, 50.0, 50);
    engage(&gcs);
    (pty, d, gcs)
}

fn main() {
    let dir = std::env::temp_dir().join(format!("rovpilot-cbench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rows: Vec<Row> = Vec::new();

    rows.push(row(
        "rovpilot control cycle (bytes in, bytes out, no I/O)",
        in_process(100_000),
    ));
    rows.push(row(
        "rovpilot in-process through the hub (--sitl path)",
        through_hub(20_000),
    ));
    rows.push(row("pty transport alone (echo thread)", pty_floor(2000)));

    {
        let (mut pty, _d, _gcs) = engaged_daemon(&dir);
        let lat = over_pty(&mut pty, 2000, 200.0, 50);
        if !lat.is_empty() {
            rows.push(row("rovpilot over a pty", lat));
        }
    }

    let py = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/bench/pymavlink_pi_loop.py");
    if py.exists() {
        if let Ok(out) = Command::new(&py)
            .arg(&script)
            .args(["--in-process", "20000"])
            .output()
        {
            let text = String::from_utf8_lossy(&out.stdout);
            let v: Vec<f64> = text
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            if v.len() == 3 {
                rows.insert(
                    1,
                    (
                        "pymavlink control cycle (bytes in, bytes out, no I/O)".into(),
                        v[0],
                        v[1],
                        v[2] as usize,
                    ),
                );
            }
        }
        let mut pty = open_pty().unwrap();
        let _p = Killed(
            Command::new(&py)
                .arg(&script)
                .arg(&pty.slave_path)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("start the pymavlink loop"),
        );
        std::thread::sleep(Duration::from_secs(2));
        let lat = over_pty(&mut pty, 2000, 200.0, 50);
        if !lat.is_empty() {
            rows.push(row("pymavlink PI loop over a pty", lat));
        }
    } else {
        eprintln!("no .venv: pymavlink row skipped (run scripts/setup-venv.sh)");
    }

    // CPU: 50 Hz, GUIDED, one ground station, 10 s.
    let cpu = {
        let (mut pty, d, _gcs) = engaged_daemon(&dir);
        let pid = d.0.id();
        let c0 = cpu_ticks(pid);
        let t0 = Instant::now();
        over_pty(&mut pty, 1500, 50.0, 0);
        let wall = t0.elapsed().as_secs_f64();
        let c1 = cpu_ticks(pid);
        let hz = 100.0; // USER_HZ on Linux
        match (c0, c1) {
            (Some(a), Some(b)) => Some((b - a) as f64 / hz / wall * 100.0),
            _ => None,
        }
    };

    println!();
    println!("| loop | p50 (µs) | p99 (µs) | samples |");
    println!("| --- | ---: | ---: | ---: |");
    for (name, p50, p99, n) in &rows {
        println!("| {name} | {p50:.1} | {p99:.1} | {n} |");
    }
    if let (Some(r), Some(p)) = (
        rows.iter()
            .find(|r| r.0.starts_with("rovpilot control cycle")),
        rows.iter()
            .find(|r| r.0.starts_with("pymavlink control cycle")),
    ) {
        println!();
        println!(
            "control cycle p99: pymavlink / rovpilot = {:.0}x",
            p.2 / r.2
        );
        println!(
            "control cycle p50: pymavlink / rovpilot = {:.0}x",
            p.1 / r.1
        );
    }
    if let (Some(r), Some(p)) = (
        rows.iter().find(|r| r.0 == "rovpilot over a pty"),
        rows.iter().find(|r| r.0.starts_with("pymavlink PI loop")),
    ) {
        println!();
        println!("pty p99: pymavlink / rovpilot = {:.1}x", p.2 / r.2);
        println!("pty p50: pymavlink / rovpilot = {:.1}x", p.1 / r.1);
    }
    if let Some(c) = cpu {
        println!("rovpilot CPU at 50 Hz heading hold, one GCS: {c:.2} % of a core");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
