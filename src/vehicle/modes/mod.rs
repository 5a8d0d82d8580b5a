//! Flight modes as units, the way ArduSub's `Mode` classes are: each mode is
//! one file with its ArduSub number, its capabilities, and `enter` (which may
//! refuse, with the reason the pilot sees), `run` (one control cycle:
//! attitude and pilot in, thrust demands out) and `exit`.
//!
//! [`REGISTRY`] lists the modes rovpilot flies; HEARTBEAT, AVAILABLE_MODES,
//! DO_SET_MODE/SET_MODE, the failsafes and the scenario files all read it, so
//! a new mode is one file plus one line there. Any other ArduSub number is
//! refused and the vehicle stays where it is.
//!
//! What modes share (the heading target, its PI controller, the stick
//! relatch) is the vehicle's heading controller ([`super::heading`]), as
//! ArduSub's modes share one attitude controller; a mode owns only what is
//! its own.

pub mod acro;
mod alt_hold;
mod guided;
mod manual;
mod motor_detect;
mod stabilize;
mod surface;

use mavlink::dialects::ardupilotmega::MavSeverity;

use crate::control::depth::{PscGains, PscLimits};
use crate::mixer::{Demand, Outputs};
use crate::params::{Param, ParamStore};
use crate::sensors::estimator::Attitude;

use super::depth::DepthStatus;
use super::heading::{HeadingHold, StickInput};

/// ArduSub's mode table (custom_mode values), all of it, for naming.
pub const ARDUSUB_MODES: &[(u32, &str)] = &[
    (0, "STABILIZE"),
    (1, "ACRO"),
    (2, "ALT_HOLD"),
    (3, "AUTO"),
    (4, "GUIDED"),
    (7, "CIRCLE"),
    (9, "SURFACE"),
    (16, "POSHOLD"),
    (19, "MANUAL"),
    (20, "MOTOR_DETECT"),
    (21, "SURFTRAK"),
];

/// Every mode rovpilot flies, in AVAILABLE_MODES order.
pub static REGISTRY: &[&ModeInfo] = &[
    &manual::INFO,
    &stabilize::INFO,
    &acro::INFO,
    &alt_hold::INFO,
    &guided::INFO,
    &surface::INFO,
    &motor_detect::INFO,
];

/// ArduSub's modes that need what this vehicle has not (a position
/// estimate, a rangefinder), with the reason ArduSub gives when it refuses
/// them.
pub const REFUSED: &[(u32, &str)] = &[
    (3, "Mode change failed: AUTO requires position"),
    (7, "Mode change failed: CIRCLE requires position"),
    (16, "Mode change failed: POSHOLD requires position"),
    (21, "Mode change failed: SURFTRAK need alt estimate"),
];

/// What the rest of the vehicle knows of a mode without running it.
#[derive(Debug)]
pub struct ModeInfo {
    /// ArduSub's number (HEARTBEAT.custom_mode).
    pub number: u32,
    /// ArduSub's name.
    pub name: &'static str,
    /// Closes a loop on the attitude, so it needs a fresh one to be entered
    /// and to run (ArduSub's `requires_attitude`).
    pub requires_attitude: bool,
    /// Holds a heading with the shared heading controller (its PID_TUNING
    /// and HDG_TGT are streamed while armed).
    pub holds_heading: bool,
    /// The pilot's sticks drive it, so the pilot-input failsafe applies.
    pub uses_pilot: bool,
    /// Flies without the pilot (AVAILABLE_MODES' AUTO_MODE property).
    pub auto: bool,
    /// Takes targets from scripts (HEARTBEAT's GUIDED_ENABLED flag).
    pub guided: bool,
    /// A fresh instance, made on every entry.
    pub make: fn() -> Box<dyn FlightMode>,
}

/// One flight mode's behaviour.
pub trait FlightMode: Send {
    /// Called before the mode becomes current; an `Err` refuses the change
    /// with the reason the pilot is told, and the old mode stays.
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String>;

    /// One control cycle while armed (with a fresh attitude when the mode
    /// requires one): the thrust to apply.
    fn run(&mut self, cycle: &mut Cycle<'_>) -> Demand;

    /// Called when another mode takes over.
    fn exit(&mut self, _hold: &mut HeadingHold) {}

    /// A loop the mode runs of its own (ACRO's rate loop), for PID_TUNING.
    fn own_loop(&self) -> Option<LoopTuning> {
        None
    }
}

/// A mode's own loop as PID_TUNING reports it (desired and achieved in the
/// loop's units, deg or deg/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopTuning {
    pub desired: f32,
    pub achieved: f32,
    pub terms: crate::control::PiTerms,
}

/// What a mode sees when it is entered.
pub struct EnterCtx<'a> {
    /// The mode being left.
    pub from: Mode,
    pub armed: bool,
    /// The latest attitude, if any.
    pub attitude: Option<Attitude>,
    /// Differential PWM being applied now (for a bumpless start).
    pub applied_yaw_pwm: f32,
    /// The vertical thruster's offset being applied now, us (up).
    pub applied_heave_pwm: f32,
    /// The depth sensor and its estimate.
    pub depth: DepthStatus,
    pub params: &'a ParamStore,
    pub hold: &'a mut HeadingHold,
}

/// One control cycle's inputs.
pub struct Cycle<'a> {
    /// Daemon time, us.
    pub now_us: u64,
    /// The attitude the cycle runs on (always `Some` for modes that require one).
    pub attitude: Option<Attitude>,
    /// Seconds since the previous sample (0 after a gap or a reset).
    pub dt_s: f32,
    /// The pilot's sticks as demands (neutral when the input is stale).
    pub pilot: Demand,
    /// The yaw stick, -1..1 (0 when the input is stale).
    pub yaw_stick: f32,
    /// The throttle stick, -1..1, positive up (0 when the input is stale).
    pub heave_stick: f32,
    /// The depth sensor and its estimate.
    pub depth: DepthStatus,
    pub params: &'a ParamStore,
    pub hold: &'a mut HeadingHold,
    /// What the mode asks of the vehicle besides thrust.
    pub requests: &'a mut Requests,
}

/// What a cycle of a mode asks of the vehicle besides its [`Demand`]
/// (MOTOR_DETECT's pulses, reports and results).
#[derive(Debug, Default)]
pub struct Requests {
    /// Pulses to send as they are, instead of mixing the demand (no
    /// MOT_n_DIRECTION applied; still within MOT_PWM_MIN..MAX).
    pub raw_outputs: Option<Outputs>,
    /// STATUSTEXTs to send.
    pub texts: Vec<(MavSeverity, String)>,
    /// Parameters to set and persist, as a PARAM_SET would.
    pub set_params: Vec<(Param, f32)>,
    /// Done: return to this mode and disarm.
    pub finished: Option<Mode>,
    /// Switch to this mode, staying armed (SURFACE done; a depth mode
    /// that lost its sensor), with the reason the pilot is told.
    pub switch_to: Option<(Mode, MavSeverity, String)>,
}

/// A mode's identity: a handle on its [`ModeInfo`] in the registry.
#[derive(Debug, Clone, Copy)]
pub struct Mode(&'static ModeInfo);

impl PartialEq for Mode {
    fn eq(&self, other: &Mode) -> bool {
        self.0.number == other.0.number
    }
}

impl Eq for Mode {}

impl Mode {
    pub const MANUAL: Mode = Mode(&manual::INFO);
    pub const STABILIZE: Mode = Mode(&stabilize::INFO);
    pub const GUIDED: Mode = Mode(&guided::INFO);
    pub const SURFACE: Mode = Mode(&surface::INFO);
    pub const ACRO: Mode = Mode(&acro::INFO);
    pub const ALT_HOLD: Mode = Mode(&alt_hold::INFO);
    pub const MOTOR_DETECT: Mode = Mode(&motor_detect::INFO);

    /// Every mode rovpilot flies, in AVAILABLE_MODES order.
    pub fn all() -> impl ExactSizeIterator<Item = Mode> {
        REGISTRY.iter().map(|i| Mode(i))
    }

    /// The mode with ArduSub number `n`, if rovpilot flies it.
    pub fn from_number(n: u32) -> Option<Mode> {
        Mode::all().find(|m| m.number() == n)
    }

    /// The mode with this name (any case), if rovpilot flies it.
    pub fn from_name(name: &str) -> Option<Mode> {
        Mode::all().find(|m| m.name().eq_ignore_ascii_case(name))
    }

    pub fn info(self) -> &'static ModeInfo {
        self.0
    }

    /// ArduSub's number for the mode (HEARTBEAT.custom_mode).
    pub fn number(self) -> u32 {
        self.0.number
    }

    pub fn name(self) -> &'static str {
        self.0.name
    }

    /// Whether the mode closes a loop on the attitude, and so needs a fresh
    /// one to be entered and to run (and keeps the heading controller current).
    pub fn requires_attitude(self) -> bool {
        self.0.requires_attitude
    }

    /// Whether the mode holds a heading with the shared heading controller.
    pub fn holds_heading(self) -> bool {
        self.0.holds_heading
    }

    /// Whether the pilot's sticks drive the mode (pilot-input failsafe applies).
    pub fn uses_pilot(self) -> bool {
        self.0.uses_pilot
    }

    /// A fresh instance of the mode's behaviour.
    pub fn make(self) -> Box<dyn FlightMode> {
        (self.0.make)()
    }
}

/// A heading mode's entry: the heading controller takes over bumplessly.
fn engage_heading(ctx: &mut EnterCtx<'_>) {
    let cfg = super::heading::pi_config(ctx.params);
    ctx.hold.engage(
        ctx.from.requires_attitude(),
        ctx.attitude.map(|a| (a.time_us, a.yaw_rad)),
        ctx.applied_yaw_pwm,
        ctx.armed,
        &cfg,
        ctx.params,
    );
}

/// STABILIZE's yaw, which the heading modes with a pilot share: the stick
/// turns the held heading; released, the vehicle is braked and the heading
/// it stopped at is held.
fn pilot_heading(c: &mut Cycle<'_>, a: &Attitude) -> f32 {
    let input = StickInput {
        stick: c.yaw_stick,
        dead_zone: c.params.value(Param::YAW_DZ),
        rate_max_rad_s: c.params.value(Param::YAW_RATE_MAX).to_radians(),
    };
    match c.hold.steer(
        input,
        a.time_us,
        a.yaw_rad,
        a.yaw_rate_rad_s,
        c.dt_s,
        c.params,
    ) {
        Some(brake_pwm) => brake_pwm,
        None => c
            .hold
            .control(a.yaw_rad, a.yaw_rate_rad_s, c.dt_s, c.params),
    }
}

/// The depth controller's gains from the `PSC_*` parameters.
fn psc_gains(p: &ParamStore) -> PscGains {
    let v = |q: Param| p.value(q) as f64;
    PscGains {
        pos_p: v(Param::PSC_POSZ_P),
        vel_p: v(Param::PSC_VELZ_P),
        acc_p: v(Param::PSC_ACCZ_P),
        acc_i: v(Param::PSC_ACCZ_I),
        acc_d: v(Param::PSC_ACCZ_D),
        acc_imax: v(Param::PSC_ACCZ_IMAX),
        acc_filt_hz: v(Param::PSC_ACCZ_FLTE),
    }
}

/// The stacked LQI's depth row from `DEPTH_LQI_*`, when `DEPTH_CTRL` picks it.
fn lqi_gains(p: &ParamStore) -> Option<crate::control::depth::LqiGains> {
    let v = |q: Param| p.value(q) as f64;
    (p.value(Param::DEPTH_CTRL) == 1.0).then(|| crate::control::depth::LqiGains {
        pos_pwm_m: v(Param::DEPTH_LQI_P),
        vel_pwm_m_s: v(Param::DEPTH_LQI_D),
        int_pwm_m_s: v(Param::DEPTH_LQI_I),
    })
}

/// The pilot's vertical limits from `PILOT_SPEED_UP/DN` and `PILOT_ACCEL_Z`.
fn psc_limits(p: &ParamStore) -> PscLimits {
    let v = |q: Param| p.value(q) as f64;
    PscLimits::from_pilot_cm(
        v(Param::PILOT_SPEED_UP),
        v(Param::PILOT_SPEED_DN),
        v(Param::PILOT_ACCEL_Z),
    )
}

/// The names of the modes rovpilot flies, in registry order, joined by `sep`
/// (for messages and docs that list them).
pub fn names(sep: &str) -> String {
    REGISTRY
        .iter()
        .map(|m| m.name)
        .collect::<Vec<_>>()
        .join(sep)
}

/// The names of the modes the pilot's sticks drive (where the pilot-input
/// failsafe applies), in registry order.
pub fn pilot_mode_names() -> Vec<&'static str> {
    REGISTRY
        .iter()
        .filter(|m| m.uses_pilot)
        .map(|m| m.name)
        .collect()
}

/// ArduSub's reason for refusing mode `n`, if it is one this vehicle cannot fly.
pub fn refusal(n: u32) -> Option<&'static str> {
    REFUSED.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)
}

/// ArduSub's name for a mode number, implemented or not.
pub fn name_of(n: u32) -> Option<&'static str> {
    ARDUSUB_MODES.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_match_ardusub() {
        for (m, n, name) in [
            (Mode::MANUAL, 19, "MANUAL"),
            (Mode::STABILIZE, 0, "STABILIZE"),
            (Mode::GUIDED, 4, "GUIDED"),
            (Mode::SURFACE, 9, "SURFACE"),
            (Mode::ACRO, 1, "ACRO"),
            (Mode::ALT_HOLD, 2, "ALT_HOLD"),
            (Mode::MOTOR_DETECT, 20, "MOTOR_DETECT"),
        ] {
            assert_eq!((m.number(), m.name()), (n, name));
            assert_eq!(Mode::from_number(n), Some(m));
        }
        assert_eq!(Mode::from_number(3), None);
        assert_eq!(name_of(2), Some("ALT_HOLD"));
    }

    #[test]
    fn every_ardusub_mode_is_flown_or_refused_with_a_reason() {
        for (n, name) in ARDUSUB_MODES {
            let flown = Mode::from_number(*n).is_some();
            let refused = refusal(*n);
            assert!(flown != refused.is_some(), "{name}");
            if let Some(r) = refused {
                assert!(r.contains(name), "{r}");
            }
        }
    }

    #[test]
    fn the_registry_names_each_mode_once_as_ardusub_does() {
        let mut numbers: Vec<u32> = Mode::all().map(|m| m.number()).collect();
        for m in Mode::all() {
            assert_eq!(name_of(m.number()), Some(m.name()));
            assert_eq!(Mode::from_name(&m.name().to_lowercase()), Some(m));
        }
        numbers.sort();
        numbers.dedup();
        assert_eq!(numbers.len(), REGISTRY.len());
    }
}
