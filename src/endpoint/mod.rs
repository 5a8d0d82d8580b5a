//! Endpoints: the transports frames enter and leave by, named by URLs in the
//! style MAVProxy and mavlink-router users know.
//!
//! | URL | what it is |
//! | --- | --- |
//! | `serial:/dev/ttyUSB0:115200` | a serial port (baud optional, 115200); reopened when it comes back |
//! | `udpin:0.0.0.0:14550` | a UDP server; every peer that sends to it is a link, forgotten after a silence (`peer_timeout=SECONDS`, 30 by default) or 3 s after the kernel reports it unreachable |
//! | `udpout:127.0.0.1:14550` | a UDP client sending to one address (QGroundControl listens there) |
//! | `tcpin:127.0.0.1:5760` | a TCP server; every client is a link |
//! | `tcpout:HOST:PORT` | a TCP client; reconnects when the connection drops |
//! | `unix:PATH` | a client of a Unix-domain stream socket; reconnects |
//!
//! `udpin:PORT` and `tcpin:PORT` listen on loopback (127.0.0.1): a ground
//! station elsewhere on the network must be named with its address.
//! Options follow the URL after commas: `sign=off|optional|required` (the
//! MAVLink 2 signing policy of its links, see [`crate::signing`]) and
//! `trusted` (SETUP_SIGNING is accepted from it), `board=forward`, and for
//! `udpin` `peer_timeout=SECONDS`, as in `tcpin:127.0.0.1:5760,sign=required`.
//! UDP sockets are read and written in batches (`udp_io.rs`); the hub reads
//! a ground station's UDP endpoints in its own future ([`bind_udp`]).
//!
//! Each driver turns its transport into links: it announces a link to the hub
//! with [`HubEvent::LinkUp`], feeds it the frames it reads, writes the frames
//! the hub queues for it, and says [`HubEvent::LinkDown`] when the peer is gone.
//!
//! Which scheme is which transport is one table, [`TRANSPORTS`]
//! (`registry.rs`): a transport's file parses its URLs and starts its
//! driver, and [`spawn`] starts whatever the table names. The UDP socket
//! layer sits below, with the links ([`crate::link::udp_io`],
//! [`crate::link::udp_out`]), and is re-exported here.
//!
//! [`HubEvent::LinkUp`]: crate::link::HubEvent::LinkUp
//! [`HubEvent::LinkDown`]: crate::link::HubEvent::LinkDown

pub mod registry;
mod serial;
mod stream;
mod tcp;
mod udp;
mod unix;
pub mod url;

use std::net::SocketAddr;

pub use crate::link::{udp_io, udp_out};
use crate::link::{HubTx, LinkConfig, Role};
pub use registry::{Transport, TRANSPORTS};
pub use url::{Endpoint, EndpointError, EndpointSpec, UDP_PEER_TIMEOUT};

pub use stream::run_stream;
pub use udp::{UdpEndpoint, MAX_UDP_PEERS};

/// Binds a UDP endpoint (`udpin`, `udpout`) without running it: the hub
/// reads a ground station's UDP endpoints itself
/// ([`crate::hub::Hub::with_udp`]). `None` for the other transports.
pub fn bind_udp(ep: &Endpoint, role: Role) -> std::io::Result<Option<UdpEndpoint>> {
    let cfg = LinkConfig {
        role,
        opts: ep.opts,
    };
    bind(&ep.spec, cfg)
}

/// [`bind_udp`] of a spec and its links' configuration.
fn bind(spec: &EndpointSpec, cfg: LinkConfig) -> std::io::Result<Option<UdpEndpoint>> {
    Ok(match *spec {
        EndpointSpec::UdpIn { addr, peer_timeout } => {
            let sock = udp_io::UdpSock::bind(addr, &format!("udpin:{addr}"))?;
            Some(UdpEndpoint::server(sock, peer_timeout, cfg))
        }
        EndpointSpec::UdpOut { addr } => {
            let bind: SocketAddr = if addr.is_ipv4() {
                "0.0.0.0:0".parse().expect("literal address")
            } else {
                "[::]:0".parse().expect("literal address")
            };
            let sock = udp_io::UdpSock::bind(bind, &format!("udpout:{addr}"))?;
            Some(UdpEndpoint::client(sock, addr, cfg))
        }
        _ => None,
    })
}

/// Binds or opens an endpoint and runs it in the background, by its
/// transport's `start`. Listening sockets are bound before this returns, so
/// a bad address is reported at once.
pub async fn spawn(ep: Endpoint, role: Role, hub: HubTx) -> std::io::Result<()> {
    let cfg = LinkConfig {
        role,
        opts: ep.opts,
    };
    (registry::of(&ep.spec).start)(ep.spec, cfg, hub).await
}
