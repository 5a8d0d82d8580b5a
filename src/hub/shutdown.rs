//! The hub's clean stop, run once the daemon's shutdown signal fires.
//!
//! In: the event queue (kept empty, its frames dropped unread; the UDP
//! sockets the hub reads itself are read no more and close with it), the
//! parameter write in flight, the links' outbound queues. Out: neutral
//! thrusters on the board link, the echoes of the last durable parameter
//! write, link queues handed to their writers, a closed `.tlog`. Every stage
//! logs one line at info, and all the waiting together is bounded by
//! [`SHUTDOWN_BUDGET`], so the daemon is gone within a second even when a
//! disk or a peer does not answer.

use std::future::Future;
use std::time::Duration;

use tokio::sync::mpsc;
use tokio::time::Instant;

use super::Hub;
use crate::link::{HubEvent, LinkTx};

/// How long the clean stop may wait in all (the parameter write, the link
/// queues) before it gives up on what is left.
pub const SHUTDOWN_BUDGET: Duration = Duration::from_millis(800);

impl Hub {
    /// Stops: no new frames, thrusters neutral, the parameter write in flight
    /// finished and echoed, link queues written out, the `.tlog` closed.
    pub(super) async fn shutdown(
        mut self,
        mut rx: Option<mpsc::Receiver<HubEvent>>,
        mut board_rx: Option<mpsc::Receiver<HubEvent>>,
    ) {
        let deadline = Instant::now() + SHUTDOWN_BUDGET;
        let mut q = Drain {
            rx: rx.as_mut(),
            board_rx: board_rx.as_mut(),
            deadline,
            dropped: 0,
            open: (true, true),
        };
        tracing::info!("stopping: no new frames taken");

        // Thrusters first: nothing else is worth a moving vehicle.
        let now = self.now_us();
        if self.vehicle.stop_thrusters(now) {
            tracing::info!("stopping: thrusters set neutral on the board link");
        } else {
            tracing::info!("stopping: no board heard from, no thrusters to set neutral");
        }
        self.flush_vehicle();
        self.flush_links();

        if self.persister.in_flight() {
            while self.persister.in_flight() {
                match q.until(self.persister.recv()).await {
                    Some(Some(w)) => {
                        self.on_written(w);
                        self.flush_vehicle();
                        self.flush_links();
                    }
                    Some(None) => break,
                    None => {
                        tracing::warn!(
                            "stopping: parameter write still running; its sets are not echoed"
                        );
                        break;
                    }
                }
            }
            tracing::info!("stopping: parameter write in flight finished and echoed");
        } else {
            tracing::info!("stopping: no parameter write in flight");
        }

        // A queue link's writer has written what the hub queued once the
        // queue is empty again: stream writers take a batch and write it in
        // the same poll, and they flush when the hub lets go of the queue
        // (UDP links have no writer: their frames left at the last `flush_links`).
        let queues: Vec<_> = self
            .links
            .drain(..)
            .filter_map(|l| match l.tx {
                LinkTx::Queue(tx) => Some((l.name, tx)),
                LinkTx::Udp { .. } => None,
            })
            .collect();
        let mut stuck = 0;
        for (name, tx) in &queues {
            if q.until(tx.reserve_many(tx.max_capacity())).await.is_none() {
                tracing::warn!("stopping: {name} did not take its last frames");
                stuck += 1;
            }
        }
        let n = queues.len();
        drop(queues);
        // Let the writers see their queue end and flush before the runtime goes.
        tokio::task::yield_now().await;
        tracing::info!("stopping: {} of {n} link queues written out", n - stuck);

        if let Some(t) = self.recorder.take() {
            let path = t.path().map_or(String::new(), |p| p.display().to_string());
            match t.finish() {
                Ok(()) => tracing::info!("stopping: {path} flushed and closed"),
                Err(e) => tracing::error!("stopping: {e}"),
            }
        }
        self.write_status(true);
        self.log_stats();
        tracing::info!("stopped; {} frames left unread", q.dropped);
    }
}

/// The event queues while the hub stops: emptied without being read.
struct Drain<'a> {
    /// The endpoint tasks' queue, unless it closed before the stop.
    rx: Option<&'a mut mpsc::Receiver<HubEvent>>,
    /// The board's queue, if it has its own.
    board_rx: Option<&'a mut mpsc::Receiver<HubEvent>>,
    /// When all waiting ends.
    deadline: Instant,
    /// Frames that arrived after the stop and were dropped.
    dropped: u64,
    /// Whether any endpoint still holds a sender (of each queue).
    open: (bool, bool),
}

impl Drain<'_> {
    /// Waits for `fut` until the deadline, meanwhile dropping what arrives on
    /// the queue, so no endpoint blocks on a full one; `None` when the
    /// deadline came first.
    async fn until<F: Future>(&mut self, fut: F) -> Option<F::Output> {
        tokio::pin!(fut);
        let mut batch = Vec::with_capacity(256);
        let mut board_batch = Vec::new();
        loop {
            tokio::select! {
                biased;
                out = &mut fut => return Some(out),
                n = recv_many_some(&mut self.rx, &mut batch), if self.open.0 => {
                    self.open.0 = n > 0;
                    self.dropped += batch
                        .drain(..)
                        .map(|e| e.frame_count() as u64)
                        .sum::<u64>();
                }
                n = recv_many_some(&mut self.board_rx, &mut board_batch), if self.open.1 => {
                    self.open.1 = n > 0;
                    self.dropped += board_batch
                        .drain(..)
                        .map(|e| e.frame_count() as u64)
                        .sum::<u64>();
                }
                _ = tokio::time::sleep_until(self.deadline) => return None,
            }
        }
    }
}

/// `recv_many` on an optional queue: 0 (closed) when there is none.
async fn recv_many_some(
    rx: &mut Option<&mut mpsc::Receiver<HubEvent>>,
    batch: &mut Vec<HubEvent>,
) -> usize {
    match rx {
        Some(rx) => rx.recv_many(batch, 256).await,
        None => 0,
    }
}
