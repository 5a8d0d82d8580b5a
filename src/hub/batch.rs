//! One batch of hub events: taken from a queue up to [`BATCH_FRAMES`]
//! frames, then handled with the board's frames first.
//!
//! In: the events queued since the hub last woke. Out: frames queued on
//! their links and flushed (UDP datagrams packed per peer), the vehicle's
//! answers among them.

use std::time::Instant;

use tokio::sync::mpsc;

use super::{Hub, BATCH_FRAMES};
use crate::link::{HubEvent, LinkId, Role};

/// Moves `first` and what else is queued into `batch`, which holds `frames`
/// frames already, until it holds [`BATCH_FRAMES`] or the queue is empty;
/// returns how many frames it holds then (an event without frames counts
/// as one).
pub(super) fn fill_batch(
    first: HubEvent,
    rx: &mut mpsc::Receiver<HubEvent>,
    batch: &mut Vec<HubEvent>,
    mut frames: usize,
) -> usize {
    let mut next = Some(first);
    while let Some(ev) = next {
        frames += ev.frame_count().max(1);
        batch.push(ev);
        next = if frames < BATCH_FRAMES {
            rx.try_recv().ok()
        } else {
            None
        };
    }
    frames
}

impl Hub {
    /// Handles a batch of events with the board's frames first, so that a
    /// flood from ground stations does not delay a control cycle: links
    /// coming up and the board's frames, then the vehicle's answers go out
    /// (UDP links' queues flushed), then ground-station frames, then links
    /// going down (so that nothing a link sent just before it closed is
    /// lost), then everything queued on UDP links goes out. Order within a
    /// link is kept.
    ///
    /// `read_at` is when the batch was read, if known (else the clock is
    /// read here): the vehicle's time for its frames.
    pub(super) fn on_batch(&mut self, batch: &mut Vec<HubEvent>, read_at: Option<Instant>) {
        let is_board = |hub: &Hub, id: LinkId| {
            hub.links
                .iter()
                .any(|l| l.id == id && l.role == Role::Board)
        };
        self.batch_now_us = Some(self.us_at(read_at.unwrap_or_else(Instant::now)));
        // Ground-station frames wait only when the batch has board frames
        // to go first; under a ground-station flood alone they are handled
        // in order, without moving the events again.
        let board_first = batch.iter().any(|ev| match ev {
            HubEvent::Frame { id, .. } | HubEvent::Frames { id, .. } => is_board(self, *id),
            _ => false,
        });
        let mut later = std::mem::take(&mut self.deferred);
        let mut downs = Vec::new();
        for ev in batch.drain(..) {
            match ev {
                HubEvent::Frame { id, .. } | HubEvent::Frames { id, .. }
                    if board_first && !is_board(self, id) =>
                {
                    later.push(ev)
                }
                HubEvent::LinkDown { .. } => downs.push(ev),
                ev => self.on_event(ev),
            }
        }
        if !later.is_empty() || !downs.is_empty() {
            // What the board's frames (and those of links now closing) made
            // goes out before the rest.
            self.flush_vehicle();
            self.flush_links();
        }
        for ev in later.drain(..).chain(downs) {
            self.on_event(ev);
        }
        self.flush_vehicle();
        self.flush_links();
        if let Some(r) = self.recorder.as_mut() {
            r.end_batch();
        }
        self.deferred = later;
        self.batch_now_us = None;
    }
}
