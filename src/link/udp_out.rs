//! The send side of a UDP socket: datagrams queued by the hub frame by
//! frame, packed per peer, and sent once per batch of hub events.
//!
//! In: frames with their destination and link counters ([`UdpOut::push`]),
//! and the hub's flush after each batch. Out: datagrams on the socket;
//! frames sent and frames dropped (no room in the kernel's buffer, or a
//! destination refused) counted on their links.

use std::net::SocketAddr;
use std::os::fd::RawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use nix::errno::Errno;
use nix::libc;
use nix::sys::socket::{SockaddrLike, SockaddrStorage};

use super::udp_io::UdpSock;
use crate::link::LinkCounters;

/// Datagrams queued on a [`UdpOut`] before it flushes by itself.
pub const SEND_BATCH: usize = 256;

/// Longest datagram that frames are packed into: 1200 bytes, the size QUIC
/// assumes every path carries unfragmented (RFC 9000, 14), so a tether
/// behind a VPN or a PPP link never sees IP fragments. A frame (at most 280
/// bytes) is never split; one that does not fit starts a new datagram.
pub const MAX_PACKED_DATAGRAM_BYTES: usize = 1200;

/// One datagram waiting in a [`UdpOut`]: one frame, or several for the
/// same peer back to back.
struct Queued {
    start: usize,
    len: usize,
    frames: u64,
    to_raw: SockaddrStorage,
    /// Index of its link's counters in [`OutQueue::counters`].
    link: usize,
}

/// Bytes kept for each queued datagram: room for a packed datagram, and
/// more than the longest MAVLink frame (280 bytes), so one frame always fits.
const SLOT_BYTES: usize = MAX_PACKED_DATAGRAM_BYTES;

/// The datagrams of one socket waiting to be sent.
#[derive(Default)]
struct OutQueue {
    /// [`SLOT_BYTES`] for each datagram of `msgs`, in order; kept allocated
    /// from one flush to the next.
    bytes: Vec<u8>,
    msgs: Vec<Queued>,
    /// The counters of the links in `msgs`, each once (a batch usually
    /// holds one or two links).
    counters: Vec<Arc<LinkCounters>>,
    /// Each peer's datagram still open to more frames (an index in `msgs`).
    open: Vec<(SocketAddr, usize)>,
}

impl OutQueue {
    fn link_index(&mut self, counters: &Arc<LinkCounters>) -> usize {
        match self.counters.iter().rposition(|c| Arc::ptr_eq(c, counters)) {
            Some(i) => i,
            None => {
                self.counters.push(counters.clone());
                self.counters.len() - 1
            }
        }
    }

    /// Adds `bytes` to the open datagram for `to` if it has room; false if
    /// a new datagram is needed.
    fn pack(&mut self, to: SocketAddr, bytes: &[u8]) -> bool {
        let Some(&(_, i)) = self.open.iter().find(|(a, _)| *a == to) else {
            return false;
        };
        let m = &mut self.msgs[i];
        if m.len + bytes.len() > SLOT_BYTES {
            return false;
        }
        let at = m.start + m.len;
        self.bytes[at..at + bytes.len()].copy_from_slice(bytes);
        m.len += bytes.len();
        m.frames += 1;
        true
    }

    /// Queues a new datagram holding `bytes` (at most [`SLOT_BYTES`]).
    fn push_datagram(&mut self, to: SocketAddr, bytes: &[u8], link: usize, keep_open: bool) {
        let i = self.msgs.len();
        let start = i * SLOT_BYTES;
        if self.bytes.len() < start + SLOT_BYTES {
            self.bytes.resize(start + SLOT_BYTES, 0);
        }
        self.bytes[start..start + bytes.len()].copy_from_slice(bytes);
        self.msgs.push(Queued {
            start,
            len: bytes.len(),
            frames: 1,
            to_raw: SockaddrStorage::from(to),
            link,
        });
        if keep_open {
            match self.open.iter_mut().find(|(a, _)| *a == to) {
                Some(o) => o.1 = i,
                None => self.open.push((to, i)),
            }
        }
    }

    fn clear(&mut self) {
        self.msgs.clear();
        self.counters.clear();
        self.open.clear();
    }
}

/// A UDP socket's send side: datagrams queued by the hub, sent together
/// when the hub flushes (after each batch of events) or when
/// [`SEND_BATCH`] are waiting. A datagram the kernel has no room for is
/// dropped and counted on its link, so a slow peer never holds up the hub.
///
/// Packing: a frame for a peer joins that peer's last queued datagram
/// while it stays within [`MAX_PACKED_DATAGRAM_BYTES`] (the receiver's
/// MAVLink parser reads a datagram as a stream, as it does ArduPilot's), so
/// a batch broadcast to several peers still makes one datagram per peer;
/// each peer's frames keep their order. Nothing waits to be packed: only
/// frames of the same hub batch share a datagram. Each datagram costs the kernel a route lookup,
/// a buffer and a wake-up of the receiver, so under load this is most of
/// the cost of routing a frame.
pub struct UdpOut {
    sock: Arc<UdpSock>,
    /// Frames share datagrams (see above).
    pack: bool,
    /// Locked by the hub alone in practice (a short, uncontended lock).
    queue: Mutex<OutQueue>,
    /// Whether `queue` may hold datagrams: an empty flush (most links, most
    /// batches) reads this and takes no lock.
    queued: AtomicBool,
}

impl std::fmt::Debug for UdpOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UdpOut({:?})", self.sock.local_addr().ok())
    }
}

impl UdpOut {
    /// The send side of `sock`; frames share datagrams if `pack`.
    pub fn new(sock: Arc<UdpSock>, pack: bool) -> UdpOut {
        UdpOut {
            sock,
            pack,
            queue: Mutex::default(),
            queued: AtomicBool::new(false),
        }
    }

    /// Queues one datagram for `to`; counted on `counters` when it is sent
    /// or dropped.
    pub fn push(&self, to: SocketAddr, bytes: &[u8], counters: &Arc<LinkCounters>) {
        let Ok(mut q) = self.queue.lock() else {
            return;
        };
        if bytes.len() > SLOT_BYTES {
            // Not a MAVLink frame (those are at most 280 bytes).
            counters.drops.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.queued.store(true, Ordering::Release);
        if self.pack && q.pack(to, bytes) {
            return;
        }
        let link = q.link_index(counters);
        q.push_datagram(to, bytes, link, self.pack);
        if q.msgs.len() >= SEND_BATCH {
            self.send_all(&mut q);
        }
    }

    /// Sends everything queued.
    pub fn flush(&self) {
        if !self.queued.load(Ordering::Acquire) {
            return;
        }
        if let Ok(mut q) = self.queue.lock() {
            self.queued.store(false, Ordering::Release);
            if !q.msgs.is_empty() {
                self.send_all(&mut q);
            }
        }
    }

    fn send_all(&self, q: &mut OutQueue) {
        let fd = self.sock.raw_fd();
        let mut i = 0;
        // A stale error report (an ICMP port unreachable for an earlier
        // datagram, to a peer that has gone) fails one call before anything
        // is sent; it is about that datagram, so the same one is tried
        // again. Each report fails one call, and several peers that have
        // gone leave several: the count is per datagram, so a healthy
        // peer's frame is never dropped for another peer's reports.
        let mut retries = 0;
        while i < q.msgs.len() {
            let m = &q.msgs[i];
            match send_one(fd, &q.bytes[m.start..m.start + m.len], &m.to_raw) {
                Ok(()) => {
                    q.counters[m.link].sent_frames(m.frames, m.len);
                    i += 1;
                    retries = 0;
                }
                Err(Errno::ECONNREFUSED) if retries < STALE_REPORTS_MAX => retries += 1,
                // No room in the kernel's buffer: the rest is dropped.
                Err(Errno::EAGAIN) => break,
                // Refused for this destination alone (no route, too long):
                // that one is dropped, the rest go on.
                Err(_) => {
                    q.counters[m.link]
                        .drops
                        .fetch_add(m.frames, Ordering::Relaxed);
                    i += 1;
                }
            }
        }
        for m in &q.msgs[i..] {
            q.counters[m.link]
                .drops
                .fetch_add(m.frames, Ordering::Relaxed);
        }
        q.clear();
    }
}

/// Stale error reports one datagram's send may meet before it is dropped
/// (each report fails one call; a report that is about this datagram's own
/// destination keeps coming back, so there is a bound).
const STALE_REPORTS_MAX: u32 = 32;

/// One datagram, by `sendto`. Not `sendmmsg`: with frames packed there are
/// few datagrams per flush (one per peer, or per 1,200 bytes), and
/// `sendmmsg` calls `cond_resched()` after each datagram, where a receiver
/// it has just woken on the same CPU takes over before the call returns
/// (measured: 1,900 such preemptions a second at 20,000 frames/s through
/// one peer, and 650 with `sendto`, which returns first).
fn send_one(fd: RawFd, data: &[u8], to: &SockaddrStorage) -> Result<(), Errno> {
    // SAFETY: `data` and the address are live for the call; the kernel
    // only reads them.
    let n = unsafe {
        libc::sendto(
            fd,
            data.as_ptr().cast(),
            data.len(),
            libc::MSG_DONTWAIT,
            to.as_ptr(),
            to.len(),
        )
    };
    Errno::result(n).map(|_| ())
}
