//! The board's serial port unplugged and replugged 100 times in a row while
//! the vehicle holds heading: a real pseudo-terminal whose master side (the
//! board, played here) is closed and replaced by a new one behind the same
//! path. Every time, the pilot is told, heading hold gives way to MANUAL with
//! neutral thrusters, and when the port returns thruster commands flow again
//! and heading hold engages again. The daemon's descriptors, threads and
//! tasks are the same after the 100th round as after the first.

mod common;

use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

use common::*;
use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use rovpilot::gcs_client::Client;
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::pty::{open_pty, symlink_replace, Pty};

const ROUNDS: usize = 100;
const STABILIZE: u32 = 0;
const MANUAL: u32 = 19;

/// The board end: a pty master sending HEARTBEAT and SCALED_IMU at 50 Hz.
struct Board {
    pty: Pty,
    enc: Encoder,
    split: Splitter,
    t0: Instant,
    next: Instant,
    /// Thruster commands (RC_CHANNELS_OVERRIDE) received on this port.
    overrides: usize,
}

impl Board {
    fn plug(link: &std::path::Path, enc: Encoder, t0: Instant) -> Board {
        let pty = open_pty().unwrap();
        let fd = pty.master.as_raw_fd();
        let fl = fcntl(fd, FcntlArg::F_GETFL).unwrap();
        fcntl(
            fd,
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
        )
        .unwrap();
        symlink_replace(&pty.slave_path, link).unwrap();
        Board {
            pty,
            enc,
            split: Splitter::new(),
            t0,
            next: Instant::now(),
            overrides: 0,
        }
    }

    fn step(&mut self) {
        if Instant::now() >= self.next {
            self.next += Duration::from_millis(20);
            let ms = self.t0.elapsed().as_millis() as u32;
            let imu = self.enc.encode(&MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                time_boot_ms: ms,
                zacc: -1000,
                ..Default::default()
            }));
            let _ = self.pty.master.write_all(imu.bytes());
            if ms % 1000 < 20 {
                let hb = self.enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    ..Default::default()
                }));
                let _ = self.pty.master.write_all(hb.bytes());
            }
        }
        let mut buf = [0u8; 4096];
        while let Ok(n) = self.pty.master.read(&mut buf) {
            if n == 0 {
                break;
            }
            let overrides = &mut self.overrides;
            self.split.push(&buf[..n], |f| {
                if f.msg_id() == 70 && f.comp_id() == 1 {
                    *overrides += 1;
                }
            });
        }
    }
}

/// What the pilot's ground station has seen.
#[derive(Default)]
struct Seen {
    mode: Option<u32>,
    armed: bool,
    texts: Vec<String>,
    /// The vehicle's last SERVO_OUTPUT_RAW (ports 1-3).
    servos: [u16; 3],
}

struct Pilot {
    c: Client,
    seen: Seen,
    next_hb: Instant,
    next_stick: Instant,
}

impl Pilot {
    fn step(&mut self) {
        let now = Instant::now();
        if now >= self.next_hb {
            self.next_hb = now + Duration::from_millis(500);
            let _ = self.c.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GCS,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                mavlink_version: 3,
                ..Default::default()
            }));
        }
        if now >= self.next_stick {
            self.next_stick = now + Duration::from_millis(100);
            let _ = self
                .c
                .send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                    target: 1,
                    z: 500,
                    ..Default::default()
                }));
        }
        let seen = &mut self.seen;
        self.c.poll(|f| {
            if f.comp_id() != 1 {
                return;
            }
            match f.decode() {
                Ok(MavMessage::HEARTBEAT(h)) => {
                    seen.mode = Some(h.custom_mode);
                    seen.armed = h
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                }
                Ok(MavMessage::STATUSTEXT(t)) => {
                    if let Ok(s) = t.text.to_str() {
                        seen.texts.push(s.to_string());
                    }
                }
                Ok(MavMessage::SERVO_OUTPUT_RAW(s)) => {
                    seen.servos = [s.servo1_raw, s.servo2_raw, s.servo3_raw];
                }
                _ => {}
            }
        });
    }

    fn set_mode(&mut self, mode: u32) {
        let _ = self.c.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            param1: 1.0,
            param2: mode as f32,
            ..Default::default()
        }));
    }
}

fn fds(pid: u32) -> usize {
    std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count())
}

fn threads(pid: u32) -> usize {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("Threads:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0)
}

fn tasks(dir: &std::path::Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["tasks"].as_u64().unwrap_or(0)
}

/// Runs both ends until `done` or `timeout`; false on timeout.
fn run_until(
    board: &mut Option<Board>,
    pilot: &mut Pilot,
    timeout: Duration,
    mut done: impl FnMut(&Option<Board>, &mut Pilot) -> bool,
) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if let Some(b) = board.as_mut() {
            b.step();
        }
        pilot.step();
        if done(board, pilot) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

#[test]
fn heading_hold_survives_100_unplugs_of_the_board_port() {
    let dir = temp_dir("unplug");
    let link = dir.join("board-tty");
    let t0 = Instant::now();
    let mut board = Some(Board::plug(&link, Encoder::new(1, 158), t0));
    let udp = free_udp_port();
    let mut d = start_with_board(&dir, &link, udp, &["--status", "status.json"]);
    let pid = d.child.id();
    let mut c = Client::open(&format!("udpout:127.0.0.1:{udp}")).unwrap();
    assert!((0..10).any(|_| {
        board.as_mut().unwrap().step();
        c.wait_vehicle(Duration::from_millis(500)).is_ok()
    }));
    let now = Instant::now();
    let mut pilot = Pilot {
        c,
        seen: Seen::default(),
        next_hb: now,
        next_stick: now,
    };
    // Arm once; the vehicle stays armed through every round.
    assert!(
        run_until(&mut board, &mut pilot, Duration::from_secs(5), |_, p| {
            if !p.seen.armed {
                let _ = p.c.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                    target_system: 1,
                    target_component: 1,
                    command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    param1: 1.0,
                    ..Default::default()
                }));
            }
            p.seen.armed
        }),
        "could not arm"
    );
    let mut baseline = None;
    let mut worst_detect = Duration::ZERO;
    let mut worst_resume = Duration::ZERO;
    for round in 0..ROUNDS {
        // Heading hold engaged with the board on line.
        let t = Instant::now();
        let mut last_ask = Instant::now() - Duration::from_secs(1);
        let engaged = run_until(&mut board, &mut pilot, Duration::from_secs(5), |b, p| {
            if p.seen.mode != Some(STABILIZE) && last_ask.elapsed() > Duration::from_millis(200) {
                last_ask = Instant::now();
                p.set_mode(STABILIZE);
            }
            p.seen.mode == Some(STABILIZE) && b.as_ref().is_some_and(|b| b.overrides >= 5)
        });
        assert!(
            engaged,
            "round {round}: control did not resume after replug"
        );
        worst_resume = worst_resume.max(t.elapsed());
        assert!(pilot.seen.armed, "round {round}: disarmed");
        if round == 1 {
            baseline = Some((fds(pid), threads(pid), tasks(&dir)));
        }

        // Unplug: the master side closes, the slave path dangles.
        let enc = board.take().unwrap().enc;
        let _ = std::fs::remove_file(&link);
        pilot.seen.texts.clear();
        let t = Instant::now();
        let told = run_until(&mut board, &mut pilot, Duration::from_secs(3), |_, p| {
            p.seen.mode == Some(MANUAL)
                && p.seen.servos == [1500; 3]
                && p.seen.texts.iter().any(|s| s.starts_with("Board silent"))
        });
        assert!(
            told,
            "round {round}: after unplug mode {:?}, servos {:?}, texts {:?}",
            pilot.seen.mode, pilot.seen.servos, pilot.seen.texts
        );
        worst_detect = worst_detect.max(t.elapsed());
        assert!(d.alive(), "round {round}: daemon died");

        // Replug: a new pseudo-terminal behind the same path.
        board = Some(Board::plug(&link, enc, t0));
    }
    // Let the status file catch up, then compare with round 1.
    run_until(
        &mut board,
        &mut pilot,
        Duration::from_millis(1500),
        |_, _| false,
    );
    let (fd0, th0, ta0) = baseline.unwrap();
    let (fd1, th1, ta1) = (fds(pid), threads(pid), tasks(&dir));
    eprintln!(
        "{ROUNDS} unplugs: told within {worst_detect:?}, control back within {worst_resume:?}; fds {fd0}->{fd1}, threads {th0}->{th1}, tasks {ta0}->{ta1}"
    );
    assert_eq!(fd1, fd0, "descriptors leaked");
    assert_eq!(th1, th0, "threads leaked");
    assert!(ta0 > 0 && ta1 == ta0, "tasks {ta0} -> {ta1}");
}
