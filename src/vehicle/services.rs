//! Protocols the vehicle answers without implementing them fully, so clients
//! move on at once instead of timing out: MAVLink FTP (a NAK for every
//! request). The mission protocol is [`super::mission`]'s; frames this does
//! not know go there first.

use mavlink::dialects::ardupilotmega::*;

use super::Vehicle;

/// FTP opcodes and error codes (MAVLink FTP specification).
mod ftp {
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const ACK: u8 = 128;
    pub const NAK: u8 = 129;
    pub const ERR_UNKNOWN_COMMAND: u8 = 7;
    pub const ERR_FILE_NOT_FOUND: u8 = 10;
}

impl Vehicle {
    pub(super) fn handle_service(&mut self, msg: MavMessage, sender: (u8, u8)) {
        if self.handle_mission(&msg, sender) {
            return;
        }
        match msg {
            MavMessage::FILE_TRANSFER_PROTOCOL(f)
                if self.for_us_comp(f.target_system, f.target_component) =>
            {
                self.ftp_reply(&f, sender);
            }
            _ => {}
        }
    }

    /// rovpilot has no files: every session request is refused, session
    /// resets are acknowledged.
    fn ftp_reply(&mut self, req: &FILE_TRANSFER_PROTOCOL_DATA, to: (u8, u8)) {
        let r = &req.payload;
        let seq = u16::from_le_bytes([r[0], r[1]]).wrapping_add(1);
        let opcode = r[3];
        let mut p = [0u8; 251];
        p[0..2].copy_from_slice(&seq.to_le_bytes());
        p[2] = r[2];
        p[5] = opcode;
        if opcode == ftp::TERMINATE_SESSION || opcode == ftp::RESET_SESSIONS {
            p[3] = ftp::ACK;
        } else {
            p[3] = ftp::NAK;
            p[4] = 1;
            p[12] = if (3..=10).contains(&opcode) || opcode == 14 || opcode == 15 {
                ftp::ERR_FILE_NOT_FOUND
            } else {
                ftp::ERR_UNKNOWN_COMMAND
            };
        }
        self.send(&MavMessage::FILE_TRANSFER_PROTOCOL(
            FILE_TRANSFER_PROTOCOL_DATA {
                target_network: 0,
                target_system: to.0,
                target_component: to.1,
                payload: p,
            },
        ));
    }
}
