//! What the lock-step benchmarks share: the daemon process killed on drop,
//! percentiles, /proc figures, and the SITL board played over a pty in
//! lock-step (each sample goes out when the command for the last is back).
#![allow(dead_code)]

use std::io::{Read, Write};
use std::os::fd::AsFd;
use std::process::Child;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::board::SitlBoard;
use rovpilot::sitl::pty::Pty;
use rovpilot::vehicle::commands::command_long;

pub struct Killed(pub Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

pub fn proc_kb(pid: u32, field: &str) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix(field))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0.0)
}

/// Lock-step over the pty: `n` samples, each answered before the next.
/// Returns latencies (µs), cycles missed and the largest heading error (rad).
pub fn lock_step(pty: &mut Pty, board: &mut SitlBoard, n: usize) -> (Vec<f64>, usize, f64) {
    let mut split = Splitter::new();
    let mut buf = [0u8; 8192];
    let mut lat = Vec::with_capacity(n);
    let mut missed = 0;
    let mut worst_err: f64 = 0.0;
    for _ in 0..n {
        let frames = board.step();
        let t0 = Instant::now();
        for f in &frames {
            let _ = pty.master.write_all(f.bytes());
        }
        let deadline = t0 + Duration::from_millis(100);
        let mut answered = false;
        while !answered && Instant::now() < deadline {
            match pty.master.read(&mut buf) {
                Ok(k) if k > 0 => split.push(&buf[..k], |g| {
                    board.handle(&g);
                    answered |= g.msg_id() == 70;
                }),
                _ => {
                    let mut fds = [PollFd::new(pty.master.as_fd(), PollFlags::POLLIN)];
                    let _ = poll(&mut fds, PollTimeout::from(100u16));
                }
            }
        }
        if answered {
            lat.push(t0.elapsed().as_nanos() as f64 / 1000.0);
        } else {
            missed += 1;
        }
        worst_err = worst_err.max(board.yaw_rad().abs());
    }
    (lat, missed, worst_err)
}

pub fn command(enc: &mut Encoder, cmd: MavCmd, p1: f32, p2: f32) -> Vec<u8> {
    enc.encode(&command_long(1, cmd, [p1, p2, 0.0, 0.0]))
        .bytes()
        .to_vec()
}

/// The daemon's CPU time so far, all its threads, seconds (from each
/// thread's schedstat, in nanoseconds).
pub fn cpu_s(pid: u32) -> f64 {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0.0;
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .sum::<f64>()
        / 1e9
}

/// The real daemon with the SITL board over a pty played in lock-step by
/// this process, and one quiet ground station (UDP) that holds STABILIZE
/// armed with a heartbeat and neutral sticks.
pub struct Rig {
    pub daemon: Killed,
    pub pty: Pty,
    pub board: SitlBoard,
    pub quiet: std::net::UdpSocket,
    pub peer: std::net::SocketAddr,
    pilot: Vec<u8>,
    gcs: Encoder,
}

impl Rig {
    /// Starts `rovpilot run` with the board on a pty, the quiet station on
    /// UDP and `extra` arguments, and waits for its first frame.
    pub fn start(dir: &std::path::Path, extra: &[&str]) -> Rig {
        use nix::fcntl::{fcntl, FcntlArg, OFlag};
        use std::os::fd::AsRawFd;
        std::fs::create_dir_all(dir).unwrap();
        let pty = rovpilot::sitl::pty::open_pty().unwrap();
        let fl = fcntl(pty.master.as_raw_fd(), FcntlArg::F_GETFL).unwrap();
        fcntl(
            pty.master.as_raw_fd(),
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
        )
        .unwrap();
        let quiet = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let board_url = format!("serial:{}:115200", pty.slave_path.display());
        let gcs_url = format!("udpout:127.0.0.1:{}", quiet.local_addr().unwrap().port());
        let params = dir.join("p.parm").display().to_string();
        let mut args = vec!["--log-level", "warn", "run", "--board", &board_url];
        args.extend_from_slice(&["--gcs", &gcs_url, "--params", &params]);
        args.extend_from_slice(extra);
        // As the figures before recording was on by default: none unless a
        // bench asks, and no user's config file.
        args.push("--no-config");
        if !extra.contains(&"--log") {
            args.extend_from_slice(&["--log", "off"]);
        }
        let daemon = Killed(
            std::process::Command::new(env!("CARGO_BIN_EXE_rovpilot"))
                .args(&args)
                .current_dir(dir)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .expect("start rovpilot"),
        );
        std::thread::sleep(Duration::from_millis(300));
        let mut board = SitlBoard::new(rovpilot::sitl::board::BoardConfig::default()).unwrap();
        let mut pty = pty;
        lock_step(&mut pty, &mut board, 50);
        quiet
            .set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let mut buf = [0u8; 2048];
        let peer = loop {
            lock_step(&mut pty, &mut board, 1);
            if let Ok((_, a)) = quiet.recv_from(&mut buf) {
                break a;
            }
        };
        let mut gcs = Encoder::new(255, 190);
        let mut pilot = gcs
            .encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GCS,
                mavlink_version: 3,
                ..Default::default()
            }))
            .bytes()
            .to_vec();
        pilot.extend_from_slice(
            gcs.encode(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                target: 1,
                z: 500,
                ..Default::default()
            }))
            .bytes(),
        );
        Rig {
            daemon,
            pty,
            board,
            quiet,
            peer,
            pilot,
            gcs,
        }
    }

    pub fn pid(&self) -> u32 {
        self.daemon.0.id()
    }

    /// Arms and engages STABILIZE's heading hold (again), the board
    /// stepping meanwhile.
    pub fn hold(&mut self) {
        let arm = command(
            &mut self.gcs,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            1.0,
            0.0,
        );
        let stabilize = command(&mut self.gcs, MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 0.0);
        for f in [self.pilot.clone(), arm, stabilize] {
            self.quiet.send_to(&f, self.peer).unwrap();
            lock_step(&mut self.pty, &mut self.board, 10);
        }
        self.steps(Duration::from_millis(200));
    }

    /// Lock-step cycles for `dur`, a pilot heartbeat every 500: the
    /// latencies (µs), cycles, cycles missed and the largest heading error.
    pub fn steps(&mut self, dur: Duration) -> (Vec<f64>, usize, usize, f64) {
        let (mut lat, mut cycles, mut missed, mut err) = (Vec::new(), 0, 0, 0.0f64);
        let t = Instant::now();
        while t.elapsed() < dur {
            self.quiet.send_to(&self.pilot, self.peer).unwrap();
            let (l, m, e) = lock_step(&mut self.pty, &mut self.board, 500);
            lat.extend(l);
            cycles += 500;
            missed += m;
            err = err.max(e);
        }
        (lat, cycles, missed, err)
    }

    /// Sends `frame` from the quiet station.
    pub fn send(&self, frame: &[u8]) {
        self.quiet.send_to(frame, self.peer).unwrap();
    }
}
