//! Serial endpoint: opens the port, runs it as one link, and when the port
//! fails or vanishes (a USB adapter unplugged, a pseudo-terminal closed) tries
//! to open it again every quarter second until it is back.

use std::time::Duration;

use tokio_serial::SerialPortBuilderExt;

use super::run_stream;
use crate::link::{HubTx, LinkConfig};

pub async fn run(path: String, baud: u32, cfg: LinkConfig, hub: HubTx) {
    let mut warned = false;
    while !hub.is_closed() {
        match tokio_serial::new(&path, baud).open_native_async() {
            Ok(port) => {
                warned = false;
                tracing::info!("serial {path} open at {baud} baud");
                let r = run_stream(port, format!("serial:{path}"), cfg, &hub).await;
                tracing::warn!("serial {path} closed ({r:?}); reopening when it returns");
            }
            Err(e) => {
                if !warned {
                    tracing::warn!("serial {path}: {e}; retrying");
                    warned = true;
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
}
