//! Who may command the vehicle through the browser end, through the real
//! binary on real sockets: a page from another site can neither open the
//! WebSocket nor POST a frame (the `text/plain` POST browsers send across
//! sites without a preflight), and nothing reaches the vehicle; a page
//! under a rebinding name is refused whatever it asks; a listed origin
//! (a Cockpit served from another port) flies the vehicle and gets CORS
//! headers; scripts without an Origin work as before; each connection is
//! logged once.

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use common::{free_tcp_port, free_udp_port, temp_dir, wait_tcp, Daemon};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

const COCKPIT: &str = "http://127.0.0.1:5173";
const EVIL: &str = "http://evil.example";

fn arm_json() -> String {
    json!({"header": {"system_id": 255, "component_id": 240, "sequence": 1},
           "message": {"type": "COMMAND_LONG", "target_system": 1, "target_component": 1,
                       "command": {"type": "MAV_CMD_COMPONENT_ARM_DISARM"},
                       "param1": 1.0, "confirmation": 0}})
    .to_string()
}

/// One HTTP/1.1 exchange on a fresh connection: the status, the head's
/// lines lowercased, the body.
fn http(port: u16, head: &str, body: &str) -> (u16, String, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    let req = format!(
        "{head}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out).to_string();
    let (h, b) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = h
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, h.to_ascii_lowercase(), b.to_string())
}

fn post(port: u16, host: &str, origin: Option<&str>, body: &str) -> (u16, String, String) {
    let origin = origin.map_or(String::new(), |o| format!("Origin: {o}\r\n"));
    http(
        port,
        &format!("POST /v1/mavlink HTTP/1.1\r\nHost: {host}\r\n{origin}Content-Type: text/plain;charset=UTF-8\r\n"),
        body,
    )
}

/// Whether the vehicle's last HEARTBEAT in the REST tree says armed.
fn armed(port: u16) -> bool {
    let (status, _, body) = http(
        port,
        &format!("GET /v1/mavlink/vehicles/1/components/1/messages/HEARTBEAT/message/base_mode HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"),
        "",
    );
    assert_eq!(status, 200, "{body}");
    let v: Value = serde_json::from_str(&body).unwrap();
    v["bits"].as_u64().unwrap() & 128 != 0
}

/// Opens the WebSocket with `origin`; `Err(status)` when refused.
async fn open_ws(
    port: u16,
    origin: Option<&str>,
) -> Result<
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>,
    u16,
> {
    let mut req = format!("ws://127.0.0.1:{port}/v1/ws/mavlink")
        .into_client_request()
        .unwrap();
    if let Some(o) = origin {
        req.headers_mut().insert("origin", o.parse().unwrap());
    }
    match tokio_tungstenite::connect_async(req).await {
        Ok((ws, _)) => Ok(ws),
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => Err(r.status().as_u16()),
        Err(e) => panic!("{e}"),
    }
}

/// Arms through an open socket; the COMMAND_ACK's result.
async fn arm_over(
    ws: &mut tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >,
) -> Option<String> {
    ws.send(Message::text(arm_json())).await.unwrap();
    let end = tokio::time::Instant::now() + Duration::from_secs(3);
    while let Ok(Some(Ok(m))) = tokio::time::timeout_at(end, ws.next()).await {
        let Message::Text(t) = m else { continue };
        if let Ok(v) = serde_json::from_str::<Value>(&t) {
            if v["message"]["type"] == "COMMAND_ACK" {
                return v["message"]["result"]["type"].as_str().map(String::from);
            }
        }
    }
    None
}

/// `run --sitl` with its web end on `port` and the `--web-origins` given.
fn start(dir: &std::path::Path, port: u16, origins: &str) -> Daemon {
    let gcs = format!("udpin:127.0.0.1:{}", free_udp_port());
    let web = port.to_string();
    let d = Daemon::start(
        &[
            "run",
            "--sitl",
            "--gcs",
            &gcs,
            "--params",
            "p.parm",
            "--log",
            "off",
            "--web",
            &web,
            "--web-origins",
            origins,
        ],
        dir,
    );
    assert!(wait_tcp(port), "no web server");
    d
}

#[test]
fn a_foreign_page_cannot_command_and_a_listed_one_can() {
    let dir = temp_dir("web-guard");
    let port = free_tcp_port();
    let _d = start(&dir, port, COCKPIT);
    let host = format!("127.0.0.1:{port}");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    // The vehicle is up (its HEARTBEAT in the tree) and can be armed.
    assert!(common::eventually(Duration::from_secs(5), || {
        http(
        port,
        &format!("GET /v1/mavlink/vehicles/1/components/1/messages/HEARTBEAT HTTP/1.1\r\nHost: {host}\r\n"),
        ""
    )
    .0 == 200
    }));
    std::thread::sleep(Duration::from_millis(1500));

    // A page from another site: its socket is refused before the upgrade,
    // its text/plain POST before the body is read, its preflight too.
    assert_eq!(rt.block_on(open_ws(port, Some(EVIL))).err(), Some(403));
    let (status, head, body) = post(port, &host, Some(EVIL), &arm_json());
    assert_eq!(status, 403, "{body}");
    assert!(body.contains("--web-origins"), "{body}");
    assert!(!head.contains("access-control-allow-origin"), "{head}");
    let (status, head, _) = http(
        port,
        &format!("OPTIONS /v1/mavlink HTTP/1.1\r\nHost: {host}\r\nOrigin: {EVIL}\r\nAccess-Control-Request-Method: POST\r\n"),
        "",
    );
    assert_eq!(status, 403);
    assert!(!head.contains("access-control-allow-origin"), "{head}");
    // The refusal does not wait for the body (a Content-Length of 4096
    // and no byte of it sent).
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    write!(
        s,
        "POST /v1/mavlink HTTP/1.1\r\nHost: {host}\r\nOrigin: {EVIL}\r\nContent-Type: text/plain\r\nContent-Length: 4096\r\n\r\n"
    )
    .unwrap();
    let mut buf = [0u8; 64];
    let n = s.read(&mut buf).expect("answered before the body");
    assert!(String::from_utf8_lossy(&buf[..n]).starts_with("HTTP/1.1 403"));
    // A DNS-rebinding page: the vehicle's address under the attacker's
    // name. Refused whatever it asks, even a read.
    let evil_host = format!("evil.example:{port}");
    let (status, _, _) = post(
        port,
        &evil_host,
        Some(&format!("http://{evil_host}")),
        &arm_json(),
    );
    assert_eq!(status, 403);
    let (status, _, body) = http(
        port,
        &format!("GET /api/params HTTP/1.1\r\nHost: {evil_host}\r\n"),
        "",
    );
    assert_eq!(status, 403);
    assert!(body.contains("--web-hosts"), "{body}");
    std::thread::sleep(Duration::from_millis(1200));
    assert!(!armed(port), "a refused request armed the vehicle");

    // The listed origin (Cockpit on another port): its socket arms, its
    // POST is answered with CORS headers, its preflight allowed.
    let mut ws = rt
        .block_on(open_ws(port, Some(COCKPIT)))
        .expect("listed origin");
    assert_eq!(
        rt.block_on(arm_over(&mut ws)).as_deref(),
        Some("MAV_RESULT_ACCEPTED")
    );
    let (status, head, _) = http(
        port,
        &format!("OPTIONS /v1/mavlink HTTP/1.1\r\nHost: {host}\r\nOrigin: {COCKPIT}\r\nAccess-Control-Request-Method: POST\r\nAccess-Control-Request-Headers: content-type\r\n"),
        "",
    );
    assert!((200..300).contains(&status), "{status} {head}");
    assert!(
        head.contains(&format!("access-control-allow-origin: {COCKPIT}")),
        "{head}"
    );
    assert!(
        head.contains("access-control-allow-headers: content-type"),
        "{head}"
    );
    let (status, head, body) = post(port, &host, Some(COCKPIT), &arm_json());
    assert_eq!(status, 200, "{body}");
    assert!(body.starts_with("Ok("), "{body}");
    assert!(
        head.contains(&format!("access-control-allow-origin: {COCKPIT}")),
        "{head}"
    );
    // A read from an unlisted page is answered, but without CORS headers
    // its script cannot see it.
    let (status, head, _) = http(
        port,
        &format!("GET /v1/mavlink/vehicles HTTP/1.1\r\nHost: {host}\r\nOrigin: {EVIL}\r\n"),
        "",
    );
    assert_eq!(status, 200);
    assert!(!head.contains("access-control-allow-origin"), "{head}");
    // The daemon's own page, and a script with no Origin, as before.
    let own = format!("http://{host}");
    assert!(rt.block_on(open_ws(port, Some(&own))).is_ok());
    assert!(rt.block_on(open_ws(port, None)).is_ok());
    assert_eq!(post(port, &host, None, &arm_json()).0, 200);
    drop(ws);
    std::thread::sleep(Duration::from_millis(300));

    // Each connection once in the log: the refused ones as warnings.
    let log = std::fs::read_to_string(dir.join("daemon.log")).unwrap();
    let refused: Vec<&str> = log.lines().filter(|l| l.contains("refused")).collect();
    assert!(
        refused.len() >= 6 && refused.iter().all(|l| l.contains("WARN")),
        "{log}"
    );
    assert!(
        log.contains(&format!("origin {EVIL}, host {host}) refused")),
        "{log}"
    );
    assert!(
        log.contains(&format!("origin {COCKPIT}, host {host}) accepted")),
        "{log}"
    );
}

#[test]
fn any_origin_is_allowed_only_when_asked_for_with_a_warning() {
    let dir = temp_dir("web-guard-any");
    let port = free_tcp_port();
    let _d = start(&dir, port, "*");
    let host = format!("127.0.0.1:{port}");
    let (status, head, _) = post(port, &host, Some(EVIL), &arm_json());
    assert_eq!(status, 200);
    assert!(
        head.contains(&format!("access-control-allow-origin: {EVIL}")),
        "{head}"
    );
    let log = std::fs::read_to_string(dir.join("daemon.log")).unwrap();
    assert!(
        log.contains("any web page the pilot opens may command the vehicle"),
        "{log}"
    );
    // A bad origin is refused at the command line.
    let out = common::rovpilot(&["run", "--sitl", "--web-origins", "127.0.0.1:8080"], &dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scheme://host[:port]"), "{err}");
}
