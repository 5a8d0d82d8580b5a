//! UDP endpoints. The server (`udpin`) makes a link of every address that
//! sends to it and forgets it after a silence (`peer_timeout=S` on its URL,
//! 30 s by default), or sooner when the kernel reports it unreachable (an
//! ICMP port unreachable: the ground station closed its socket, e.g. it
//! restarted and now sends from another port): from that report on, frames
//! for it are dropped unsent, and unless it speaks again within
//! [`UNREACHABLE_GRACE`] (a station restarting on the same port stays the
//! same link) it is forgotten. The client (`udpout`) is one
//! link to a fixed address and accepts replies from it; while the kernel
//! reports that address unreachable (nobody listens yet) frames for it are
//! dropped unsent for 200 ms at a time (a station that starts listening
//! waits at most that for its first frame).
//!
//! In: datagrams, read [`RECV_BATCH`](super::udp_io::RECV_BATCH) per system
//! call; each batch becomes one [`HubEvent::Frames`] per peer. An endpoint
//! ([`UdpEndpoint`]) is a synchronous state machine around its socket: the
//! hub polls a ground station's endpoints itself, in its own future, with
//! no task or queue between ([`UdpEndpoint::poll_read`]); a board's runs as
//! a task of its own that queues the events ([`run`]).
//! Out: frames go from the hub straight onto the socket's send queue
//! ([`LinkTx::Udp`], see `udp_io.rs`). A server keeps at most
//! [`MAX_UDP_PEERS`] peers: datagrams from further addresses are dropped
//! (and logged) until a peer goes, so a flood from many source ports cannot
//! grow the daemon's memory or its routing table.

use std::collections::hash_map::{Entry, HashMap};
use std::hash::{BuildHasherDefault, Hasher};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::task::{ready, Context, Poll};
use std::time::{Duration, Instant};

use super::registry::Start;
use super::udp_io::{Reach, RecvBatch, UdpSock};
use super::udp_out::UdpOut;
use super::url::{EndpointError, EndpointSpec, UrlParts, UDP_PEER_TIMEOUT};
use crate::link::{
    new_link_id, FramePool, HubEvent, HubTx, LinkConfig, LinkCounters, LinkId, LinkTx,
};
use crate::mav::{Frame, Splitter};
use nix::errno::Errno;

/// `udpin:ADDR:PORT`, or `udpin:PORT` on loopback.
pub(super) fn parse_in(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    Ok(EndpointSpec::UdpIn {
        addr: u.listen_addr()?,
        peer_timeout: UDP_PEER_TIMEOUT,
    })
}

/// `udpout:ADDR:PORT`.
pub(super) fn parse_out(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    Ok(EndpointSpec::UdpOut {
        addr: u.peer_addr()?,
    })
}

/// Binds the socket ([`super::bind`]) and runs the endpoint as a task of
/// its own: how a board's UDP endpoint runs (the hub reads a ground
/// station's itself, [`super::bind_udp`]).
pub(super) fn start(spec: EndpointSpec, cfg: LinkConfig, hub: HubTx) -> Start {
    Box::pin(async move {
        if let Some(ep) = super::bind(&spec, cfg)? {
            tokio::spawn(run(ep, hub));
        }
        Ok(())
    })
}

/// Peers a UDP server keeps at once.
pub const MAX_UDP_PEERS: usize = 64;

/// How long a server keeps a peer the kernel reported unreachable, silenced,
/// in case it comes back on the same port (at most its `peer_timeout`).
pub const UNREACHABLE_GRACE: Duration = Duration::from_secs(3);

/// How long a `udpout` destination the kernel reported unreachable gets no
/// frames before it is tried again.
const CLIENT_QUIET: Duration = Duration::from_millis(200);

/// FNV-1a, for the peer table: it is looked up once per datagram and holds
/// at most [`MAX_UDP_PEERS`] entries, so SipHash's protection against
/// crafted collisions buys nothing there and costs more than the lookup.
#[derive(Default)]
struct Fnv(u64);

impl Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        let mut h = if self.0 == 0 {
            0xcbf2_9ce4_8422_2325
        } else {
            self.0
        };
        for b in bytes {
            h = (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        self.0 = h;
    }
}

type PeerMap = HashMap<SocketAddr, Peer, BuildHasherDefault<Fnv>>;

/// One remote address of a UDP server.
struct Peer {
    id: LinkId,
    splitter: Splitter,
    counters: Arc<LinkCounters>,
    reach: Arc<Reach>,
    last_seen: Instant,
    /// When the kernel reported it unreachable, if it has not spoken since.
    unreachable_since: Option<Instant>,
}

/// The frames of `id` at the end of `events`: appended to its last event
/// when that is already this link's, so one read makes one event per peer.
fn frames_for<'a>(
    events: &'a mut Vec<HubEvent>,
    pool: &mut FramePool,
    id: LinkId,
) -> &'a mut Vec<Frame> {
    let open = matches!(events.last(), Some(HubEvent::Frames { id: l, .. }) if *l == id);
    if !open {
        events.push(HubEvent::Frames {
            id,
            frames: pool.take(),
        });
    }
    match events.last_mut() {
        Some(HubEvent::Frames { frames, .. }) => frames,
        _ => unreachable!("a Frames event was just made the last"),
    }
}

/// Whether an error report means nobody is there any more.
fn unreachable(e: Errno) -> bool {
    matches!(
        e,
        Errno::ECONNREFUSED | Errno::EHOSTUNREACH | Errno::ENETUNREACH
    )
}

/// A new link to the UDP peer `to`, sent through `out`: its id, counters
/// and reachability, and the event that tells the hub.
fn udp_link(
    name: String,
    cfg: LinkConfig,
    out: &Arc<UdpOut>,
    to: SocketAddr,
) -> (LinkId, Arc<LinkCounters>, Arc<Reach>, HubEvent) {
    let id = new_link_id();
    let counters = Arc::new(LinkCounters::default());
    let reach = Arc::new(Reach::default());
    let up = HubEvent::LinkUp {
        id,
        name,
        cfg,
        tx: LinkTx::Udp {
            out: out.clone(),
            to,
            reach: reach.clone(),
        },
        counters: counters.clone(),
    };
    (id, counters, reach, up)
}

/// What a server does between batches: how often it looks for silent peers.
fn sweep_period(peer_timeout: Duration) -> Duration {
    (peer_timeout / 4).clamp(Duration::from_millis(50), Duration::from_secs(1))
}

/// A UDP endpoint: its socket, the send side the hub's links share, and
/// its peers (a server's, learnt; a client's one).
pub struct UdpEndpoint {
    sock: Arc<UdpSock>,
    out: Arc<UdpOut>,
    cfg: LinkConfig,
    /// `udpin:ADDR` (the local address) or `udpout:ADDR`, for the log.
    name: String,
    batch: RecvBatch,
    errors: Vec<(SocketAddr, Errno)>,
    side: Side,
}

enum Side {
    Server(Server),
    Client(Client),
}

struct Server {
    /// The bound address, in its links' names.
    local: String,
    peers: PeerMap,
    peer_timeout: Duration,
    grace: Duration,
    next_sweep: Instant,
    /// Datagrams from new peers dropped while the table was full.
    refused: u64,
}

struct Client {
    to: SocketAddr,
    id: LinkId,
    splitter: Splitter,
    counters: Arc<LinkCounters>,
    reach: Arc<Reach>,
    /// Its link's LinkUp, until the first read hands it over (boxed: an
    /// event has room for a frame).
    up: Option<Box<HubEvent>>,
    /// Whether "unreachable" was logged since it last answered.
    warned: bool,
}

impl UdpEndpoint {
    /// A server: every address that sends to `sock` becomes a link.
    pub fn server(sock: UdpSock, peer_timeout: Duration, cfg: LinkConfig) -> UdpEndpoint {
        let local = sock.local_addr().map(|a| a.to_string()).unwrap_or_default();
        UdpEndpoint::new(sock, cfg, format!("udpin {local}"), |_| {
            Side::Server(Server {
                local,
                peers: PeerMap::default(),
                peer_timeout,
                grace: UNREACHABLE_GRACE.min(peer_timeout),
                next_sweep: Instant::now() + sweep_period(peer_timeout),
                refused: 0,
            })
        })
    }

    /// A client: one link to `to`, announced by the first read.
    pub fn client(sock: UdpSock, to: SocketAddr, cfg: LinkConfig) -> UdpEndpoint {
        UdpEndpoint::new(sock, cfg, format!("udpout {to}"), |out| {
            let (id, counters, reach, up) = udp_link(format!("udpout:{to}"), cfg, out, to);
            Side::Client(Client {
                to,
                id,
                splitter: Splitter::new(),
                counters,
                reach,
                up: Some(Box::new(up)),
                warned: false,
            })
        })
    }

    fn new(
        sock: UdpSock,
        cfg: LinkConfig,
        name: String,
        side: impl FnOnce(&Arc<UdpOut>) -> Side,
    ) -> UdpEndpoint {
        let sock = Arc::new(sock);
        // Packing unless its URL says `pack=off`.
        let out = Arc::new(UdpOut::new(sock.clone(), !cfg.opts.one_frame_per_datagram));
        UdpEndpoint {
            side: side(&out),
            sock,
            out,
            cfg,
            name,
            batch: RecvBatch::default(),
            errors: Vec::new(),
        }
    }

    /// `udpin ADDR` or `udpout ADDR`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The address its socket is bound to.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Waits for the socket, then reads one batch of datagrams into
    /// `events` (frame lists taken from `pool`): a LinkUp for each new
    /// peer, then its frames. `Ready(Ok)`
    /// once something was read (`events` may gain nothing, e.g. for a
    /// datagram with no whole frame); `Ready(Err)` when the socket failed
    /// and the endpoint is done.
    ///
    /// `clock` is the time of the read: taken from it if set, else read
    /// once and kept there, so that the sources of one batch (and the hub
    /// handling it) share a single clock read.
    pub fn poll_read(
        &mut self,
        cx: &mut Context<'_>,
        clock: &mut Option<Instant>,
        events: &mut Vec<HubEvent>,
        pool: &mut FramePool,
    ) -> Poll<std::io::Result<()>> {
        if let Side::Client(c) = &mut self.side {
            if let Some(up) = c.up.take() {
                events.push(*up);
                return Poll::Ready(Ok(()));
            }
        }
        let n = ready!(self.batch.poll_recv(&self.sock, &mut self.errors, cx))?;
        let now = *clock.get_or_insert_with(Instant::now);
        match &mut self.side {
            Side::Server(s) => {
                s.on_errors(self.errors.drain(..), now);
                if n > 0 {
                    s.on_batch(self.cfg, &self.out, &self.batch, now, events, pool);
                }
            }
            Side::Client(c) => {
                c.on_errors(self.errors.drain(..));
                if n > 0 {
                    c.warned = false;
                    for (_, data, truncated) in self.batch.iter() {
                        let to = (&mut *events, &mut *pool, c.id);
                        split(&mut c.splitter, &c.counters, data, truncated, to);
                    }
                }
            }
        }
        Poll::Ready(Ok(()))
    }

    /// When [`UdpEndpoint::sweep`] is next due (a server's look for silent
    /// peers; never for a client).
    pub fn next_sweep(&self) -> Option<Instant> {
        match &self.side {
            Side::Server(s) => Some(s.next_sweep),
            Side::Client(_) => None,
        }
    }

    /// Forgets the peers silent for their timeout, or unreachable for the
    /// grace: a LinkDown each into `events`.
    pub fn sweep(&mut self, now: Instant, events: &mut Vec<HubEvent>) {
        if let Side::Server(s) = &mut self.side {
            s.sweep(now, events);
        }
    }
}

impl Server {
    fn on_errors(&mut self, errors: impl Iterator<Item = (SocketAddr, Errno)>, now: Instant) {
        let (local, grace) = (&self.local, self.grace);
        for (addr, e) in errors.filter(|(_, e)| unreachable(*e)) {
            if let Some(p) = self.peers.get_mut(&addr) {
                if p.unreachable_since.is_none() {
                    p.reach.gone();
                    p.unreachable_since = Some(now);
                    tracing::info!("udp peer {addr} on {local} unreachable ({}); no more frames sent to it, forgotten in {grace:?} unless it speaks", e.desc());
                }
            }
        }
    }

    fn on_batch(
        &mut self,
        cfg: LinkConfig,
        out: &Arc<UdpOut>,
        batch: &RecvBatch,
        now: Instant,
        events: &mut Vec<HubEvent>,
        pool: &mut FramePool,
    ) {
        let local = &self.local;
        for (from, data, truncated) in batch.iter() {
            let full = self.peers.len() >= MAX_UDP_PEERS;
            let p = match self.peers.entry(from) {
                Entry::Occupied(o) => o.into_mut(),
                Entry::Vacant(_) if full => {
                    if self.refused == 0 {
                        tracing::warn!("udpin {local}: {MAX_UDP_PEERS} peers already; datagrams from {from} and other new peers dropped");
                    }
                    self.refused += 1;
                    continue;
                }
                Entry::Vacant(v) => {
                    let name = format!("udpin:{local}<-{from}");
                    let (id, counters, reach, up) = udp_link(name, cfg, out, from);
                    events.push(up);
                    tracing::info!("udp peer {from} on {local}");
                    v.insert(Peer {
                        id,
                        splitter: Splitter::new(),
                        counters,
                        reach,
                        last_seen: now,
                        unreachable_since: None,
                    })
                }
            };
            p.last_seen = now;
            if p.unreachable_since.take().is_some() {
                p.reach.back();
                tracing::info!("udp peer {from} on {local} is back");
            }
            let to = (&mut *events, &mut *pool, p.id);
            split(&mut p.splitter, &p.counters, data, truncated, to);
        }
    }

    fn sweep(&mut self, now: Instant, events: &mut Vec<HubEvent>) {
        if now < self.next_sweep {
            return;
        }
        self.next_sweep = now + sweep_period(self.peer_timeout);
        let (timeout, grace) = (self.peer_timeout, self.grace);
        let gone: Vec<SocketAddr> = self
            .peers
            .iter()
            .filter(|(_, p)| {
                now.duration_since(p.last_seen) > timeout
                    || p.unreachable_since
                        .is_some_and(|t| now.duration_since(t) > grace)
            })
            .map(|(a, _)| *a)
            .collect();
        if self.refused > 0 && !gone.is_empty() {
            tracing::info!(
                "udpin {}: {} datagrams from new peers were dropped while full",
                self.local,
                self.refused
            );
            self.refused = 0;
        }
        for a in gone {
            if let Some(p) = self.peers.remove(&a) {
                p.reach.gone();
                match p.unreachable_since {
                    Some(_) => tracing::info!("udp peer {a} unreachable for {grace:?}; forgotten"),
                    None => tracing::info!("udp peer {a} silent for {timeout:?}; forgotten"),
                }
                events.push(HubEvent::LinkDown { id: p.id });
            }
        }
    }
}

impl Client {
    fn on_errors(&mut self, errors: impl Iterator<Item = (SocketAddr, Errno)>) {
        for (addr, e) in errors {
            if addr == self.to && unreachable(e) {
                self.reach.quiet_for(CLIENT_QUIET);
                if !self.warned {
                    tracing::info!("udpout {}: unreachable ({}); frames for it dropped unsent, tried again every {CLIENT_QUIET:?}", self.to, e.desc());
                    self.warned = true;
                }
            }
        }
    }
}

/// Splits one datagram's frames into events (as frames of link `id`, in
/// lists from the pool), counting on the link.
fn split(
    splitter: &mut Splitter,
    counters: &LinkCounters,
    data: &[u8],
    truncated: bool,
    (events, pool, id): (&mut Vec<HubEvent>, &mut FramePool, LinkId),
) {
    let before = splitter.stats;
    splitter.push(data, |f| frames_for(events, pool, id).push(f));
    counters.add_split(before, splitter.stats, data.len());
    if truncated {
        // The end of the datagram is lost: what was cut is garbage.
        counters.garbage_bytes.fetch_add(1, Ordering::Relaxed);
    }
}

/// Runs an endpoint as a task of its own, queueing its events to the hub
/// (a board's UDP endpoint, which must use the board's queue, and the SITL
/// board's link).
pub async fn run(mut ep: UdpEndpoint, hub: HubTx) {
    let mut events = Vec::new();
    // Its lists go to the hub and do not come back: the pool stays empty.
    let mut pool = FramePool::default();
    loop {
        let sweep_at = ep.next_sweep();
        tokio::select! {
            r = std::future::poll_fn(|cx| ep.poll_read(cx, &mut None, &mut events, &mut pool)) => {
                if let Err(e) = r {
                    tracing::error!("{}: {e}; endpoint stopped", ep.name());
                    return;
                }
            }
            _ = sleep_until(sweep_at) => {
                ep.sweep(Instant::now(), &mut events);
                if hub.is_closed() {
                    return;
                }
            }
        }
        for ev in events.drain(..) {
            if hub.send(ev).await.is_err() {
                return;
            }
        }
    }
}

/// Sleeps until `at`, or for ever.
async fn sleep_until(at: Option<Instant>) {
    match at {
        Some(at) => tokio::time::sleep_until(at.into()).await,
        None => std::future::pending().await,
    }
}
