//! rovpilot's own page: served at `/`, its assets compiled into the binary
//! (hand-written HTML, CSS and JavaScript; nothing is fetched from
//! elsewhere), and the JSON it reads beside the MAVLink WebSocket.
//!
//! | route | what it is |
//! | --- | --- |
//! | `/`, `/assets/NAME` | the page and its scripts and style |
//! | `/api/status` | the hub's status with per-link rates ([`page_api`]) |
//! | `/api/params` | the parameter table: units, ranges, descriptions |
//! | `/api/modes` | ArduSub's modes, which this vehicle flies, why not the rest |
//! | `/api/gains?kp=&ki=` | a PI's step response and margins on the daemon's plant |
//! | `/api/logs`, `/api/logs/NAME`, `/api/logs/NAME/series` | the `.tlog`s, one, a plot's series ([`page_logs`]) |
//!
//! The page flies the vehicle through the WebSocket (`/v1/ws/mavlink`) as
//! Cockpit does; these routes only read.
//!
//! In: HTTP requests; the daemon's [`WebContext`] (log folder, plant, the
//! hub's status). Out: the page's files and JSON.

use std::sync::Arc;

use axum::extract::Path;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;

use super::{page_api, page_logs, WebContext, WebState};

/// One file of the page.
struct Asset {
    name: &'static str,
    content_type: &'static str,
    text: &'static str,
}

const INDEX_HTML: &str = include_str!("assets/index.html");

/// The page's files under `/assets/`.
const ASSETS: &[Asset] = &[
    Asset {
        name: "style.css",
        content_type: "text/css; charset=utf-8",
        text: include_str!("assets/style.css"),
    },
    Asset {
        name: "app.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/app.js"),
    },
    Asset {
        name: "mav.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/mav.js"),
    },
    Asset {
        name: "chart.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/chart.js"),
    },
    Asset {
        name: "live.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/live.js"),
    },
    Asset {
        name: "params.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/params.js"),
    },
    Asset {
        name: "gains.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/gains.js"),
    },
    Asset {
        name: "logs.js",
        content_type: "text/javascript; charset=utf-8",
        text: include_str!("assets/logs.js"),
    },
    Asset {
        name: "icon.svg",
        content_type: "image/svg+xml",
        text: include_str!("assets/icon.svg"),
    },
];

/// The page's routes. Starts the status watcher that computes link rates
/// (a task that ends when the hub drops the status channel).
pub(super) fn routes(ctx: &WebContext) -> Router<Arc<WebState>> {
    let rates = page_api::StatusRates::start(ctx.status.clone());
    Router::new()
        .route("/", get(index))
        .route("/index.html", get(index))
        .route("/favicon.ico", get(favicon))
        .route("/assets/{name}", get(asset))
        .route("/api/params", get(page_api::params))
        .route("/api/modes", get(page_api::modes))
        .route("/api/gains", get(page_api::gains))
        .route("/api/logs", get(page_logs::list))
        .route("/api/logs/{name}", get(page_logs::download))
        .route("/api/logs/{name}/series", get(page_logs::series))
        .merge(
            Router::new()
                .route("/api/status", get(page_api::status))
                .with_state(rates),
        )
}

/// Assets change with the binary: the browser asks again each time rather
/// than keep a copy from an older daemon.
const NO_CACHE: (header::HeaderName, &str) = (header::CACHE_CONTROL, "no-cache");

async fn index() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8"), NO_CACHE],
        INDEX_HTML,
    )
}

async fn favicon() -> Response {
    asset(Path("icon.svg".to_string())).await
}

async fn asset(Path(name): Path<String>) -> Response {
    match ASSETS.iter().find(|a| a.name == name) {
        Some(a) => ([(header::CONTENT_TYPE, a.content_type), NO_CACHE], a.text).into_response(),
        None => (StatusCode::NOT_FOUND, format!("no asset {name:?}")).into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_names_only_assets_that_exist() {
        // Every `/assets/NAME` the page and its scripts load is served.
        let texts = std::iter::once(INDEX_HTML).chain(ASSETS.iter().map(|a| a.text));
        for text in texts {
            for (i, _) in text.match_indices("/assets/") {
                let rest = &text[i + "/assets/".len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '.' || *c == '_')
                    .collect();
                assert!(
                    ASSETS.iter().any(|a| a.name == name),
                    "/assets/{name} is not served"
                );
            }
        }
    }

    #[test]
    fn nothing_comes_from_another_origin() {
        for a in ASSETS.iter().map(|a| a.text).chain([INDEX_HTML]) {
            for bad in ["http://", "https://", "//cdn", "@import"] {
                // The SVG's namespace is a name, not a fetch.
                let hits = a
                    .match_indices(bad)
                    .filter(|(i, _)| !a[*i..].starts_with("http://www.w3.org/"))
                    .count();
                assert_eq!(hits, 0, "{bad} in an asset");
            }
        }
    }
}
