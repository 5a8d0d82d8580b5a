//! TCP endpoints: a server whose every client is a link, and a client that
//! reconnects once a second while its server is away.

use std::time::Duration;

use tokio::net::{TcpListener, TcpStream};

use super::run_stream;
use crate::link::{HubTx, LinkConfig};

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
