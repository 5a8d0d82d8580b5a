//! Serial endpoint: opens the port, runs it as one link, and when the port
//! fails or vanishes (a USB adapter unplugged, a pseudo-terminal closed) tries
//! to open it again every quarter second until it is back.
//!
//! In: `serial:PATH[:BAUD]` ([`parse`]); the port's bytes. Out: one link
//! to the hub, up while the port is open ([`super::run_stream`]).

use std::time::Duration;

use tokio_serial::SerialPortBuilderExt;

use super::registry::Start;
use super::run_stream;
use super::url::{EndpointError, EndpointSpec, UrlParts};
use crate::link::{HubTx, LinkConfig};

/// Baud rate of a URL that names none.
const DEFAULT_BAUD: u32 = 115_200;

/// `serial:PATH[:BAUD]`: a trailing `:DIGITS` is the baud rate.
pub(super) fn parse(u: &UrlParts) -> Result<EndpointSpec, EndpointError> {
    let (path, baud) = match u.rest.rsplit_once(':') {
        Some((p, b)) if !p.is_empty() && b.chars().all(|c| c.is_ascii_digit()) => {
            let baud = b
                .parse()
                .map_err(|_| u.bad(format!("`{b}` is not a baud rate")))?;
            (p.to_string(), baud)
        }
        _ => (u.rest.to_string(), DEFAULT_BAUD),
    };
    if path.is_empty() {
        return Err(u.bad("no device path"));
    }
    Ok(EndpointSpec::Serial { path, baud })
}

/// Runs the port in the background; it is opened there, and retried while
/// it is missing.
pub(super) fn start(spec: EndpointSpec, cfg: LinkConfig, hub: HubTx) -> Start {
    let EndpointSpec::Serial { path, baud } = spec else {
        unreachable!("serial::start given {spec}")
    };
    Box::pin(async move {
        tokio::spawn(run(path, baud, cfg, hub));
        Ok(())
    })
}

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
