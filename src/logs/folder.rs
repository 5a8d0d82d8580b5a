//! The log folder: which `.tlog`s it holds (oldest first, with their sizes
//! and start times), reading one at an offset, and erasing them all but the
//! one being written.
//!
//! In: the folder's path and the name of the file this daemon run records
//! to. Out: [`Entry`] lists, bytes, and how an erase went. Only `*.tlog`
//! files directly in the folder are logs; nothing else there is read or
//! removed.

use std::ffi::OsString;
use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use super::LogsError;

/// Log ids are `u16`s from 1: a folder with more logs lists the newest
/// this many.
pub const MAX_LOGS: usize = u16::MAX as usize;

/// One log as a listing saw it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The file's name in the folder.
    pub name: OsString,
    /// Its size when listed, bytes (at most `u32::MAX`: LOG_DATA's offsets
    /// are `u32`). The file being written grows; downloads stop here, so
    /// they are a prefix of it.
    pub size_bytes: u32,
    /// When the recording started, Unix seconds: from a name that ends in
    /// `YYYYmmdd-HHMMSS.tlog` (the daemon's own), else the file's mtime.
    pub time_utc_s: u32,
    /// The file this daemon run is writing: listed, never erased.
    pub current: bool,
}

/// The folder the daemon records to.
#[derive(Debug, Clone)]
pub struct Folder {
    dir: PathBuf,
    /// The name of the file being written now, if any.
    current: Option<OsString>,
}

/// What an erase did.
#[derive(Debug, Default)]
pub struct Erased {
    /// Logs removed.
    pub removed: usize,
    /// Logs that could not be removed, with the first reason.
    pub failed: usize,
    pub first_error: Option<LogsError>,
}

impl Folder {
    /// The folder `dir`, where `current` (a path in it, or `None`) is being
    /// written.
    pub fn new(dir: PathBuf, current: Option<&Path>) -> Folder {
        Folder {
            dir,
            current: current.and_then(|p| p.file_name()).map(OsString::from),
        }
    }

    /// From now on `current` is the file being written.
    pub fn set_current(&mut self, current: &Path) {
        self.current = current.file_name().map(OsString::from);
    }

    fn io(&self, path: PathBuf) -> impl FnOnce(std::io::Error) -> LogsError {
        move |err| LogsError::Io { path, err }
    }

    /// The logs in the folder now, oldest first (by start time, then name);
    /// a log's id is its place in this list plus one.
    pub fn list(&self) -> Result<Vec<Entry>, LogsError> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(&self.dir).map_err(self.io(self.dir.clone()))? {
            let Ok(e) = e else { continue };
            let name = e.file_name();
            let is_tlog = Path::new(&name).extension().is_some_and(|x| x == "tlog");
            if !is_tlog {
                continue;
            }
            // A file that vanished or is not a file is not a log.
            let Ok(meta) = e.metadata() else { continue };
            if !meta.is_file() {
                continue;
            }
            let mtime_s = meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_secs());
            let time_utc_s = name
                .to_str()
                .and_then(start_time_from_name)
                .unwrap_or(mtime_s)
                .min(u32::MAX as u64) as u32;
            out.push(Entry {
                current: self.current.as_ref() == Some(&name),
                size_bytes: meta.len().min(u32::MAX as u64) as u32,
                time_utc_s,
                name,
            });
        }
        out.sort_by(|a, b| (a.time_utc_s, &a.name).cmp(&(b.time_utc_s, &b.name)));
        if out.len() > MAX_LOGS {
            out.drain(..out.len() - MAX_LOGS);
        }
        Ok(out)
    }

    /// Opens a listed log for reading.
    pub fn open(&self, e: &Entry) -> Result<LogFile, LogsError> {
        let path = self.dir.join(&e.name);
        let file = File::open(&path).map_err(self.io(path.clone()))?;
        Ok(LogFile { file, path })
    }

    /// Removes every log of `entries` but the one being written.
    pub fn erase(&self, entries: &[Entry]) -> Erased {
        let mut done = Erased::default();
        for e in entries.iter().filter(|e| !e.current) {
            let path = self.dir.join(&e.name);
            match std::fs::remove_file(&path) {
                Ok(()) => done.removed += 1,
                // Gone already: what was asked is done.
                Err(err) if err.kind() == std::io::ErrorKind::NotFound => {}
                Err(err) => {
                    done.failed += 1;
                    done.first_error.get_or_insert(LogsError::Io { path, err });
                }
            }
        }
        done
    }
}

/// A log open for reading.
#[derive(Debug)]
pub struct LogFile {
    file: File,
    path: PathBuf,
}

impl LogFile {
    /// Reads up to `buf.len()` bytes at `ofs`; fewer only at the file's end.
    pub fn read_at(&self, ofs: u64, buf: &mut [u8]) -> Result<usize, LogsError> {
        let mut n = 0;
        while n < buf.len() {
            match self.file.read_at(&mut buf[n..], ofs + n as u64) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(err) => {
                    return Err(LogsError::Io {
                        path: self.path.clone(),
                        err,
                    })
                }
            }
        }
        Ok(n)
    }
}

/// The start time in a name ending `YYYYmmdd-HHMMSS.tlog` (the daemon's
/// `rovpilot-20231114-221320.tlog`), Unix seconds; `None` for other names
/// or impossible dates.
pub fn start_time_from_name(name: &str) -> Option<u64> {
    let stem = name.strip_suffix(".tlog")?;
    let s = stem.get(stem.len().checked_sub(15)?..)?.as_bytes();
    if s[8] != b'-' {
        return None;
    }
    let num = |r: std::ops::Range<usize>| -> Option<i64> {
        let d = s.get(r)?;
        if !d.iter().all(u8::is_ascii_digit) {
            return None;
        }
        std::str::from_utf8(d).ok()?.parse().ok()
    };
    let (y, m, d) = (num(0..4)?, num(4..6)?, num(6..8)?);
    let (hh, mm, ss) = (num(9..11)?, num(11..13)?, num(13..15)?);
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) || hh > 23 || mm > 59 || ss > 60 {
        return None;
    }
    let secs = days_from_civil(y, m, d) * 86_400 + hh * 3600 + mm * 60 + ss;
    u64::try_from(secs).ok()
}

/// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's
/// algorithm, the inverse of the recorder's `utc_stamp`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    #[test]
    fn start_times_from_the_daemons_names() {
        assert_eq!(
            start_time_from_name("rovpilot-20231114-221320.tlog"),
            Some(1_700_000_000)
        );
        assert_eq!(start_time_from_name("19700101-000000.tlog"), Some(0));
        assert_eq!(
            start_time_from_name("x-20240229-235959.tlog"),
            Some(1_709_251_199)
        );
        for bad in [
            "flight.tlog",
            "rovpilot-20231314-221320.tlog",
            "rovpilot-20231114x221320.tlog",
            "rovpilot-2023111a-221320.tlog",
            "rovpilot-20231114-221320.bin",
            "-20231114-2213.tlog",
            "é-20231114-22132é.tlog",
        ] {
            assert_eq!(start_time_from_name(bad), None, "{bad}");
        }
    }

    #[test]
    fn lists_tlogs_oldest_first_and_erases_all_but_the_current_one() {
        let dir = std::env::temp_dir().join(format!("rovpilot-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub.tlog")).unwrap();
        std::fs::write(dir.join("rovpilot-20240101-000000.tlog"), [1u8; 10]).unwrap();
        std::fs::write(dir.join("notes.txt"), b"keep").unwrap();
        let other = dir.join("flight.tlog");
        std::fs::write(&other, [2u8; 3]).unwrap();
        let old = SystemTime::UNIX_EPOCH + Duration::from_secs(1_600_000_000);
        File::options()
            .write(true)
            .open(&other)
            .unwrap()
            .set_modified(old)
            .unwrap();
        let current = dir.join("rovpilot-20250101-000000.tlog");
        std::fs::write(&current, [3u8; 7]).unwrap();
        let f = Folder::new(dir.clone(), Some(&current));
        let l = f.list().unwrap();
        let names: Vec<_> = l.iter().map(|e| e.name.to_str().unwrap()).collect();
        assert_eq!(
            names,
            [
                "flight.tlog",
                "rovpilot-20240101-000000.tlog",
                "rovpilot-20250101-000000.tlog"
            ]
        );
        assert_eq!(
            l.iter().map(|e| e.size_bytes).collect::<Vec<_>>(),
            [3, 10, 7]
        );
        assert_eq!(l[0].time_utc_s, 1_600_000_000);
        assert_eq!(l[1].time_utc_s, 1_704_067_200);
        assert_eq!(l.iter().filter(|e| e.current).count(), 1);
        assert!(l[2].current);
        let mut buf = [0u8; 90];
        assert_eq!(f.open(&l[1]).unwrap().read_at(4, &mut buf).unwrap(), 6);
        assert_eq!(f.open(&l[1]).unwrap().read_at(40, &mut buf).unwrap(), 0);
        let e = f.erase(&l);
        assert_eq!((e.removed, e.failed), (2, 0));
        let left = f.list().unwrap();
        assert_eq!(left.len(), 1);
        assert!(left[0].current);
        assert!(dir.join("notes.txt").exists() && dir.join("sub.tlog").is_dir());
        // A second erase of the same listing finds nothing to do.
        assert_eq!(f.erase(&l).removed, 0);
        let _ = std::fs::remove_dir_all(&dir);
        assert!(matches!(f.list(), Err(LogsError::Io { .. })));
    }
}
