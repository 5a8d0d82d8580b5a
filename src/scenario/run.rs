//! Plays a scenario through the whole daemon in lock-step.
//!
//! The daemon runs in this process with its board endpoint on a real
//! pseudo-terminal (or, with [`BoardLink::Unix`], a Unix-domain socket: the
//! same byte stream without the kernel's tty layer) and a UDP ground-station
//! endpoint; this module plays the simulated board on the other end of the
//! board link and the ground station on UDP.
//! After each IMU sample it waits for the daemon's thruster command before the
//! plant advances, so simulated time only moves when the daemon has answered,
//! a run depends only on the scenario and its seed, and it goes as fast as the
//! CPU allows (`speed` None) or at most `speed` times real time.

use std::io::{Read, Write};
use std::os::fd::{AsFd, AsRawFd};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

use super::report::{self, Report, Sample};
use super::{Action, Scenario};
use crate::daemon::{self, BoardSpec, RunConfig};
use crate::gcs_client::Client;
use crate::mav::Splitter;
use crate::params::{file as param_file, ParamStore};
use crate::sitl::board::{BoardConfig, SitlBoard};
use crate::sitl::pty::open_pty;

/// Why a run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Setup(String),
    #[error("the daemon did not answer: {0}")]
    NoAnswer(String),
    #[error(transparent)]
    Client(#[from] crate::gcs_client::ClientError),
}

/// The byte stream between the simulated board and the daemon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BoardLink {
    /// A pseudo-terminal the daemon opens as a serial port (`serial:`), as
    /// a USB serial board would be.
    #[default]
    Pty,
    /// A Unix-domain stream socket the daemon connects to (`unix:`): the same
    /// framing, splitter and queues, without the tty layer's latency.
    Unix,
}

/// How a scenario is played.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// At most this many times real time; None is lock-step as fast as possible.
    pub speed: Option<f64>,
    pub link: BoardLink,
}

/// What a run leaves behind.
pub struct RunOutput {
    pub report: Report,
    pub samples: Vec<Sample>,
    /// Folder holding the `.tlog`, the CSV and the parameters used.
    pub dir: PathBuf,
    /// The terminal stays open while the output lives, so the daemon does
    /// not see its board vanish before the report is out.
    _link: (Option<crate::sitl::pty::Pty>, Board),
}

fn setup<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> RunError + '_ {
    move |e| RunError::Setup(format!("{what}: {e}"))
}

/// Whether a vehicle STATUSTEXT reports a failsafe.
fn is_failsafe(text: &str) -> bool {
    let l = text.to_ascii_lowercase();
    l.contains("failsafe") || l.contains("lost") || l.contains("silent")
}

/// The board's side: the simulated board on the far end of the board link
/// (the pty master, or the accepted socket), in lock-step.
struct Board {
    sim: SitlBoard,
    master: std::fs::File,
    split: Splitter,
}

impl Board {
    /// Applies everything the daemon has written so far.
    fn drain(&mut self) {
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
        let end = Instant::now() + Duration::from_secs(1);
        while !bytes.is_empty() {
            match self.master.write(bytes) {
                Ok(n) => bytes = &bytes[n..],
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && Instant::now() < end => {
                    self.drain();
                    let mut fds = [PollFd::new(self.master.as_fd(), PollFlags::POLLOUT)];
                    let _ = poll(&mut fds, PollTimeout::from(10u16));
                }
                Err(_) => return false,
            }
        }
        true
    }

    /// One sample: the plant advances, the IMU goes out, and the daemon's
    /// thruster command is awaited before returning.
    fn step(&mut self) -> bool {
        self.drain();
        for f in self.sim.step() {
            if !self.write(f.bytes()) {
                return false;
            }
        }
        let end = Instant::now() + Duration::from_secs(1);
        let mut buf = [0u8; 8192];
        while Instant::now() < end {
            let mut got = false;
            match self.master.read(&mut buf) {
                Ok(n) if n > 0 => {
                    let sim = &mut self.sim;
                    self.split.push(&buf[..n], |f| {
                        got |= f.msg_id() == 70;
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

/// Runs `scn` with its output under `dir`.
///
/// Over a Unix socket the run happens on a thread of its own pinned, with the
/// daemon it starts, to one CPU: lock-step is a strict ping-pong between the
/// two, and on one core each hand-over is a context switch instead of a
/// wake-up sent to another CPU (six times faster on this machine). The
/// caller's thread is left as it was.
pub fn run(scn: &Scenario, dir: &Path, opts: RunOptions) -> Result<RunOutput, RunError> {
    if opts.link != BoardLink::Unix {
        return run_here(scn, dir, opts);
    }
    let (scn, dir) = (scn.clone(), dir.to_path_buf());
    std::thread::spawn(move || {
        pin_to_current_cpu();
        run_here(&scn, &dir, opts)
    })
    .join()
    .unwrap_or_else(|_| Err(RunError::Setup("the scenario thread panicked".into())))
}

/// Restricts this thread (and the threads it starts) to the CPU it is on.
fn pin_to_current_cpu() {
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

fn run_here(scn: &Scenario, dir: &Path, opts: RunOptions) -> Result<RunOutput, RunError> {
    let speed = opts.speed;
    std::fs::create_dir_all(dir).map_err(setup(&dir.display().to_string()))?;
    let params_path = dir.join("params.parm");
    let mut params = ParamStore::default();
    params.set("YAW_KP", scn.kp).map_err(setup("gains"))?;
    params.set("YAW_KI", scn.ki).map_err(setup("gains"))?;
    param_file::save(&params, &params_path).map_err(setup("parameters"))?;
    // The ground station listens; the daemon sends to it (udpout).
    let mut gcs = Client::open("udpin:127.0.0.1:0").map_err(setup("udp"))?;
    let port = gcs
        .local_port()
        .ok_or_else(|| RunError::Setup("udp: no local port".into()))?;
    enum Far {
        Pty(crate::sitl::pty::Pty),
        Unix(UnixListener, PathBuf),
    }
    let far = match opts.link {
        BoardLink::Pty => Far::Pty(open_pty().map_err(setup("pseudo-terminal"))?),
        BoardLink::Unix => {
            let (l, path) = unix_listener().map_err(setup("unix socket"))?;
            Far::Unix(l, path)
        }
    };
    let board_url = match &far {
        Far::Pty(p) => format!("serial:{}:115200", p.slave_path.display()),
        Far::Unix(_, path) => format!("unix:{}", path.display()),
    };
    let cfg = RunConfig {
        gcs: vec![format!("udpout:127.0.0.1:{port}")
            .parse()
            .map_err(setup("endpoint"))?],
        board: BoardSpec::Endpoint(board_url.parse().map_err(setup("endpoint"))?),
        params_path,
        log_dir: Some(dir.to_path_buf()),
        status_path: None,
        stats_interval: Duration::from_secs(3600),
        signing_key: None,
    };
    std::thread::spawn(move || {
        if let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        {
            if let Err(e) = rt.block_on(daemon::run(cfg, std::future::pending())) {
                let mut why = e.to_string();
                let mut src = std::error::Error::source(&e);
                while let Some(s) = src {
                    why = format!("{why}: {s}");
                    src = s.source();
                }
                tracing::error!("scenario daemon: {why}");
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
    let mut bc = BoardConfig {
        plant: scn.plant.clone(),
        seed: scn.seed,
        initial_yaw_rad: scn.initial_heading_deg.to_radians(),
        ..BoardConfig::default()
    };
    bc.sensor = scn.sensor;
    if !scn.magnetometer {
        bc.earth_field_mgauss = [0.0; 3];
    }
    if !scn.sensor_noise {
        bc.gyro_noise_rad_s = 0.0;
        bc.accel_noise_mg = 0.0;
        bc.mag_noise_mgauss = 0.0;
    }
    let sim = SitlBoard::new(bc).map_err(setup("plant"))?;
    let mut board = Board {
        sim,
        master,
        split: Splitter::new(),
    };
    let _keep = pty;
    gcs.wait_vehicle(Duration::from_secs(10))
        .map_err(|e| RunError::NoAnswer(e.to_string()))?;
    // Five seconds of answered samples for the estimator to align, then arm.
    let mut armed = false;
    let mut answered = 0u32;
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if !board.step() {
            continue;
        }
        answered += 1;
        if answered.is_multiple_of(20) {
            gcs.drain();
        }
        if answered >= 250
            && answered.is_multiple_of(5)
            && gcs.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])? == 0
        {
            armed = true;
            break;
        }
    }
    if !armed {
        return Err(RunError::NoAnswer(format!(
            "the vehicle would not arm ({answered} samples answered)"
        )));
    }
    let t_base = board.sim.time_s();
    let mut setpoint = board.sim.yaw_rad();
    let mut stick = 0.0f64;
    let mut steps = Vec::new();
    let mut samples = Vec::new();
    let mut events = scn.timeline.iter().peekable();
    let wall0 = Instant::now();
    let dt = 1.0 / board.sim.config.imu_rate_hz;
    let n = (scn.duration_s / dt).round() as usize;
    for k in 0..=n {
        let t = board.sim.time_s() - t_base;
        while let Some((te, a)) = events.peek() {
            if *te > t + 1e-9 {
                break;
            }
            match a {
                Action::Mode(m) => {
                    gcs.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, *m as f32, 0.0, 0.0])?;
                }
                Action::Step(size) => {
                    let deg = size.to_degrees().abs() as f32;
                    let dir = if *size < 0.0 { -1.0 } else { 1.0 };
                    if gcs.command(MavCmd::MAV_CMD_CONDITION_YAW, [deg, 0.0, dir, 1.0])? == 0 {
                        setpoint += size;
                        steps.push((t, *size));
                    }
                }
                Action::Disturbance(d) => board.sim.config.disturbance_pwm = *d,
                Action::Stick(s) => stick = *s,
            }
            events.next();
        }
        if k % 5 == 0 {
            gcs.drain();
            let _ = gcs.send(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                target: 1,
                r: (stick * 1000.0) as i16,
                z: 500,
                ..Default::default()
            }));
        }
        samples.push(Sample {
            t_s: t,
            setpoint_rad: setpoint,
            yaw_rad: board.sim.yaw_rad(),
            pulses: board.sim.pulses(),
            u_pwm: board.sim.differential_pwm(),
        });
        if k == n {
            break;
        }
        if !board.step() {
            return Err(RunError::NoAnswer(format!(
                "no thruster command at t = {t:.2} s"
            )));
        }
        if let Some(sp) = speed {
            let due = wall0 + Duration::from_secs_f64((t + dt) / sp);
            if let Some(w) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(w);
            }
        }
    }
    let wall = wall0.elapsed().as_secs_f64();
    gcs.drain();
    let report = report::build(
        scn,
        &samples,
        &steps,
        gcs.statustexts
            .iter()
            .filter(|t| is_failsafe(t))
            .cloned()
            .collect(),
        wall,
    );
    std::fs::write(dir.join("run.csv"), report::csv(&samples)).map_err(setup("csv"))?;
    Ok(RunOutput {
        report,
        samples,
        dir: dir.to_path_buf(),
        _link: (_keep, board),
    })
}
