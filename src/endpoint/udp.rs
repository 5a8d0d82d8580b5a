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
//! call; each batch goes to the hub as one [`HubEvent::Frames`] per peer.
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
use std::time::{Duration, Instant};

use super::udp_io::{Reach, RecvBatch, UdpSock};
use super::udp_out::UdpOut;
use crate::link::{new_link_id, HubEvent, HubTx, LinkConfig, LinkCounters, LinkId, LinkTx};
use crate::mav::{Frame, Splitter};
use nix::errno::Errno;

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

/// Frames of one batch, grouped by link in arrival order.
#[derive(Default)]
struct Outgoing(Vec<(LinkId, Vec<Frame>)>);

impl Outgoing {
    fn frames_for(&mut self, id: LinkId) -> &mut Vec<Frame> {
        if self.0.last().is_none_or(|(l, _)| *l != id) {
            self.0.push((id, Vec::new()));
        }
        &mut self.0.last_mut().expect("just pushed").1
    }

    /// Hands the batch to the hub; false when the hub is gone.
    async fn send(&mut self, hub: &HubTx) -> bool {
        for (id, frames) in self.0.drain(..) {
            if !frames.is_empty() && hub.send(HubEvent::Frames { id, frames }).await.is_err() {
                return false;
            }
        }
        true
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

/// The send side of an endpoint's socket, packing unless its URL says `pack=off`.
fn udp_out(sock: &Arc<UdpSock>, cfg: LinkConfig) -> Arc<UdpOut> {
    Arc::new(UdpOut::new(sock.clone(), !cfg.opts.one_frame_per_datagram))
}

/// What a server does between batches: how often it looks for silent peers.
fn sweep_period(peer_timeout: Duration) -> Duration {
    (peer_timeout / 4).clamp(Duration::from_millis(50), Duration::from_secs(1))
}

pub async fn run_server(sock: UdpSock, peer_timeout: Duration, cfg: LinkConfig, hub: HubTx) {
    let sock = Arc::new(sock);
    let out = udp_out(&sock, cfg);
    let local = sock.local_addr().map(|a| a.to_string()).unwrap_or_default();
    let mut peers = PeerMap::default();
    let mut batch = RecvBatch::default();
    let mut frames = Outgoing::default();
    let mut errors = Vec::new();
    let mut sweep = tokio::time::interval(sweep_period(peer_timeout));
    let mut refused: u64 = 0;
    let grace = UNREACHABLE_GRACE.min(peer_timeout);
    loop {
        tokio::select! {
            r = batch.recv(&sock, &mut errors) => {
                let n = match r {
                    Ok(n) => n,
                    Err(e) => {
                        tracing::error!("udpin {local}: {e}; endpoint stopped");
                        return;
                    }
                };
                for (addr, e) in errors.drain(..) {
                    if !unreachable(e) {
                        continue;
                    }
                    if let Some(p) = peers.get_mut(&addr) {
                        if p.unreachable_since.is_none() {
                            p.reach.gone();
                            p.unreachable_since = Some(Instant::now());
                            tracing::info!("udp peer {addr} on {local} unreachable ({}); no more frames sent to it, forgotten in {grace:?} unless it speaks", e.desc());
                        }
                    }
                }
                if n == 0 {
                    continue;
                }
                let now = Instant::now();
                for (from, data, truncated) in batch.iter() {
                    let full = peers.len() >= MAX_UDP_PEERS;
                    let p = match peers.entry(from) {
                        Entry::Occupied(o) => o.into_mut(),
                        Entry::Vacant(_) if full => {
                            if refused == 0 {
                                tracing::warn!("udpin {local}: {MAX_UDP_PEERS} peers already; datagrams from {from} and other new peers dropped");
                            }
                            refused += 1;
                            continue;
                        }
                        Entry::Vacant(v) => {
                            let (id, counters, reach, up) =
                                udp_link(format!("udpin:{local}<-{from}"), cfg, &out, from);
                            if hub.send(up).await.is_err() {
                                return;
                            }
                            tracing::info!("udp peer {from} on {local}");
                            v.insert(Peer { id, splitter: Splitter::new(), counters, reach, last_seen: now, unreachable_since: None })
                        }
                    };
                    p.last_seen = now;
                    if p.unreachable_since.take().is_some() {
                        p.reach.back();
                        tracing::info!("udp peer {from} on {local} is back");
                    }
                    split(&mut p.splitter, &p.counters, data, truncated, frames.frames_for(p.id));
                }
                if !frames.send(&hub).await {
                    return;
                }
            }
            _ = sweep.tick() => {
                let now = Instant::now();
                let gone: Vec<SocketAddr> = peers
                    .iter()
                    .filter(|(_, p)| {
                        now.duration_since(p.last_seen) > peer_timeout
                            || p.unreachable_since.is_some_and(|t| now.duration_since(t) > grace)
                    })
                    .map(|(a, _)| *a)
                    .collect();
                if refused > 0 && !gone.is_empty() {
                    tracing::info!("udpin {local}: {refused} datagrams from new peers were dropped while full");
                    refused = 0;
                }
                for a in gone {
                    if let Some(p) = peers.remove(&a) {
                        p.reach.gone();
                        match p.unreachable_since {
                            Some(_) => tracing::info!("udp peer {a} unreachable for {grace:?}; forgotten"),
                            None => tracing::info!("udp peer {a} silent for {peer_timeout:?}; forgotten"),
                        }
                        let _ = hub.send(HubEvent::LinkDown { id: p.id }).await;
                    }
                }
                if hub.is_closed() {
                    return;
                }
            }
        }
    }
}

/// Splits one datagram's frames into `out`, counting on the link.
fn split(
    splitter: &mut Splitter,
    counters: &LinkCounters,
    data: &[u8],
    truncated: bool,
    out: &mut Vec<Frame>,
) {
    let before = splitter.stats;
    splitter.push(data, |f| out.push(f));
    counters.add_split(before, splitter.stats, data.len());
    if truncated {
        // The end of the datagram is lost: what was cut is garbage.
        counters.garbage_bytes.fetch_add(1, Ordering::Relaxed);
    }
}

pub async fn run_client(sock: UdpSock, to: SocketAddr, cfg: LinkConfig, hub: HubTx) {
    let sock = Arc::new(sock);
    let (id, counters, reach, up) = udp_link(format!("udpout:{to}"), cfg, &udp_out(&sock, cfg), to);
    if hub.send(up).await.is_err() {
        return;
    }
    let mut splitter = Splitter::new();
    let mut batch = RecvBatch::default();
    let mut frames = Outgoing::default();
    let mut errors = Vec::new();
    let mut warned = false;
    loop {
        let n = match batch.recv(&sock, &mut errors).await {
            Ok(n) => n,
            Err(e) => {
                tracing::error!("udpout {to}: {e}; endpoint stopped");
                return;
            }
        };
        for (addr, e) in errors.drain(..) {
            if addr == to && unreachable(e) {
                reach.quiet_for(CLIENT_QUIET);
                if !warned {
                    tracing::info!("udpout {to}: unreachable ({}); frames for it dropped unsent, tried again every {CLIENT_QUIET:?}", e.desc());
                    warned = true;
                }
            }
        }
        if n == 0 {
            continue;
        }
        warned = false;
        for (_, data, truncated) in batch.iter() {
            split(
                &mut splitter,
                &counters,
                data,
                truncated,
                frames.frames_for(id),
            );
        }
        if !frames.send(&hub).await {
            return;
        }
    }
}
