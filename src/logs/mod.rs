//! Log download over MAVLink: ArduPilot's LOG_* protocol serving the
//! daemon's `--log` folder of `.tlog` recordings.
//!
//! In: LOG_REQUEST_LIST, LOG_REQUEST_DATA, LOG_REQUEST_END and LOG_ERASE
//! frames from ground-station links (with the link they came on and the
//! daemon's time), and the hub's periodic [`LogServer::pump`] with the room
//! the session's link has. Out: LOG_ENTRY, LOG_DATA and STATUSTEXT frames
//! from the vehicle (system SYSID_THISMAV, component 1), each for one link
//! ([`LogServer::take_frames`]): LOG_ENTRY and LOG_DATA carry no target, so
//! the hub sends them to the link that asked, never to every station.
//! Synchronous, file I/O only; it keeps no clock, it is handed the time.
//!
//! As ArduPilot's `AP_Logger_MAVLinkLogTransfer.cpp` does: ids from 1, oldest
//! first; a listing with no logs is one LOG_ENTRY with id 0 and num_logs 0;
//! one transfer at a time (a listing or a download), and a request from
//! another link meanwhile gets "Log download in progress" (a LOG_REQUEST_DATA
//! from the same link is dropped: MAVProxy sends several at once to fill
//! gaps); LOG_DATA carries 90 bytes, count 0xFFFFFFFF means to the end, the
//! last chunk is short, and a request at or past the end gets one LOG_DATA
//! with count 0; LOG_REQUEST_END from any link ends the transfer.
//!
//! Where rovpilot differs, on purpose:
//! - a listing is a snapshot, kept per link: the file being written is
//!   listed at its size then, and data is served only up to that size, so a
//!   download of it is a valid prefix (the hub flushes the recording first,
//!   so the prefix ends on a whole record);
//! - a request for an unknown log gets LOG_DATA count 0 and a STATUSTEXT
//!   (ArduPilot says nothing), LOG_ERASE a STATUSTEXT with what was erased;
//! - downloads are allowed while armed (ArduPilot refuses: its logs are on
//!   the flight controller's SD card, read from its main loop). Here the
//!   logs are on the topside's disk and the transfer is paced: at most
//!   [`LOG_FRAMES_PER_S`] frames a second, [`LOG_BURST_FRAMES`] at once,
//!   and only while the link has room for bulk frames (the hub's
//!   `LinkTx::bulk_room`), so a download never starves control traffic;
//! - LOG_ERASE never removes the file being written.

mod folder;
mod transfer;

pub use folder::{start_time_from_name, Entry, Erased, Folder, LogFile, MAX_LOGS};
use transfer::{Job, Session};

use std::path::{Path, PathBuf};

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use crate::mav::{Encoder, Frame};
use crate::router::LinkId;

/// Bytes of log in one LOG_DATA (the message's data field).
pub const LOG_DATA_BYTES: usize = 90;

/// LOG_ENTRY and LOG_DATA frames sent per second at most: 500 LOG_DATA are
/// 45,000 bytes of log a second, a few times the rate the daemon records
/// at, in about 55 kB/s of UDP. A burst is [`LOG_BURST_FRAMES`].
pub const LOG_FRAMES_PER_S: u64 = 500;

/// Frames sent at once at most: what the time since the last pump earned,
/// up to this. Well under the link queue's `OWN_FRAMES_ROOM` (256).
pub const LOG_BURST_FRAMES: u64 = 10;

/// How often the hub pumps a transfer: every 10 ms, 5 frames each time.
pub const LOG_TICK_US: u64 = 10_000;

/// The time one frame's credit takes to earn, us.
const FRAME_COST_US: u64 = 1_000_000 / LOG_FRAMES_PER_S;

/// Links whose listings are kept at once (the oldest is forgotten first).
const KEPT_LISTINGS: usize = 8;

/// The folder is read at most this often, us: a listing asked for sooner
/// is the last one again. A station that floods LOG_REQUEST_LIST (an empty
/// range is answered at once) costs a directory scan five times a second,
/// not once a frame, however many logs there are.
const RELIST_US: u64 = 200_000;

/// Why the log folder could not be read or changed.
#[derive(Debug, thiserror::Error)]
pub enum LogsError {
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
}

impl LogsError {
    /// The reason alone, without the path (a STATUSTEXT has 50 bytes).
    fn short(&self) -> String {
        match self {
            LogsError::Io { err, .. } => err.to_string(),
        }
    }
}

/// The LOG_* protocol's state (see the module's documentation).
pub struct LogServer {
    /// The `--log` folder; `None`: no logs, every listing is empty.
    folder: Option<Folder>,
    /// Our system and component, and the sequence of the frames made here
    /// (the hub restamps the sequence per link).
    enc: Encoder,
    /// The listing each link was last given (ids are places in it).
    listings: Vec<(LinkId, Vec<Entry>)>,
    /// The last read of the folder and when it was made (see [`RELIST_US`]).
    last_read: Option<(u64, Vec<Entry>)>,
    /// The time of the request being handled, us.
    now_us: u64,
    session: Option<Session>,
    /// Frame credit earned and not spent, us of [`FRAME_COST_US`] each.
    credit_us: u64,
    /// When credit was last added.
    credit_at_us: Option<u64>,
    /// Frames made and not yet taken, with the link each is for.
    out: Vec<(LinkId, Frame)>,
    /// LOG_DATA frames sent since start (the status file's `log_data_sent`).
    pub data_frames: u64,
}

/// Whether a message id is one of the requests [`LogServer::handle`] takes.
pub fn is_request(msg_id: u32) -> bool {
    matches!(
        msg_id,
        LOG_REQUEST_LIST_DATA::ID
            | LOG_REQUEST_DATA_DATA::ID
            | LOG_REQUEST_END_DATA::ID
            | LOG_ERASE_DATA::ID
    )
}

impl LogServer {
    /// Serves the logs in `dir` (none if `None`) as system `sys_id`,
    /// component `comp_id`; `current` is the file this run is writing.
    pub fn new(dir: Option<PathBuf>, current: Option<&Path>, sys_id: u8, comp_id: u8) -> LogServer {
        LogServer {
            folder: dir.map(|d| Folder::new(d, current)),
            enc: Encoder::new(sys_id, comp_id),
            listings: Vec::new(),
            last_read: None,
            now_us: 0,
            session: None,
            credit_us: LOG_BURST_FRAMES * FRAME_COST_US,
            credit_at_us: None,
            out: Vec::new(),
            data_frames: 0,
        }
    }

    /// Whether a transfer is under way (the hub then pumps every
    /// [`LOG_TICK_US`]).
    pub fn busy(&self) -> bool {
        self.session.is_some()
    }

    /// The link the transfer under way answers.
    pub fn session_link(&self) -> Option<LinkId> {
        self.session.as_ref().map(|s| s.link)
    }

    /// Frames made since the last call, each with the link it is for.
    pub fn take_frames(&mut self) -> std::vec::Drain<'_, (LinkId, Frame)> {
        self.out.drain(..)
    }

    /// A link went away: its listing is forgotten, its transfer ended.
    pub fn forget_link(&mut self, link: LinkId) {
        self.listings.retain(|(l, _)| *l != link);
        if self.session_link() == Some(link) {
            self.session = None;
        }
    }

    fn for_us(&self, target_system: u8, target_component: u8) -> bool {
        [0, self.enc.sys_id].contains(&target_system)
            && [0, self.enc.comp_id].contains(&target_component)
    }

    fn send(&mut self, to: LinkId, msg: &MavMessage) {
        let f = self.enc.encode(msg);
        self.out.push((to, f));
    }

    fn text(&mut self, to: LinkId, severity: MavSeverity, text: &str) {
        let mut bytes = [0u8; 50];
        let n = (0..=text.len().min(50))
            .rev()
            .find(|i| text.is_char_boundary(*i))
            .unwrap_or(0);
        bytes[..n].copy_from_slice(&text.as_bytes()[..n]);
        self.send(
            to,
            &MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: bytes.into(),
                ..Default::default()
            }),
        );
    }

    /// The recorder started a new file (an arming): `current` is the one
    /// being written from now on, listed last and never erased.
    pub fn set_current(&mut self, current: &Path) {
        if let Some(f) = self.folder.as_mut() {
            f.set_current(current);
        }
        // The next listing reads the folder again.
        self.last_read = None;
    }

    /// The folder's logs now, for `link`'s requests from here on; an error
    /// is told to `link` and lists nothing.
    fn relist(&mut self, link: LinkId) -> &[Entry] {
        let now_us = self.now_us;
        let entries = match &self.last_read {
            Some((t, e)) if now_us.saturating_sub(*t) < RELIST_US => e.clone(),
            _ => {
                let listed = match &self.folder {
                    Some(f) => f.list(),
                    None => Ok(Vec::new()),
                };
                let entries = listed.unwrap_or_else(|e| {
                    tracing::warn!("log list: {e}");
                    self.text(
                        link,
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("Log list failed: {}", e.short()),
                    );
                    Vec::new()
                });
                self.last_read = Some((now_us, entries.clone()));
                entries
            }
        };
        self.listings.retain(|(l, _)| *l != link);
        if self.listings.len() >= KEPT_LISTINGS {
            self.listings.remove(0);
        }
        self.listings.push((link, entries));
        &self.listings[self.listings.len() - 1].1
    }

    /// `link`'s listing, made now if it has none.
    fn listing(&mut self, link: LinkId) -> &[Entry] {
        match self.listings.iter().position(|(l, _)| *l == link) {
            Some(i) => &self.listings[i].1,
            None => self.relist(link),
        }
    }

    /// Takes one request from ground-station link `from` at `now_us`.
    /// Frames not addressed to this component (system ours or 0, component
    /// ours or 0), other messages and undecodable frames are ignored. The
    /// transfer a request starts goes out in [`LogServer::pump`].
    pub fn handle(&mut self, from: LinkId, frame: &Frame, now_us: u64) {
        if !is_request(frame.msg_id()) {
            return;
        }
        self.now_us = now_us;
        self.earn(now_us);
        match frame.decode() {
            Ok(MavMessage::LOG_REQUEST_LIST(r))
                if self.for_us(r.target_system, r.target_component) =>
            {
                self.request_list(from, r.start, r.end)
            }
            Ok(MavMessage::LOG_REQUEST_DATA(r))
                if self.for_us(r.target_system, r.target_component) =>
            {
                self.request_data(from, r.id, r.ofs, r.count)
            }
            Ok(MavMessage::LOG_REQUEST_END(r))
                if self.for_us(r.target_system, r.target_component) =>
            {
                self.session = None;
            }
            Ok(MavMessage::LOG_ERASE(r)) if self.for_us(r.target_system, r.target_component) => {
                self.erase(from)
            }
            _ => {}
        }
    }

    fn in_progress(&mut self, from: LinkId) -> bool {
        if self.session.is_some() {
            self.text(
                from,
                MavSeverity::MAV_SEVERITY_INFO,
                "Log download in progress",
            );
            return true;
        }
        false
    }

    fn request_list(&mut self, from: LinkId, start: u16, end: u16) {
        if self.in_progress(from) {
            return;
        }
        let entries: Vec<(u32, u32)> = self
            .relist(from)
            .iter()
            .map(|e| (e.time_utc_s, e.size_bytes))
            .collect();
        let n = entries.len() as u16;
        let (next, last) = if n == 0 {
            (0, 0)
        } else {
            (start.max(1), end.min(n))
        };
        if next > last {
            self.text(
                from,
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("No logs in {start}..{end} ({n} logs)"),
            );
            return;
        }
        self.session = Some(Session {
            link: from,
            job: Job::Listing {
                entries,
                next,
                last,
            },
        });
    }

    fn request_data(&mut self, from: LinkId, id: u16, ofs: u32, count: u32) {
        if let Some(s) = &self.session {
            // MAVProxy asks for several gaps at once; as ArduPilot, the
            // ones behind the first are dropped quietly, and asked again.
            if s.link != from {
                self.in_progress(from);
            }
            return;
        }
        let listing = self.listing(from);
        let n = listing.len();
        let Some(entry) = (id as usize).checked_sub(1).and_then(|i| listing.get(i)) else {
            self.refuse(from, id, ofs, &format!("No log {id} ({n} logs)"));
            return;
        };
        let entry = entry.clone();
        let opened = match &self.folder {
            Some(f) => f.open(&entry),
            // Without a folder every listing is empty: not reached.
            None => return self.refuse(from, id, ofs, "No logs"),
        };
        match opened {
            Ok(file) => {
                self.session = Some(Session {
                    link: from,
                    job: Job::Sending {
                        id,
                        file,
                        ofs,
                        remaining: entry.size_bytes.saturating_sub(ofs).min(count),
                    },
                })
            }
            Err(e) => {
                tracing::warn!("log {id}: {e}");
                self.refuse(from, id, ofs, &format!("Log {id}: {}", e.short()));
            }
        }
    }

    /// LOG_DATA with count 0 (nothing here) and the reason.
    fn refuse(&mut self, to: LinkId, id: u16, ofs: u32, why: &str) {
        self.send(
            to,
            &MavMessage::LOG_DATA(LOG_DATA_DATA {
                ofs,
                id,
                count: 0,
                data: [0; LOG_DATA_BYTES],
            }),
        );
        self.text(to, MavSeverity::MAV_SEVERITY_WARNING, why);
    }

    fn erase(&mut self, from: LinkId) {
        self.session = None;
        let Some(folder) = self.folder.clone() else {
            self.text(from, MavSeverity::MAV_SEVERITY_INFO, "No logs to erase");
            return;
        };
        let entries = self.relist(from).to_vec();
        let done = folder.erase(&entries);
        // Every listing's ids are stale now.
        self.listings.clear();
        self.last_read = None;
        let kept = if entries.iter().any(|e| e.current) {
            ", kept the current one"
        } else {
            ""
        };
        let text = match &done.first_error {
            None => format!("Erased {} logs{kept}", done.removed),
            Some(e) => {
                tracing::warn!("log erase: {e}");
                format!(
                    "Erased {}, {} failed: {}",
                    done.removed,
                    done.failed,
                    e.short()
                )
            }
        };
        tracing::info!("{text}");
        self.text(from, MavSeverity::MAV_SEVERITY_INFO, &text);
    }
}

#[cfg(test)]
mod server_tests;
