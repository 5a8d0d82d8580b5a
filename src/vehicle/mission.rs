//! The mission protocol as ArduPilot has it, for a vehicle that flies no
//! missions: the mission holds only home (item 0, at HOME_POSITION's
//! location), the fence and rally lists are empty, and both are complete
//! protocols (MISSION_INT and the MISSION_REQUEST fallback alike).
//!
//! In: MISSION_REQUEST_LIST, MISSION_REQUEST(_INT), MISSION_COUNT,
//! MISSION_CLEAR_ALL, MISSION_ITEM(_INT) and MISSION_ACK from ground stations,
//! and frames of those that did not decode. Out: MISSION_COUNT, MISSION_ITEM
//! (_INT) and MISSION_ACK, to the sender.
//!
//! Uploads: an empty list (count 0) or a clear is accepted; anything longer
//! is refused with MAV_MISSION_UNSUPPORTED and a STATUSTEXT, because rovpilot
//! has no AUTO mode to fly it (ArduSub stores it; we choose not to pretend).
//! Every malformed or unexpected MISSION_* frame addressed to us gets a
//! MISSION_ACK with an error, never silence.

// MISSION_REQUEST and MISSION_ITEM are deprecated, but dronekit asks for
// items with them and ArduPilot still answers them.
#![allow(deprecated)]

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use super::Vehicle;

/// Number of items of each list: the mission has home.
fn item_count(t: MavMissionType) -> Option<u16> {
    match t {
        MavMissionType::MAV_MISSION_TYPE_MISSION => Some(1),
        MavMissionType::MAV_MISSION_TYPE_FENCE | MavMissionType::MAV_MISSION_TYPE_RALLY => Some(0),
        _ => None,
    }
}

/// Message ids of the mission protocol the vehicle answers.
pub(super) const MISSION_IDS: [u32; 7] = [
    MISSION_REQUEST_LIST_DATA::ID,
    MISSION_COUNT_DATA::ID,
    MISSION_REQUEST_INT_DATA::ID,
    MISSION_REQUEST_DATA::ID,
    MISSION_CLEAR_ALL_DATA::ID,
    MISSION_ITEM_DATA::ID,
    MISSION_ITEM_INT_DATA::ID,
];

impl Vehicle {
    /// Handles a decoded mission message; returns false if `msg` is not one.
    pub(super) fn handle_mission(&mut self, msg: &MavMessage, sender: (u8, u8)) -> bool {
        use MavMissionResult as R;
        match msg {
            MavMessage::MISSION_REQUEST_LIST(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    match item_count(r.mission_type) {
                        Some(count) => self.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                            count,
                            target_system: sender.0,
                            target_component: sender.1,
                            mission_type: r.mission_type,
                            opaque_id: 0,
                        })),
                        None => {
                            self.mission_ack(sender, r.mission_type, R::MAV_MISSION_UNSUPPORTED)
                        }
                    }
                }
            }
            MavMessage::MISSION_REQUEST_INT(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.send_item(r.seq, r.mission_type, true, sender);
                }
            }
            MavMessage::MISSION_REQUEST(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.send_item(r.seq, r.mission_type, false, sender);
                }
            }
            MavMessage::MISSION_CLEAR_ALL(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    // Every list is already as clear as it gets (home stays).
                    let result = match (r.mission_type, item_count(r.mission_type)) {
                        (MavMissionType::MAV_MISSION_TYPE_ALL, _) | (_, Some(_)) => {
                            R::MAV_MISSION_ACCEPTED
                        }
                        _ => R::MAV_MISSION_UNSUPPORTED,
                    };
                    self.mission_ack(sender, r.mission_type, result);
                }
            }
            MavMessage::MISSION_COUNT(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    let result = if item_count(r.mission_type).is_none() {
                        R::MAV_MISSION_UNSUPPORTED
                    } else if r.count == 0 {
                        R::MAV_MISSION_ACCEPTED
                    } else {
                        self.status_text(
                            MavSeverity::MAV_SEVERITY_WARNING,
                            "Mission upload refused: no AUTO mode",
                        );
                        R::MAV_MISSION_UNSUPPORTED
                    };
                    self.mission_ack(sender, r.mission_type, result);
                }
            }
            // Items nobody asked for (no upload is ever in progress).
            MavMessage::MISSION_ITEM(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.mission_ack(sender, r.mission_type, R::MAV_MISSION_ERROR);
                }
            }
            MavMessage::MISSION_ITEM_INT(r) => {
                if self.for_us_comp(r.target_system, r.target_component) {
                    self.mission_ack(sender, r.mission_type, R::MAV_MISSION_ERROR);
                }
            }
            // A station's ack closes its download; nothing to do.
            MavMessage::MISSION_ACK(_) => {}
            _ => return false,
        }
        true
    }

    /// A mission frame that did not decode (an unknown mission type, frame or
    /// command number): answered with MISSION_ACK MAV_MISSION_ERROR (or
    /// UNSUPPORTED for an unknown mission type), echoing the raw mission
    /// type. Returns false for frames of other messages.
    pub(super) fn mission_undecodable(&mut self, frame: &crate::mav::Frame) -> bool {
        let id = frame.msg_id();
        if !MISSION_IDS.contains(&id) {
            return false;
        }
        let (ts, tc) = frame.target();
        if !self.for_us_comp(ts, tc) {
            return true;
        }
        // Offset of mission_type in each payload (MAVLink 2 extension field).
        let type_ofs = match id {
            MISSION_REQUEST_LIST_DATA::ID | MISSION_CLEAR_ALL_DATA::ID => 2,
            MISSION_COUNT_DATA::ID | MISSION_REQUEST_INT_DATA::ID | MISSION_REQUEST_DATA::ID => 4,
            _ => 37,
        };
        let raw_type = frame.payload().get(type_ofs).copied().unwrap_or(0);
        let known = raw_type <= 2;
        let result = if known {
            MavMissionResult::MAV_MISSION_ERROR
        } else {
            MavMissionResult::MAV_MISSION_UNSUPPORTED
        };
        self.rejected_frames += 1;
        let p = [
            frame.sys_id(),
            frame.comp_id(),
            result as u8,
            raw_type,
            0,
            0,
            0,
            0,
        ];
        let f = self.enc.encode_raw(MISSION_ACK_DATA::ID, &p);
        self.out.push(f);
        true
    }

    /// Item `seq` of a list: home for the mission's 0, an error ack otherwise.
    fn send_item(&mut self, seq: u16, t: MavMissionType, int: bool, to: (u8, u8)) {
        let Some(count) = item_count(t) else {
            self.mission_ack(to, t, MavMissionResult::MAV_MISSION_UNSUPPORTED);
            return;
        };
        if seq >= count {
            self.mission_ack(to, t, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE);
            return;
        }
        let (lat_e7, lon_e7, alt_m) = match super::commands::home_position() {
            MavMessage::HOME_POSITION(h) => (h.latitude, h.longitude, h.altitude as f32 / 1000.0),
            _ => (0, 0, 0.0),
        };
        let cmd = MavCmd::MAV_CMD_NAV_WAYPOINT;
        let frame = MavFrame::MAV_FRAME_GLOBAL;
        let msg = if int {
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                x: lat_e7,
                y: lon_e7,
                z: alt_m,
                seq,
                command: cmd,
                target_system: to.0,
                target_component: to.1,
                frame,
                current: 0,
                autocontinue: 1,
                mission_type: t,
                ..Default::default()
            })
        } else {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                x: lat_e7 as f32 * 1e-7,
                y: lon_e7 as f32 * 1e-7,
                z: alt_m,
                seq,
                command: cmd,
                target_system: to.0,
                target_component: to.1,
                frame,
                current: 0,
                autocontinue: 1,
                mission_type: t,
                ..Default::default()
            })
        };
        self.send(&msg);
    }

    fn mission_ack(
        &mut self,
        to: (u8, u8),
        mission_type: MavMissionType,
        result: MavMissionResult,
    ) {
        self.send(&MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: to.0,
            target_component: to.1,
            mavtype: result,
            mission_type,
            opaque_id: 0,
        }));
    }
}
