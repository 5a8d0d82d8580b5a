//! The board link over a real pseudo-terminal: the test plays the board on
//! the master side, the daemon opens the slave as a serial port. The port is
//! closed and replaced several times; the daemon must come back each time.

mod common;

use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

use common::*;
use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use rovpilot::mav::{Encoder, Splitter};
use rovpilot::sitl::pty::{open_pty, symlink_replace, Pty};

/// Plays the board for `dur`: sends HEARTBEAT and SCALED_IMU at 50 Hz and
/// returns how many thruster commands (RC_CHANNELS_OVERRIDE) came back.
fn play_board(pty: &mut Pty, enc: &mut Encoder, t0: Instant, dur: Duration) -> usize {
    let fl = fcntl(pty.master.as_raw_fd(), FcntlArg::F_GETFL).unwrap();
    fcntl(
        pty.master.as_raw_fd(),
        FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
    )
    .unwrap();
    let mut split = Splitter::new();
    let mut overrides = 0;
    let end = Instant::now() + dur;
    let mut buf = [0u8; 4096];
    while Instant::now() < end {
        let ms = t0.elapsed().as_millis() as u32;
        let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        }));
        let imu = enc.encode(&MavMessage::SCALED_IMU(SCALED_IMU_DATA {
            time_boot_ms: ms,
            zacc: -1000,
            ..Default::default()
        }));
        let _ = pty.master.write_all(hb.bytes());
        let _ = pty.master.write_all(imu.bytes());
        std::thread::sleep(Duration::from_millis(20));
        while let Ok(n) = pty.master.read(&mut buf) {
            if n == 0 {
                break;
            }
            split.push(&buf[..n], |f| {
                if f.msg_id() == 70 && f.sys_id() == 1 && f.comp_id() == 1 {
                    overrides += 1;
                }
            });
        }
    }
    overrides
}

#[test]
fn serial_board_link_survives_the_port_closing_and_returning() {
    let dir = temp_dir("serial");
    let link = dir.join("board-tty");
    let mut pty = open_pty().unwrap();
    symlink_replace(&pty.slave_path, &link).unwrap();
    let gcs = free_udp_port();
    let mut d = Daemon::start(
        &[
            "run",
            "--board",
            &format!("serial:{}:115200", link.display()),
            "--gcs",
            &format!("udpout:127.0.0.1:{gcs}"),
            "--params",
            "p.parm",
        ],
        &dir,
    );
    let mut enc = Encoder::new(1, 158);
    let t0 = Instant::now();
    assert!(
        play_board(&mut pty, &mut enc, t0, Duration::from_secs(2)) > 10,
        "no thruster commands on the first port"
    );
    for round in 0..3 {
        drop(pty);
        std::thread::sleep(Duration::from_millis(300));
        pty = open_pty().unwrap();
        symlink_replace(&pty.slave_path, &link).unwrap();
        let n = play_board(&mut pty, &mut enc, t0, Duration::from_secs(3));
        assert!(
            n > 10,
            "round {round}: only {n} thruster commands after reopening"
        );
        assert!(d.alive());
    }
}
