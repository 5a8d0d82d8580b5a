//! TCP endpoints: a server whose every client is a link, and a client that
//! reconnects once a second while its server is away.
//!
//! In: `tcpin:ADDR:PORT` and `tcpout:HOST:PORT` ([`parse_in`],
//! [`parse_out`]); the connections' bytes. Out: a link to the hub per
//! connection ([`super::run_stream`]).

use std::time::Duration;

use tokio::net::{TcpListener, TcpStream};

use super::registry::Start;
use super::run_stream;
use super::url::{EndpointError, EndpointSpec, UrlParts};
use crate::link::{HubTx, LinkConfig};

/// `tcpin:ADDR:PORT`, or `tcpin:PORT` on loopback.
pub(super) fn parse_in(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    Ok(EndpointSpec::TcpIn {
        addr: u.listen_addr()?,
    })
}

/// `tcpout:HOST:PORT`: the host may be a name, looked up at each connect.
pub(super) fn parse_out(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    if u.rest
        .rsplit_once(':')
        .is_none_or(|(h, p)| h.is_empty() || p.parse::<u16>().is_err())
    {
        return Err(u.bad("expected HOST:PORT"));
    }
    Ok(EndpointSpec::TcpOut {
        host: u.rest.to_string(),
    })
}

/// Binds the listener before resolving (a bad address is reported at
/// once), then serves in the background.
pub(super) fn start_server(spec: EndpointSpec, cfg: LinkConfig, hub: HubTx) -> Start {
    let EndpointSpec::TcpIn { addr } = spec else {
        unreachable!("tcp::start_server given {spec}")
    };
    Box::pin(async move {
        let l = TcpListener::bind(addr).await?;
        tokio::spawn(run_server(l, cfg, hub));
        Ok(())
    })
}

/// Runs the client in the background; it connects there, and reconnects.
pub(super) fn start_client(spec: EndpointSpec, cfg: LinkConfig, hub: HubTx) -> Start {
    let EndpointSpec::TcpOut { host } = spec else {
        unreachable!("tcp::start_client given {spec}")
    };
    Box::pin(async move {
        tokio::spawn(run_client(host, cfg, hub));
        Ok(())
    })
}

pub async fn run_server(listener: TcpListener, cfg: LinkConfig, hub: HubTx) {
    loop {
        match listener.accept().await {
            Ok((sock, peer)) => {
                let _ = sock.set_nodelay(true);
                let hub = hub.clone();
                tokio::spawn(async move {
                    tracing::info!("tcp client {peer} connected");
                    let r = run_stream(sock, format!("tcp:{peer}"), cfg, &hub).await;
                    tracing::info!("tcp client {peer} left ({r:?})");
                });
            }
            Err(e) => {
                tracing::warn!("tcp accept: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
        if hub.is_closed() {
            return;
        }
    }
}

pub async fn run_client(host: String, cfg: LinkConfig, hub: HubTx) {
    let mut warned = false;
    while !hub.is_closed() {
        match TcpStream::connect(&host).await {
            Ok(sock) => {
                warned = false;
                let _ = sock.set_nodelay(true);
                tracing::info!("tcpout {host} connected");
                let r = run_stream(sock, format!("tcpout:{host}"), cfg, &hub).await;
                tracing::info!("tcpout {host} disconnected ({r:?}); reconnecting");
            }
            Err(e) => {
                if !warned {
                    tracing::warn!("tcpout {host}: {e}; retrying every second");
                    warned = true;
                }
            }
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
}
