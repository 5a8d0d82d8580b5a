//! Batched UDP I/O under the UDP endpoints: many datagrams per system call
//! each way (`recvmmsg`, `sendmmsg`), socket buffers sized for bursts, and
//! the kernel's reports of peers it found unreachable.
//!
//! In: a bound tokio socket. Out: batches of received datagrams with their
//! source addresses ([`RecvBatch`]); a send queue per socket ([`UdpOut`])
//! that the hub fills frame by frame and flushes once per batch of events;
//! the destinations the kernel reported unreachable ([`recv_errors`]).
//!
//! Unreachable peers: an unconnected UDP socket hears of an ICMP "port
//! unreachable" only with `IP_RECVERR` set, through its error queue
//! (`MSG_ERRQUEUE`), which names the original destination. We use that on
//! the one socket of each endpoint rather than a connected socket per peer:
//! one socket keeps one receive buffer and one `recvmmsg` for every peer,
//! and a peer needs no socket of its own (a UDP server has up to 64).
//! Each peer's [`Reach`] is marked when the kernel reports it, and from
//! then on frames for it are dropped before any system call.

use std::net::SocketAddr;
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::sys::socket::{
    recvmmsg, recvmsg, sendmmsg, setsockopt, sockopt, MsgFlags, MultiHeaders, SockaddrStorage,
};
use std::io::{IoSlice, IoSliceMut};
use tokio::io::Interest;
use tokio::net::UdpSocket;

use crate::link::LinkCounters;

/// Datagrams taken per `recvmmsg`.
pub const RECV_BATCH: usize = 32;

/// Largest datagram read whole; a longer one is truncated and counted as
/// garbage (MAVLink over UDP stays under the 1500-byte MTU in practice).
pub const MAX_DATAGRAM_BYTES: usize = 8192;

/// Receive and send buffer asked of the kernel for each UDP socket: about
/// 20 ms of a 200,000 frames/s flood in the kernel's accounting (each small
/// datagram costs it about 1 KiB), so a scheduling gap does not overflow it.
/// The kernel grants at most `net.core.rmem_max`/`wmem_max`; the granted
/// value is logged.
pub const SOCKET_BUFFER_BYTES: usize = 4 << 20;

/// Datagrams queued on a [`UdpOut`] before it flushes by itself.
pub const SEND_BATCH: usize = 256;

/// Sizes the socket's buffers and asks for error reports (`IP_RECVERR`);
/// logs at info what the kernel granted. Failures are logged, not fatal:
/// the socket still works with the kernel's defaults.
pub fn prepare(sock: &UdpSocket, name: &str) {
    let fd = sock;
    let want = SOCKET_BUFFER_BYTES;
    if let Err(e) = setsockopt(fd, sockopt::RcvBuf, &want) {
        tracing::warn!("{name}: SO_RCVBUF {want}: {e}");
    }
    if let Err(e) = setsockopt(fd, sockopt::SndBuf, &want) {
        tracing::warn!("{name}: SO_SNDBUF {want}: {e}");
    }
    let rcv = nix::sys::socket::getsockopt(fd, sockopt::RcvBuf).unwrap_or(0);
    let snd = nix::sys::socket::getsockopt(fd, sockopt::SndBuf).unwrap_or(0);
    tracing::info!(
        "{name}: receive buffer {rcv} bytes, send buffer {snd} bytes (asked {want}; the kernel caps at net.core.rmem_max/wmem_max and counts double)"
    );
    let v6 = sock.local_addr().map(|a| a.is_ipv6()).unwrap_or(false);
    let r = if v6 {
        setsockopt(fd, sockopt::Ipv6RecvErr, &true)
    } else {
        setsockopt(fd, sockopt::Ipv4RecvErr, &true)
    };
    if let Err(e) = r {
        tracing::warn!("{name}: IP_RECVERR: {e}; unreachable peers are found by silence only");
    }
}

fn to_std(a: &SockaddrStorage) -> Option<SocketAddr> {
    if let Some(v4) = a.as_sockaddr_in() {
        return Some(SocketAddr::V4((*v4).into()));
    }
    a.as_sockaddr_in6().map(|v6| SocketAddr::V6((*v6).into()))
}

/// One `recvmmsg`'s datagrams.
pub struct RecvBatch {
    /// `RECV_BATCH` slots of `MAX_DATAGRAM_BYTES`.
    bufs: Vec<u8>,
    /// Length, source and whether truncated, of each datagram received.
    got: Vec<(usize, SocketAddr, bool)>,
}

impl Default for RecvBatch {
    fn default() -> Self {
        RecvBatch {
            bufs: vec![0u8; RECV_BATCH * MAX_DATAGRAM_BYTES],
            got: Vec::with_capacity(RECV_BATCH),
        }
    }
}

impl RecvBatch {
    /// Waits until the socket has datagrams or error reports; `Ok(true)`
    /// when there are error reports to read with [`recv_errors`].
    pub async fn wait(sock: &UdpSocket) -> std::io::Result<bool> {
        let r = sock.ready(Interest::READABLE | Interest::ERROR).await?;
        Ok(r.is_error())
    }

    /// Takes up to [`RECV_BATCH`] datagrams without waiting: `Ok(0)` when
    /// there are none. A pending error report (`ECONNREFUSED` from an ICMP
    /// that arrived since the last call) is returned as the error.
    pub fn recv(&mut self, sock: &UdpSocket) -> std::io::Result<usize> {
        self.got.clear();
        let fd = sock.as_raw_fd();
        let got = &mut self.got;
        let bufs = &mut self.bufs;
        let r = sock.try_io(Interest::READABLE, || {
            // The headers hold raw pointers (not Send), so they live only
            // for this call, never across an await.
            let mut hdrs = MultiHeaders::<SockaddrStorage>::preallocate(RECV_BATCH, None);
            let mut iovs: Vec<[IoSliceMut<'_>; 1]> = bufs
                .chunks_mut(MAX_DATAGRAM_BYTES)
                .map(|c| [IoSliceMut::new(c)])
                .collect();
            let res = recvmmsg(fd, &mut hdrs, iovs.iter_mut(), MsgFlags::MSG_DONTWAIT, None)
                .map_err(std::io::Error::from)?;
            for m in res {
                let Some(from) = m.address.as_ref().and_then(to_std) else {
                    continue;
                };
                let trunc = m.flags.contains(MsgFlags::MSG_TRUNC);
                got.push((m.bytes.min(MAX_DATAGRAM_BYTES), from, trunc));
            }
            Ok(())
        });
        match r {
            Ok(()) => Ok(self.got.len()),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Ok(0),
            Err(e) => Err(e),
        }
    }

    /// The datagrams of the last [`RecvBatch::recv`]: source, bytes, and
    /// whether the datagram was longer than [`MAX_DATAGRAM_BYTES`].
    pub fn iter(&self) -> impl Iterator<Item = (SocketAddr, &[u8], bool)> {
        self.got.iter().enumerate().map(|(i, &(n, from, trunc))| {
            let start = i * MAX_DATAGRAM_BYTES;
            (from, &self.bufs[start..start + n], trunc)
        })
    }
}

/// Reads the socket's error queue without waiting: the destinations the
/// kernel reported, with the error (`ECONNREFUSED` for an ICMP port
/// unreachable, `EHOSTUNREACH`, `ENETUNREACH`).
pub fn recv_errors(sock: &UdpSocket, out: &mut Vec<(SocketAddr, Errno)>) {
    let fd = sock.as_raw_fd();
    loop {
        let r = sock.try_io(Interest::ERROR, || {
            let mut data = [0u8; 64];
            let mut iov = [IoSliceMut::new(&mut data)];
            let mut cmsg = nix::cmsg_space!(nix::libc::sock_extended_err, nix::libc::sockaddr_in6);
            let m = recvmsg::<SockaddrStorage>(
                fd,
                &mut iov,
                Some(&mut cmsg),
                MsgFlags::MSG_ERRQUEUE | MsgFlags::MSG_DONTWAIT,
            )
            .map_err(std::io::Error::from)?;
            let to = m.address.as_ref().and_then(to_std);
            let mut errno = None;
            if let Ok(cmsgs) = m.cmsgs() {
                for c in cmsgs {
                    use nix::sys::socket::ControlMessageOwned as C;
                    if let C::Ipv4RecvErr(e, _) | C::Ipv6RecvErr(e, _) = c {
                        errno = Some(Errno::from_raw(e.ee_errno as i32));
                    }
                }
            }
            Ok(to.zip(errno))
        });
        match r {
            Ok(Some(x)) => out.push(x),
            Ok(None) => {}
            Err(_) => return,
        }
    }
}

/// Milliseconds since the first call: the clock of [`Reach`].
fn now_ms() -> u64 {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    EPOCH.get_or_init(Instant::now).elapsed().as_millis() as u64 + 1
}

/// Whether a UDP destination is worth a system call: set when the kernel
/// reported it unreachable, read by the hub before every send (one atomic
/// load while it is reachable).
#[derive(Debug, Default)]
pub struct Reach {
    /// Until when (ms of [`now_ms`]) frames for it are dropped unsent; 0
    /// while reachable, `u64::MAX` for a peer that is gone for good.
    quiet_until_ms: AtomicU64,
}

impl Reach {
    /// Frames for it are dropped from now on.
    pub fn gone(&self) {
        self.quiet_until_ms.store(u64::MAX, Ordering::Relaxed);
    }

    /// It is back: frames for it go out again.
    pub fn back(&self) {
        self.quiet_until_ms.store(0, Ordering::Relaxed);
    }

    /// Frames for it are dropped for `d`, then tried again.
    pub fn quiet_for(&self, d: Duration) {
        let until = now_ms() + d.as_millis() as u64;
        self.quiet_until_ms.store(until, Ordering::Relaxed);
    }

    /// Whether frames for it are to be dropped now.
    pub fn is_quiet(&self) -> bool {
        match self.quiet_until_ms.load(Ordering::Relaxed) {
            0 => false,
            u64::MAX => true,
            until => now_ms() < until,
        }
    }
}

/// One datagram waiting in a [`UdpOut`].
struct Queued {
    start: usize,
    len: usize,
    to: SocketAddr,
    counters: Arc<LinkCounters>,
}

/// The datagrams of one socket waiting to be sent.
#[derive(Default)]
struct OutQueue {
    bytes: Vec<u8>,
    msgs: Vec<Queued>,
}

/// A UDP socket's send side: datagrams queued by the hub, sent together by
/// one `sendmmsg` when the hub flushes (after each batch of events) or when
/// [`SEND_BATCH`] are waiting. A datagram the kernel has no room for is
/// dropped and counted on its link, so a slow peer never holds up the hub.
pub struct UdpOut {
    sock: Arc<UdpSocket>,
    /// Locked by the hub alone in practice (a short, uncontended lock).
    queue: Mutex<OutQueue>,
}

impl std::fmt::Debug for UdpOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UdpOut({:?})", self.sock.local_addr().ok())
    }
}

impl UdpOut {
    pub fn new(sock: Arc<UdpSocket>) -> UdpOut {
        UdpOut {
            sock,
            queue: Mutex::default(),
        }
    }

    /// Queues one datagram for `to`; counted on `counters` when it is sent
    /// or dropped.
    pub fn push(&self, to: SocketAddr, bytes: &[u8], counters: &Arc<LinkCounters>) {
        let Ok(mut q) = self.queue.lock() else {
            return;
        };
        let start = q.bytes.len();
        q.bytes.extend_from_slice(bytes);
        q.msgs.push(Queued {
            start,
            len: bytes.len(),
            to,
            counters: counters.clone(),
        });
        if q.msgs.len() >= SEND_BATCH {
            self.send_all(&mut q);
        }
    }

    /// Sends everything queued.
    pub fn flush(&self) {
        if let Ok(mut q) = self.queue.lock() {
            if !q.msgs.is_empty() {
                self.send_all(&mut q);
            }
        }
    }

    fn send_all(&self, q: &mut OutQueue) {
        let fd = self.sock.as_raw_fd();
        let slices: Vec<[IoSlice<'_>; 1]> = q
            .msgs
            .iter()
            .map(|m| [IoSlice::new(&q.bytes[m.start..m.start + m.len])])
            .collect();
        let addrs: Vec<Option<SockaddrStorage>> = q
            .msgs
            .iter()
            .map(|m| Some(SockaddrStorage::from(m.to)))
            .collect();
        let mut i = 0;
        // A stale error report may fail one call before anything is sent;
        // it is about an earlier datagram, so the same one is tried again.
        let mut retries = 0;
        while i < q.msgs.len() {
            let mut hdrs = MultiHeaders::<SockaddrStorage>::preallocate(q.msgs.len() - i, None);
            let r = sendmmsg(
                fd,
                &mut hdrs,
                slices[i..].iter(),
                &addrs[i..],
                [],
                MsgFlags::MSG_DONTWAIT,
            )
            .map(|res| res.count());
            match r {
                Ok(n) if n > 0 => {
                    for m in &q.msgs[i..i + n] {
                        m.counters.sent(m.len);
                    }
                    i += n;
                }
                Err(Errno::ECONNREFUSED) if retries < 4 => retries += 1,
                // No room in the kernel's buffer: the rest is dropped.
                Ok(_) | Err(Errno::EAGAIN) => break,
                // Refused for this destination alone (no route, too long):
                // that one is dropped, the rest go on.
                Err(_) => {
                    q.msgs[i].counters.drops.fetch_add(1, Ordering::Relaxed);
                    i += 1;
                }
            }
        }
        for m in &q.msgs[i..] {
            m.counters.drops.fetch_add(1, Ordering::Relaxed);
        }
        drop(slices);
        q.msgs.clear();
        q.bytes.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reach_goes_quiet_and_comes_back() {
        let r = Reach::default();
        assert!(!r.is_quiet());
        r.quiet_for(Duration::from_millis(30));
        assert!(r.is_quiet());
        std::thread::sleep(Duration::from_millis(40));
        assert!(!r.is_quiet());
        r.gone();
        assert!(r.is_quiet());
        r.back();
        assert!(!r.is_quiet());
    }

    #[tokio::test]
    async fn batches_go_out_and_come_in_and_dead_peers_are_reported() {
        let a = Arc::new(UdpSocket::bind("127.0.0.1:0").await.unwrap());
        let b = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        prepare(&a, "a");
        prepare(&b, "b");
        let to = b.local_addr().unwrap();
        let out = UdpOut::new(a.clone());
        let c = Arc::new(LinkCounters::default());
        for i in 0..100u8 {
            out.push(to, &[i; 20], &c);
        }
        out.flush();
        assert_eq!(c.frames_out.load(Ordering::Relaxed), 100);
        let mut batch = RecvBatch::default();
        let mut seen = Vec::new();
        while seen.len() < 100 {
            RecvBatch::wait(&b).await.unwrap();
            batch.recv(&b).unwrap();
            seen.extend(batch.iter().map(|(from, d, _)| {
                assert_eq!(from, a.local_addr().unwrap());
                d[0]
            }));
        }
        assert_eq!(seen, (0..100).collect::<Vec<u8>>());
        // Nobody listens there any more: the kernel says so.
        drop(b);
        out.push(to, b"hello", &c);
        out.flush();
        let mut errs = Vec::new();
        for _ in 0..100 {
            recv_errors(&a, &mut errs);
            if !errs.is_empty() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        assert_eq!(errs, vec![(to, Errno::ECONNREFUSED)]);
    }
}
