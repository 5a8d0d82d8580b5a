//! Log download through the hub: LOG_* requests from ground stations to the
//! [`LogServer`], and its frames back to the link that asked.
//!
//! In: LOG_* frames from ground-station links (after signing, recording and
//! routing, as any frame), the hub's timer, links going down. Out: the
//! server's LOG_ENTRY, LOG_DATA and STATUSTEXT frames, each on one link as
//! the vehicle's own (its sequence, signed where the link signs), paced by
//! the server ([`crate::logs::LOG_FRAMES_PER_S`]) and by the link's room for
//! bulk frames ([`crate::link::LinkTx::bulk_room`]). LOG_DATA is not
//! recorded: a download would copy the logs into the one being written.

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{
    LOG_DATA_DATA, LOG_REQUEST_DATA_DATA, LOG_REQUEST_LIST_DATA,
};
use mavlink::MessageData;

use super::{log_vehicle_text, Hub};
use crate::link::{LinkId, Role};
use crate::logs::LOG_TICK_US;
use crate::mav::Frame;

impl Hub {
    /// A LOG_* request from ground-station link `from`.
    pub(super) fn on_log_request(&mut self, from: LinkId, frame: &Frame) {
        if matches!(
            frame.msg_id(),
            LOG_REQUEST_LIST_DATA::ID | LOG_REQUEST_DATA_DATA::ID
        ) {
            // What is recorded so far is on disk, whole records, before the
            // file being written is listed (or listed again for a download).
            if let Some(r) = self.recorder.as_mut() {
                r.flush();
            }
            self.follow_recording();
        }
        let now_us = self.frame_time_us();
        self.logs.handle(from, frame, now_us);
        self.pump_logs(now_us);
    }

    /// Sends what the transfer under way may now, and the server's answers.
    pub(super) fn pump_logs(&mut self, now_us: u64) {
        if let Some(to) = self.logs.session_link() {
            match self.links.iter().find(|l| l.id == to) {
                Some(l) => {
                    let room = l.tx.bulk_room();
                    self.logs.pump(now_us, room);
                }
                None => self.logs.forget_link(to),
            }
        }
        let mut frames = std::mem::take(&mut self.log_frames);
        frames.extend(self.logs.take_frames());
        for (to, f) in frames.drain(..) {
            if f.msg_id() != LOG_DATA_DATA::ID {
                log_vehicle_text(&f);
                self.record(&f);
            }
            self.send_own(to, &f);
        }
        self.log_frames = frames;
    }

    /// When the transfer under way wants its next pump, if one is.
    pub(super) fn logs_due(&self, now: Instant) -> Option<Instant> {
        self.logs
            .busy()
            .then(|| now + Duration::from_micros(LOG_TICK_US))
    }

    /// Queues one of the vehicle's frames on link `to` alone: restamped with
    /// the link's sequence and signed as the link wants. Never on a board's
    /// link.
    fn send_own(&mut self, to: LinkId, frame: &Frame) {
        let key_set = self.signing.key_set();
        let Some(l) = self
            .links
            .iter_mut()
            .find(|l| l.id == to && l.role == Role::Gcs)
        else {
            return;
        };
        let restamped = frame.with_seq(l.vehicle_seq);
        l.vehicle_seq = l.vehicle_seq.wrapping_add(1);
        let frame = restamped.as_ref().unwrap_or(frame);
        let policy = l.opts.policy(l.role, key_set);
        let out = self.signing.outgoing(policy, frame, l.sign_link_id());
        l.tx.send(out.as_ref().unwrap_or(frame), &l.counters);
    }
}
