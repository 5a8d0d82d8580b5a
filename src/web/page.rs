//! rovpilot's own page: served at `/`, its assets compiled into the binary
//! (nothing is fetched from elsewhere), and the JSON it reads beside the
//! MAVLink WebSocket.
//!
//! In: HTTP requests. Out: the page's files.

use std::sync::Arc;

use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;

use super::WebState;

const INDEX_HTML: &str = include_str!("assets/index.html");

pub(super) fn routes() -> Router<Arc<WebState>> {
    Router::new().route("/", get(index))
}

async fn index() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        INDEX_HTML,
    )
}
