//! COMMAND_LONG and COMMAND_INT: parsed from the raw payload (so a command
//! number the dialect does not know still gets its COMMAND_ACK), carried out,
//! and acknowledged, every one of them.

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use super::modes::Mode;
use super::telemetry::Stream;
use super::{Vehicle, ARDUSUB_COMPAT_VERSION, VERSION};
use crate::mav::Frame;

const COMMAND_INT_ID: u32 = COMMAND_INT_DATA::ID;
const COMMAND_LONG_ID: u32 = COMMAND_LONG_DATA::ID;
const COMMAND_ACK_ID: u32 = COMMAND_ACK_DATA::ID;

/// Command numbers handled here (MAV_CMD_*).
mod cmd {
    pub const CONDITION_YAW: u16 = 115;
    pub const DO_SET_MODE: u16 = 176;
    pub const COMPONENT_ARM_DISARM: u16 = 400;
    pub const GET_HOME_POSITION: u16 = 410;
    pub const GET_MESSAGE_INTERVAL: u16 = 510;
    pub const SET_MESSAGE_INTERVAL: u16 = 511;
    pub const REQUEST_MESSAGE: u16 = 512;
    pub const REQUEST_AUTOPILOT_CAPABILITIES: u16 = 520;
}

/// FIRMWARE_VERSION_TYPE_OFFICIAL, the low byte of a released version.
const FIRMWARE_VERSION_TYPE_OFFICIAL: u32 = 255;

/// ArduPilot's magic param2 values that force arming and disarming.
const FORCE_ARM_MAGIC: f32 = 2989.0;
const FORCE_DISARM_MAGIC: f32 = 21196.0;

/// A command from COMMAND_LONG or COMMAND_INT, as numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// MAV_CMD number.
    pub id: u16,
    /// param1..param7 (for COMMAND_INT, x and y are given as f32 in 5 and 6).
    pub params: [f32; 7],
    pub target_system: u8,
    pub target_component: u8,
}

impl Command {
    /// Reads a command from a COMMAND_LONG or COMMAND_INT frame (other frames: None).
    pub fn parse(frame: &Frame) -> Option<Command> {
        let id = frame.msg_id();
        if id != COMMAND_LONG_ID && id != COMMAND_INT_ID {
            return None;
        }
        let mut p = [0u8; 35];
        let src = frame.payload();
        let n = src.len().min(35);
        p[..n].copy_from_slice(&src[..n]);
        let f32_at = |o: usize| f32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
        let i32_at = |o: usize| i32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]);
        let c = if id == COMMAND_LONG_ID {
            Command {
                id: u16::from_le_bytes([p[28], p[29]]),
                params: [0, 4, 8, 12, 16, 20, 24].map(f32_at),
                target_system: p[30],
                target_component: p[31],
            }
        } else {
            Command {
                id: u16::from_le_bytes([p[28], p[29]]),
                params: [
                    f32_at(0),
                    f32_at(4),
                    f32_at(8),
                    f32_at(12),
                    i32_at(16) as f32,
                    i32_at(20) as f32,
                    f32_at(24),
                ],
                target_system: p[30],
                target_component: p[31],
            }
        };
        Some(c)
    }
}

impl Vehicle {
    pub(super) fn handle_command(&mut self, c: Command, sender: (u8, u8), now_us: u64) {
        if !self.for_us_comp(c.target_system, c.target_component) {
            return;
        }
        // A command addressed to us is contact from a ground station (as in
        // ArduPilot), so a station that arms before its first HEARTBEAT is
        // not disarmed by the GCS failsafe a tick later.
        self.gcs_contact(now_us);
        match self.calibration_command(c.id, c.params, sender, now_us) {
            Some(super::calibration::Answer::Now(r)) => return self.send_ack(c.id, r, sender),
            Some(super::calibration::Answer::Later) => return,
            None => {}
        }
        let result = self.run_command(&c, now_us);
        if c.id == cmd::COMPONENT_ARM_DISARM && result == MavResult::MAV_RESULT_ACCEPTED {
            // An accepted arm starts the failsafe's clock afresh.
            self.gcs_contact(now_us);
        }
        self.send_ack(c.id, result, sender);
    }

    fn run_command(&mut self, c: &Command, now_us: u64) -> MavResult {
        let p = c.params;
        match c.id {
            cmd::COMPONENT_ARM_DISARM => {
                if p[0] == 1.0 {
                    self.set_armed(true, p[1] == FORCE_ARM_MAGIC, now_us)
                } else if p[0] == 0.0 {
                    let _forced = p[1] == FORCE_DISARM_MAGIC;
                    self.set_armed(false, true, now_us)
                } else {
                    MavResult::MAV_RESULT_DENIED
                }
            }
            cmd::DO_SET_MODE => {
                let base = p[0];
                if !base.is_finite() || (base as u32) & 1 == 0 {
                    self.status_text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "DO_SET_MODE needs CUSTOM_MODE_ENABLED in param1",
                    );
                    return MavResult::MAV_RESULT_DENIED;
                }
                if !p[1].is_finite() || p[1] < 0.0 || p[1] > u32::MAX as f32 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.try_set_mode(p[1] as u32, now_us)
            }
            cmd::CONDITION_YAW => self.condition_yaw(p),
            cmd::REQUEST_MESSAGE => {
                if !p[0].is_finite() || p[0] < 0.0 {
                    return MavResult::MAV_RESULT_DENIED;
                }
                let msgs = self.one_shot(p[0] as u32, p[1], now_us);
                if msgs.is_empty() {
                    return MavResult::MAV_RESULT_UNSUPPORTED;
                }
                for m in msgs {
                    self.send(&m);
                }
                MavResult::MAV_RESULT_ACCEPTED
            }
            cmd::REQUEST_AUTOPILOT_CAPABILITIES => {
                let m = self.autopilot_version();
                self.send(&m);
                MavResult::MAV_RESULT_ACCEPTED
            }
            cmd::GET_HOME_POSITION => {
                let m = home_position();
                self.send(&m);
                MavResult::MAV_RESULT_ACCEPTED
            }
            cmd::SET_MESSAGE_INTERVAL => {
                if !p[0].is_finite() || !p[1].is_finite() {
                    return MavResult::MAV_RESULT_DENIED;
                }
                let Some(s) = Stream::from_msg_id(p[0] as u32) else {
                    return MavResult::MAV_RESULT_UNSUPPORTED;
                };
                let iv = if p[1] == 0.0 {
                    s.default_interval_us()
                } else if p[1] < 0.0 {
                    None
                } else {
                    Some(p[1] as u64)
                };
                self.streams.set_interval(s, iv, now_us);
                MavResult::MAV_RESULT_ACCEPTED
            }
            cmd::GET_MESSAGE_INTERVAL => {
                let id = p[0];
                let interval_us = match Stream::from_msg_id(id as u32) {
                    Some(s) => self.streams.interval(s).map_or(-1, |v| v as i32),
                    None if id == 0.0 => 1_000_000,
                    None => 0,
                };
                self.send(&MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: id as u16,
                }));
                MavResult::MAV_RESULT_ACCEPTED
            }
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    /// Messages sent once on MAV_CMD_REQUEST_MESSAGE (`p2` is its param2),
    /// empty when the vehicle does not have that message.
    fn one_shot(&self, id: u32, p2: f32, now_us: u64) -> Vec<MavMessage> {
        match id {
            AUTOPILOT_VERSION_DATA::ID => vec![self.autopilot_version()],
            HOME_POSITION_DATA::ID => vec![home_position()],
            HEARTBEAT_DATA::ID => vec![self.heartbeat()],
            AVAILABLE_MODES_DATA::ID => self.available_modes(p2),
            CURRENT_MODE_DATA::ID => vec![self.current_mode()],
            _ => Stream::from_msg_id(id)
                .map(|s| self.stream_messages(s, now_us))
                .unwrap_or_default(),
        }
    }

    /// AVAILABLE_MODES: every mode (`index` 0) or the one at 1-based `index`.
    fn available_modes(&self, index: f32) -> Vec<MavMessage> {
        let all: Vec<Mode> = Mode::all().collect();
        let pick: Vec<usize> = if index >= 1.0 && (index as usize) <= all.len() {
            vec![index as usize - 1]
        } else if index == 0.0 || !index.is_finite() {
            (0..all.len()).collect()
        } else {
            vec![]
        };
        pick.into_iter()
            .map(|i| {
                let m = all[i];
                let mut props = MavModeProperty::empty();
                if m.info().auto {
                    props |= MavModeProperty::MAV_MODE_PROPERTY_AUTO_MODE;
                }
                MavMessage::AVAILABLE_MODES(AVAILABLE_MODES_DATA {
                    custom_mode: m.number(),
                    properties: props,
                    number_modes: all.len() as u8,
                    mode_index: i as u8 + 1,
                    standard_mode: MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD,
                    mode_name: m.name().into(),
                })
            })
            .collect()
    }

    fn current_mode(&self) -> MavMessage {
        MavMessage::CURRENT_MODE(CURRENT_MODE_DATA {
            custom_mode: self.mode.number(),
            intended_custom_mode: self.mode.number(),
            standard_mode: MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD,
        })
    }

    /// AUTOPILOT_VERSION with the capabilities rovpilot really has.
    pub(super) fn autopilot_version(&self) -> MavMessage {
        use MavProtocolCapability as C;
        let (maj, min, pat) = VERSION;
        let (a_maj, a_min, a_pat) = ARDUSUB_COMPAT_VERSION;
        MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
            capabilities: C::MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | C::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | C::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
            // The ArduSub release whose behaviour rovpilot follows, encoded as
            // ArduPilot does (major<<24 | minor<<16 | patch<<8 | type):
            // QGroundControl's Sub plugin picks its setup pages by it.
            flight_sw_version: (a_maj << 24)
                | (a_min << 16)
                | (a_pat << 8)
                | FIRMWARE_VERSION_TYPE_OFFICIAL,
            // rovpilot's own version, same encoding, FIRMWARE_VERSION_TYPE_DEV.
            middleware_sw_version: (maj << 24) | (min << 16) | (pat << 8),
            uid: self.sys_id() as u64,
            ..Default::default()
        })
    }

    /// COMMAND_ACK laid out by hand, so any command number can be acknowledged.
    pub(super) fn send_ack(&mut self, command: u16, result: MavResult, to: (u8, u8)) {
        if !matches!(
            result,
            MavResult::MAV_RESULT_ACCEPTED | MavResult::MAV_RESULT_IN_PROGRESS
        ) {
            self.refused_commands += 1;
        }
        let mut p = [0u8; 10];
        p[0..2].copy_from_slice(&command.to_le_bytes());
        p[2] = result as u8;
        p[8] = to.0;
        p[9] = to.1;
        let f = self.enc.encode_raw(COMMAND_ACK_ID, &p);
        self.out.push(f);
    }
}

/// A COMMAND_LONG to the autopilot of `sys_id` with params 1 to 4 (the rest
/// zero), as ground stations send them; for tools and tests that play one.
pub fn command_long(sys_id: u8, cmd: MavCmd, p: [f32; 4]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        target_system: sys_id,
        target_component: super::AUTOPILOT_COMP_ID,
        command: cmd,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        ..Default::default()
    })
}

/// HOME_POSITION: a tethered vehicle without GPS has its home at the origin of
/// its local frame (where it was launched), latitude and longitude unknown (0).
pub(super) fn home_position() -> MavMessage {
    MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        q: [1.0, 0.0, 0.0, 0.0],
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use crate::vehicle::AUTOPILOT_COMP_ID;

    #[test]
    fn parses_command_long_and_int() {
        let mut enc = Encoder::new(255, 190);
        let f = enc.encode(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            param1: 1.0,
            param2: 19.0,
            target_system: 1,
            target_component: AUTOPILOT_COMP_ID,
            ..Default::default()
        }));
        let c = Command::parse(&f).unwrap();
        assert_eq!((c.id, c.params[1], c.target_system), (176, 19.0, 1));
        let f = enc.encode(&MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            x: 7,
            target_system: 1,
            ..Default::default()
        }));
        let c = Command::parse(&f).unwrap();
        assert_eq!((c.id, c.params[0], c.params[4]), (400, 1.0, 7.0));
    }
}
