//! The daemon's recording: every frame to a `.tlog` in the log folder, a new
//! file per daemon start and per arming (as ArduPilot's logs are per
//! flight), and the folder kept within a size cap and an age (the oldest
//! deleted first, the file being written never).
//!
//! In: frames with their wall time, the vehicle's armed state, the time.
//! Out: `DIR/rovpilot-YYYYmmdd-HHMMSS.tlog` files (UTC), and the names of
//! the files a prune removed. Only files of that name are ever deleted:
//! other `.tlog`s a user keeps in the folder are listed by the log server
//! but never pruned. Synchronous, file I/O only; the daemon runs it on a
//! thread of its own ([`background`]), the scenario player's hub as well.

pub mod background;

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use crate::logs::start_time_from_name;
use crate::mav::Frame;
use crate::tlog::{TlogError, TlogWriter};

/// How often the folder is checked against the limits while recording.
pub const PRUNE_PERIOD: Duration = Duration::from_secs(60);

/// When a new file starts, and what the log folder may hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogPolicy {
    /// A new file at each arming (the daemon's way); off: one file per
    /// start (a scenario's run, whose folder holds one `.tlog`).
    pub per_arming: bool,
    /// The daemon's own logs together, bytes; 0: no cap.
    pub max_bytes: u64,
    /// Logs that started longer ago than this many days are deleted; 0: kept
    /// whatever their age.
    pub keep_days: u32,
}

impl Default for LogPolicy {
    /// A file per arming, 1000 MB, kept whatever their age: about 40 hours
    /// of the SITL vehicle's own traffic (7.0 kB/s: 146 kB in 21 s of `run
    /// --sitl` with no ground station asking for more streams).
    fn default() -> LogPolicy {
        LogPolicy {
            per_arming: true,
            max_bytes: 1000 * 1_000_000,
            keep_days: 0,
        }
    }
}

/// One of the daemon's own logs, as the pruner sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OwnLog {
    pub name: String,
    pub bytes: u64,
    /// Start of the recording (from its name), Unix seconds.
    pub start_s: u64,
}

/// The logs to delete, oldest first, so that what is left fits `limits`:
/// first those older than `keep_days`, then the oldest until the total is
/// within `max_bytes`. `current` (the file being written) is never one of
/// them, even when it alone is over the cap. Pure.
pub fn plan_prune(logs: &[OwnLog], current: &str, limits: LogPolicy, now_s: u64) -> Vec<String> {
    let mut by_age: Vec<&OwnLog> = logs.iter().collect();
    by_age.sort_by(|a, b| (a.start_s, &a.name).cmp(&(b.start_s, &b.name)));
    let mut total: u64 = logs.iter().map(|l| l.bytes).sum();
    let max_age_s = u64::from(limits.keep_days) * 86_400;
    let mut out = Vec::new();
    for l in by_age.into_iter().filter(|l| l.name != current) {
        let too_old = limits.keep_days > 0 && now_s.saturating_sub(l.start_s) > max_age_s;
        let over = limits.max_bytes > 0 && total > limits.max_bytes;
        if too_old || over {
            total -= l.bytes;
            out.push(l.name.clone());
        }
    }
    out
}

/// The name of a log started at `t`: `rovpilot-YYYYmmdd-HHMMSS.tlog`, or a
/// second later for each name `taken` already (two armings in one second),
/// so every name keeps the pattern its start time is read from and names
/// sort in the order the logs were started.
pub fn log_name(t: SystemTime, taken: impl Fn(&str) -> bool) -> String {
    (0u64..)
        .map(|k| format!("rovpilot-{}.tlog", utc_stamp(t + Duration::from_secs(k))))
        .find(|n| !taken(n))
        .unwrap_or_default()
}

/// The UTC time of `t` as `YYYYmmdd-HHMMSS`.
pub fn utc_stamp(t: SystemTime) -> String {
    let [y, m, d, hh, mm, ss] = utc_civil(t);
    format!("{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}")
}

/// UTC year, month, day, hour, minute and second of `t` (whole seconds;
/// the epoch for a time before it).
pub fn utc_civil(t: SystemTime) -> [i64; 6] {
    let secs = unix_s(t) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    [y, m, d, rem / 3600, rem % 3600 / 60, rem % 60]
}

fn unix_s(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs())
}

/// Records to the log folder; see the module's text.
pub struct Recorder {
    dir: PathBuf,
    limits: LogPolicy,
    writer: TlogWriter,
    armed: bool,
    /// When the folder was last checked; `None`: at the next tick.
    last_prune: Option<SystemTime>,
}

impl Recorder {
    /// Creates the folder if needed, starts the first file and prunes.
    pub fn start(dir: &Path, limits: LogPolicy, now: SystemTime) -> Result<Recorder, TlogError> {
        std::fs::create_dir_all(dir).map_err(|err| TlogError::Io {
            path: dir.to_path_buf(),
            err,
        })?;
        let writer = new_file(dir, now)?;
        let mut r = Recorder {
            dir: dir.to_path_buf(),
            limits,
            writer,
            armed: false,
            last_prune: None,
        };
        r.prune(now);
        Ok(r)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        self.writer.path()
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Records one frame at `unix_us`.
    pub fn write(&mut self, unix_us: u64, frame: &Frame) -> Result<(), TlogError> {
        self.writer.write(unix_us, frame)
    }

    pub fn flush(&mut self) -> Result<(), TlogError> {
        self.writer.flush()
    }

    /// Tells the recorder whether the vehicle is armed: an arming closes the
    /// file and starts a new one (whose path it returns); the rest of a dive
    /// after disarming stays in the dive's file. This runs on the control
    /// loop's thread as the vehicle arms, so it only flushes and closes the
    /// old file (no sync to disk) and leaves the pruning to the next tick.
    pub fn set_armed(&mut self, armed: bool, now: SystemTime) -> Result<Option<&Path>, TlogError> {
        let was = std::mem::replace(&mut self.armed, armed);
        if !armed || was || !self.limits.per_arming {
            return Ok(None);
        }
        let next = new_file(&self.dir, now)?;
        let mut old = std::mem::replace(&mut self.writer, next);
        old.flush()?;
        self.last_prune = None;
        Ok(Some(self.writer.path()))
    }

    /// Flushes, and checks the folder against the limits once every
    /// [`PRUNE_PERIOD`] and after each new file (the hub calls it once a
    /// second).
    pub fn tick(&mut self, now: SystemTime) -> Result<(), TlogError> {
        self.flush()?;
        let due = self
            .last_prune
            .is_none_or(|t| now.duration_since(t).unwrap_or_default() >= PRUNE_PERIOD);
        if due {
            self.prune(now);
        }
        Ok(())
    }

    /// Deletes what [`plan_prune`] says, and returns the names removed;
    /// what cannot be read or removed is logged and left.
    pub fn prune(&mut self, now: SystemTime) -> Vec<String> {
        self.last_prune = Some(now);
        let current = self
            .path()
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let logs = match own_logs(&self.dir) {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("{}: {e}; logs not pruned", self.dir.display());
                return Vec::new();
            }
        };
        let mut removed = Vec::new();
        for name in plan_prune(&logs, &current, self.limits, unix_s(now)) {
            match std::fs::remove_file(self.dir.join(&name)) {
                Ok(()) => removed.push(name),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => tracing::warn!("{}: {e}", self.dir.join(&name).display()),
            }
        }
        if !removed.is_empty() {
            tracing::info!(
                "{}: removed {} old log(s) to stay within {}",
                self.dir.display(),
                removed.len(),
                describe(self.limits)
            );
        }
        removed
    }

    /// Flushes and syncs the file being written, and closes it.
    pub fn finish(self) -> Result<(), TlogError> {
        self.writer.finish()
    }
}

/// The limits in words, for the log.
pub fn describe(l: LogPolicy) -> String {
    let size = match l.max_bytes {
        0 => "no size cap".to_string(),
        b => format!("{} MB", b / 1_000_000),
    };
    match l.keep_days {
        0 => size,
        d => format!("{size} and {d} days"),
    }
}

fn new_file(dir: &Path, now: SystemTime) -> Result<TlogWriter, TlogError> {
    let name = log_name(now, |n| dir.join(n).exists());
    TlogWriter::create(&dir.join(name))
}

/// The daemon's own logs in `dir` (by name: `rovpilot-` and a start time).
fn own_logs(dir: &Path) -> std::io::Result<Vec<OwnLog>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let Ok(e) = e else { continue };
        let Ok(name) = e.file_name().into_string() else {
            continue;
        };
        let Some(start_s) = name
            .strip_prefix("rovpilot-")
            .and_then(start_time_from_name)
        else {
            continue;
        };
        let Ok(meta) = e.metadata() else { continue };
        if meta.is_file() {
            out.push(OwnLog {
                name,
                bytes: meta.len(),
                start_s,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(name: &str, bytes: u64, start_s: u64) -> OwnLog {
        OwnLog {
            name: name.into(),
            bytes,
            start_s,
        }
    }

    const DAY: u64 = 86_400;

    #[test]
    fn the_oldest_go_first_until_the_rest_fits() {
        let logs = [
            log("c", 40, 30),
            log("a", 40, 10),
            log("b", 40, 20),
            log("d", 40, 40),
        ];
        let l = LogPolicy {
            max_bytes: 100,
            keep_days: 0,
            per_arming: true,
        };
        assert_eq!(plan_prune(&logs, "d", l, 50), ["a", "b"]);
        // Within the cap: nothing.
        let l = LogPolicy {
            max_bytes: 160,
            ..l
        };
        assert!(plan_prune(&logs, "d", l, 50).is_empty());
    }

    #[test]
    fn the_file_being_written_is_never_deleted() {
        let logs = [log("old", 10, 1), log("now", 500, 2)];
        let l = LogPolicy {
            max_bytes: 100,
            keep_days: 1,
            per_arming: true,
        };
        assert_eq!(plan_prune(&logs, "now", l, 10 * DAY), ["old"]);
        assert!(plan_prune(&logs[1..], "now", l, 10 * DAY).is_empty());
    }

    #[test]
    fn logs_older_than_keep_days_go_whatever_the_size() {
        let logs = [log("a", 1, 0), log("b", 1, 5 * DAY), log("c", 1, 9 * DAY)];
        let l = LogPolicy {
            max_bytes: 0,
            keep_days: 3,
            per_arming: true,
        };
        assert_eq!(plan_prune(&logs, "c", l, 10 * DAY), ["a", "b"]);
        let l = LogPolicy { keep_days: 0, ..l };
        assert!(plan_prune(&logs, "c", l, 10 * DAY).is_empty());
    }

    #[test]
    fn names_keep_their_pattern_and_order_when_a_second_is_taken() {
        let t = UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        assert_eq!(log_name(t, |_| false), "rovpilot-20231114-221320.tlog");
        let taken = [
            "rovpilot-20231114-221320.tlog",
            "rovpilot-20231114-221321.tlog",
        ];
        let n = log_name(t, |n| taken.contains(&n));
        assert_eq!(n, "rovpilot-20231114-221322.tlog");
        assert!(taken.iter().all(|t| *t < n.as_str()));
        assert_eq!(
            start_time_from_name(&n),
            Some(1_700_000_002),
            "the start time is read back from the name"
        );
    }

    #[test]
    fn utc_stamp_known_dates() {
        let t = UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        assert_eq!(utc_stamp(t), "20231114-221320");
        assert_eq!(utc_stamp(UNIX_EPOCH), "19700101-000000");
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rovpilot-rec-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_new_file_per_start_and_per_arming_and_the_cap_kept() {
        let dir = temp("arm");
        let t0 = UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        // Another tool's log and a stranger's file are never pruned.
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("mission.tlog"), vec![0u8; 5000]).unwrap();
        std::fs::write(dir.join("notes.txt"), b"x").unwrap();
        let limits = LogPolicy {
            max_bytes: 2000,
            ..LogPolicy::default()
        };
        let mut r = Recorder::start(&dir, limits, t0).unwrap();
        let first = r.path().to_path_buf();
        assert!(first.ends_with("rovpilot-20231114-221320.tlog"));
        let frame = crate::mav::Encoder::new(1, 1).encode(
            &mavlink::dialects::ardupilotmega::MavMessage::HEARTBEAT(Default::default()),
        );
        let record = 8 + frame.bytes().len() as u64;
        for _ in 0..20 {
            r.write(1, &frame).unwrap();
        }
        assert!(r.set_armed(false, t0).unwrap().is_none());
        let second = r.set_armed(true, t0).unwrap().unwrap().to_path_buf();
        assert!(
            second.ends_with("rovpilot-20231114-221321.tlog"),
            "{second:?}"
        );
        assert!(
            r.set_armed(true, t0).unwrap().is_none(),
            "still armed: same file"
        );
        assert!(
            r.set_armed(false, t0).unwrap().is_none(),
            "disarmed: same file"
        );
        // The first file is whole on disk.
        assert_eq!(crate::tlog::read(&first).unwrap().len(), 20);
        // Past the cap with the second file: at the next arming the oldest
        // of ours goes, and what is left fits.
        for _ in 0..60 {
            r.write(2, &frame).unwrap();
        }
        r.flush().unwrap();
        assert!(20 * record + 60 * record > limits.max_bytes && 60 * record <= limits.max_bytes);
        let third = r.set_armed(true, t0).unwrap().unwrap().to_path_buf();
        assert!(first.exists(), "pruned at the next tick, not on arming");
        r.tick(t0).unwrap();
        assert!(!first.exists(), "the oldest log was pruned");
        assert!(second.exists(), "the next one fits and is kept");
        assert!(third.exists());
        assert!(dir.join("mission.tlog").exists() && dir.join("notes.txt").exists());
        r.finish().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }
}
