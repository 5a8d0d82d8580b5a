//! The daemon stops cleanly on SIGTERM: the real binary, a board played by
//! the test on a pseudo-terminal, a ground station on real UDP sockets.
//!
//! In the middle of a PARAM_SET storm (YAW_KP counting up, sent without
//! waiting) with the vehicle armed and driving forward, SIGTERM. Then: exit
//! status 0 within a second; the `.parm` holds the last value the vehicle
//! acknowledged (a set is echoed only once it is on disk, and the write in
//! flight is finished and echoed before exit); the `.tlog` reads to its last
//! byte with pymavlink, no record cut short; the last thruster command the
//! board received is neutral. And a second SIGTERM during a stop that is
//! held up (the board's port full) ends the process at once, status 130.

mod common;

use std::fs::File;
use std::io::{Read, Write};
use std::net::UdpSocket;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::pty::{open_pty, Pty};

/// The board's (system, component).
const BOARD: (u8, u8) = (1, 158);

/// What the board end of the pty saw.
#[derive(Default)]
struct BoardLog {
    /// Every thruster command (RC_CHANNELS_OVERRIDE) from the vehicle, with
    /// when it arrived.
    overrides: Vec<(Instant, [u16; 3])>,
}

/// Plays the board on a pty master in a thread: HEARTBEAT every second and,
/// when `imu`, SCALED_IMU at 50 Hz; reads what the daemon sends unless
/// `deaf` (then the port fills up).
fn board(
    pty: Pty,
    imu: bool,
    deaf: bool,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<BoardLog> {
    std::thread::spawn(move || {
        let mut master: File = pty.master;
        let _slave = pty.slave;
        let fd = master.as_raw_fd();
        let fl = fcntl(fd, FcntlArg::F_GETFL).unwrap();
        fcntl(
            fd,
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
        )
        .unwrap();
        let mut enc = Encoder::new(BOARD.0, BOARD.1);
        let mut split = Splitter::new();
        let mut log = BoardLog::default();
        let t0 = Instant::now();
        let (mut next_imu, mut next_hb) = (t0, t0);
        let mut buf = [0u8; 4096];
        let mut read_all = |master: &mut File, log: &mut BoardLog, split: &mut Splitter| {
            while let Some(n) = (!deaf).then(|| master.read(&mut buf).ok()).flatten() {
                if n == 0 {
                    break;
                }
                let at = Instant::now();
                split.push(&buf[..n], |f| {
                    if f.comp_id() != 1 {
                        return;
                    }
                    if let Ok(MavMessage::RC_CHANNELS_OVERRIDE(o)) = f.decode() {
                        log.overrides
                            .push((at, [o.chan1_raw, o.chan2_raw, o.chan3_raw]));
                    }
                });
            }
        };
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= next_hb {
                next_hb += Duration::from_secs(1);
                let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    ..Default::default()
                }));
                let _ = master.write_all(hb.bytes());
            }
            if imu && now >= next_imu {
                next_imu += Duration::from_millis(20);
                let f = enc.encode(&MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                    time_boot_ms: t0.elapsed().as_millis() as u32,
                    zacc: -1000,
                    ..Default::default()
                }));
                let _ = master.write_all(f.bytes());
            }
            read_all(&mut master, &mut log, &mut split);
            std::thread::sleep(Duration::from_millis(1));
        }
        // Stopped once the daemon has exited: what it wrote is all in the
        // pty's buffer now, and read to the end, however late this thread
        // ran (no sleep to guess how long that takes).
        read_all(&mut master, &mut log, &mut split);
        log
    })
}

/// What the ground station heard from the vehicle.
#[derive(Default)]
struct Heard {
    armed: bool,
    /// YAW_KP echoes (PARAM_VALUE), in arrival order.
    echoes: Vec<f32>,
}

/// Reads the ground station's socket in a thread until `stop`.
fn listen(
    sock: UdpSocket,
    stop: Arc<AtomicBool>,
) -> (Arc<Mutex<Heard>>, std::thread::JoinHandle<()>) {
    let heard = Arc::new(Mutex::new(Heard::default()));
    let h = heard.clone();
    let t = std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_millis(10)))
            .unwrap();
        let mut split = Splitter::new();
        let mut buf = [0u8; 65536];
        let mut stopping = false;
        loop {
            // After the stop, what the daemon sent before it exited is all
            // in the socket's buffer: read until it is empty.
            if !stopping && stop.load(Ordering::Relaxed) {
                stopping = true;
                sock.set_nonblocking(true).unwrap();
            }
            let n = match sock.recv(&mut buf) {
                Ok(n) => n,
                Err(_) if stopping => break,
                Err(_) => continue,
            };
            split.push(&buf[..n], |f| {
                if f.comp_id() != 1 {
                    return;
                }
                let mut h = h.lock().unwrap();
                match f.decode() {
                    Ok(MavMessage::HEARTBEAT(hb)) => {
                        h.armed = hb
                            .base_mode
                            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
                    }
                    Ok(MavMessage::PARAM_VALUE(p)) if p.param_id.to_str() == Ok("YAW_KP") => {
                        h.echoes.push(p.param_value)
                    }
                    _ => {}
                }
            });
        }
    });
    (heard, t)
}

/// The ground station's sending side.
struct Gcs {
    sock: UdpSocket,
    enc: Encoder,
}

impl Gcs {
    fn send(&mut self, m: &MavMessage) {
        let _ = self.sock.send(self.enc.encode(m).bytes());
    }

    fn param_set(&mut self, name: &str, value: f32) {
        self.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_value: value,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }));
    }

    /// Heartbeat, and the sticks: forward at 60 %, heave neutral.
    fn pilot(&mut self) {
        self.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            mavlink_version: 3,
            ..Default::default()
        }));
        self.send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            target: 1,
            x: 600,
            z: 500,
            ..Default::default()
        }));
    }
}

/// Starts the daemon on a pty board and a UDP ground station.
fn start(dir: &Path, pty: &Pty, extra: &[&str]) -> (common::Daemon, Gcs, UdpSocket) {
    let port = common::free_udp_port();
    let gcs = format!("udpin:127.0.0.1:{port}");
    // gcs=forward: the flood tests fill the board's queue from a ground station.
    let board = format!("serial:{}:115200,gcs=forward", pty.slave_path.display());
    let mut args = vec![
        "--log-level",
        "info",
        "run",
        "--board",
        &board,
        "--gcs",
        &gcs,
        "--params",
        "p.parm",
    ];
    args.extend_from_slice(extra);
    let d = common::Daemon::start(&args, dir);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect(("127.0.0.1", port)).unwrap();
    let gcs = Gcs {
        sock: sock.try_clone().unwrap(),
        enc: Encoder::new(255, 190),
    };
    (d, gcs, sock)
}

/// Waits for the daemon to end; its status and how long that took.
fn wait_exit(
    d: &mut common::Daemon,
    limit: Duration,
) -> Option<(std::process::ExitStatus, Duration)> {
    let t = Instant::now();
    while t.elapsed() < limit {
        if let Some(s) = d.child.try_wait().unwrap() {
            return Some((s, t.elapsed()));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

fn log_text(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("daemon.log")).unwrap_or_default()
}

/// Python with pymavlink: `ROVPILOT_PYTHON`, or the project's `.venv`.
fn python() -> Option<PathBuf> {
    std::env::var_os("ROVPILOT_PYTHON")
        .map(PathBuf::from)
        .or_else(|| Some(Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python")))
        .filter(|p| p.exists())
}

/// Walks the tlog's records by hand (8-byte time, one whole frame, up to the
/// last byte), then reads it with pymavlink to the end; prints what it found.
const READ_TLOG: &str = r#"
import json, os, sys
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil
raw = open(sys.argv[1], "rb").read()
pos, records = 0, 0
while pos + 8 < len(raw):
    stx = raw[pos + 8]
    if stx not in (0xFD, 0xFE):
        break
    n = raw[pos + 9]
    size = (12 + n + (13 if raw[pos + 10] & 1 else 0)) if stx == 0xFD else 8 + n
    pos += 8 + size
    records += 1
log = mavutil.mavlink_connection(sys.argv[1])
read, bad, rc, kp = 0, 0, None, None
while True:
    m = log.recv_msg()
    if m is None:
        break
    if m.get_type() == "BAD_DATA":
        bad += 1
        continue
    read += 1
    if m.get_type() == "RC_CHANNELS_OVERRIDE" and m.get_srcComponent() == 1:
        rc = [m.chan1_raw, m.chan2_raw, m.chan3_raw]
    if m.get_type() == "PARAM_VALUE" and m.param_id == "YAW_KP":
        kp = m.param_value
print(json.dumps({"size": len(raw), "walked": pos, "records": records, "read": read,
                  "bad": bad, "last_override": rc, "last_yaw_kp": kp}))
"#;

/// What the tlog holds.
struct TlogSummary {
    /// pymavlink or rovpilot::tlog.
    reader: &'static str,
    read: u64,
    last_override: Option<[u16; 3]>,
    last_yaw_kp: Option<f32>,
}

fn read_tlog(path: &Path) -> TlogSummary {
    let Some(py) = python() else {
        // No pymavlink here: rovpilot's own reader, just as strict.
        eprintln!("(no pymavlink: the tlog is read with rovpilot::tlog)");
        let bytes = std::fs::read(path).unwrap();
        let frames = rovpilot::tlog::parse(&bytes);
        let whole: usize = frames.iter().map(|(_, f)| 8 + f.bytes().len()).sum();
        assert_eq!(whole, bytes.len(), "the tlog ends in a partial record");
        let (mut last_override, mut last_yaw_kp) = (None, None);
        for (_, f) in &frames {
            match f.decode() {
                Ok(MavMessage::RC_CHANNELS_OVERRIDE(o)) if f.comp_id() == 1 => {
                    last_override = Some([o.chan1_raw, o.chan2_raw, o.chan3_raw])
                }
                Ok(MavMessage::PARAM_VALUE(p)) if p.param_id.to_str() == Ok("YAW_KP") => {
                    last_yaw_kp = Some(p.param_value)
                }
                _ => {}
            }
        }
        let read = frames.len() as u64;
        return TlogSummary {
            reader: "rovpilot::tlog",
            read,
            last_override,
            last_yaw_kp,
        };
    };
    let out = std::process::Command::new(&py)
        .arg("-c")
        .arg(READ_TLOG)
        .arg(path)
        .output()
        .expect("run python");
    assert!(
        out.status.success(),
        "pymavlink: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = |k: &str| v[k].as_u64().unwrap_or(u64::MAX);
    assert_eq!(
        n("walked"),
        n("size"),
        "the tlog ends in a partial record: {v}"
    );
    assert_eq!(
        n("read"),
        n("records"),
        "pymavlink did not read every record: {v}"
    );
    assert_eq!(n("bad"), 0, "pymavlink found bad data: {v}");
    TlogSummary {
        reader: "pymavlink",
        read: n("read"),
        last_override: v["last_override"]
            .as_array()
            .map(|a| [0, 1, 2].map(|i| a[i].as_u64().unwrap_or(0) as u16)),
        last_yaw_kp: v["last_yaw_kp"].as_f64().map(|x| x as f32),
    }
}

#[test]
fn sigterm_in_a_param_storm_stops_cleanly() {
    let dir = common::temp_dir("shutdown");
    let pty = open_pty().unwrap();
    let (mut d, mut gcs, sock) = start(&dir, &pty, &["--log", "logs"]);
    let stop = Arc::new(AtomicBool::new(false));
    let board = board(pty, true, false, stop.clone());
    let (heard, listener) = listen(sock, stop.clone());

    // Up, armed, driving forward.
    let t = Instant::now();
    while !heard.lock().unwrap().armed {
        assert!(t.elapsed() < Duration::from_secs(10), "could not arm");
        gcs.pilot();
        gcs.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            ..Default::default()
        }));
        std::thread::sleep(Duration::from_millis(100));
    }

    // The storm; SIGTERM 300 ms into it, and it goes on until the daemon is gone.
    let storm = Instant::now();
    let mut last_pilot = Instant::now();
    let (mut sent, mut k) = (Vec::new(), 0u32);
    let mut signalled = None;
    let mut exit = None;
    while exit.is_none() {
        let v = 100.0 + k as f32 * 0.5;
        gcs.param_set("YAW_KP", v);
        sent.push(v);
        k += 1;
        if last_pilot.elapsed() > Duration::from_millis(50) {
            last_pilot = Instant::now();
            gcs.pilot();
        }
        if signalled.is_none() && storm.elapsed() > Duration::from_millis(300) {
            kill(Pid::from_raw(d.child.id() as i32), Signal::SIGTERM).unwrap();
            signalled = Some(Instant::now());
        }
        if let Some(t) = signalled {
            if let Some(s) = d.child.try_wait().unwrap() {
                exit = Some((s, t.elapsed()));
            }
            assert!(
                t.elapsed() < Duration::from_secs(3),
                "still running 3 s after SIGTERM"
            );
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    let (status, took) = exit.unwrap();
    let signalled = signalled.unwrap();
    // The daemon has exited: the board and the listener read what it sent
    // to the end of their buffers, and stop.
    stop.store(true, Ordering::Relaxed);
    listener.join().unwrap();
    let board = board.join().unwrap();
    let log = log_text(&dir);
    eprintln!("{log}");

    assert_eq!(status.code(), Some(0), "exit status");
    assert!(took < Duration::from_secs(1), "exit took {took:?}");

    let echoes = heard.lock().unwrap().echoes.clone();
    let on_disk = rovpilot::params::file::load(&dir.join("p.parm"))
        .unwrap()
        .value(rovpilot::params::Param::YAW_KP);
    assert!(!echoes.is_empty(), "no set acknowledged");
    assert!(
        echoes.windows(2).all(|w| w[0] < w[1]),
        "echoes out of order: {echoes:?}"
    );
    let last = *echoes.last().unwrap();
    assert_eq!(on_disk, last, "on disk {on_disk}, last acknowledged {last}");
    assert!(sent.contains(&on_disk));

    let moving = board
        .overrides
        .iter()
        .filter(|(at, _)| *at < signalled)
        .any(|(_, c)| c[0] != 1500 || c[1] != 1500);
    assert!(moving, "the vehicle never drove forward before the signal");
    let (at, neutral) = *board.overrides.last().expect("thruster commands");
    assert_eq!(neutral, [1500; 3], "last thruster command");
    assert!(
        at >= signalled,
        "the neutral command came before the signal"
    );

    let tlog = read_tlog(&common::find_tlog(&dir.join("logs")));
    assert_eq!(
        tlog.last_override,
        Some([1500; 3]),
        "last override in the tlog"
    );
    assert_eq!(
        tlog.last_yaw_kp,
        Some(on_disk),
        "last YAW_KP echo in the tlog"
    );
    for stage in [
        "SIGTERM: stopping cleanly",
        "stopping: no new frames taken",
        "stopping: thrusters set neutral",
        "link queues written out",
        "flushed and closed",
        "stopped;",
    ] {
        assert!(log.contains(stage), "no `{stage}` in the log");
    }
    assert!(!log.contains("\x1b["), "colour codes in a log file");
    eprintln!(
        "SIGTERM to exit: {took:?}; {} sets sent, {} acknowledged, last {last}, on disk {on_disk}; {} tlog records read by {}",
        sent.len(),
        echoes.len(),
        tlog.read,
        tlog.reader
    );
}

#[test]
fn a_second_signal_during_the_stop_exits_at_once() {
    let dir = common::temp_dir("shutdown-twice");
    let pty = open_pty().unwrap();
    let (mut d, mut gcs, _sock) = start(&dir, &pty, &["--status", "status.json"]);
    let stop = Arc::new(AtomicBool::new(false));
    // A board that never reads: its port fills, and the stop waits on it.
    let board = board(pty, false, true, stop.clone());
    let ftp = |seq: u8| {
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: BOARD.0,
            target_component: BOARD.1,
            payload: [seq; 251],
        })
    };
    let full = common::eventually(Duration::from_secs(10), || {
        for i in 0..200u8 {
            gcs.send(&ftp(i));
        }
        common::status_counter(&dir, "board", "drops") > 0
    });
    assert!(
        full,
        "the board's queue never filled: {}",
        std::fs::read_to_string(dir.join("status.json")).unwrap_or_default()
    );

    let pid = Pid::from_raw(d.child.id() as i32);
    kill(pid, Signal::SIGTERM).unwrap();
    assert!(
        common::eventually(Duration::from_secs(2), || log_text(&dir)
            .contains("stopping: no new frames taken")),
        "the first signal did not start the stop"
    );
    kill(pid, Signal::SIGTERM).unwrap();
    let (status, took) = wait_exit(&mut d, Duration::from_secs(3)).expect("still running");
    stop.store(true, Ordering::Relaxed);
    board.join().unwrap();
    let log = log_text(&dir);
    eprintln!("{log}");
    assert_eq!(
        status.code(),
        Some(130),
        "exit status after a second signal"
    );
    assert!(
        took < Duration::from_millis(300),
        "took {took:?} after the second signal"
    );
    assert!(log.contains("SIGTERM again: exiting now"));
    assert!(!log.contains("stopped;"), "the first stop was not held up");
    eprintln!("second SIGTERM to exit: {took:?}");
}
