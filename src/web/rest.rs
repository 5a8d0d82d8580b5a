//! mavlink2rest's REST side: the last message of each kind per vehicle and
//! component, with when it came and how often, and frames sent by POST.
//!
//! In: the frames the hub routes to one ground-station link of its own
//! (`web:rest`), as to any other; `POST /v1/mavlink` bodies. Out: the tree
//! `vehicles/<sysid>/components/<compid>/messages/<NAME>` holding
//! `{"message":{...},"status":{"time":{"first_update","last_update","counter","frequency"}}}`,
//! whole or at a JSON pointer below `/v1/mavlink`; POSTed frames to the hub
//! from that link.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime};

use axum::extract::{Path, Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::Deserialize;
use serde_json::{json, Map, Value};
use tokio::sync::mpsc;

use super::legacy;
use super::ws::text_frame;
use super::WebState;
use crate::link::LINK_QUEUE;
use crate::link::{new_link_id, HubEvent, HubTx, LinkConfig, LinkCounters, LinkId, LinkTx};
use crate::mav::Frame;

/// One kind of message from one component.
struct Entry {
    frame: Frame,
    first: SystemTime,
    last: SystemTime,
    counter: u64,
    /// Messages per second over the last whole second.
    frequency: f64,
    window_start: Instant,
    window_count: u64,
}

/// Every component's last messages, by message id.
#[derive(Default)]
struct Tree(BTreeMap<(u8, u8), BTreeMap<u32, Entry>>);

impl Tree {
    fn update(&mut self, frame: Frame, now: Instant, wall: SystemTime) {
        let msgs = self.0.entry((frame.sys_id(), frame.comp_id())).or_default();
        match msgs.get_mut(&frame.msg_id()) {
            Some(e) => {
                e.frame = frame;
                e.last = wall;
                e.counter += 1;
                e.window_count += 1;
                let dt = now.saturating_duration_since(e.window_start).as_secs_f64();
                if dt >= 1.0 {
                    e.frequency = e.window_count as f64 / dt;
                    e.window_start = now;
                    e.window_count = 0;
                }
            }
            None => {
                msgs.insert(
                    frame.msg_id(),
                    Entry {
                        frame,
                        first: wall,
                        last: wall,
                        counter: 1,
                        frequency: 0.0,
                        window_start: now,
                        window_count: 0,
                    },
                );
            }
        }
    }

    fn to_json(&self) -> Value {
        let mut vehicles = Map::new();
        for (&(sys, comp), msgs) in &self.0 {
            let mut messages = Map::new();
            for e in msgs.values() {
                let Ok(msg) = e.frame.decode() else { continue };
                let Ok(body) = legacy::to_legacy(&msg) else {
                    continue;
                };
                let name = body["type"].as_str().unwrap_or_default().to_string();
                messages.insert(
                    name,
                    json!({
                        "message": body,
                        "status": {"time": {
                            "first_update": rfc3339(e.first),
                            "last_update": rfc3339(e.last),
                            "counter": e.counter,
                            "frequency": e.frequency,
                        }},
                    }),
                );
            }
            let vehicle = vehicles
                .entry(sys.to_string())
                .or_insert_with(|| json!({"components": {}}));
            vehicle["components"][comp.to_string()] = json!({ "messages": messages });
        }
        json!({ "vehicles": vehicles })
    }
}

/// UTC as RFC 3339 with milliseconds (`2026-12-20T22:01:49.123Z`).
fn rfc3339(t: SystemTime) -> String {
    let [y, m, d, hh, mm, ss] = crate::recorder::utc_civil(t);
    let ms = t
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_millis());
    format!("{y:04}-{m:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}.{ms:03}Z")
}

/// The REST tree's link of the hub.
pub(super) struct RestLink {
    id: LinkId,
    counters: Arc<LinkCounters>,
    tree: Arc<Mutex<Tree>>,
}

impl RestLink {
    /// Announces the link and starts feeding the tree; `None` when the hub
    /// is gone already.
    pub(super) async fn start(hub: &HubTx, cfg: LinkConfig, addr: SocketAddr) -> Option<RestLink> {
        let id = new_link_id();
        let counters = Arc::new(LinkCounters::default());
        let (tx, mut rx) = mpsc::channel::<Frame>(LINK_QUEUE);
        let up = HubEvent::LinkUp {
            id,
            name: format!("web:rest http://{addr}/v1/mavlink"),
            cfg,
            tx: LinkTx::Queue(tx),
            counters: counters.clone(),
        };
        hub.send(up).await.ok()?;
        let tree = Arc::new(Mutex::new(Tree::default()));
        let (fed, seen) = (tree.clone(), counters.clone());
        tokio::spawn(async move {
            // What has queued meanwhile goes in under the same lock, with
            // one reading of the clocks: under a flood of broadcasts this
            // link gets every one of them.
            while let Some(first) = rx.recv().await {
                let (now, wall) = (Instant::now(), SystemTime::now());
                let Ok(mut t) = fed.lock() else { break };
                let mut next = Some(first);
                let mut n = 0;
                while let Some(f) = next.take() {
                    seen.sent(f.bytes().len());
                    t.update(f, now, wall);
                    n += 1;
                    if n < 256 {
                        next = rx.try_recv().ok();
                    }
                }
            }
        });
        Some(RestLink { id, counters, tree })
    }

    fn json(&self) -> Value {
        self.tree.lock().map(|t| t.to_json()).unwrap_or(Value::Null)
    }
}

pub(super) fn routes(prefix: &str) -> Router<Arc<WebState>> {
    Router::new()
        .route(&format!("{prefix}/mavlink"), get(tree).post(post))
        .route(&format!("{prefix}/mavlink/{{*pointer}}"), get(pointer))
        .route(&format!("{prefix}/helper/mavlink"), get(helper))
}

async fn tree(State(st): State<Arc<WebState>>) -> Json<Value> {
    Json(st.rest.json())
}

async fn pointer(State(st): State<Arc<WebState>>, Path(p): Path<String>) -> Response {
    let all = st.rest.json();
    match all.pointer(&format!("/{}", p.trim_end_matches('/'))) {
        Some(v) => Json(v.clone()).into_response(),
        None => (StatusCode::NOT_FOUND, format!("nothing at /v1/mavlink/{p}")).into_response(),
    }
}

async fn post(State(st): State<Arc<WebState>>, body: String) -> Response {
    let frame = match text_frame(&body) {
        Ok(f) => f,
        Err(e) => return (StatusCode::BAD_REQUEST, e.to_string()).into_response(),
    };
    let n = frame.bytes().len();
    let c = &st.rest.counters;
    c.frames_in.fetch_add(1, Ordering::Relaxed);
    c.bytes_in.fetch_add(body.len() as u64, Ordering::Relaxed);
    let ev = HubEvent::Frame {
        id: st.rest.id,
        frame,
    };
    match st.hub.send(ev).await {
        Ok(()) => format!("Ok({n})").into_response(),
        Err(_) => (StatusCode::SERVICE_UNAVAILABLE, "the daemon is stopping").into_response(),
    }
}

#[derive(Deserialize)]
struct HelperQuery {
    name: String,
}

async fn helper(Query(q): Query<HelperQuery>) -> Response {
    match legacy::template(&q.name) {
        Ok(v) => Json(v).into_response(),
        Err(e) => (StatusCode::NOT_FOUND, e.to_string()).into_response(),
    }
}

/// `GET /info`, as mavlink2rest answers it.
/// The mavlink2rest release whose API the browser end serves: the legacy
/// JSON schema, and MANUAL_CONTROL with its extension fields, which Cockpit
/// checks `/mavlink2rest/info` for (0.11.19 or later).
pub const MAVLINK2REST_API_VERSION: &str = "0.11.19";

/// mavlink2rest's `/info`: the service and the API's release (rovpilot's
/// own version beside them).
pub(super) async fn info() -> Json<Value> {
    Json(json!({
        "version": 0,
        "rovpilot_version": env!("CARGO_PKG_VERSION"),
        "service": {
            "name": "rovpilot",
            "version": MAVLINK2REST_API_VERSION,
            "sha": option_env!("ROVPILOT_GIT_SHA").unwrap_or(""),
            "build_date": "",
            "authors": env!("CARGO_PKG_AUTHORS"),
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::*;

    #[test]
    fn the_tree_holds_the_last_of_each_kind_with_its_rate() {
        let mut tree = Tree::default();
        let mut enc = Encoder::new(1, 1);
        let t0 = Instant::now();
        let wall = SystemTime::UNIX_EPOCH + std::time::Duration::from_millis(1_700_000_000_123);
        for i in 0..=20u32 {
            let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: i * 50,
                yaw: i as f32 * 0.01,
                ..Default::default()
            });
            let at = t0 + std::time::Duration::from_millis(u64::from(i) * 50);
            tree.update(enc.encode(&att), at, wall);
        }
        let v = tree.to_json();
        let e = &v["vehicles"]["1"]["components"]["1"]["messages"]["ATTITUDE"];
        assert_eq!(e["message"]["time_boot_ms"], 1000);
        assert_eq!(e["status"]["time"]["counter"], 21);
        assert_eq!(e["status"]["time"]["frequency"], 20.0);
        assert_eq!(
            e["status"]["time"]["first_update"],
            "2023-11-14T22:13:20.123Z"
        );
        assert!(v
            .pointer("/vehicles/1/components/1/messages/ATTITUDE/message/yaw")
            .is_some());
    }
}
