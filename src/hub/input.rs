//! Ground-station input: where the hub's ground-station frames come from.
//!
//! In: the UDP endpoints the hub reads itself (their sockets are polled in
//! the hub's own future: no task, no queue and no second wake-up between a
//! datagram and the router) and the queue of the endpoint tasks (TCP,
//! serial, Unix sockets). Out: one batch of [`HubEvent`]s of at most
//! [`BATCH_FRAMES`] frames, taken from every source that is ready, the
//! first source turning at each batch so that no source starves another.

use std::task::Poll;
use std::time::Instant;

use tokio::sync::mpsc;

use super::batch::fill_batch;
use super::wake::Wakers;
use super::BATCH_FRAMES;
use crate::endpoint::UdpEndpoint;
use crate::link::{FramePool, HubEvent};

/// The hub's ground-station sources.
pub(super) struct GcsInput {
    /// The endpoint tasks' queue, while a sender is left.
    rx: Option<mpsc::Receiver<HubEvent>>,
    udp: Vec<UdpEndpoint>,
    /// The source polled first next time (`udp.len()` is the queue).
    first: usize,
    /// When the last batch was read, if a UDP endpoint read the clock.
    read_at: Option<Instant>,
}

impl GcsInput {
    pub(super) fn new(rx: mpsc::Receiver<HubEvent>, udp: Vec<UdpEndpoint>) -> GcsInput {
        GcsInput {
            rx: Some(rx),
            udp,
            first: 0,
            read_at: None,
        }
    }

    /// How many sources it polls (for [`Wakers::new`]).
    pub(super) fn sources(&self) -> usize {
        self.udp.len() + 1
    }

    /// Whether any source can still bring frames.
    pub(super) fn is_open(&self) -> bool {
        self.rx.is_some() || !self.udp.is_empty()
    }

    /// The endpoint tasks' queue, for the clean stop to drain.
    pub(super) fn into_queue(self) -> Option<mpsc::Receiver<HubEvent>> {
        self.rx
    }

    /// Waits until a source has something, then fills `batch` from each
    /// ready source in turn (UDP frames in lists from `pool`). `Ready` also
    /// when a source closed (the batch may then be empty), so that the hub
    /// sees [`GcsInput::is_open`] change. Source `i` (the UDP endpoints,
    /// then the queue) is polled through `wake`'s source `base + i`, and
    /// only when it is due.
    pub(super) fn poll_batch(
        &mut self,
        wake: &mut Wakers,
        base: usize,
        batch: &mut Vec<HubEvent>,
        pool: &mut FramePool,
    ) -> Poll<()> {
        let sources = self.udp.len() + 1;
        let start = self.first % sources;
        self.first = start + 1;
        let mut frames = 0;
        let mut changed = false;
        self.read_at = None;
        for k in 0..sources {
            if frames >= BATCH_FRAMES {
                break;
            }
            let i = (start + k) % sources;
            if i < self.udp.len() {
                let before = batch.len();
                let (udp, clock) = (&mut self.udp[i], &mut self.read_at);
                match wake.poll(base + i, |cx| udp.poll_read(cx, clock, batch, pool)) {
                    Poll::Ready(Ok(())) => {
                        changed = true;
                        frames += batch[before..]
                            .iter()
                            .map(HubEvent::frame_count)
                            .sum::<usize>();
                    }
                    Poll::Ready(Err(e)) => {
                        tracing::error!("{}: {e}; endpoint stopped", self.udp[i].name());
                        self.udp.remove(i);
                        // The sources after it moved down one: each is
                        // polled with its new waker, and the turn starts
                        // afresh.
                        wake.all_due();
                        return Poll::Ready(());
                    }
                    Poll::Pending => {}
                }
            } else if let Some(rx) = self.rx.as_mut() {
                match wake.poll(base + i, |cx| rx.poll_recv(cx)) {
                    Poll::Ready(Some(ev)) => {
                        changed = true;
                        frames = fill_batch(ev, rx, batch, frames);
                    }
                    Poll::Ready(None) => {
                        self.rx = None;
                        changed = true;
                    }
                    Poll::Pending => {}
                }
            }
        }
        if changed {
            Poll::Ready(())
        } else {
            Poll::Pending
        }
    }

    /// When the batch of the last [`GcsInput::poll_batch`] was read, if a
    /// UDP endpoint had to know (the hub's time for that batch).
    pub(super) fn read_at(&self) -> Option<Instant> {
        self.read_at
    }

    /// When the next UDP server's look for silent peers is due.
    pub(super) fn next_sweep(&self) -> Option<Instant> {
        self.udp.iter().filter_map(UdpEndpoint::next_sweep).min()
    }

    /// Lets the UDP servers forget silent peers (LinkDowns into `batch`).
    pub(super) fn sweep(&mut self, now: Instant, batch: &mut Vec<HubEvent>) {
        for u in &mut self.udp {
            u.sweep(now, batch);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::endpoint::udp_io::UdpSock;
    use crate::link::{LinkId, Role};
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};
    use std::time::Duration;

    /// Frames per link in `batch`, LinkUps left out.
    fn frames_by_link(batch: &[HubEvent]) -> Vec<(LinkId, usize)> {
        batch
            .iter()
            .filter_map(|ev| match ev {
                HubEvent::Frames { id, frames } => Some((*id, frames.len())),
                _ => None,
            })
            .collect()
    }

    async fn next_batch(
        input: &mut GcsInput,
        wake: &mut Wakers,
        batch: &mut Vec<HubEvent>,
        pool: &mut FramePool,
    ) {
        std::future::poll_fn(|cx| {
            wake.begin(cx);
            input.poll_batch(wake, 0, batch, pool)
        })
        .await
    }

    #[tokio::test]
    async fn one_batch_takes_from_every_ready_source_and_the_queue_closing_is_seen() {
        let any = "127.0.0.1:0".parse().unwrap();
        let servers: Vec<UdpEndpoint> = (0..2)
            .map(|i| {
                let sock = UdpSock::bind(any, &format!("test {i}")).unwrap();
                UdpEndpoint::server(sock, Duration::from_secs(30), Role::Gcs.into())
            })
            .collect();
        let addrs: Vec<_> = servers.iter().map(|s| s.local_addr().unwrap()).collect();
        let (tx, rx) = mpsc::channel(8);
        let mut input = GcsInput::new(rx, servers);
        let hb = Encoder::new(255, 190).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        let peer = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        for a in &addrs {
            for _ in 0..3 {
                peer.send_to(hb.bytes(), a).unwrap();
            }
        }
        tx.send(HubEvent::Frame {
            id: 7,
            frame: hb.clone(),
        })
        .await
        .unwrap();
        // Loopback delivers at once, but give the runtime its turn to see it.
        tokio::time::sleep(Duration::from_millis(50)).await;
        let (mut batch, mut pool) = (Vec::new(), FramePool::default());
        let mut wake = Wakers::new(input.sources());
        next_batch(&mut input, &mut wake, &mut batch, &mut pool).await;
        let ups = batch
            .iter()
            .filter(|ev| matches!(ev, HubEvent::LinkUp { .. }))
            .count();
        assert_eq!(ups, 2, "each server met its peer");
        let per_link = frames_by_link(&batch);
        assert_eq!(per_link.len(), 2, "both servers read: {per_link:?}");
        assert!(per_link.iter().all(|(_, n)| *n == 3), "{per_link:?}");
        assert!(
            batch
                .iter()
                .any(|ev| matches!(ev, HubEvent::Frame { id: 7, .. })),
            "the queue was read in the same batch"
        );
        drop(tx);
        batch.clear();
        next_batch(&mut input, &mut wake, &mut batch, &mut pool).await;
        assert!(input.is_open(), "the UDP servers are still there");
        assert!(input.into_queue().is_none(), "the closed queue was let go");
    }
}
