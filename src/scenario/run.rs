//! Plays a scenario through the whole daemon in lock-step.
//!
//! In: a [`Scenario`], an output folder and [`RunOptions`]. Out: a
//! [`RunOutput`] (the report, the samples, the folder with the `.tlog`, the
//! CSV and the parameters used).
//!
//! The daemon runs in this process; the player ([`super::board_link`]) plays
//! the simulated board and a ground station on its links: by default both in
//! the daemon's own hub, or (`--link pty` / `unix`) the board on a real
//! pseudo-terminal or a Unix socket and the ground station on UDP.
//! After each IMU sample it waits for the daemon's thruster command before the
//! plant advances, and every ground-station input is acknowledged before the
//! next sample, so simulated time only moves when the daemon has answered,
//! a run depends only on the scenario and its seed (not on the link), and it
//! goes as fast as the CPU allows (`speed` None) or at most `speed` times
//! real time.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;

pub use super::board_link::{BoardLink, UnknownLink};

use super::board_link::{HubPlayer, Player};
use super::report::{self, Report, Sample};
use super::wire::{pin_to_current_cpu, WirePlayer};
use super::{Action, Scenario};
use crate::daemon::{BoardSpec, RunConfig};
use crate::gcs_client::gcs_heartbeat;
use crate::params::{file as param_file, ParamStore};
use crate::sitl::board::{BoardConfig, SitlBoard};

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

/// How a scenario is played.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// At most this many times real time; None is lock-step as fast as possible.
    pub speed: Option<f64>,
    pub link: BoardLink,
    /// Told `("simulated s", seconds played, seconds in all)` once a
    /// simulated second; by default nobody.
    pub progress: Progress,
}

/// Where long work says how far it is (a progress bar): `(what, done, of)`.
/// The scenario player tells it seconds played; the benchmark, flights.
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<ProgressFn>>);

/// What a [`Progress`] calls.
type ProgressFn = dyn Fn(&str, usize, usize) + Send + Sync;

impl Progress {
    pub fn new(f: impl Fn(&str, usize, usize) + Send + Sync + 'static) -> Progress {
        Progress(Some(Arc::new(f)))
    }

    pub fn report(&self, what: &str, done: usize, of: usize) {
        if let Some(f) = &self.0 {
            f(what, done, of);
        }
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Progress(told)"
        } else {
            "Progress(nobody)"
        })
    }
}

/// What a run leaves behind.
pub struct RunOutput {
    pub report: Report,
    pub samples: Vec<Sample>,
    /// Folder holding the `.tlog`, the CSV and the parameters used.
    pub dir: PathBuf,
    /// The links stay open while the output lives, so the daemon does not
    /// see its board vanish before the report is out.
    _player: Box<dyn Player>,
}

fn setup<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> RunError + '_ {
    move |e| RunError::Setup(format!("{what}: {e}"))
}

/// Whether a vehicle STATUSTEXT reports a failsafe.
fn is_failsafe(text: &str) -> bool {
    let l = text.to_ascii_lowercase();
    l.contains("failsafe") || l.contains("lost") || l.contains("silent")
}

/// Simulated samples between two ground-station heartbeats (1 s at 50 Hz),
/// so a run slower than real time does not trip the GCS failsafe.
const HEARTBEAT_EVERY: usize = 50;

/// Simulated samples between two reports to [`RunOptions::progress`].
const STEPS_PER_REPORT: usize = 50;

/// A command with no effect but its answer, sent to know that what went
/// before it was handled: REQUEST_MESSAGE of HOME_POSITION (242), which stays
/// off the board link.
const SYNC_REQUEST: [f32; 4] = [242.0, 0.0, 0.0, 0.0];

/// REQUEST_MESSAGE of AHRS2 (the vehicle's depth).
const AHRS2_REQUEST: [f32; 4] = [178.0, 0.0, 0.0, 0.0];

/// Samples between two MANUAL_CONTROL keep-alives.
const STICK_EVERY: usize = 5;

/// Runs `scn` with its output under `dir`.
///
/// Over a Unix socket the run happens on a thread of its own pinned, with the
/// daemon it starts, to one CPU: lock-step is a strict ping-pong between the
/// two, and on one core each hand-over is a context switch instead of a
/// wake-up sent to another CPU (six times faster on this machine). The
/// caller's thread is left as it was. In-process, the daemon and the player
/// share the caller's thread and nothing is woken at all.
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

/// The simulated board a scenario describes.
fn board_of(scn: &Scenario) -> Result<SitlBoard, RunError> {
    let mut bc = BoardConfig {
        plant: scn.plant.clone(),
        seed: scn.seed,
        initial_yaw_rad: scn.initial_heading_deg.to_radians(),
        ..BoardConfig::default()
    };
    bc.sensor = scn.sensor;
    bc.gyro_bias_rad_s = scn.gyro_bias_deg_s.to_radians();
    if !scn.magnetometer {
        bc.magnetometer = false;
    }
    if !scn.sensor_noise {
        bc.gyro_noise_rad_s = 0.0;
        bc.accel_noise_mg = 0.0;
        bc.mag_noise_mgauss = 0.0;
    }
    SitlBoard::new(bc).map_err(setup("plant"))
}

/// Starts the daemon (gains in a parameter file under `dir`, recording to
/// `dir`) with its board and ground station on `link`.
fn start(scn: &Scenario, dir: &Path, link: BoardLink) -> Result<Box<dyn Player>, RunError> {
    std::fs::create_dir_all(dir).map_err(setup(&dir.display().to_string()))?;
    let params_path = dir.join("params.parm");
    let mut params = ParamStore::default();
    params.set("YAW_KP", scn.kp).map_err(setup("gains"))?;
    params.set("YAW_KI", scn.ki).map_err(setup("gains"))?;
    for (name, v) in &scn.params {
        params.set(name, *v).map_err(setup("param"))?;
    }
    param_file::save(&params, &params_path).map_err(setup("parameters"))?;
    let cfg = RunConfig {
        gcs: Vec::new(),
        board: BoardSpec::None,
        params_path,
        log_dir: Some(dir.to_path_buf()),
        // One .tlog for the run, never pruned.
        log_policy: crate::recorder::LogPolicy {
            per_arming: false,
            max_bytes: 0,
            keep_days: 0,
        },
        status_path: None,
        stats_interval: Duration::from_secs(3600),
        signing_key: None,
        web: None,
    };
    let sim = board_of(scn)?;
    Ok(match link {
        BoardLink::Hub => Box::new(HubPlayer::start(cfg, sim)?),
        BoardLink::Pty | BoardLink::Unix => Box::new(WirePlayer::start(cfg, sim, link)?),
    })
}

/// The pilot's sticks: yaw at `stick`, heave neutral.
/// The pilot's sticks: yaw and throttle (-1..1, positive up).
fn sticks(stick: f64, throttle: f64, forward: f64) -> MavMessage {
    MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x: (forward * 1000.0) as i16,
        r: (stick * 1000.0) as i16,
        z: (500.0 + throttle * 500.0).round() as i16,
        ..Default::default()
    })
}

/// Five seconds of answered samples for the estimator to align, then arms.
fn align_and_arm(p: &mut dyn Player) -> Result<(), RunError> {
    let mut answered = 0u32;
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if !p.step() {
            continue;
        }
        answered += 1;
        if answered >= 250
            && answered.is_multiple_of(5)
            && p.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])? == 0
        {
            return Ok(());
        }
    }
    Err(RunError::NoAnswer(format!(
        "the vehicle would not arm ({answered} samples answered)"
    )))
}

fn run_here(scn: &Scenario, dir: &Path, opts: RunOptions) -> Result<RunOutput, RunError> {
    let speed = opts.speed;
    let progress = opts.progress;
    let mut player = start(scn, dir, opts.link)?;
    let p = player.as_mut();
    p.wait_vehicle()?;
    align_and_arm(p)?;
    // The depth criteria compare the vehicle's reported depth with the
    // truth at every sample: its AHRS2 is asked for each time (its streams
    // run on the daemon's clock, which a lock-step run outpaces).
    let wants_depth = scn.checks.iter().any(|c| c.metric.starts_with("depth_"));
    let t_base = p.sim().time_s();
    let mut setpoint = p.sim().yaw_rad();
    let mut stick = 0.0f64;
    let mut throttle = 0.0f64;
    let mut forward = 0.0f64;
    let mut steps = Vec::new();
    let mut events = scn.timeline.iter().peekable();
    let wall0 = Instant::now();
    let dt = 1.0 / p.sim().config.imu_rate_hz;
    let n = (scn.duration_s / dt).round() as usize;
    let mut samples = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = p.sim().time_s() - t_base;
        while let Some((te, a)) = events.peek() {
            if *te > t + 1e-9 {
                break;
            }
            match a {
                Action::Mode(m) => {
                    p.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, *m as f32, 0.0, 0.0])?;
                }
                Action::Step(size) => {
                    let deg = size.to_degrees().abs() as f32;
                    let dir = if *size < 0.0 { -1.0 } else { 1.0 };
                    if p.command(MavCmd::MAV_CMD_CONDITION_YAW, [deg, 0.0, dir, 1.0])? == 0 {
                        setpoint += size;
                        steps.push((t, *size));
                    }
                }
                Action::Disturbance(d) => p.sim().config.disturbance_pwm = *d,
                Action::GyroBias(b) => p.sim().config.sim.gyro_bias_rad_s[2] = b.to_radians(),
                Action::Buoyancy(b) => p.sim().config.sim.buoyancy_n = *b,
                Action::Stick(_) | Action::Throttle(_) | Action::Forward(_) => {
                    // The new stick goes out at once, and an acknowledged
                    // command behind it makes sure the daemon has it before
                    // the next sample, over any link.
                    match a {
                        Action::Stick(s) => stick = *s,
                        Action::Throttle(s) => throttle = *s,
                        Action::Forward(s) => forward = *s,
                        _ => {}
                    }
                    p.send(&sticks(stick, throttle, forward))?;
                    p.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, SYNC_REQUEST)?;
                }
            }
            events.next();
        }
        if k % HEARTBEAT_EVERY == 0 {
            p.send(&gcs_heartbeat())?;
        }
        if wants_depth {
            p.command(MavCmd::MAV_CMD_REQUEST_MESSAGE, AHRS2_REQUEST)?;
        }
        if k % STICK_EVERY == 0 {
            // Pilot input is kept fresh (FS_PILOT_TIMEOUT); the value only
            // changes at the events above.
            let _ = p.send(&sticks(stick, throttle, forward));
        }
        let sim = p.sim();
        samples.push(Sample {
            t_s: t,
            setpoint_rad: setpoint,
            yaw_rad: sim.yaw_rad(),
            pulses: sim.pulses(),
            u_pwm: sim.differential_pwm(),
            stick,
            disturbance_pwm: sim.config.disturbance_pwm,
            depth_m: sim.water().depth_m(),
            // Asked for at every sample when a criterion needs it; the
            // background stream's timing would differ between links.
            depth_est_m: if wants_depth {
                p.reported_depth_m()
            } else {
                None
            },
        });
        if k % STEPS_PER_REPORT == 0 {
            let of = scn.duration_s.ceil() as usize;
            progress.report("simulated s", t.round() as usize, of);
        }
        if k == n {
            break;
        }
        if !p.step() {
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
    p.drain();
    let failsafes = p
        .statustexts()
        .iter()
        .filter(|t| is_failsafe(t))
        .cloned()
        .collect();
    let report = report::build(scn, &samples, &steps, failsafes, wall);
    std::fs::write(dir.join("run.csv"), report::csv(&samples)).map_err(setup("csv"))?;
    Ok(RunOutput {
        report,
        samples,
        dir: dir.to_path_buf(),
        _player: player,
    })
}
