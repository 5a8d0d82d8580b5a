//! Plays a scenario through the whole daemon in lock-step.
//!
//! The daemon runs in this process with its board endpoint on a real
//! pseudo-terminal and a UDP ground-station endpoint; this module plays the
//! simulated board on the pty's master side and the ground station on UDP.
//! After each IMU sample it waits for the daemon's thruster command before the
//! plant advances, so simulated time only moves when the daemon has answered,
//! a run depends only on the scenario and its seed, and it goes as fast as the
//! CPU allows (`speed` None) or at most `speed` times real time.

use std::io::{Read, Write};
use std::os::fd::{AsFd, AsRawFd};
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

/// What a run leaves behind.
pub struct RunOutput {
    pub report: Report,
    pub samples: Vec<Sample>,
    /// Folder holding the `.tlog`, the CSV and the parameters used.
    pub dir: PathBuf,
    /// The terminal stays open while the output lives, so the daemon does
    /// not see its board vanish before the report is out.
    _link: (crate::sitl::pty::Pty, Board),
}

fn setup<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> RunError + '_ {
    move |e| RunError::Setup(format!("{what}: {e}"))
}

/// Whether a vehicle STATUSTEXT reports a failsafe.
fn is_failsafe(text: &str) -> bool {
    let l = text.to_ascii_lowercase();
    l.contains("failsafe") || l.contains("lost") || l.contains("silent")
}

/// The board's side: the simulated board on the pty master, in lock-step.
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

/// Runs `scn` with its output under `dir`; `speed` None is lock-step as fast
/// as possible.
pub fn run(scn: &Scenario, dir: &Path, speed: Option<f64>) -> Result<RunOutput, RunError> {
    std::fs::create_dir_all(dir).map_err(setup(&dir.display().to_string()))?;
    let params_path = dir.join("params.parm");
    let mut params = ParamStore::default();
    params.set("YAW_KP", scn.kp).map_err(setup("gains"))?;
    params.set("YAW_KI", scn.ki).map_err(setup("gains"))?;
    param_file::save(&params, &params_path).map_err(setup("parameters"))?;
    let pty = open_pty().map_err(setup("pseudo-terminal"))?;
    // The ground station listens; the daemon sends to it (udpout).
    let mut gcs = Client::open("udpin:127.0.0.1:0").map_err(setup("udp"))?;
    let port = gcs
        .local_port()
        .ok_or_else(|| RunError::Setup("udp: no local port".into()))?;
    let cfg = RunConfig {
        gcs: vec![format!("udpout:127.0.0.1:{port}")
            .parse()
            .map_err(setup("endpoint"))?],
        board: BoardSpec::Endpoint(
            format!("serial:{}:115200", pty.slave_path.display())
                .parse()
                .map_err(setup("endpoint"))?,
        ),
        params_path,
        log_dir: Some(dir.to_path_buf()),
        status_path: None,
        stats_interval: Duration::from_secs(3600),
    };
    std::thread::spawn(move || {
        if let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        {
            if let Err(e) = rt.block_on(daemon::run(cfg)) {
                tracing::error!("scenario daemon: {e}");
            }
        }
    });
    let fd = pty.master.as_raw_fd();
    let fl = fcntl(fd, FcntlArg::F_GETFL).map_err(setup("pty"))?;
    fcntl(
        fd,
        FcntlArg::F_SETFL(OFlag::from_bits_truncate(fl) | OFlag::O_NONBLOCK),
    )
    .map_err(setup("pty"))?;
    let mut bc = BoardConfig {
        plant: scn.plant.clone(),
        seed: scn.seed,
        initial_yaw_rad: scn.initial_heading_deg.to_radians(),
        ..BoardConfig::default()
    };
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
        master: pty.master.try_clone().map_err(setup("pty"))?,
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
