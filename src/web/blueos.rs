//! The BlueOS services Cockpit asks at the vehicle's address, answered on
//! the daemon's web port as BlueOS answers them, so that a Cockpit pointed
//! at this vehicle imports its Submarine views and joystick mapping, keeps
//! its settings on the vehicle, and polls nothing in a loop:
//!
//! | route | what it is |
//! | --- | --- |
//! | `GET /bag/v1.0/get/PATH`, `POST /bag/v1.0/set/PATH` | the settings store ([`super::bag`]): a missing path is 400 `{"detail":"Invalid path"}` |
//! | `/mavlink2rest/info` | (with the API's routes, [`super::rest`]) the mavlink2rest release whose API this serves |
//! | `/ardupilot-manager/v1.0/firmware_info` | the ArduSub release the vehicle presents itself as |
//! | `/helper/v1.0/web_services` | BlueOS's extensions: none |
//! | `/system-information/system/{cpu,temperature,network}` | the topside computer ([`super::sysinfo`]) |
//!
//! In: HTTP requests (past [`super::guard`]). Out: JSON, the bag's file.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::{json, Value};

use super::bag::{self, Bag, BagError};
use super::sysinfo::{self, CpuLoad};
use super::WebState;
use crate::vehicle::ARDUSUB_COMPAT_VERSION;

/// What the routes share.
pub(super) struct Services {
    pub bag: Bag,
    cpu: CpuLoad,
}

impl Services {
    pub fn new(bag: Bag) -> Services {
        Services {
            bag,
            cpu: CpuLoad::default(),
        }
    }
}

pub(super) fn routes() -> Router<Arc<WebState>> {
    Router::new()
        .route("/bag/v1.0/get/{*path}", get(bag_get))
        .route(
            "/bag/v1.0/set/{*path}",
            post(bag_set).layer(DefaultBodyLimit::max(bag::MAX_BODY_BYTES)),
        )
        .route("/ardupilot-manager/v1.0/firmware_info", get(firmware_info))
        .route(
            "/helper/v1.0/web_services",
            get(|| async { Json(json!([])) }),
        )
        .route("/system-information/system/cpu", get(cpu))
        .route(
            "/system-information/system/temperature",
            get(|| async { Json(sysinfo::temperatures()) }),
        )
        .route(
            "/system-information/system/network",
            get(|| async { Json(sysinfo::networks()) }),
        )
}

/// A bag error as BlueOS sends it: `{"detail": ...}` with its status.
fn refused(e: BagError) -> Response {
    let status = match e {
        BagError::InvalidPath | BagError::NotAFolder(_) | BagError::NotJson(_) => {
            StatusCode::BAD_REQUEST
        }
        BagError::TooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
        BagError::Io { .. } => StatusCode::INTERNAL_SERVER_ERROR,
    };
    if let BagError::Io { .. } = &e {
        tracing::error!("settings store: {e}");
    }
    (status, Json(json!({"detail": e.to_string()}))).into_response()
}

async fn bag_get(State(st): State<Arc<WebState>>, Path(path): Path<String>) -> Response {
    match st.services.bag.get(&path) {
        Ok(v) => Json(v).into_response(),
        Err(e) => refused(e),
    }
}

async fn bag_set(
    State(st): State<Arc<WebState>>,
    Path(path): Path<String>,
    body: Bytes,
) -> Response {
    let value = match bag::body_value(&body) {
        Ok(v) => v,
        Err(e) => return refused(e),
    };
    match st.services.bag.set(&path, value).await {
        Ok(()) => Json(Value::Null).into_response(),
        Err(e) => refused(e),
    }
}

async fn firmware_info() -> Json<Value> {
    let (a, b, c) = ARDUSUB_COMPAT_VERSION;
    Json(json!({"version": format!("{a}.{b}.{c}"), "type": "DEV"}))
}

async fn cpu(State(st): State<Arc<WebState>>) -> Json<Value> {
    Json(st.services.cpu.report())
}
