//! The vehicle: the ArduSub-compatible autopilot component (system
//! SYSID_THISMAV, component 1) as a pure, synchronous state machine.
//!
//! In: frames from ground stations and from the board (with the daemon's
//! monotonic time), periodic ticks, and completions of parameter writes.
//! Out: frames to send ([`Vehicle::take_frames`]), which the hub routes like any
//! other, and parameter snapshots to persist ([`Vehicle::take_persist`]).
//! No I/O happens here, so every behaviour is testable without sockets.
//!
//! Submodules: [`board`] (the board's frames in, thruster pulses out),
//! [`flight`] (the control cycle, arming, mode changes),
//! [`modes`] (each flight mode as a unit, and their registry), [`heading`]
//! (the heading controller the heading modes share), [`gains`] (the
//! parameter groups of the PI loops),
//! [`failsafe`] (GCS, pilot and board loss), [`commands`] (COMMAND_LONG/INT
//! and their acks), [`param_proto`]
//! (the PARAM protocol), [`pilot`] (stick input), [`buttons`] (the gamepad's
//! buttons), [`mission`] (the mission protocol: home, empty fence and rally),
//! [`services`] (FTP answers, TIMESYNC), [`telemetry`] (streams and their rates),
//! [`sensing`] (the IMU through the calibrations into the estimator, the
//! simulated world), [`calibration`] (gyro, level and compass calibrations),
//! [`compassmot`] (each thruster's field on the compass), [`depth`] (the
//! depth sensor, its estimate, zeroing and reports),
//! [`payload`] (the turbidity sensor and the board's STATUSTEXTs, passed on).

pub mod board;
#[cfg(test)]
mod brake_tests;
pub mod buttons;
pub mod calibration;
#[cfg(test)]
mod calibration_tests;
pub mod commands;
pub mod compassmot;
pub mod cycles;
pub mod depth;
#[cfg(test)]
mod depth_tests;
pub mod failsafe;
#[cfg(test)]
mod failsafe_tests;
pub mod flight;
pub mod gains;
pub mod heading;
#[cfg(test)]
mod hold_tests;
pub mod indicators;
#[cfg(test)]
mod indicators_tests;
pub mod mission;
pub mod modes;
#[cfg(test)]
mod modes_tests;
#[cfg(test)]
mod msgs_tests;
pub mod param_proto;
pub mod payload;
pub mod pilot;
pub mod sensing;
pub mod services;
pub mod telemetry;
#[cfg(test)]
mod vehicle_tests;

use crate::params::Param;
use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use crate::mav::{Encoder, Frame};
use crate::mixer::{Outputs, NEUTRAL};
use crate::params::ParamStore;
use crate::sensors::estimator::{Attitude, Estimator, EstimatorConfig};
use modes::{FlightMode, Mode};
use param_proto::PendingSet;
use telemetry::Streams;

/// Component id of the autopilot (MAV_COMP_ID_AUTOPILOT1).
pub const AUTOPILOT_COMP_ID: u8 = 1;

/// rovpilot's version (major, minor, patch): AUTOPILOT_VERSION's
/// middleware_sw_version.
pub const VERSION: (u32, u32, u32) = (0, 1, 0);

/// The ArduSub release rovpilot presents itself as (AUTOPILOT_VERSION's
/// flight_sw_version), so ground stations choose their current Sub pages.
pub const ARDUSUB_COMPAT_VERSION: (u32, u32, u32) = (4, 5, 7);

/// A parameter snapshot the hub must write durably, then report with
/// [`Vehicle::persisted`].
#[derive(Debug, Clone)]
pub struct PersistRequest {
    /// Increasing number identifying this write.
    pub seq: u64,
    /// The values to write.
    pub store: ParamStore,
}

/// The autopilot component.
pub struct Vehicle {
    /// Live parameters.
    params: ParamStore,
    /// Wall time minus daemon time, us, as the daemon last told it
    /// ([`Vehicle::set_wall_clock`]); `None` until then (SYSTEM_TIME says 0,
    /// as ArduPilot does without a time source).
    wall_offset_us: Option<i64>,
    /// Encoder stamping our system and component ids and sequence.
    enc: Encoder,
    /// Current mode.
    mode: Mode,
    /// The current mode's behaviour (made on entry).
    active: Box<dyn FlightMode>,
    /// Whether the thrusters may move.
    armed: bool,
    /// Attitude from the board's IMU.
    estimator: Estimator,
    /// Daemon time of the last IMU or ATTITUDE sample from the board.
    last_sample_us: Option<u64>,
    /// Daemon time of the last frame of any kind from the board.
    last_board_us: Option<u64>,
    /// The board's (system, component), learned from its frames.
    board_id: Option<(u8, u8)>,
    /// Whether the board's IMU has a magnetometer (non-zero field seen).
    board_has_mag: bool,
    /// The board's last SYS_STATUS had its magnetometer present or enabled
    /// but not healthy (stale, overflowed, gone): the estimator does
    /// without it until a report says healthy again.
    board_mag_unhealthy: bool,
    /// The board's last supply report (POWER_STATUS.Vservo): (mV, daemon time).
    supply: Option<(u16, u64)>,
    /// Daemon time the supply voltage went below BATT_LOW_VOLT (the
    /// low-voltage failsafe's timer), or came back above it while tripped.
    supply_low_since_us: Option<u64>,
    /// The board's latest SCALED_IMU, for the vehicle's own SCALED_IMU stream.
    board_imu: Option<SCALED_IMU_DATA>,
    /// The board's turbidity reading and its reports.
    payload: payload::Payload,
    /// Pilot's sticks from the last MANUAL_CONTROL or RC override.
    sticks: pilot::Sticks,
    /// Daemon time of the last pilot input.
    last_pilot_us: Option<u64>,
    /// The gamepad's buttons and what they set: pilot gain, lights, mount,
    /// input hold.
    js: buttons::Joystick,
    /// The tether's turns (TetherTrn).
    turns: indicators::TurnCounter,
    /// How the control cycles came (the status file's `control`).
    cycles: cycles::CycleStats,
    /// Daemon time of the last arming or disarming.
    armed_at_us: Option<u64>,
    /// Heading hold's target and controller.
    hold: heading::HeadingHold,
    /// Failsafe latches.
    fs: failsafe::FailsafeState,
    /// Pulses last sent to the board.
    outputs: Outputs,
    /// Daemon time the last thruster command was sent.
    last_output_us: Option<u64>,
    /// Telemetry streams and their rates.
    streams: Streams,
    /// When the next HEARTBEAT is due.
    next_heartbeat_us: u64,
    /// Daemon time of the last contact from a ground station: its HEARTBEAT,
    /// pilot input or a command addressed to us (the GCS failsafe's clock).
    last_gcs_contact_us: Option<u64>,
    /// Frames waiting to be sent.
    out: Vec<Frame>,
    /// Snapshots waiting to be written.
    persist: Vec<PersistRequest>,
    /// Number of the last persist request made.
    persist_seq: u64,
    /// PARAM_SETs waiting for their write before they are echoed.
    pending_sets: Vec<PendingSet>,
    /// Frames from ground stations that could not be decoded, or carried
    /// impossible values (a NaN attitude target).
    pub rejected_frames: u64,
    /// Commands answered with anything but ACCEPTED or IN_PROGRESS.
    pub refused_commands: u64,
    /// Why the parameters are not the user's (a broken file): arming and
    /// PARAM_SET are refused while this is set.
    params_problem: Option<String>,
    /// The sensing's state: the simulated world handed over, the compass's
    /// use told, the last raw sample and SIM_STATE.
    sense: sensing::Sensing,
    /// The calibration running, if any.
    cal: calibration::Calibrations,
    /// The depth sensor and its estimate.
    depth: depth::Depth,
}

/// Whether the vehicle reads a ground station's message of id `id`
/// (commands aside, which are parsed by hand): the messages `handle_frame`
/// and its services match on. Others are not decoded at all.
// SET_MODE and REQUEST_DATA_STREAM are deprecated but still answered.
#[allow(deprecated)]
fn reads(id: u32) -> bool {
    matches!(
        id,
        HEARTBEAT_DATA::ID
            | MANUAL_CONTROL_DATA::ID
            | SET_ATTITUDE_TARGET_DATA::ID
            | RC_CHANNELS_OVERRIDE_DATA::ID
            | SET_MODE_DATA::ID
            | REQUEST_DATA_STREAM_DATA::ID
            | PARAM_REQUEST_LIST_DATA::ID
            | PARAM_REQUEST_READ_DATA::ID
            | PARAM_SET_DATA::ID
            | FILE_TRANSFER_PROTOCOL_DATA::ID
            | TIMESYNC_DATA::ID
            | MISSION_ACK_DATA::ID
    ) || mission::MISSION_IDS.contains(&id)
}

impl Vehicle {
    pub fn new(params: ParamStore) -> Vehicle {
        let sys_id = params.value(Param::SYSID_THISMAV) as u8;
        Vehicle {
            enc: Encoder::new(sys_id, AUTOPILOT_COMP_ID),
            params,
            wall_offset_us: None,
            mode: Mode::MANUAL,
            active: Mode::MANUAL.make(),
            armed: false,
            estimator: Estimator::new(EstimatorConfig::default()),
            last_sample_us: None,
            last_board_us: None,
            board_id: None,
            board_has_mag: false,
            board_mag_unhealthy: false,
            supply: None,
            supply_low_since_us: None,
            board_imu: None,
            payload: payload::Payload::default(),
            sticks: pilot::Sticks::default(),
            last_pilot_us: None,
            js: buttons::Joystick::default(),
            turns: indicators::TurnCounter::default(),
            cycles: cycles::CycleStats::default(),
            armed_at_us: None,
            hold: heading::HeadingHold::default(),
            fs: failsafe::FailsafeState::default(),
            outputs: NEUTRAL,
            last_output_us: None,
            streams: Streams::default(),
            next_heartbeat_us: 0,
            last_gcs_contact_us: None,
            out: Vec::new(),
            persist: Vec::new(),
            persist_seq: 0,
            pending_sets: Vec::new(),
            rejected_frames: 0,
            refused_commands: 0,
            params_problem: None,
            sense: sensing::Sensing::default(),
            cal: calibration::Calibrations::default(),
            depth: depth::Depth::default(),
        }
    }

    /// Marks the parameters as defaults the user did not choose.
    pub fn set_params_problem(&mut self, why: String) {
        self.params_problem = Some(why);
    }

    pub fn params_problem(&self) -> Option<&str> {
        self.params_problem.as_deref()
    }

    pub fn sys_id(&self) -> u8 {
        self.enc.sys_id
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    pub fn armed(&self) -> bool {
        self.armed
    }

    pub fn params(&self) -> &ParamStore {
        &self.params
    }

    pub fn attitude(&self) -> Option<Attitude> {
        self.estimator.attitude()
    }

    /// Pulses most recently commanded (port rear, starboard rear, vertical).
    pub fn outputs(&self) -> Outputs {
        self.outputs
    }

    /// Whether frames or parameter snapshots wait to be taken.
    pub fn has_output(&self) -> bool {
        !self.out.is_empty() || !self.persist.is_empty()
    }

    /// Frames produced since the last call, in order.
    pub fn take_frames(&mut self) -> std::vec::Drain<'_, Frame> {
        self.out.drain(..)
    }

    /// Parameter snapshots to write, oldest first.
    pub fn take_persist(&mut self) -> std::vec::Drain<'_, PersistRequest> {
        self.persist.drain(..)
    }

    /// Queues a message from this component.
    fn send(&mut self, msg: &MavMessage) {
        let f = self.enc.encode(msg);
        self.out.push(f);
    }

    /// Queues a STATUSTEXT (truncated to MAVLink's 50 bytes).
    pub fn status_text(&mut self, severity: MavSeverity, text: &str) {
        let mut bytes = [0u8; 50];
        let mut n = 0;
        for (i, c) in text.char_indices() {
            if i + c.len_utf8() > 50 {
                break;
            }
            n = i + c.len_utf8();
        }
        bytes[..n].copy_from_slice(&text.as_bytes()[..n]);
        self.send(&MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: bytes.into(),
            ..Default::default()
        }));
    }

    /// Handles one frame. `from_board` says it arrived on the board link.
    // SET_MODE and REQUEST_DATA_STREAM are deprecated, but older scripts and
    // QGroundControl's ArduSub plugin still send them, so they are answered.
    #[allow(deprecated)]
    pub fn handle_frame(&mut self, frame: &Frame, from_board: bool, now_us: u64) {
        if from_board {
            self.handle_board_frame(frame, now_us);
            return;
        }
        let sender = (frame.sys_id(), frame.comp_id());
        // Commands are parsed by hand so that unknown command numbers still get an ack.
        if let Some(cmd) = commands::Command::parse(frame) {
            self.handle_command(cmd, sender, now_us);
            return;
        }
        if frame.msg_id() == COMMAND_ACK_DATA::ID && self.cal.motor_running() {
            // MAVProxy's `compassmot` stops with a COMMAND_ACK of its own.
            self.stop_motor_cal("stopped by the ground station");
            return;
        }
        if !reads(frame.msg_id()) {
            // Routed past the vehicle undecoded (telemetry between ground
            // stations, say); a message id the dialect does not know is
            // still counted as rejected.
            if crate::mav::info(frame.msg_id()).is_none() {
                self.rejected_frames += 1;
            }
            return;
        }
        let msg = match frame.decode() {
            Ok(m) => m,
            Err(_) => {
                if !self.mission_undecodable(frame) {
                    self.rejected_frames += 1;
                }
                return;
            }
        };
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                if hb.mavtype == MavType::MAV_TYPE_GCS {
                    self.gcs_heartbeat(now_us);
                }
            }
            MavMessage::MANUAL_CONTROL(mc) => {
                if self.for_us(mc.target) {
                    self.gcs_contact(now_us);
                    self.handle_manual_control(&mc, now_us);
                }
            }
            MavMessage::SET_ATTITUDE_TARGET(a) => {
                if self.for_us_comp(a.target_system, a.target_component) {
                    self.set_attitude_target(&a, now_us);
                }
            }
            MavMessage::RC_CHANNELS_OVERRIDE(o) => {
                if self.for_us_comp(o.target_system, o.target_component) {
                    self.gcs_contact(now_us);
                    self.handle_rc_override(&o, now_us);
                }
            }
            MavMessage::SET_MODE(sm) => {
                if self.for_us(sm.target_system) {
                    if sm
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
                    {
                        let _ = self.try_set_mode(sm.custom_mode, now_us);
                    } else {
                        self.status_text(
                            MavSeverity::MAV_SEVERITY_WARNING,
                            "SET_MODE without CUSTOM_MODE_ENABLED ignored",
                        );
                    }
                }
            }
            MavMessage::REQUEST_DATA_STREAM(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.streams.request_data_stream(
                        r.req_stream_id,
                        r.req_message_rate,
                        r.start_stop != 0,
                        now_us,
                    );
                }
            }
            MavMessage::PARAM_REQUEST_LIST(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.send_all_params();
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.handle_param_read(&r);
                }
            }
            MavMessage::PARAM_SET(s) => {
                if self.for_us_comp(s.target_system, s.target_component) {
                    self.handle_param_set(&s);
                }
            }
            other => self.handle_service(other, sender, now_us),
        }
    }

    /// A target system field that addresses this vehicle (or everyone).
    fn for_us(&self, target_system: u8) -> bool {
        target_system == 0 || target_system == self.sys_id()
    }

    /// Target system and component fields that address this component.
    fn for_us_comp(&self, target_system: u8, target_component: u8) -> bool {
        self.for_us(target_system)
            && (target_component == 0 || target_component == AUTOPILOT_COMP_ID)
    }

    /// Longest time between two ticks: failsafe timeouts and the thruster
    /// keep-alive are checked at least this often.
    pub const MAX_TICK_US: u64 = 100_000;

    /// When [`Vehicle::tick`] next has work to do: the next stream or
    /// heartbeat due, and at most [`Vehicle::MAX_TICK_US`] from `now_us`.
    pub fn next_tick_us(&self, now_us: u64) -> u64 {
        let mut t = (now_us + Self::MAX_TICK_US).min(self.next_heartbeat_us);
        if let Some(s) = self.streams.next_due_us() {
            t = t.min(s);
        }
        t.max(now_us + 1_000)
    }

    /// The wall time (Unix, us) at daemon time `now_us`: the vehicle keeps
    /// no clock of its own, so SYSTEM_TIME reports what it is told here.
    pub fn set_wall_clock(&mut self, unix_us: u64, now_us: u64) {
        self.wall_offset_us = Some(unix_us as i64 - now_us as i64);
    }

    /// Periodic work: heartbeat, telemetry streams, keep-alive of the thruster
    /// command when the board's samples stop. Call at [`Vehicle::next_tick_us`].
    pub fn tick(&mut self, now_us: u64) {
        self.check_failsafes(now_us);
        if now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us + 1_000_000;
            self.send_heartbeat();
        }
        // Without samples the control cycle does not run: keep the board fed
        // with neutral (disarmed or stale) commands at 10 Hz.
        if !self.attitude_fresh(now_us)
            && self
                .last_output_us
                .is_none_or(|t| now_us.saturating_sub(t) >= 100_000)
        {
            self.outputs = NEUTRAL;
            self.send_outputs(now_us);
        }
        for s in self.streams.due(now_us) {
            for m in self.stream_messages(s, now_us) {
                self.send(&m);
            }
        }
    }
}
