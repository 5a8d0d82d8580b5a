//! `unix:PATH`: a client of a Unix-domain stream socket, reconnecting when the
//! peer goes away. A local byte stream without a tty layer, for a board bridged
//! by another program (socat, a simulator) and for the lock-step scenario runner.

use std::time::Duration;

use tokio::net::UnixStream;

use super::run_stream;
use crate::link::{HubTx, LinkConfig};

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
