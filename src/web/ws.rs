//! One WebSocket client, one ground-station link of the hub.
//!
//! In: text frames of one MAVLink frame's JSON each (mavlink2rest's legacy
//! schema), each answered with `Ok(N)` (N bytes went to the hub) or the
//! reason it was refused; the frames the hub queues on the link. Out: the
//! frames, encoded as MAVLink 2 with the header's system, component and
//! sequence, to the hub; the hub's frames whose message name matches the
//! client's `?filter=` as JSON text frames. A client that reads slowly
//! fills its link's queue, and the hub drops and counts rather than wait.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{ConnectInfo, Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use futures_util::{SinkExt, StreamExt};
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::Message as _;
use regex::Regex;
use serde::Deserialize;
use tokio::sync::mpsc;

use super::legacy::{self, Header};
use super::WebState;
use crate::link::{new_link_id, HubEvent, LinkCounters, LinkTx, LINK_QUEUE};
use crate::mav::{Encoder, Frame};

/// Replies (`Ok(N)`) waiting to be written; more are dropped.
const REPLY_QUEUE: usize = 64;

/// Frames encoded to JSON in one turn of the writer before it gives the
/// runtime back (each is some microseconds of work on the hub's thread).
const PER_TURN: usize = 8;

#[derive(Deserialize)]
pub(super) struct WsQuery {
    filter: Option<String>,
}

/// `GET /v1/ws/mavlink[?filter=REGEX]`.
pub(super) async fn upgrade(
    ws: WebSocketUpgrade,
    Query(q): Query<WsQuery>,
    ConnectInfo(conn): ConnectInfo<super::guard::Conn>,
    State(st): State<Arc<WebState>>,
) -> Response {
    let peer = conn.peer;
    let filter = match q.filter.as_deref().map(Regex::new).transpose() {
        Ok(f) => Filter::new(f),
        Err(e) => return (StatusCode::BAD_REQUEST, format!("filter: {e}")).into_response(),
    };
    ws.on_upgrade(move |socket| run(socket, filter, st, peer))
}

/// Which message names a client asked for, remembered per id.
pub(super) struct Filter {
    re: Option<Regex>,
    seen: HashMap<u32, bool>,
}

impl Filter {
    pub(super) fn new(re: Option<Regex>) -> Filter {
        Filter {
            re,
            seen: HashMap::new(),
        }
    }

    fn wants(&mut self, id: u32) -> bool {
        let re = match &self.re {
            None => return true,
            Some(re) => re,
        };
        *self.seen.entry(id).or_insert_with(|| {
            MavMessage::default_message_from_id(id).is_some_and(|m| re.is_match(m.message_name()))
        })
    }
}

/// A frame as the JSON text mavlink2rest pushes; `None` for a frame the
/// dialect cannot decode (it is counted as dropped).
pub(super) fn frame_text(f: &Frame) -> Option<String> {
    let msg = f.decode().ok()?;
    let h = Header {
        system_id: f.sys_id(),
        component_id: f.comp_id(),
        sequence: f.seq(),
    };
    legacy::frame_json(h, &msg).ok().map(|v| v.to_string())
}

/// A client's JSON as a frame.
pub(super) fn text_frame(text: &str) -> Result<Frame, legacy::LegacyError> {
    let (h, msg) = legacy::from_json(text)?;
    let f = Encoder::new(h.system_id, h.component_id).encode(&msg);
    Ok(f.with_seq(h.sequence).unwrap_or(f))
}

async fn run(socket: WebSocket, mut filter: Filter, st: Arc<WebState>, peer: SocketAddr) {
    let id = new_link_id();
    let counters = Arc::new(LinkCounters::default());
    let (tx, mut rx) = mpsc::channel::<Frame>(LINK_QUEUE);
    let up = HubEvent::LinkUp {
        id,
        name: format!("web:ws {peer}"),
        cfg: st.link_cfg,
        tx: LinkTx::Queue(tx),
        counters: counters.clone(),
    };
    if st.hub.send(up).await.is_err() {
        return;
    }
    let (mut sink, mut stream) = socket.split();
    let (reply_tx, mut reply_rx) = mpsc::channel::<String>(REPLY_QUEUE);
    let reading = async {
        while let Some(Ok(m)) = stream.next().await {
            let text = match m {
                Message::Text(t) => t,
                Message::Close(_) => break,
                _ => continue,
            };
            counters
                .bytes_in
                .fetch_add(text.len() as u64, Ordering::Relaxed);
            let reply = match text_frame(text.as_str()) {
                Ok(frame) => {
                    counters.frames_in.fetch_add(1, Ordering::Relaxed);
                    let n = frame.bytes().len();
                    if st.hub.send(HubEvent::Frame { id, frame }).await.is_err() {
                        break;
                    }
                    format!("Ok({n})")
                }
                Err(e) => {
                    counters
                        .garbage_bytes
                        .fetch_add(text.len() as u64, Ordering::Relaxed);
                    e.to_string()
                }
            };
            let _ = reply_tx.try_send(reply);
        }
    };
    let writing = async {
        loop {
            let first = tokio::select! {
                f = rx.recv() => match f {
                    Some(f) => Out::Frame(f),
                    None => break,
                },
                r = reply_rx.recv() => match r {
                    Some(r) => Out::Reply(r),
                    None => break,
                },
            };
            // What is already queued goes in one flush, a few at a time.
            let mut next = Some(first);
            let mut fed = 0;
            while let Some(out) = next.take() {
                let text = match out {
                    Out::Frame(f) if !filter.wants(f.msg_id()) => None,
                    Out::Frame(f) => match frame_text(&f) {
                        Some(t) => {
                            counters.sent(t.len());
                            Some(t)
                        }
                        None => {
                            counters.drops.fetch_add(1, Ordering::Relaxed);
                            None
                        }
                    },
                    Out::Reply(r) => Some(r),
                };
                if let Some(t) = text {
                    if sink.feed(Message::Text(t.into())).await.is_err() {
                        return;
                    }
                    fed += 1;
                }
                if fed < PER_TURN {
                    next = match rx.try_recv() {
                        Ok(f) => Some(Out::Frame(f)),
                        Err(_) => reply_rx.try_recv().ok().map(Out::Reply),
                    };
                }
            }
            if sink.flush().await.is_err() {
                return;
            }
            // The hub shares this thread: a turn's encoding stays short.
            tokio::task::yield_now().await;
        }
        // The hub let go (the daemon is stopping): what it queued is out.
        let _ = sink.close().await;
    };
    tokio::select! {
        _ = reading => {}
        _ = writing => {}
    }
    let _ = st.hub.send(HubEvent::LinkDown { id }).await;
}

// A frame is inline (as in the hub's events): the hot path, no allocation.
#[allow(clippy::large_enum_variant)]
enum Out {
    Frame(Frame),
    Reply(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filter_matches_message_names() {
        let mut f = Filter::new(Some(Regex::new("^(HEARTBEAT|ATTITUDE)$").unwrap()));
        assert!(f.wants(0));
        assert!(f.wants(30));
        assert!(!f.wants(1));
        assert!(!f.wants(999_999), "an unknown id");
        let mut send_only = Filter::new(Some(Regex::new("SEND_ONLY").unwrap()));
        assert!(!(0..400).any(|id| send_only.wants(id)));
        assert!(Filter::new(None).wants(1));
    }

    #[test]
    fn json_in_is_a_mavlink2_frame_with_its_header() {
        let f = text_frame(
            r#"{"header":{"system_id":255,"component_id":240,"sequence":9},
                "message":{"type":"HEARTBEAT","mavtype":{"type":"MAV_TYPE_GCS"},
                "autopilot":{"type":"MAV_AUTOPILOT_INVALID"},"base_mode":{"bits":0},
                "custom_mode":0,"system_status":{"type":"MAV_STATE_ACTIVE"},"mavlink_version":3}}"#,
        )
        .unwrap();
        assert_eq!(
            (f.sys_id(), f.comp_id(), f.seq(), f.msg_id()),
            (255, 240, 9, 0)
        );
        assert_eq!(f.version(), crate::mav::Version::V2);
        let back: serde_json::Value = serde_json::from_str(&frame_text(&f).unwrap()).unwrap();
        assert_eq!(back["header"]["sequence"], 9);
        assert_eq!(back["message"]["mavtype"]["type"], "MAV_TYPE_GCS");
    }
}
