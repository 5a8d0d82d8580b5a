//! Durable parameter writes, on a thread of their own so an fsync never
//! delays a control cycle.
//!
//! In: numbered snapshots of the store ([`Persister::submit`]). Out: one
//! [`Written`] per write that reached the disk (or failed), read with
//! [`Persister::recv`]. A storm of sets is coalesced: the writer takes the
//! newest snapshot waiting and skips the older ones, and a [`Written`] for
//! `seq` stands for every snapshot numbered up to `seq`. The file itself is
//! written by [`file::save`] (temporary file, fsync, rename, fsync of the
//! folder), so a power cut leaves the old file or the new one.

use std::path::PathBuf;
use std::task::{Context, Poll};

use tokio::sync::mpsc;

use super::file::{self, ParamFileError};
use super::ParamStore;

/// Completions that may wait for the hub before the writer blocks.
const DONE_QUEUE: usize = 64;

/// Why the writer could not start.
#[derive(Debug, thiserror::Error)]
pub enum PersistError {
    #[error("starting the parameter writer thread: {0}")]
    Spawn(std::io::Error),
}

/// The end of a write.
#[derive(Debug)]
pub struct Written {
    /// The snapshot written; every earlier one is superseded by it.
    pub seq: u64,
    /// Whether it is on disk.
    pub result: Result<(), ParamFileError>,
}

/// The handle to the writer thread. Dropping it stops the thread once the
/// write it is doing ends.
pub struct Persister {
    /// Snapshots to the thread.
    to_writer: std::sync::mpsc::Sender<(u64, ParamStore)>,
    /// Completions from the thread.
    done: mpsc::Receiver<Written>,
    /// The highest `seq` submitted.
    submitted: u64,
    /// The highest `seq` reported written (or failed).
    finished: u64,
}

impl Persister {
    /// Starts the writer thread for the file at `path`.
    pub fn start(path: PathBuf) -> Result<Persister, PersistError> {
        let (to_writer, from_hub) = std::sync::mpsc::channel();
        let (done_tx, done) = mpsc::channel(DONE_QUEUE);
        std::thread::Builder::new()
            .name("param-writer".into())
            .spawn(move || writer(path, from_hub, done_tx))
            .map_err(PersistError::Spawn)?;
        Ok(Persister {
            to_writer,
            done,
            submitted: 0,
            finished: 0,
        })
    }

    /// Hands a snapshot to the writer; never waits. `seq` must increase from
    /// one call to the next. Returns false if the writer has stopped.
    pub fn submit(&mut self, seq: u64, store: ParamStore) -> bool {
        self.submitted = self.submitted.max(seq);
        self.to_writer.send((seq, store)).is_ok()
    }

    /// Whether a submitted snapshot has not been reported yet.
    pub fn in_flight(&self) -> bool {
        self.finished < self.submitted
    }

    /// The next completion; `None` once the writer has stopped. Cancel-safe.
    pub async fn recv(&mut self) -> Option<Written> {
        std::future::poll_fn(|cx| self.poll_recv(cx)).await
    }

    /// [`Persister::recv`] as a poll: `cx` is woken when a write is done.
    pub fn poll_recv(&mut self, cx: &mut Context<'_>) -> Poll<Option<Written>> {
        let w = std::task::ready!(self.done.poll_recv(cx));
        if let Some(w) = &w {
            self.finished = self.finished.max(w.seq);
        }
        Poll::Ready(w)
    }
}

/// The writer thread: writes the newest snapshot of each burst and reports it.
fn writer(
    path: PathBuf,
    rx: std::sync::mpsc::Receiver<(u64, ParamStore)>,
    done: mpsc::Sender<Written>,
) {
    while let Ok(mut req) = rx.recv() {
        while let Ok(newer) = rx.try_recv() {
            req = newer;
        }
        let (seq, store) = req;
        let result = file::save(&store, &path);
        if done.blocking_send(Written { seq, result }).is_err() {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_burst_is_coalesced_and_the_last_write_wins() {
        let dir = std::env::temp_dir().join(format!("rovpilot-persist-{}", std::process::id()));
        let path = dir.join("p.parm");
        let mut p = Persister::start(path.clone()).unwrap();
        assert!(!p.in_flight());
        let mut store = ParamStore::default();
        for seq in 1..=20u64 {
            store.set("YAW_KP", seq as f32 / 10.0).unwrap();
            assert!(p.submit(seq, store.clone()));
        }
        assert!(p.in_flight());
        while p.in_flight() {
            let w = p.recv().await.unwrap();
            assert!(w.result.is_ok(), "{:?}", w.result);
        }
        assert_eq!(
            file::load(&path)
                .unwrap()
                .value(crate::params::Param::YAW_KP),
            2.0
        );
        std::fs::remove_dir_all(dir).ok();
    }

    #[tokio::test]
    async fn a_failed_write_is_reported() {
        // A folder where the file should be: the rename fails.
        let dir = std::env::temp_dir().join(format!("rovpilot-persist-bad-{}", std::process::id()));
        let path = dir.join("p.parm");
        std::fs::create_dir_all(&path).unwrap();
        let mut p = Persister::start(path).unwrap();
        p.submit(1, ParamStore::default());
        let w = p.recv().await.unwrap();
        assert_eq!(w.seq, 1);
        assert!(w.result.is_err());
        assert!(!p.in_flight());
        std::fs::remove_dir_all(dir).ok();
    }
}
