//! Scenario links over the kernel: the board on a real pseudo-terminal
//! (`--link pty`) or a Unix-domain socket (`--link unix`), the ground station
//! on UDP, the daemon on a thread of its own.
//!
//! In: a daemon configuration without its board or ground stations, the
//! simulated board and the link. Out: a [`Player`] that plays the board on
//! the far end of the board link and the ground station with
//! [`crate::gcs_client::Client`]. The daemon's serial (or socket) endpoint,
//! splitter and queues run exactly as with hardware.

use std::io::{Read, Write};
use std::os::fd::{AsFd, AsRawFd};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

use super::board_link::{error_chain, BoardLink, Player, ANSWER_TIMEOUT, THRUSTER_CMD_ID};
use super::run::RunError;
use crate::daemon::{self, BoardSpec, RunConfig};
use crate::gcs_client::Client;
use crate::mav::Splitter;
use crate::sitl::board::SitlBoard;
use crate::sitl::pty::{open_pty, Pty};

fn setup<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> RunError + '_ {
    move |e| RunError::Setup(format!("{what}: {e}"))
}

/// The board's side: the simulated board on the far end of the board link
/// (the pty master, or the accepted socket), in lock-step, and the ground
/// station on UDP.
pub(super) struct WirePlayer {
    sim: SitlBoard,
    master: std::fs::File,
    split: Splitter,
    gcs: Client,
    /// The terminal stays open while the player lives, so the daemon does
    /// not see its board vanish before the report is out.
    _pty: Option<Pty>,
}

impl WirePlayer {
    /// Starts the daemon of `cfg` on a thread, with its board on `link`
    /// (pty or unix) and a UDP ground station.
    pub(super) fn start(
        mut cfg: RunConfig,
        sim: SitlBoard,
        link: BoardLink,
    ) -> Result<WirePlayer, RunError> {
        // The ground station listens; the daemon sends to it (udpout).
        let gcs = Client::open("udpin:127.0.0.1:0").map_err(setup("udp"))?;
        let port = gcs
            .local_port()
            .ok_or_else(|| RunError::Setup("udp: no local port".into()))?;
        enum Far {
            Pty(Pty),
            Unix(UnixListener, PathBuf),
        }
        let far = match link {
            BoardLink::Unix => {
                let (l, path) = unix_listener().map_err(setup("unix socket"))?;
                Far::Unix(l, path)
            }
            _ => Far::Pty(open_pty().map_err(setup("pseudo-terminal"))?),
        };
        let board_url = match &far {
            Far::Pty(p) => format!("serial:{}:115200", p.slave_path.display()),
            Far::Unix(_, path) => format!("unix:{}", path.display()),
        };
        cfg.gcs = vec![format!("udpout:127.0.0.1:{port}")
            .parse()
            .map_err(setup("endpoint"))?];
        cfg.board = BoardSpec::Endpoint(board_url.parse().map_err(setup("endpoint"))?);
        std::thread::spawn(move || {
            if let Ok(rt) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                if let Err(e) = rt.block_on(daemon::run(cfg, std::future::pending())) {
                    tracing::error!("scenario daemon: {}", error_chain(&e));
                }
            }
        });
        let (master, pty) = match far {
            Far::Pty(pty) => (pty.master.try_clone().map_err(setup("pty"))?, Some(pty)),
            Far::Unix(l, path) => {
                let sock = accept_within(&l, Duration::from_secs(10));
                let _ = std::fs::remove_file(&path);
                let sock = sock.map_err(setup("unix socket"))?;
                (std::fs::File::from(std::os::fd::OwnedFd::from(sock)), None)
            }
        };
        let fd = master.as_raw_fd();
        let fl = fcntl(fd, FcntlArg::F_GETFL).map_err(setup("board link"))?;
        fcntl(
            fd,
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
        )
        .map_err(setup("board link"))?;
        Ok(WirePlayer {
            sim,
            master,
            split: Splitter::new(),
            gcs,
            _pty: pty,
        })
    }

    /// Applies everything the daemon has written so far.
    fn drain_board(&mut self) {
        let mut buf = [0u8; 8192];
        while let Ok(n) = self.master.read(&mut buf) {
            if n == 0 {
                break;
            }
            let sim = &mut self.sim;
            self.split.push(&buf[..n], |f| sim.handle(&f));
        }
    }

    /// Writes all of `bytes`, waiting (up to a second) while the terminal's
    /// buffer is full.
    fn write(&mut self, mut bytes: &[u8]) -> bool {
        let end = Instant::now() + ANSWER_TIMEOUT;
        while !bytes.is_empty() {
            match self.master.write(bytes) {
                Ok(n) => bytes = &bytes[n..],
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && Instant::now() < end => {
                    self.drain_board();
                    let mut fds = [PollFd::new(self.master.as_fd(), PollFlags::POLLOUT)];
                    let _ = poll(&mut fds, PollTimeout::from(10u16));
                }
                Err(_) => return false,
            }
        }
        true
    }
}

impl Player for WirePlayer {
    fn sim(&mut self) -> &mut SitlBoard {
        &mut self.sim
    }

    fn step(&mut self) -> bool {
        self.drain_board();
        for f in self.sim.step() {
            if !self.write(f.bytes()) {
                return false;
            }
        }
        let end = Instant::now() + ANSWER_TIMEOUT;
        let mut buf = [0u8; 8192];
        while Instant::now() < end {
            let mut got = false;
            match self.master.read(&mut buf) {
                Ok(n) if n > 0 => {
                    let sim = &mut self.sim;
                    self.split.push(&buf[..n], |f| {
                        got |= f.msg_id() == THRUSTER_CMD_ID;
                        sim.handle(&f);
                    });
                    if got {
                        return true;
                    }
                }
                _ => {
                    let mut fds = [PollFd::new(self.master.as_fd(), PollFlags::POLLIN)];
                    let _ = poll(&mut fds, PollTimeout::from(100u16));
                }
            }
        }
        false
    }

    fn wait_vehicle(&mut self) -> Result<(), RunError> {
        self.gcs
            .wait_vehicle(Duration::from_secs(10))
            .map_err(|e| RunError::NoAnswer(e.to_string()))
    }

    fn send(&mut self, m: &MavMessage) -> Result<(), RunError> {
        Ok(self.gcs.send(m)?)
    }

    fn command(&mut self, cmd: MavCmd, p: [f32; 4]) -> Result<u8, RunError> {
        Ok(self.gcs.command(cmd, p)?)
    }

    fn drain(&mut self) {
        self.gcs.drain();
    }

    fn statustexts(&self) -> &[String] {
        &self.gcs.statustexts
    }

    fn reported_depth_m(&self) -> Option<f64> {
        self.gcs.depth_m
    }
}

/// A listening Unix socket at a fresh short path (socket paths are limited to
/// about 100 bytes, so not under the run's folder).
fn unix_listener() -> std::io::Result<(UnixListener, PathBuf)> {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("rovpilot-{}-{n}.sock", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let l = UnixListener::bind(&path)?;
    l.set_nonblocking(true)?;
    Ok((l, path))
}

/// Waits for the daemon to connect.
fn accept_within(l: &UnixListener, limit: Duration) -> std::io::Result<UnixStream> {
    let end = Instant::now() + limit;
    loop {
        match l.accept() {
            Ok((s, _)) => return Ok(s),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && Instant::now() < end => {
                let mut fds = [PollFd::new(l.as_fd(), PollFlags::POLLIN)];
                let _ = poll(&mut fds, PollTimeout::from(100u16));
            }
            Err(e) => return Err(e),
        }
    }
}

/// Restricts this thread (and the threads it starts) to the CPU it is on.
pub(super) fn pin_to_current_cpu() {
    use nix::sched::{sched_getaffinity, sched_getcpu, sched_setaffinity, CpuSet};
    use nix::unistd::Pid;
    let (Ok(cpu), Ok(allowed)) = (sched_getcpu(), sched_getaffinity(Pid::from_raw(0))) else {
        return;
    };
    if !allowed.is_set(cpu).unwrap_or(false) {
        return;
    }
    let mut one = CpuSet::new();
    if one.set(cpu).is_ok() {
        let _ = sched_setaffinity(Pid::from_raw(0), &one);
    }
}
