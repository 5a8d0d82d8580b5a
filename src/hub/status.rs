//! The status file: per-link counters and the vehicle's state as JSON,
//! rewritten every second (tests and monitoring scripts read it), and the
//! same JSON on a watch channel for the web page.
//!
//! In: the hub's links, router and vehicle. Out: one JSON object,
//! `{"links":[{"id","name","role",<counters>}...],"routed",...}`, written to
//! a temporary file and renamed over the old one, so a reader never sees
//! half of it.

use serde::Serialize;

use super::Hub;
use crate::link::{LinkId, Role};

/// The whole file.
#[derive(Serialize)]
struct Status<'a> {
    links: Vec<LinkStatus<'a>>,
    /// Frames routed since start.
    routed: u64,
    unroutable: u64,
    spoofed: u64,
    mode: &'static str,
    armed: bool,
    /// Whether a signing key is set.
    signing: bool,
    /// Live tokio tasks: a leak shows as growth here.
    tasks: usize,
    rejected_frames: u64,
    refused_commands: u64,
    /// LOG_DATA frames the log server sent since start.
    log_data_sent: u64,
    /// The `.tlog` being written, if recording.
    recording: Option<String>,
    /// Frames not recorded because the disk could not keep up.
    recording_dropped: u64,
    /// The control cycles: count, samples missed, the gaps between them.
    control: &'a crate::vehicle::cycles::CycleStats,
}

/// One link.
#[derive(Serialize)]
struct LinkStatus<'a> {
    id: LinkId,
    name: &'a str,
    /// `board` or `gcs`.
    role: &'static str,
    #[serde(flatten)]
    counters: Counters,
}

/// A link's counters, named as in [`crate::link::COUNTER_NAMES`].
#[derive(Serialize)]
struct Counters {
    frames_in: u64,
    bytes_in: u64,
    frames_out: u64,
    bytes_out: u64,
    crc_errors: u64,
    garbage_bytes: u64,
    drops: u64,
    unsigned: u64,
    bad_signature: u64,
    replays: u64,
    held: u64,
}

impl From<[u64; 11]> for Counters {
    fn from(s: [u64; 11]) -> Counters {
        let [frames_in, bytes_in, frames_out, bytes_out, crc_errors, garbage_bytes, drops, unsigned, bad_signature, replays, held] =
            s;
        Counters {
            frames_in,
            bytes_in,
            frames_out,
            bytes_out,
            crc_errors,
            garbage_bytes,
            drops,
            unsigned,
            bad_signature,
            replays,
            held,
        }
    }
}

impl Hub {
    /// The status as JSON, one line.
    pub(super) fn status_json(&self) -> String {
        let status = Status {
            links: self
                .links
                .iter()
                .map(|l| LinkStatus {
                    id: l.id,
                    name: &l.name,
                    role: match l.role {
                        Role::Board => "board",
                        Role::Gcs => "gcs",
                    },
                    counters: l.counters.snapshot().into(),
                })
                .collect(),
            routed: self.routed,
            unroutable: self.router.unroutable,
            spoofed: self.router.spoofed,
            mode: self.vehicle.mode().name(),
            armed: self.vehicle.armed(),
            signing: self.signing.key_set(),
            tasks: tokio::runtime::Handle::try_current()
                .map_or(0, |h| h.metrics().num_alive_tasks()),
            rejected_frames: self.vehicle.rejected_frames,
            refused_commands: self.vehicle.refused_commands,
            log_data_sent: self.logs.data_frames,
            recording: self
                .recorder
                .as_ref()
                .and_then(|r| r.path())
                .map(|p| p.display().to_string()),
            recording_dropped: self.recorder.as_ref().map_or(0, |r| r.dropped()),
            control: self.vehicle.cycle_stats(),
        };
        // Plain structs of numbers and strings: serialising cannot fail.
        let mut s = serde_json::to_string(&status).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Publishes the status: to the page's watch, and the file rewritten
    /// by the status writer's thread (a write to disk never runs on the
    /// control loop's thread); at the stop (`now`), written here, whole,
    /// before the daemon ends.
    pub(super) fn write_status(&mut self, now: bool) {
        let watched = self
            .status_watch
            .as_ref()
            .filter(|tx| tx.receiver_count() > 0);
        if watched.is_none() && self.config.status_path.is_none() {
            return;
        }
        // One snapshot for the page and the file alike.
        let json = self.status_json();
        if let Some(tx) = watched {
            tx.send_replace(json.as_str().into());
        }
        let Some(path) = self.config.status_path.clone() else {
            return;
        };
        if now {
            self.status_writer = None;
            write_file(&path, &json);
            return;
        }
        let writer = self
            .status_writer
            .get_or_insert_with(|| StatusWriter::start(path));
        writer.send(json);
    }
}

/// Writes the status file so a reader never sees half of it: a temporary
/// file renamed over the old one.
fn write_file(path: &std::path::Path, json: &str) {
    let tmp = path.with_extension("json.tmp");
    let r = std::fs::write(&tmp, json).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = r {
        tracing::warn!("{}: {e}", path.display());
    }
}

/// The thread that rewrites the status file with the newest status it was
/// sent (older ones still waiting are skipped).
pub(super) struct StatusWriter {
    tx: Option<std::sync::mpsc::Sender<String>>,
}

impl StatusWriter {
    fn start(path: std::path::PathBuf) -> StatusWriter {
        let (tx, rx) = std::sync::mpsc::channel::<String>();
        let spawned = std::thread::Builder::new()
            .name("status-writer".into())
            .spawn(move || {
                while let Ok(mut json) = rx.recv() {
                    while let Ok(newer) = rx.try_recv() {
                        json = newer;
                    }
                    write_file(&path, &json);
                }
            });
        match spawned {
            Ok(_) => StatusWriter { tx: Some(tx) },
            Err(e) => {
                tracing::warn!("the status file's thread could not start: {e}; no status file");
                StatusWriter { tx: None }
            }
        }
    }

    fn send(&self, json: String) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(json);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::COUNTER_NAMES;

    #[test]
    fn counters_are_named_as_in_the_log() {
        let v = serde_json::to_value(Counters::from([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10])).unwrap();
        let obj = v.as_object().unwrap();
        let keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
        let mut names = COUNTER_NAMES.to_vec();
        names.sort();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(sorted, names);
        for (i, n) in COUNTER_NAMES.iter().enumerate() {
            assert_eq!(obj[*n], i as u64, "{n}");
        }
    }

    #[test]
    fn a_link_is_one_flat_object() {
        let l = LinkStatus {
            id: 3,
            name: "udpin:127.0.0.1:1 \"peer\"",
            role: "gcs",
            counters: [7; 11].into(),
        };
        let v = serde_json::to_value(&l).unwrap();
        assert_eq!(v["id"], 3);
        assert_eq!(v["name"], "udpin:127.0.0.1:1 \"peer\"");
        assert_eq!(v["role"], "gcs");
        assert_eq!(v["replays"], 7);
    }
}
