//! One transfer and its pace: the LOG_ENTRYs of a listing or the LOG_DATA
//! of a download, made a frame at a time as the credit that time earns
//! allows (a token bucket of [`LOG_BURST_FRAMES`] frames refilled at
//! [`LOG_FRAMES_PER_S`](super::LOG_FRAMES_PER_S)) and the link's room.
//!
//! In: the session [`LogServer::handle`] started, the hub's pumps with the
//! daemon's time. Out: frames in the server's queue; the session ended
//! after its last frame.

use mavlink::dialects::ardupilotmega::{MavMessage, LOG_DATA_DATA, LOG_ENTRY_DATA};

use super::{LogFile, LogServer, FRAME_COST_US, LOG_BURST_FRAMES, LOG_DATA_BYTES};
use crate::router::LinkId;

/// What one transfer is doing.
#[derive(Debug)]
pub(super) enum Job {
    /// LOG_ENTRYs `next..=last` of `entries` (a listing with no logs is
    /// `next` 0: one entry with id 0).
    Listing {
        entries: Vec<(u32, u32)>,
        next: u16,
        last: u16,
    },
    /// LOG_DATA of log `id` from `ofs`, `remaining` bytes more.
    Sending {
        id: u16,
        file: LogFile,
        ofs: u32,
        remaining: u32,
    },
}

/// The one transfer under way, and the link it answers.
#[derive(Debug)]
pub(super) struct Session {
    pub(super) link: LinkId,
    pub(super) job: Job,
}

impl LogServer {
    /// Adds the credit the time since the last call earned, up to a burst.
    pub(super) fn earn(&mut self, now_us: u64) {
        let since = self
            .credit_at_us
            .map_or(u64::MAX, |t| now_us.saturating_sub(t));
        self.credit_us = self
            .credit_us
            .saturating_add(since)
            .min(LOG_BURST_FRAMES * FRAME_COST_US);
        self.credit_at_us = Some(now_us);
    }

    /// Sends what the transfer under way may at `now_us`: as many frames as
    /// its credit pays for, and at most `room` (what its link takes now).
    pub fn pump(&mut self, now_us: u64, room: usize) {
        self.earn(now_us);
        let mut room = room;
        while room > 0 && self.credit_us >= FRAME_COST_US && self.session.is_some() {
            self.next_frame();
            self.credit_us -= FRAME_COST_US;
            room -= 1;
        }
    }

    /// Makes the transfer's next frame; ends the transfer after its last.
    fn next_frame(&mut self) {
        let Some(Session { link, job }) = self.session.as_mut() else {
            return;
        };
        let link = *link;
        let (msg, done) = match job {
            Job::Listing {
                entries,
                next,
                last,
            } => {
                let (time_utc, size) = match next.checked_sub(1) {
                    Some(i) => entries.get(i as usize).copied().unwrap_or((0, 0)),
                    None => (0, 0),
                };
                let msg = MavMessage::LOG_ENTRY(LOG_ENTRY_DATA {
                    id: *next,
                    num_logs: entries.len() as u16,
                    last_log_num: *last,
                    time_utc,
                    size,
                });
                let done = *next >= *last;
                *next = next.saturating_add(1);
                (msg, done)
            }
            Job::Sending {
                id,
                file,
                ofs,
                remaining,
            } => {
                let mut data = [0u8; LOG_DATA_BYTES];
                let want = (*remaining).min(LOG_DATA_BYTES as u32) as usize;
                let got = file.read_at(*ofs as u64, &mut data[..want]);
                // A read error ends the log there, as ArduPilot reports it.
                let n = got.as_ref().map_or(0, |n| *n);
                let msg = MavMessage::LOG_DATA(LOG_DATA_DATA {
                    ofs: *ofs,
                    id: *id,
                    count: n as u8,
                    data,
                });
                *ofs = ofs.saturating_add(n as u32);
                *remaining -= n as u32;
                self.data_frames += 1;
                if let Err(e) = got {
                    tracing::warn!("log {id}: {e}");
                }
                (msg, n < LOG_DATA_BYTES || *remaining == 0)
            }
        };
        self.send(link, &msg);
        if done {
            self.session = None;
        }
    }
}
