//! Small protocols the vehicle answers: TIMESYNC (the vehicle's clock, as
//! ArduPilot's `GCS_MAVLINK::handle_timesync` gives it), and MAVLink FTP,
//! answered without being implemented so clients move on at once instead of
//! timing out (a NAK for every request). The mission protocol is
//! [`super::mission`]'s; frames this does not know go there first.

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
    pub(super) fn handle_service(&mut self, msg: MavMessage, sender: (u8, u8), now_us: u64) {
        if self.handle_mission(&msg, sender) {
            return;
        }
        match msg {
            // A request (tc1 0) for us or everyone; an answer (tc1 set) to
            // someone's request is not ours to answer.
            MavMessage::TIMESYNC(t)
                if t.tc1 == 0 && self.for_us_comp(t.target_system, t.target_component) =>
            {
                self.timesync_reply(t.ts1, sender, now_us);
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f)
                if self.for_us_comp(f.target_system, f.target_component) =>
            {
                self.ftp_reply(&f, sender);
            }
            _ => {}
        }
    }

    /// TIMESYNC's answer: tc1 the vehicle's time (ns since the daemon
    /// started, never 0, which would make it a request), ts1 the request's,
    /// addressed to the requester, so the router sends it back there alone
    /// (ArduPilot answers on the channel that asked).
    fn timesync_reply(&mut self, ts1: i64, to: (u8, u8), now_us: u64) {
        let tc1 = (now_us.saturating_mul(1000).min(i64::MAX as u64) as i64).max(1);
        self.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1,
            ts1,
            target_system: to.0,
            target_component: to.1,
        }));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::{Encoder, Frame};
    use crate::params::ParamStore;

    /// What the vehicle sends after a TIMESYNC from 255/190 at `now_us`.
    fn answer(v: &mut Vehicle, t: TIMESYNC_DATA, now_us: u64) -> Vec<Frame> {
        let f = Encoder::new(255, 190).encode(&MavMessage::TIMESYNC(t));
        v.handle_frame(&f, false, now_us);
        v.take_frames().collect()
    }

    #[test]
    fn timesync_requests_get_the_vehicles_time_back_to_the_sender() {
        let mut v = Vehicle::new(ParamStore::default());
        for (ts, tc) in [(0, 0), (1, 1), (1, 0), (0, 1)] {
            let out = answer(
                &mut v,
                TIMESYNC_DATA {
                    tc1: 0,
                    ts1: 123_456_789,
                    target_system: ts,
                    target_component: tc,
                },
                2_500_000,
            );
            assert_eq!(out.len(), 1, "target {ts}/{tc}");
            // Addressed to the requester: the router sends it there alone.
            assert_eq!(out[0].target(), (255, 190));
            match out[0].decode() {
                Ok(MavMessage::TIMESYNC(r)) => {
                    assert_eq!((r.tc1, r.ts1), (2_500_000_000, 123_456_789));
                }
                other => panic!("{other:?}"),
            }
        }
        // Not ours: another system or component, or an answer (tc1 set).
        for (tc1, ts, tc) in [(0, 2, 0), (0, 1, 158), (5, 0, 0)] {
            let t = TIMESYNC_DATA {
                tc1,
                ts1: 1,
                target_system: ts,
                target_component: tc,
            };
            assert!(answer(&mut v, t, 1_000).is_empty(), "{tc1} {ts}/{tc}");
        }
        // At time 0 the answer still says it is one (tc1 is not 0).
        let t = TIMESYNC_DATA {
            ts1: 9,
            ..Default::default()
        };
        match answer(&mut v, t, 0)[0].decode() {
            Ok(MavMessage::TIMESYNC(r)) => assert_eq!((r.tc1, r.ts1), (1, 9)),
            other => panic!("{other:?}"),
        }
    }
}
