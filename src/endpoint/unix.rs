//! `unix:PATH`: a client of a Unix-domain stream socket, reconnecting when the
//! peer goes away. A local byte stream without a tty layer, for a board bridged
//! by another program (socat, a simulator) and for the lock-step scenario runner.
//!
//! In: `unix:PATH` ([`parse`]); the socket's bytes. Out: one link to the
//! hub, up while connected ([`super::run_stream`]).

use std::time::Duration;

use tokio::net::UnixStream;

use super::registry::Start;
use super::run_stream;
use super::url::{EndpointError, EndpointSpec, UrlParts};
use crate::link::{HubTx, LinkConfig};

/// `unix:PATH`.
pub(super) fn parse(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    if u.rest.is_empty() {
        return Err(u.bad("no socket path"));
    }
    Ok(EndpointSpec::Unix {
        path: u.rest.to_string(),
    })
}

/// Runs the client in the background; it connects there, and reconnects.
pub(super) fn start(spec: EndpointSpec, cfg: LinkConfig, hub: HubTx) -> Start {
    let EndpointSpec::Unix { path } = spec else {
        unreachable!("unix::start given {spec}")
    };
    Box::pin(async move {
        tokio::spawn(run_client(path, cfg, hub));
        Ok(())
    })
}

pub async fn run_client(path: String, cfg: LinkConfig, hub: HubTx) {
    let mut warned = false;
    while !hub.is_closed() {
        match UnixStream::connect(&path).await {
            Ok(sock) => {
                warned = false;
                tracing::info!("unix {path} connected");
                let r = run_stream(sock, format!("unix:{path}"), cfg, &hub).await;
                tracing::info!("unix {path} disconnected ({r:?}); reconnecting");
            }
            Err(e) => {
                if !warned {
                    tracing::warn!("unix {path}: {e}; retrying every 0.5 s");
                    warned = true;
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}
