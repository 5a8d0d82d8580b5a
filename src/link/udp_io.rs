//! Batched UDP I/O under the UDP endpoints and the hub's UDP sends (kept
//! with the links, below both): many datagrams per system call in
//! (`recvmmsg`), socket buffers sized for bursts, and the kernel's reports
//! of peers it found unreachable.
//!
//! In: an address to bind ([`UdpSock`]). Out: batches of received
//! datagrams with their source addresses ([`RecvBatch`]) and the
//! destinations the kernel reported unreachable ([`recv_errors`]); the send
//! side, a queue per socket that the hub fills frame by frame and flushes
//! once per batch of events, is `udp_out.rs` ([`UdpOut`](super::UdpOut)).
//!
//! Unreachable peers: an unconnected UDP socket hears of an ICMP "port
//! unreachable" only with `IP_RECVERR` set, through its error queue
//! (`MSG_ERRQUEUE`), which names the original destination. We use that on
//! the one socket of each endpoint rather than a connected socket per peer:
//! one socket keeps one receive buffer and one `recvmmsg` for every peer,
//! and a peer needs no socket of its own (a UDP server has up to 64).
//! Each peer's [`Reach`] is marked when the kernel reports it, and from
//! then on frames for it are dropped before any system call.

use std::io::{self, IoSliceMut};
use std::mem::{size_of, MaybeUninit};
use std::net::SocketAddr;
use std::os::fd::{AsFd, AsRawFd, RawFd};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::task::{ready, Context, Poll};
use std::time::{Duration, Instant};

use nix::errno::Errno;
use nix::libc;
use nix::sys::socket::{recvmsg, setsockopt, sockopt, MsgFlags, SockaddrLike, SockaddrStorage};
use tokio::io::unix::AsyncFd;
use tokio::io::Interest;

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

/// A bound, non-blocking UDP socket registered with the runtime for reads
/// and error reports only. Unlike `tokio::net::UdpSocket`, which also
/// registers for writability, it is not woken each time the kernel frees
/// room in its send buffer, which happens after every datagram sent: the
/// hub sends without waiting (a datagram with no room is dropped), so those
/// wake-ups would only cost a spare turn of the event loop per batch.
pub struct UdpSock {
    fd: AsyncFd<std::net::UdpSocket>,
}

impl std::fmt::Debug for UdpSock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UdpSock({:?})", self.local_addr().ok())
    }
}

impl UdpSock {
    /// Binds `addr`, sizes the buffers and asks for error reports
    /// ([`prepare`], logged under `name`). Must run inside the runtime.
    pub fn bind(addr: SocketAddr, name: &str) -> io::Result<UdpSock> {
        let sock = std::net::UdpSocket::bind(addr)?;
        sock.set_nonblocking(true)?;
        prepare(&sock, name);
        // SAFETY: the AsyncFd owns the socket, so its descriptor stays open
        // and names the same socket until the AsyncFd (and the socket with
        // it) is dropped.
        // Error reports raise EPOLLPRI (`SO_SELECT_ERR_QUEUE`, set in
        // [`prepare`]), which the runtime counts as readable: one readiness
        // covers datagrams and reports.
        let fd = unsafe {
            AsyncFd::register_with_interest(sock, Interest::READABLE | Interest::PRIORITY)?
        };
        Ok(UdpSock { fd })
    }

    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.fd.get_ref().local_addr()
    }

    pub(super) fn raw_fd(&self) -> RawFd {
        self.fd.get_ref().as_raw_fd()
    }
}

/// Sizes the socket's buffers and asks for error reports (`IP_RECVERR`);
/// logs at info what the kernel granted. Failures are logged, not fatal:
/// the socket still works with the kernel's defaults.
pub fn prepare(sock: &impl AsFd, name: &str) {
    let fd = sock.as_fd();
    let want = SOCKET_BUFFER_BYTES;
    if let Err(e) = setsockopt(&fd, sockopt::RcvBuf, &want) {
        tracing::warn!("{name}: SO_RCVBUF {want}: {e}");
    }
    if let Err(e) = setsockopt(&fd, sockopt::SndBuf, &want) {
        tracing::warn!("{name}: SO_SNDBUF {want}: {e}");
    }
    let rcv = nix::sys::socket::getsockopt(&fd, sockopt::RcvBuf).unwrap_or(0);
    let snd = nix::sys::socket::getsockopt(&fd, sockopt::SndBuf).unwrap_or(0);
    tracing::info!(
        "{name}: receive buffer {rcv} bytes, send buffer {snd} bytes (asked {want}; the kernel caps at net.core.rmem_max/wmem_max and counts double)"
    );
    let v6 = nix::sys::socket::getsockname::<SockaddrStorage>(fd.as_raw_fd())
        .map(|a| a.family() == Some(nix::sys::socket::AddressFamily::Inet6))
        .unwrap_or(false);
    let r = if v6 {
        setsockopt(&fd, sockopt::Ipv6RecvErr, &true)
    } else {
        setsockopt(&fd, sockopt::Ipv4RecvErr, &true)
    };
    if let Err(e) = r {
        tracing::warn!("{name}: IP_RECVERR: {e}; unreachable peers are found by silence only");
    }
    if let Err(e) = select_err_queue(fd.as_raw_fd()) {
        tracing::warn!("{name}: SO_SELECT_ERR_QUEUE: {e}; unreachable peers are found when a datagram comes in, or by silence");
    }
}

/// Asks the kernel to signal a report in the error queue as EPOLLPRI as
/// well as EPOLLERR, so that a reader waiting for readability is woken by it.
fn select_err_queue(fd: RawFd) -> io::Result<()> {
    let on: libc::c_int = 1;
    // SAFETY: `on` is a live c_int and the length passed is its size; the
    // kernel only reads it.
    let r = unsafe {
        libc::setsockopt(
            fd,
            libc::SOL_SOCKET,
            libc::SO_SELECT_ERR_QUEUE,
            (&on as *const libc::c_int).cast(),
            size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

fn to_std(a: &SockaddrStorage) -> Option<SocketAddr> {
    if let Some(v4) = a.as_sockaddr_in() {
        return Some(SocketAddr::V4((*v4).into()));
    }
    a.as_sockaddr_in6().map(|v6| SocketAddr::V6((*v6).into()))
}

/// One `recvmmsg`'s datagrams, and the headers the kernel fills, set up
/// once: each header points at its own slot of `bufs`, its own iovec and
/// its own address slot.
pub struct RecvBatch {
    /// `RECV_BATCH` slots of `MAX_DATAGRAM_BYTES` (never resized: the
    /// headers point into it).
    bufs: Vec<u8>,
    /// Slot, length, source and whether truncated, of each datagram
    /// received.
    got: Vec<(usize, usize, SocketAddr, bool)>,
    hdrs: Box<[libc::mmsghdr; RECV_BATCH]>,
    /// Read by the kernel through `hdrs` only.
    _iovs: Box<[libc::iovec; RECV_BATCH]>,
    addrs: Box<[MaybeUninit<libc::sockaddr_storage>; RECV_BATCH]>,
    /// Headers the last call filled in (their `msg_namelen` to reset).
    written: usize,
}

// SAFETY: the raw pointers in `hdrs` and `iovs` point only into the batch's
// own heap allocations (`bufs`, `iovs`, `addrs`), which move with it; they
// are written through only by `recv_mmsg`, which takes `&mut self`, so a
// shared `&RecvBatch` (reading the datagrams) never races with the kernel.
unsafe impl Send for RecvBatch {}
unsafe impl Sync for RecvBatch {}

impl Default for RecvBatch {
    fn default() -> Self {
        let mut bufs = vec![0u8; RECV_BATCH * MAX_DATAGRAM_BYTES];
        let mut addrs = Box::new([MaybeUninit::<libc::sockaddr_storage>::uninit(); RECV_BATCH]);
        let mut slots = bufs.chunks_mut(MAX_DATAGRAM_BYTES);
        let mut iovs: Box<[libc::iovec; RECV_BATCH]> = Box::new(std::array::from_fn(|_| {
            let slot = slots.next().expect("RECV_BATCH slots");
            libc::iovec {
                iov_base: slot.as_mut_ptr().cast(),
                iov_len: slot.len(),
            }
        }));
        let mut iov_ptrs = iovs.iter_mut();
        let mut addr_ptrs = addrs.iter_mut();
        let hdrs = Box::new(std::array::from_fn(|_| libc::mmsghdr {
            msg_hdr: libc::msghdr {
                msg_name: addr_ptrs
                    .next()
                    .expect("one per header")
                    .as_mut_ptr()
                    .cast(),
                msg_namelen: 0,
                msg_iov: iov_ptrs.next().expect("one per header"),
                msg_iovlen: 1,
                msg_control: std::ptr::null_mut(),
                msg_controllen: 0,
                msg_flags: 0,
            },
            msg_len: 0,
        }));
        RecvBatch {
            bufs,
            got: Vec::with_capacity(RECV_BATCH),
            hdrs,
            _iovs: iovs,
            addrs,
            // The first call gives every header its room.
            written: RECV_BATCH,
        }
    }
}

impl RecvBatch {
    /// Waits until the socket has datagrams or error reports, then takes
    /// up to [`RECV_BATCH`] datagrams (the count is returned; 0 when there
    /// were only reports) and appends every error report to `errors`
    /// (see [`recv_errors`]).
    pub async fn recv(
        &mut self,
        sock: &UdpSock,
        errors: &mut Vec<(SocketAddr, Errno)>,
    ) -> io::Result<usize> {
        std::future::poll_fn(|cx| self.poll_recv(sock, errors, cx)).await
    }

    /// [`RecvBatch::recv`] as a poll, for a reader that waits on several
    /// sources in one future (the hub): `Pending` with the waker kept
    /// until the socket has datagrams or reports.
    ///
    /// One system call per wake-up in the common case: a `recvmmsg` that
    /// returns fewer datagrams than asked has emptied the socket, so the
    /// readiness is cleared then, without a second call to see `EAGAIN`
    /// (a datagram arriving meanwhile raises a new edge, so none is missed).
    pub fn poll_recv(
        &mut self,
        sock: &UdpSock,
        errors: &mut Vec<(SocketAddr, Errno)>,
        cx: &mut Context<'_>,
    ) -> Poll<io::Result<usize>> {
        loop {
            let mut guard = ready!(sock.fd.poll_read_ready(cx))?;
            self.got.clear();
            match guard.try_io(|s| self.recv_mmsg(s.get_ref().as_raw_fd())) {
                Ok(Ok(n)) => return Poll::Ready(Ok(n)),
                // A pending report (ECONNREFUSED): the error queue names the
                // peer; the datagrams behind it are read by the next call.
                Ok(Err(_)) => {
                    recv_errors(sock, errors);
                    return Poll::Ready(Ok(0));
                }
                Err(_drained) if !self.got.is_empty() => return Poll::Ready(Ok(self.got.len())),
                Err(_empty) => {
                    // Woken with no datagram: a report whose pending error
                    // was already taken may still be queued.
                    recv_errors(sock, errors);
                    if !errors.is_empty() {
                        return Poll::Ready(Ok(0));
                    }
                }
            }
        }
    }

    /// The datagrams of the last [`RecvBatch::recv`]: source, bytes, and
    /// whether the datagram was longer than [`MAX_DATAGRAM_BYTES`].
    pub fn iter(&self) -> impl Iterator<Item = (SocketAddr, &[u8], bool)> {
        self.got.iter().map(|&(slot, n, from, trunc)| {
            let start = slot * MAX_DATAGRAM_BYTES;
            (from, &self.bufs[start..start + n], trunc)
        })
    }

    /// One `recvmmsg` into the slots. `Ok(n)` for a full batch (more may
    /// be waiting); `Err(WouldBlock)` once the socket is empty, with what
    /// was read (possibly nothing) in `got`.
    fn recv_mmsg(&mut self, fd: RawFd) -> io::Result<usize> {
        // In: the room for the address; out: its length. Only the headers
        // of the datagrams last received were changed by the kernel (and a
        // header is 64 bytes: resetting all 32 would touch 2 KiB per call).
        for h in self.hdrs.iter_mut().take(self.written) {
            h.msg_hdr.msg_namelen = size_of::<libc::sockaddr_storage>() as libc::socklen_t;
        }
        self.written = 0;
        // SAFETY: every header points at its own address slot, iovec and
        // buffer slot, all owned by `self` and alive for the call; the count
        // is the number of headers.
        let n = unsafe {
            libc::recvmmsg(
                fd,
                self.hdrs.as_mut_ptr(),
                RECV_BATCH as libc::c_uint,
                libc::MSG_DONTWAIT,
                std::ptr::null_mut(),
            )
        };
        let n = match n {
            n if n >= 0 => n as usize,
            _ => return Err(io::Error::last_os_error()),
        };
        self.written = n;
        for (slot, (h, addr)) in self.hdrs.iter().zip(self.addrs.iter()).take(n).enumerate() {
            // SAFETY: the kernel wrote a socket address of `msg_namelen`
            // bytes (from_raw reads no more than that).
            let from = unsafe {
                SockaddrStorage::from_raw(addr.as_ptr().cast(), Some(h.msg_hdr.msg_namelen))
            };
            let Some(from) = from.as_ref().and_then(to_std) else {
                continue;
            };
            let trunc = h.msg_hdr.msg_flags & libc::MSG_TRUNC != 0;
            let len = (h.msg_len as usize).min(MAX_DATAGRAM_BYTES);
            self.got.push((slot, len, from, trunc));
        }
        if n < RECV_BATCH {
            return Err(io::ErrorKind::WouldBlock.into());
        }
        Ok(n)
    }
}

/// Reads the socket's error queue without waiting: the destinations the
/// kernel reported, with the error (`ECONNREFUSED` for an ICMP port
/// unreachable, `EHOSTUNREACH`, `ENETUNREACH`).
pub fn recv_errors(sock: &UdpSock, out: &mut Vec<(SocketAddr, Errno)>) {
    let fd = sock.raw_fd();
    loop {
        let mut data = [0u8; 64];
        let mut iov = [IoSliceMut::new(&mut data)];
        let mut cmsg = nix::cmsg_space!(nix::libc::sock_extended_err, nix::libc::sockaddr_in6);
        let Ok(m) = recvmsg::<SockaddrStorage>(
            fd,
            &mut iov,
            Some(&mut cmsg),
            MsgFlags::MSG_ERRQUEUE | MsgFlags::MSG_DONTWAIT,
        ) else {
            return;
        };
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
        if let Some(x) = to.zip(errno) {
            out.push(x);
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

#[cfg(test)]
#[path = "udp_io_tests.rs"]
mod tests;
