//! The browser end: an HTTP server in the daemon (axum, on the daemon's
//! tokio runtime) with mavlink2rest's API, so Cockpit and BlueOS tools fly
//! the vehicle, and rovpilot's own page.
//!
//! | route | what it is |
//! | --- | --- |
//! | `/v1/ws/mavlink`, `/ws/mavlink`, `/mavlink2rest/ws/mavlink` | a WebSocket of frames as JSON, both ways (`?filter=REGEX` on message names) |
//! | `/v1/mavlink[/POINTER]`, `/mavlink[...]` | the last message of each kind, per vehicle and component, with its rate |
//! | `POST /v1/mavlink` | sends one frame's JSON |
//! | `/v1/helper/mavlink?name=NAME` | a frame of NAME to fill in |
//! | `/info`, `/v1/info` | which service this is |
//! | `/status` | 204, as BlueOS answers it |
//! | `/` and `/api/...` | the page and what it reads ([`page`]) |
//! | `/bag/...`, `/helper/...`, `/system-information/...`, `/ardupilot-manager/...` | the BlueOS services Cockpit asks ([`blueos`]) |
//!
//! The API's routes are also under `/mavlink2rest`, as BlueOS serves them.
//! JSON is mavlink2rest's legacy schema ([`legacy`]). Every request passes
//! [`guard`] first: only the pilot's pages may command the vehicle.
//!
//! In: HTTP requests and WebSocket frames; the hub's sender. Out: each
//! WebSocket client is a ground-station link of the hub ([`ws`]), with its
//! own queue, counters and the signing policy of the `--web` options;
//! the REST tree is fed by one more link of the same kind ([`rest`]).

pub mod bag;
mod blueos;
pub mod guard;
pub mod legacy;
pub mod page;
pub mod page_api;
pub mod page_logs;
mod rest;
pub mod sysinfo;
mod ws;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

use axum::http::StatusCode;
use axum::routing::get;
use axum::Router;
use tokio::sync::watch;

use crate::endpoint::{Endpoint, EndpointSpec};
use crate::link::{HubTx, LinkConfig, LinkOpts, Role};
use crate::model::plants::PlantSpec;

/// mavlink2rest's port, which Cockpit and BlueOS look for.
pub const DEFAULT_WEB_PORT: u16 = 6040;

/// Why the web server could not start.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    #[error("--web {0}: expected ADDR:PORT (or PORT, on loopback) with options, or off")]
    Addr(String),
    #[error("--web {addr} is reachable from the network and nothing is signed: set a signing key, or say --web-insecure")]
    Insecure { addr: SocketAddr },
    #[error("--web {addr}: {err}")]
    Bind {
        addr: SocketAddr,
        err: std::io::Error,
    },
    #[error("the web server's thread could not start: {0}")]
    Thread(std::io::Error),
}

/// Where the web server listens and what its links may do.
#[derive(Debug, Clone, PartialEq)]
pub struct WebConfig {
    pub addr: SocketAddr,
    /// The WebSocket links' options (`sign=`, `trusted`), as on an endpoint URL.
    pub opts: LinkOpts,
    /// The address was given (`--web`): failing to bind it stops the
    /// daemon. The default one, when taken (another daemon, mavlink2rest),
    /// is warned of and skipped.
    pub explicit: bool,
    /// Listen beyond loopback without signing (`--web-insecure`).
    pub insecure: bool,
    /// The origins and host names the browser end takes besides its own
    /// (`--web-origins`, `--web-hosts`; [`guard`]).
    pub access: guard::Access,
}

impl WebConfig {
    /// The default: loopback, mavlink2rest's port.
    pub fn default_loopback() -> WebConfig {
        WebConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], DEFAULT_WEB_PORT)),
            opts: LinkOpts::default(),
            explicit: false,
            insecure: false,
            access: guard::Access::default(),
        }
    }

    /// `--web` as given: `off`, `PORT`, `ADDR:PORT`, with the options of an
    /// endpoint URL after commas (`0.0.0.0:6040,sign=optional`).
    pub fn parse(s: &str) -> Result<Option<WebConfig>, WebError> {
        if s == "off" {
            return Ok(None);
        }
        let ep: Endpoint = format!("tcpin:{s}")
            .parse()
            .map_err(|_| WebError::Addr(s.to_string()))?;
        let EndpointSpec::TcpIn { addr } = ep.spec else {
            return Err(WebError::Addr(s.to_string()));
        };
        Ok(Some(WebConfig {
            addr,
            opts: ep.opts,
            explicit: true,
            insecure: false,
            access: guard::Access::default(),
        }))
    }

    /// Refuses a network-facing server while nothing is signed, unless told.
    pub fn check(&self, signing_key_set: bool) -> Result<(), WebError> {
        if !self.addr.ip().is_loopback() && !signing_key_set {
            if !self.insecure {
                return Err(WebError::Insecure { addr: self.addr });
            }
            tracing::warn!(
                "web {} accepts commands from the network without signing; set a key (--signing-key or SETUP_SIGNING)",
                self.addr
            );
        }
        if self.access.any_origin() {
            tracing::warn!(
                "web: --web-origins '*': any web page the pilot opens may command the vehicle"
            );
        }
        Ok(())
    }
}

/// What the page shows beside the MAVLink traffic.
#[derive(Debug, Clone, Default)]
pub struct WebContext {
    /// The `.tlog` folder, if recording.
    pub log_dir: Option<PathBuf>,
    /// The plant the gains are analysed on (the built-in board's, or eq 18).
    pub plant: Option<PlantSpec>,
    /// The hub's status (links and their counters), once a second.
    pub status: Option<watch::Receiver<Arc<str>>>,
    /// Where BlueOS's settings store is kept (`bag.json` in the data
    /// folder); `None`: in memory only.
    pub bag_file: Option<PathBuf>,
}

/// What every handler shares.
struct WebState {
    hub: HubTx,
    link_cfg: LinkConfig,
    rest: rest::RestLink,
    /// BlueOS's services: the settings store, the system's load.
    services: blueos::Services,
    // Read by the page's routes.
    #[allow(dead_code)]
    ctx: WebContext,
}

/// Binds the server and runs it on a thread of its own until the hub stops:
/// nothing the browser end does (JSON for a page, a log's series, the
/// settings store's writes, a slow client) runs on the control loop's
/// thread. `Ok(None)`: the default address was taken, and the daemon goes on
/// without it.
pub async fn start(
    cfg: WebConfig,
    hub: HubTx,
    ctx: WebContext,
) -> Result<Option<SocketAddr>, WebError> {
    let (bound_tx, bound_rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("rovpilot-web".into())
        .spawn(move || {
            let rt = match tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                Ok(rt) => rt,
                Err(e) => {
                    let _ = bound_tx.send(Err(WebError::Thread(e)));
                    return;
                }
            };
            rt.block_on(async move {
                match bind(cfg, hub, ctx).await {
                    Ok(Some((addr, serve))) => {
                        let _ = bound_tx.send(Ok(Some(addr)));
                        serve.await;
                    }
                    Ok(None) => {
                        let _ = bound_tx.send(Ok(None));
                    }
                    Err(e) => {
                        let _ = bound_tx.send(Err(e));
                    }
                }
            });
        })
        .map_err(WebError::Thread)?;
    bound_rx.await.unwrap_or(Ok(None))
}

/// Binds the address and brings the REST link up; the server to run.
async fn bind(
    cfg: WebConfig,
    hub: HubTx,
    ctx: WebContext,
) -> Result<Option<(SocketAddr, impl std::future::Future<Output = ()>)>, WebError> {
    let listener = match tokio::net::TcpListener::bind(cfg.addr).await {
        Ok(l) => l,
        Err(e) if !cfg.explicit => {
            tracing::warn!("web page and mavlink2rest API off: {}: {e}", cfg.addr);
            return Ok(None);
        }
        Err(err) => {
            return Err(WebError::Bind {
                addr: cfg.addr,
                err,
            })
        }
    };
    let addr = listener.local_addr().unwrap_or(cfg.addr);
    let link_cfg = LinkConfig {
        role: Role::Gcs,
        opts: cfg.opts,
    };
    let Some(rest) = rest::RestLink::start(&hub, link_cfg, addr).await else {
        return Ok(None);
    };
    let state = Arc::new(WebState {
        hub: hub.clone(),
        link_cfg,
        rest,
        services: blueos::Services::new(bag::Bag::open(ctx.bag_file.clone())),
        ctx,
    });
    let app = routes(state).layer(axum::middleware::from_fn_with_state(
        Arc::new(cfg.access.clone()),
        guard::guard,
    ));
    let stopped = async move { hub.closed().await };
    let listener = guard::NoDelayListener(listener);
    tracing::info!("web page and mavlink2rest API on http://{addr}/");
    Ok(Some((addr, async move {
        let served = axum::serve(
            listener,
            app.into_make_service_with_connect_info::<guard::Conn>(),
        )
        .with_graceful_shutdown(stopped)
        .await;
        if let Err(e) = served {
            tracing::error!("web server: {e}");
        }
    })))
}

fn routes(state: Arc<WebState>) -> Router {
    let api = Router::new()
        .route("/v1/ws/mavlink", get(ws::upgrade))
        .route("/ws/mavlink", get(ws::upgrade))
        .route("/info", get(rest::info))
        .route("/v1/info", get(rest::info))
        .route("/status", get(|| async { StatusCode::NO_CONTENT }))
        .merge(rest::routes("/v1"))
        .merge(rest::routes(""));
    Router::new()
        .merge(api.clone())
        .nest("/mavlink2rest", api)
        .merge(page::routes(&state.ctx))
        .merge(blueos::routes())
        .with_state(state)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn web_addresses_parse_as_endpoints_do() {
        assert_eq!(WebConfig::parse("off").unwrap(), None);
        let c = WebConfig::parse("6041").unwrap().unwrap();
        assert_eq!(c.addr, "127.0.0.1:6041".parse().unwrap());
        assert!(c.explicit);
        let c = WebConfig::parse("0.0.0.0:6040,sign=optional")
            .unwrap()
            .unwrap();
        assert_eq!(c.addr, "0.0.0.0:6040".parse().unwrap());
        assert_eq!(c.opts.sign, Some(crate::signing::SignPolicy::Optional));
        assert!(WebConfig::parse("nowhere").is_err());
        assert!(WebConfig::parse("127.0.0.1:6040,bogus").is_err());
    }

    #[test]
    fn the_network_needs_signing_or_a_word() {
        let mut c = WebConfig::parse("0.0.0.0:6040").unwrap().unwrap();
        assert!(matches!(c.check(false), Err(WebError::Insecure { .. })));
        assert!(c.check(true).is_ok());
        c.insecure = true;
        assert!(c.check(false).is_ok());
        assert!(WebConfig::default_loopback().check(false).is_ok());
    }
}
