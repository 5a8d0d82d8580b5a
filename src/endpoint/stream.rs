//! One link over a byte stream (a TCP connection or a serial port): read,
//! split into frames, hand to the hub; write what the hub queues.
//!
//! In: bytes, as many as the stream has at each wakeup (up to
//! [`READ_BYTES`]); each read's frames go to the hub as one
//! [`HubEvent::Frames`]. Out: the frames the hub queues on the link, written
//! together while more are waiting.

use std::sync::Arc;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::sync::mpsc;

use crate::link::{new_link_id, HubEvent, HubTx, LinkConfig, LinkCounters, LinkTx, LINK_QUEUE};
use crate::mav::Splitter;

/// Bytes taken per read: what a 115200-baud line brings in 1.4 s, what a
/// loopback TCP flood brings in a few hundred frames.
pub const READ_BYTES: usize = 16 * 1024;

/// Runs a link until the stream ends or fails; the hub is told it went down.
pub async fn run_stream<S>(
    stream: S,
    name: String,
    cfg: LinkConfig,
    hub: &HubTx,
) -> std::io::Result<()>
where
    S: AsyncRead + AsyncWrite + Send,
{
    let id = new_link_id();
    let counters = Arc::new(LinkCounters::default());
    let (tx, mut rx) = mpsc::channel(LINK_QUEUE);
    if hub
        .send(HubEvent::LinkUp {
            id,
            name,
            cfg,
            tx: LinkTx::Queue(tx),
            counters: counters.clone(),
        })
        .await
        .is_err()
    {
        return Ok(());
    }
    let (mut r, mut w) = tokio::io::split(stream);
    // Reading and writing run side by side: a write that waits for room (a
    // slow serial line, a board that does not read) never stops the board's
    // samples from coming in.
    let reading = async {
        let mut splitter = Splitter::new();
        let mut buf = vec![0u8; READ_BYTES];
        loop {
            match r.read(&mut buf).await {
                Ok(0) => return Ok(()),
                Ok(n) => {
                    let before = splitter.stats;
                    let mut frames = Vec::new();
                    splitter.push(&buf[..n], |f| frames.push(f));
                    counters.add_split(before, splitter.stats, n);
                    if !frames.is_empty()
                        && hub.send(HubEvent::Frames { id, frames }).await.is_err()
                    {
                        return Ok(());
                    }
                }
                Err(e) => return Err(e),
            }
        }
    };
    let writing = async {
        let mut out = Vec::with_capacity(8192);
        while let Some(f) = rx.recv().await {
            // One write for everything queued: fewer syscalls on a serial
            // line that carries telemetry as well.
            out.clear();
            out.extend_from_slice(f.bytes());
            counters.sent(f.bytes().len());
            while out.len() < 4096 {
                match rx.try_recv() {
                    Ok(g) => {
                        out.extend_from_slice(g.bytes());
                        counters.sent(g.bytes().len());
                    }
                    Err(_) => break,
                }
            }
            w.write_all(&out).await?;
        }
        // The hub let go (the daemon is stopping): everything it queued is
        // written; see it out of our buffers too.
        w.flush().await
    };
    let result = tokio::select! {
        r = reading => r,
        w = writing => w,
    };
    let _ = hub.send(HubEvent::LinkDown { id }).await;
    result
}
