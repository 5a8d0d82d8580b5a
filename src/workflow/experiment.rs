//! An identification experiment driven as a ground station: `rovpilot
//! experiment`, and the first stage of [`super::autotune`].
//!
//! In: [`ExperimentSettings`] (the vehicle's URL, the excitation signal, its
//! amplitude, period and duration; whether to arm; where to record). Through
//! [`crate::gcs_client`]: the vehicle armed (if allowed) and put in MANUAL,
//! its thrusters' span read, the signal sent as yaw stick at 50 Hz with a
//! ground station's heartbeat, then a second of neutral sticks. Out: an
//! [`Outcome`], the `.tlog` this client heard (if asked), and [`Note`]s on
//! the way for the caller to show; or why the vehicle would not do it.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;

use crate::gcs_client::{gcs_heartbeat, Client, ClientError};
use crate::ident::signal::{Excitation, Signal};

/// ArduSub's MANUAL.
const MANUAL: u32 = 19;

/// What to send, to whom.
#[derive(Debug, Clone)]
pub struct ExperimentSettings {
    /// Where the vehicle is (a [`Client`] URL).
    pub connect: String,
    pub signal: Signal,
    /// Differential PWM amplitude.
    pub amplitude_pwm: f64,
    /// Doublet: the square wave's period; PRBS: the time between sign draws.
    pub period_s: f64,
    /// How long the signal runs (wall-clock time).
    pub duration_s: f64,
    /// PRBS seed.
    pub seed: u64,
    /// Arm a disarmed vehicle (else it is refused).
    pub arm: bool,
    /// Record what this client hears to this `.tlog`.
    pub tlog: Option<PathBuf>,
}

impl ExperimentSettings {
    /// The command line's defaults: a 60 PWM doublet of period 8 s for 120 s.
    pub fn new(connect: impl Into<String>) -> ExperimentSettings {
        ExperimentSettings {
            connect: connect.into(),
            signal: Signal::Doublet,
            amplitude_pwm: 60.0,
            period_s: 8.0,
            duration_s: 120.0,
            seed: 1,
            arm: false,
            tlog: None,
        }
    }
}

/// What the experiment tells its caller while it runs (the CLI prints these
/// to stderr).
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// A `.tlog` is recorded but the board's own frames do not reach this
    /// client: the log holds only the vehicle's telemetry.
    NoBoardFrames,
    /// The signal starts now.
    Started {
        signal: Signal,
        amplitude_pwm: f64,
        period_s: f64,
        duration_s: f64,
    },
    /// Once a second while the signal runs: how far it is (a progress bar).
    Progress { elapsed_s: f64, duration_s: f64 },
}

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Note::NoBoardFrames => write!(
                f,
                "note: the board's frames do not reach this link, so this client's log holds only the \
                 vehicle's telemetry; identify from the daemon's --log, or add ,board=forward to the \
                 daemon's endpoint for this client (docs/running.md, Endpoints)"
            ),
            Note::Started {
                signal,
                amplitude_pwm,
                period_s,
                duration_s,
            } => write!(
                f,
                "experiment: {signal:?} of {amplitude_pwm} PWM, period {period_s} s, for {duration_s} s \
                 (a mode change or disarm stops it)"
            ),
            Note::Progress {
                elapsed_s,
                duration_s,
            } => write!(f, "experiment: {elapsed_s:.0} of {duration_s:.0} s"),
        }
    }
}

/// A finished experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub signal: Signal,
    pub duration_s: f64,
    /// This client's recording, if one was asked for.
    pub tlog: Option<PathBuf>,
    /// The stick ticks sent (50 a second).
    pub ticks: u64,
}

impl std::fmt::Display for Outcome {
    /// The line `rovpilot experiment` ends with.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "experiment done: {:.1} s of {:?}; identify it from the daemon's .tlog of this arming (its log folder){}",
            self.duration_s,
            self.signal,
            self.tlog
                .as_ref()
                .map(|p| format!(" or from {}", p.display()))
                .unwrap_or_default()
        )
    }
}

/// Why the experiment did not run, or stopped. (The messages name the
/// command line's options, as `rovpilot experiment` reports them.)
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("--amplitude must be a positive number of PWM")]
    Amplitude,
    #[error("--period must be at least 0.04 s (two input ticks) and --duration positive")]
    Timing,
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error(transparent)]
    Tlog(#[from] crate::tlog::TlogError),
    #[error("no heartbeat from the autopilot")]
    NoHeartbeat,
    #[error("the vehicle is disarmed: arm it first, or pass --arm to let the experiment arm it")]
    Disarmed,
    #[error("the vehicle refused to arm (result {result}): {last_text:?}")]
    ArmRefused {
        result: u8,
        last_text: Option<String>,
    },
    #[error("the vehicle refused MANUAL (result {0})")]
    ManualRefused(u8),
    #[error(
        "--amplitude {amplitude_pwm} PWM is more than full stick gives ({full_pwm:.0} PWM: \
         JS_GAIN_DEFAULT {js_gain} of the thrusters' span)"
    )]
    TooLarge {
        amplitude_pwm: f64,
        full_pwm: f64,
        js_gain: f64,
    },
    #[error("experiment stopped after {after_s:.1} s: {why}{said}; thrusters neutral")]
    Stopped {
        after_s: f64,
        why: String,
        /// ` (the vehicle said: ...)`, or empty.
        said: String,
    },
}

/// Why a vehicle would not be readied (armed, in MANUAL) for a tool that
/// drives its thrusters; each tool's error has a variant for each.
pub(super) enum NotReady {
    Disarmed,
    ArmRefused {
        result: u8,
        last_text: Option<String>,
    },
    ManualRefused(u8),
}

impl From<NotReady> for ExperimentError {
    fn from(n: NotReady) -> Self {
        match n {
            NotReady::Disarmed => ExperimentError::Disarmed,
            NotReady::ArmRefused { result, last_text } => {
                ExperimentError::ArmRefused { result, last_text }
            }
            NotReady::ManualRefused(r) => ExperimentError::ManualRefused(r),
        }
    }
}

/// Arms the vehicle (if it is disarmed and `may_arm`) and puts it in
/// MANUAL, from its (armed, mode) now; returns whether this armed it.
pub(super) fn ready_in_manual<E: From<NotReady> + From<ClientError>>(
    c: &mut Client,
    (armed, mode): (bool, u32),
    may_arm: bool,
) -> Result<bool, E> {
    if !armed {
        if !may_arm {
            return Err(NotReady::Disarmed.into());
        }
        let r = c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])?;
        if r != 0 {
            return Err(NotReady::ArmRefused {
                result: r,
                last_text: c.statustexts.last().cloned(),
            }
            .into());
        }
    }
    if mode != MANUAL {
        let r = c.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, MANUAL as f32, 0.0, 0.0])?;
        if r != 0 {
            return Err(NotReady::ManualRefused(r).into());
        }
    }
    Ok(!armed)
}

/// Neutral sticks (ArduSub: z 500 is no vertical thrust).
pub(super) fn sticks(r: i16) -> MavMessage {
    MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        r,
        z: 500,
        ..Default::default()
    })
}

/// Armed and mode, from the autopilot's heartbeat `f`.
pub(super) fn state(f: &crate::mav::Frame) -> Option<(bool, u32)> {
    if f.msg_id() != 0 || f.comp_id() != 1 {
        return None;
    }
    match f.decode() {
        Ok(MavMessage::HEARTBEAT(h)) => Some((
            h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            h.custom_mode,
        )),
        _ => None,
    }
}

/// Whether the board's own frames (component 158) reach this client: only
/// on an endpoint whose URL says `board=forward`. A client's log without
/// them holds the vehicle's telemetry only, stamped on the host's clock,
/// which identifies a real-time experiment at best.
pub fn board_frames_reach(c: &mut Client) -> Result<bool, ClientError> {
    Ok(c.wait(Duration::from_millis(500), |f| {
        f.comp_id() == crate::mav::BOARD_COMP_ID
    })?
    .is_some())
}

/// Drives an armed vehicle in MANUAL as a ground station for `duration_s`
/// (wall clock): `stick(elapsed_s)` every 20 ms, a ground station's
/// heartbeat once a second (the GCS failsafe) with `each_second(elapsed_s)`
/// after the first, every frame heard to `on_frame`. A disarm or a mode
/// change stops it with neutral sticks and the vehicle's last word; at the
/// end, a second of neutral sticks. Returns the ticks sent.
pub(super) fn drive_in_manual(
    c: &mut Client,
    duration_s: f64,
    stick: &mut dyn FnMut(f64) -> MavMessage,
    on_frame: &mut dyn FnMut(&crate::mav::Frame),
    each_second: &mut dyn FnMut(f64),
) -> Result<u64, ExperimentError> {
    let t0 = Instant::now();
    let tick = Duration::from_millis(20);
    let mut next = t0;
    let mut stop = None;
    let mut ticks = 0u64;
    while t0.elapsed().as_secs_f64() < duration_s {
        c.send(&stick(t0.elapsed().as_secs_f64()))?;
        if ticks.is_multiple_of(50) {
            c.send(&gcs_heartbeat())?;
            if ticks > 0 {
                each_second(t0.elapsed().as_secs_f64());
            }
        }
        ticks += 1;
        c.poll(|f| {
            match state(f) {
                Some((false, _)) => stop = Some("the vehicle was disarmed".to_string()),
                Some((true, m)) if m != MANUAL => stop = Some(format!("the mode changed (to {m})")),
                _ => {}
            }
            on_frame(f);
        });
        if let Some(why) = stop {
            for _ in 0..10 {
                c.send(&sticks(0))?;
            }
            c.flush();
            let said = c
                .statustexts
                .last()
                .map(|t| format!(" (the vehicle said: {t})"))
                .unwrap_or_default();
            return Err(ExperimentError::Stopped {
                after_s: t0.elapsed().as_secs_f64(),
                why,
                said,
            });
        }
        next += tick;
        if let Some(w) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
    }
    // Neutral, and a second of the vehicle settling in the log.
    let end = Instant::now() + Duration::from_secs(1);
    while Instant::now() < end {
        c.send(&sticks(0))?;
        c.send(&gcs_heartbeat())?;
        c.poll(|_| {});
        std::thread::sleep(tick);
    }
    c.flush();
    Ok(ticks)
}

/// Runs the experiment of `s`, telling `note` what a person should know.
pub fn experiment(
    s: &ExperimentSettings,
    note: &mut dyn FnMut(&Note),
) -> Result<Outcome, ExperimentError> {
    if !(s.amplitude_pwm.is_finite() && s.amplitude_pwm > 0.0) {
        return Err(ExperimentError::Amplitude);
    }
    if !(s.period_s.is_finite()
        && s.period_s >= 0.04
        && s.duration_s.is_finite()
        && s.duration_s > 0.0)
    {
        return Err(ExperimentError::Timing);
    }
    let mut c = Client::connect(&s.connect)?;
    if let Some(p) = &s.tlog {
        c.record_to(crate::tlog::TlogWriter::create(p)?);
    }
    // The input and output at the sample rate, for this client's own log.
    for id in [30u32, 36] {
        c.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [id as f32, 20_000.0, 0.0, 0.0],
        )?;
    }
    let hb = c
        .wait(Duration::from_secs(3), |f| state(f).is_some())?
        .ok_or(ExperimentError::NoHeartbeat)?;
    let (armed, mode) = state(&hb).ok_or(ExperimentError::NoHeartbeat)?;
    if s.tlog.is_some() && !board_frames_reach(&mut c)? {
        note(&Note::NoBoardFrames);
    }
    ready_in_manual::<ExperimentError>(&mut c, (armed, mode), s.arm)?;
    // Full stick is JS_GAIN_DEFAULT of the thrusters' symmetric span.
    let js = c.get_param("JS_GAIN_DEFAULT")? as f64;
    let (lo, hi) = (
        c.get_param("MOT_PWM_MIN")? as f64,
        c.get_param("MOT_PWM_MAX")? as f64,
    );
    let full = js * (hi - 1500.0).min(1500.0 - lo);
    if s.amplitude_pwm > full {
        return Err(ExperimentError::TooLarge {
            amplitude_pwm: s.amplitude_pwm,
            full_pwm: full,
            js_gain: js,
        });
    }
    let mut sig = Excitation::new(
        s.signal,
        s.amplitude_pwm / full * 1000.0,
        s.period_s,
        s.seed,
    );
    note(&Note::Started {
        signal: s.signal,
        amplitude_pwm: s.amplitude_pwm,
        period_s: s.period_s,
        duration_s: s.duration_s,
    });
    let ticks = drive_in_manual(
        &mut c,
        s.duration_s,
        &mut |t| sticks(sig.at(t).round() as i16),
        &mut |_| {},
        &mut |elapsed_s| {
            note(&Note::Progress {
                elapsed_s,
                duration_s: s.duration_s,
            })
        },
    )?;
    Ok(Outcome {
        signal: s.signal,
        duration_s: s.duration_s,
        tlog: s.tlog.clone(),
        ticks,
    })
}
