//! The recorder on a thread of its own, so that no `.tlog` write, file
//! creation or prune (each can wait on the disk when a build or a copy
//! fills the page cache) runs on the control loop's thread. The hub hands
//! it each batch's frames and the events that matter (an arming, the
//! second's tick, a flush before a log listing, the stop); nothing it sends
//! waits for the disk.
//!
//! Frames queue without bound up to [`MAX_QUEUED_FRAMES`] (about 28 MB):
//! past that a batch is dropped and counted, never waited for. Events
//! always go. What the thread knows that the hub reports (the file being
//! written, frames dropped, a write that failed) is shared.
//!
//! In: frames with their wall time, the armed state, the time. Out: the
//! [`super::Recorder`]'s files.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::SystemTime;

use super::Recorder;
use crate::mav::Frame;
use crate::tlog::TlogError;

/// Frames waiting for the thread, at most (each about 290 bytes).
pub const MAX_QUEUED_FRAMES: usize = 100_000;

/// What the hub asks of the thread.
enum Job {
    Frames(Vec<(u64, Frame)>),
    Armed(bool, SystemTime),
    Tick(SystemTime),
    /// Flush, then say so (the listing waits for it).
    Flush(std::sync::mpsc::Sender<()>),
    Finish(Sender<Result<(), TlogError>>),
}

/// What the thread tells the hub.
#[derive(Default)]
struct Shared {
    /// The file being written; `None` once recording stopped on an error.
    path: Mutex<Option<PathBuf>>,
    queued: AtomicUsize,
    dropped: AtomicU64,
}

/// The hub's end of the recorder's thread.
pub struct Background {
    jobs: Sender<Job>,
    batch: Vec<(u64, Frame)>,
    armed: bool,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl Background {
    /// Starts the thread with `recorder` (its first file already open).
    pub fn start(recorder: Recorder) -> std::io::Result<Background> {
        let shared = Arc::new(Shared {
            path: Mutex::new(Some(recorder.path().to_path_buf())),
            ..Shared::default()
        });
        let (jobs, rx) = channel();
        let theirs = shared.clone();
        let thread = std::thread::Builder::new()
            .name("tlog-writer".into())
            .spawn(move || run(recorder, rx, &theirs))?;
        Ok(Background {
            jobs,
            batch: Vec::new(),
            armed: false,
            shared,
            thread: Some(thread),
        })
    }

    /// Records `frame` at `unix_us` with the batch it came in.
    pub fn write(&mut self, unix_us: u64, frame: &Frame) {
        self.batch.push((unix_us, frame.clone()));
    }

    /// Hands the batch's frames to the thread (or drops and counts them
    /// when too many wait already).
    pub fn end_batch(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let frames = std::mem::take(&mut self.batch);
        let n = frames.len();
        if self.shared.queued.load(Ordering::Relaxed) + n > MAX_QUEUED_FRAMES {
            self.shared.dropped.fetch_add(n as u64, Ordering::Relaxed);
            return;
        }
        self.shared.queued.fetch_add(n, Ordering::Relaxed);
        let _ = self.jobs.send(Job::Frames(frames));
    }

    /// The vehicle's armed state as of `now`: an arming starts a new file
    /// (the frames before it go to the old one).
    pub fn set_armed(&mut self, armed: bool, now: SystemTime) {
        if armed != self.armed {
            self.armed = armed;
            self.end_batch();
            let _ = self.jobs.send(Job::Armed(armed, now));
        }
    }

    /// The second's tick: flush, and prune when due.
    pub fn tick(&mut self, now: SystemTime) {
        self.end_batch();
        let _ = self.jobs.send(Job::Tick(now));
    }

    /// Writes out what is queued and waits (at most a second) until it is
    /// in the file: the log server lists the files' sizes next, and a size
    /// read while a write is under way can end inside a record.
    pub fn flush(&mut self) {
        self.end_batch();
        let (tx, rx) = std::sync::mpsc::channel();
        if self.jobs.send(Job::Flush(tx)).is_ok() {
            let _ = rx.recv_timeout(std::time::Duration::from_secs(1));
        }
    }

    /// The file being written (`None`: recording stopped on an error).
    pub fn path(&self) -> Option<PathBuf> {
        self.shared
            .path
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Frames dropped because the disk could not keep up.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Writes out everything, syncs and closes the file, and ends the
    /// thread (at the daemon's stop, where waiting is fine).
    pub fn finish(mut self) -> Result<(), TlogError> {
        self.end_batch();
        let (tx, rx) = channel();
        let _ = self.jobs.send(Job::Finish(tx));
        let result = rx.recv().unwrap_or(Ok(()));
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        result
    }
}

/// Says that recording stopped, and why.
fn stop(e: TlogError, shared: &Shared) {
    tracing::error!("{e}; recording stopped");
    *shared.path.lock().unwrap_or_else(|p| p.into_inner()) = None;
}

/// The thread: the jobs in order, until the hub's end is gone or finishes.
fn run(mut rec: Recorder, jobs: Receiver<Job>, shared: &Shared) {
    let mut failed = false;
    while let Ok(job) = jobs.recv() {
        let result = match job {
            Job::Frames(frames) => {
                shared.queued.fetch_sub(frames.len(), Ordering::Relaxed);
                if failed {
                    continue;
                }
                frames.iter().try_for_each(|(us, f)| rec.write(*us, f))
            }
            Job::Finish(done) => {
                let _ = done.send(if failed { Ok(()) } else { rec.finish() });
                return;
            }
            _ if failed => continue,
            Job::Armed(armed, now) => rec.set_armed(armed, now).map(|new| {
                if let Some(path) = new {
                    tracing::info!("armed: recording to {}", path.display());
                    *shared.path.lock().unwrap_or_else(|p| p.into_inner()) =
                        Some(path.to_path_buf());
                }
            }),
            Job::Tick(now) => rec.tick(now),
            Job::Flush(done) => {
                let r = rec.flush();
                let _ = done.send(());
                r
            }
        };
        if let Err(e) = result {
            stop(e, shared);
            failed = true;
        }
    }
    // The hub's end went without a finish (a test's hub dropped): what is
    // written is flushed at least.
    if !failed {
        let _ = rec.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use crate::recorder::LogPolicy;
    use mavlink::dialects::ardupilotmega::*;
    use std::time::Duration;

    #[test]
    fn frames_reach_the_file_and_an_arming_starts_another() {
        let dir = std::env::temp_dir().join(format!("rovpilot-bgrec-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let t0 = SystemTime::UNIX_EPOCH + Duration::from_secs(1_800_000_000);
        let rec = Recorder::start(&dir, LogPolicy::default(), t0).unwrap();
        let mut bg = Background::start(rec).unwrap();
        let first = bg.path().unwrap();
        let f = Encoder::new(1, 1).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        for i in 0..10 {
            bg.write(i, &f);
        }
        bg.end_batch();
        bg.set_armed(true, t0 + Duration::from_secs(5));
        bg.write(99, &f);
        bg.tick(t0 + Duration::from_secs(6));
        // The new file shows once the thread has opened it.
        let mut second = bg.path();
        for _ in 0..200 {
            if second.as_ref() != Some(&first) {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
            second = bg.path();
        }
        let second = second.unwrap();
        assert_ne!(second, first);
        bg.finish().unwrap();
        let record = 8 + f.bytes().len() as u64;
        assert_eq!(std::fs::metadata(&first).unwrap().len(), 10 * record);
        assert_eq!(std::fs::metadata(&second).unwrap().len(), record);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
