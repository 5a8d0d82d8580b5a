//! `rovpilot calibrate compass`: the calibration in the water, driven as a
//! ground station. The vehicle, armed in MANUAL, turns on its own yaw
//! thrusters through at least two full turns while this client records the
//! board's raw IMU (SCALED_IMU at 50 Hz); then the thrusters go neutral,
//! the vehicle is disarmed (if this armed it), [`crate::sensors::water_cal`]
//! fits the horizontal terms, and they are set on the vehicle. From a
//! recorded dive (`--log`) the same fit runs on the log's SCALED_IMU.
//!
//! In: [`WaterSettings`]. Out: the fit, the parameters set, [`Note`]s on the
//! way; or why not (the turn too small, the fit too poor, the vehicle
//! refusing).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use super::experiment::{ready_in_manual, state, sticks, NotReady};
use crate::gcs_client::{gcs_heartbeat, Client, ClientError};
use crate::sensors::mag::MagCorrection;
use crate::sensors::water_cal::{fit_turn, TurnSample, WaterCalError, WaterFit, WaterLimits};

/// ArduSub's MANUAL.
const MANUAL: u32 = 19;

/// What to calibrate from.
#[derive(Debug, Clone)]
pub struct WaterSettings {
    /// The vehicle (a [`Client`] URL); with `log`, only to save to.
    pub connect: Option<String>,
    /// Fit from this recorded dive instead of turning the vehicle.
    pub log: Option<PathBuf>,
    /// Arm a disarmed vehicle (else it is refused).
    pub arm: bool,
    /// Yaw stick while turning (MANUAL_CONTROL r, -1000..1000).
    pub stick: i16,
    /// Full turns to make.
    pub turns: f64,
    /// Give up turning after this long, s.
    pub max_time_s: f64,
}

/// What the calibration tells its caller while it runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// Turning: how far the gyro says, of how far.
    Turning { turned_deg: f64, goal_deg: f64 },
    /// Read this many samples from the log.
    FromLog { samples: usize },
}

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Note::Turning {
                turned_deg,
                goal_deg,
            } => write!(f, "turning: {turned_deg:.0} of {goal_deg:.0} deg"),
            Note::FromLog { samples } => write!(f, "{samples} IMU samples from the log"),
        }
    }
}

/// Why the calibration did not finish.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    #[error(transparent)]
    Client(#[from] ClientError),
    #[error("the log: {0}")]
    Log(String),
    #[error("no heartbeat from the autopilot")]
    NoHeartbeat,
    #[error("the vehicle is disarmed: arm it first, or pass --arm to let the calibration arm it")]
    Disarmed,
    #[error("the vehicle refused to arm (result {result}): {last_text:?}")]
    ArmRefused {
        result: u8,
        last_text: Option<String>,
    },
    #[error("the vehicle refused MANUAL (result {0})")]
    ManualRefused(u8),
    #[error("the turn stopped: {0}; thrusters neutral")]
    Stopped(String),
    #[error("no SCALED_IMU from the vehicle: is its board sending the IMU?")]
    NoImu,
    #[error("{0}; nothing was saved")]
    Fit(#[from] WaterCalError),
    #[error("the vehicle kept {name} at {got} (asked {want})")]
    NotSaved { name: String, got: f32, want: f32 },
    #[error("nothing to do: give --connect, --log, or both")]
    Nothing,
}

impl From<NotReady> for CalibrateError {
    fn from(n: NotReady) -> Self {
        match n {
            NotReady::Disarmed => CalibrateError::Disarmed,
            NotReady::ArmRefused { result, last_text } => {
                CalibrateError::ArmRefused { result, last_text }
            }
            NotReady::ManualRefused(r) => CalibrateError::ManualRefused(r),
        }
    }
}

/// The fit and what was set.
#[derive(Debug, Clone)]
pub struct WaterOutcome {
    pub fit: WaterFit,
    /// The parameters and values set on the vehicle (empty: none was).
    pub saved: Vec<(&'static str, f32)>,
    /// The parameters the fit gives (set or not).
    pub params: Vec<(&'static str, f32)>,
}

/// The raw sample of a SCALED_IMU, with the gyro's z offset taken off.
fn sample(m: &SCALED_IMU_DATA, gyro_ofs_z: f32) -> TurnSample {
    TurnSample {
        time_s: m.time_boot_ms as f64 * 1e-3,
        mag_mgauss: [m.xmag, m.ymag, m.zmag].map(|v| v as f64),
        yaw_rate_rad_s: (m.zgyro as f32 * 1e-3 - gyro_ofs_z) as f64,
        accel_mg: [m.xacc, m.yacc, m.zacc].map(|v| v as f64),
    }
}

/// Keeps a sample only if it is newer than the last (the stream can repeat one).
fn push_new(out: &mut Vec<TurnSample>, s: TurnSample) {
    if out.last().is_none_or(|l| s.time_s > l.time_s) {
        out.push(s);
    }
}

/// The calibration in use on the vehicle.
fn current(c: &mut Client) -> Result<(MagCorrection, f32), ClientError> {
    let mut g = |n: &str| c.get_param(n);
    Ok((
        MagCorrection {
            offsets_mgauss: [
                g("COMPASS_OFS_X")?,
                g("COMPASS_OFS_Y")?,
                g("COMPASS_OFS_Z")?,
            ],
            diag: [
                g("COMPASS_DIA_X")?,
                g("COMPASS_DIA_Y")?,
                g("COMPASS_DIA_Z")?,
            ],
            offdiag: [
                g("COMPASS_ODI_X")?,
                g("COMPASS_ODI_Y")?,
                g("COMPASS_ODI_Z")?,
            ],
            per_motor_mgauss_a: [[0.0; 3]; 3],
        },
        g("INS_GYROFFS_Z")?,
    ))
}

/// The parameters a fit gives.
fn params_of(f: &WaterFit) -> Vec<(&'static str, f32)> {
    vec![
        ("COMPASS_OFS_X", f.offsets_mgauss[0] as f32),
        ("COMPASS_OFS_Y", f.offsets_mgauss[1] as f32),
        ("COMPASS_DIA_X", f.diag[0] as f32),
        ("COMPASS_DIA_Y", f.diag[1] as f32),
        ("COMPASS_ODI_X", f.offdiag_xy as f32),
        // A level turn cannot see the terms that mix in the vertical.
        ("COMPASS_ODI_Y", 0.0),
        ("COMPASS_ODI_Z", 0.0),
        ("COMPASS_FLD_STR", f.field_mgauss as f32),
        ("COMPASS_FLD_INC", f.inclination_deg as f32),
        (
            "COMPASS_DEV_ID",
            crate::vehicle::calibration::BOARD_MAG_DEV_ID,
        ),
    ]
}

/// Runs the calibration of `s`, telling `note` how it goes.
pub fn calibrate_compass(
    s: &WaterSettings,
    note: &mut dyn FnMut(&Note),
) -> Result<WaterOutcome, CalibrateError> {
    let mut client = match &s.connect {
        Some(url) => Some(Client::connect(url)?),
        None => None,
    };
    let (cal, gyro_ofs_z) = match client.as_mut() {
        Some(c) => current(c)?,
        None => (MagCorrection::default(), 0.0),
    };
    let samples = match (&s.log, client.as_mut()) {
        (Some(path), _) => {
            let bytes = std::fs::read(path)
                .map_err(|e| CalibrateError::Log(format!("{}: {e}", path.display())))?;
            let mut out = Vec::new();
            for (_, f) in crate::tlog::parse(&bytes) {
                if let Ok(MavMessage::SCALED_IMU(m)) = f.decode() {
                    push_new(&mut out, sample(&m, gyro_ofs_z));
                }
            }
            note(&Note::FromLog { samples: out.len() });
            out
        }
        (None, Some(c)) => turn(c, s, gyro_ofs_z, note)?,
        (None, None) => return Err(CalibrateError::Nothing),
    };
    let fit = fit_turn(&samples, &cal, &WaterLimits::default())?;
    let params = params_of(&fit);
    let mut saved = Vec::new();
    if let Some(c) = client.as_mut() {
        for (name, want) in &params {
            let got = c.set_param(name, *want)?;
            if (got - want).abs() > 1e-3 * want.abs().max(1.0) {
                return Err(CalibrateError::NotSaved {
                    name: name.to_string(),
                    got,
                    want: *want,
                });
            }
            saved.push((*name, got));
        }
    }
    Ok(WaterOutcome { fit, saved, params })
}

/// Turns the vehicle on its yaw thrusters and records its raw IMU.
fn turn(
    c: &mut Client,
    s: &WaterSettings,
    gyro_ofs_z: f32,
    note: &mut dyn FnMut(&Note),
) -> Result<Vec<TurnSample>, CalibrateError> {
    c.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [SCALED_IMU_DATA::ID as f32, 20_000.0, 0.0, 0.0],
    )?;
    let hb = c
        .wait(Duration::from_secs(3), |f| state(f).is_some())?
        .ok_or(CalibrateError::NoHeartbeat)?;
    let (armed, mode) = state(&hb).ok_or(CalibrateError::NoHeartbeat)?;
    let we_armed = ready_in_manual::<CalibrateError>(c, (armed, mode), s.arm)?;
    let goal = s.turns * std::f64::consts::TAU;
    let mut samples: Vec<TurnSample> = Vec::new();
    let (t0, tick) = (Instant::now(), Duration::from_millis(20));
    let (mut next, mut ticks, mut turned) = (t0, 0u64, 0.0f64);
    let mut stop = None;
    // A little past the goal: the first and last samples are the turn's ends.
    while turned < goal + 0.3 {
        if t0.elapsed().as_secs_f64() > s.max_time_s {
            break;
        }
        c.send(&sticks(s.stick))?;
        if ticks.is_multiple_of(50) {
            c.send(&gcs_heartbeat())?;
            if ticks > 0 {
                note(&Note::Turning {
                    turned_deg: turned.to_degrees(),
                    goal_deg: goal.to_degrees(),
                });
            }
        }
        ticks += 1;
        c.poll(|f| match f.decode() {
            Ok(MavMessage::SCALED_IMU(m)) if f.comp_id() == 1 => {
                push_new(&mut samples, sample(&m, gyro_ofs_z));
            }
            _ => match state(f) {
                Some((false, _)) => stop = Some("the vehicle was disarmed".to_string()),
                Some((true, m)) if m != MANUAL => stop = Some(format!("the mode changed (to {m})")),
                _ => {}
            },
        });
        turned = gyro_turn(&samples);
        if let Some(why) = stop.take() {
            neutral(c)?;
            return Err(CalibrateError::Stopped(why));
        }
        next += tick;
        if let Some(w) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
    }
    neutral(c)?;
    if we_armed {
        c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 0.0, 0.0, 0.0])?;
    }
    c.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [SCALED_IMU_DATA::ID as f32, -1.0, 0.0, 0.0],
    )?;
    if samples.is_empty() {
        return Err(CalibrateError::NoImu);
    }
    Ok(samples)
}

/// How far the gyro says the samples turned, rad.
fn gyro_turn(s: &[TurnSample]) -> f64 {
    s.windows(2)
        .map(|w| {
            0.5 * (w[0].yaw_rate_rad_s + w[1].yaw_rate_rad_s)
                * (w[1].time_s - w[0].time_s).clamp(0.0, 0.5)
        })
        .sum::<f64>()
        .abs()
}

/// Neutral sticks for half a second.
fn neutral(c: &mut Client) -> Result<(), ClientError> {
    for _ in 0..25 {
        c.send(&sticks(0))?;
        c.poll(|_| {});
        std::thread::sleep(Duration::from_millis(20));
    }
    c.flush();
    Ok(())
}

/// One COMPASSMOT_STATUS as the motor calibration reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorStatus {
    pub current_a: f32,
    pub throttle_pct: f32,
    pub interference_pct: u16,
}

/// `rovpilot calibrate motors`: asks the vehicle for its compassmot
/// (MAV_CMD_PREFLIGHT_CALIBRATION param6 1, as MAVProxy's `compassmot`),
/// shows its COMPASSMOT_STATUS, and returns the compensation it saved.
pub fn calibrate_motors(
    connect: &str,
    status: &mut dyn FnMut(&MotorStatus),
) -> Result<Vec<(String, f32)>, CalibrateError> {
    let mut c = Client::connect(connect)?;
    let hb = c
        .wait(Duration::from_secs(3), |f| state(f).is_some())?
        .ok_or(CalibrateError::NoHeartbeat)?;
    if state(&hb).is_some_and(|(armed, _)| armed) {
        return Err(CalibrateError::Stopped(
            "the vehicle is armed: disarm it first".into(),
        ));
    }
    let cmd = MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION;
    c.drain();
    c.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: 1,
        target_component: 1,
        command: cmd,
        param6: 1.0,
        ..Default::default()
    }))?;
    let first = c
        .wait(Duration::from_secs(3), |f| {
            crate::gcs_client::ack_result(f, cmd).is_some()
        })?
        .and_then(|f| crate::gcs_client::ack_result(&f, cmd));
    if first != Some(0) {
        return Err(CalibrateError::Stopped(format!(
            "the vehicle refused (result {first:?}): {:?}",
            c.statustexts.last()
        )));
    }
    let end = Instant::now() + Duration::from_secs(120);
    let mut last = Instant::now();
    let result = loop {
        if Instant::now() > end {
            return Err(CalibrateError::Stopped("no result in 120 s".into()));
        }
        if last.elapsed() > Duration::from_secs(1) {
            c.send(&gcs_heartbeat())?;
            last = Instant::now();
        }
        let f = c.wait(Duration::from_millis(200), |f| {
            f.comp_id() == 1
                && (crate::gcs_client::ack_result(f, cmd).is_some()
                    || f.msg_id() == COMPASSMOT_STATUS_DATA::ID)
        })?;
        let Some(f) = f else { continue };
        if let Ok(MavMessage::COMPASSMOT_STATUS(m)) = f.decode() {
            status(&MotorStatus {
                current_a: m.current,
                throttle_pct: m.throttle as f32 / 10.0,
                interference_pct: m.interference,
            });
            continue;
        }
        break crate::gcs_client::ack_result(&f, cmd);
    };
    if result != Some(0) {
        return Err(CalibrateError::Stopped(format!(
            "compassmot ended with result {result:?}: {:?}",
            c.statustexts.last()
        )));
    }
    let mut out = Vec::new();
    for t in 1..=3 {
        for a in ["X", "Y", "Z"] {
            let name = format!("COMPASS_PMOT{t}_{a}");
            let v = c.get_param(&name)?;
            out.push((name, v));
        }
    }
    Ok(out)
}
