//! UDP endpoints. The server (`udpin`) makes a link of every address that
//! sends to it and forgets it after a silence; the client (`udpout`) is one
//! link to a fixed address and accepts replies from it. Frames go out from
//! the hub straight onto the socket ([`LinkTx::Udp`]). A server keeps at
//! most [`MAX_UDP_PEERS`] peers: datagrams from further addresses are
//! dropped (and logged) until a peer goes silent, so a flood from many
//! source ports cannot grow the daemon's memory or its routing table.

use std::collections::hash_map::{Entry, HashMap};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::net::UdpSocket;

use crate::link::{new_link_id, HubEvent, HubTx, LinkConfig, LinkCounters, LinkId, LinkTx};
use crate::mav::{Frame, Splitter};

/// Peers a UDP server keeps at once.
pub const MAX_UDP_PEERS: usize = 64;

/// One remote address of a UDP server.
struct Peer {
    id: LinkId,
    splitter: Splitter,
    counters: Arc<LinkCounters>,
    last_seen: Instant,
}

async fn forward(hub: &HubTx, id: LinkId, frames: &mut Vec<Frame>) -> bool {
    for frame in frames.drain(..) {
        if hub.send(HubEvent::Frame { id, frame }).await.is_err() {
            return false;
        }
    }
    true
}

pub async fn run_server(sock: UdpSocket, peer_timeout: Duration, cfg: LinkConfig, hub: HubTx) {
    let sock = Arc::new(sock);
    let local = sock.local_addr().map(|a| a.to_string()).unwrap_or_default();
    let mut peers: HashMap<SocketAddr, Peer> = HashMap::new();
    let mut buf = vec![0u8; 65536];
    let mut frames = Vec::new();
    let mut sweep = tokio::time::interval(Duration::from_secs(1));
    let mut refused: u64 = 0;
    loop {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                let (n, from) = match r {
                    Ok(x) => x,
                    // ICMP errors from a peer that went away; carry on.
                    Err(_) => continue,
                };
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
                        let id = new_link_id();
                        let counters = Arc::new(LinkCounters::default());
                        let up = HubEvent::LinkUp {
                            id,
                            name: format!("udpin:{local}<-{from}"),
                            cfg,
                            tx: LinkTx::Udp { sock: sock.clone(), to: from },
                            counters: counters.clone(),
                        };
                        if hub.send(up).await.is_err() {
                            return;
                        }
                        tracing::info!("udp peer {from} on {local}");
                        v.insert(Peer { id, splitter: Splitter::new(), counters, last_seen: Instant::now() })
                    }
                };
                p.last_seen = Instant::now();
                let before = p.splitter.stats;
                p.splitter.push(&buf[..n], |f| frames.push(f));
                p.counters.add_split(before, p.splitter.stats, n);
                let id = p.id;
                if !forward(&hub, id, &mut frames).await {
                    return;
                }
            }
            _ = sweep.tick() => {
                let now = Instant::now();
                let gone: Vec<SocketAddr> = peers
                    .iter()
                    .filter(|(_, p)| now.duration_since(p.last_seen) > peer_timeout)
                    .map(|(a, _)| *a)
                    .collect();
                if refused > 0 && !gone.is_empty() {
                    tracing::info!("udpin {local}: {refused} datagrams from new peers were dropped while full");
                    refused = 0;
                }
                for a in gone {
                    if let Some(p) = peers.remove(&a) {
                        tracing::info!("udp peer {a} silent for {peer_timeout:?}; forgotten");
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

pub async fn run_client(sock: UdpSocket, to: SocketAddr, cfg: LinkConfig, hub: HubTx) {
    let sock = Arc::new(sock);
    let id = new_link_id();
    let counters = Arc::new(LinkCounters::default());
    let up = HubEvent::LinkUp {
        id,
        name: format!("udpout:{to}"),
        cfg,
        tx: LinkTx::Udp {
            sock: sock.clone(),
            to,
        },
        counters: counters.clone(),
    };
    if hub.send(up).await.is_err() {
        return;
    }
    let mut splitter = Splitter::new();
    let mut buf = vec![0u8; 65536];
    let mut frames = Vec::new();
    loop {
        let n = match sock.recv_from(&mut buf).await {
            Ok((n, _)) => n,
            Err(_) => continue,
        };
        let before = splitter.stats;
        splitter.push(&buf[..n], |f| frames.push(f));
        counters.add_split(before, splitter.stats, n);
        if !forward(&hub, id, &mut frames).await {
            return;
        }
    }
}
