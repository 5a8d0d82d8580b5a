//! Who may use the browser end. A browser runs whatever page the pilot
//! opens, and every page can reach loopback: without a rule, any web site
//! could open the WebSocket and arm the vehicle, or POST a frame as
//! `text/plain` (which browsers send across sites without asking). So,
//! before any handler runs:
//!
//! - the `Host` a request names must be one this daemon answers to: an IP
//!   address, `localhost` (and `*.localhost`), or a name listed in
//!   `--web-hosts`. A DNS-rebinding page reaches the daemon under its own
//!   name, which is none of these;
//! - a request that changes something (a WebSocket upgrade, any method but
//!   GET, HEAD and OPTIONS) is taken only without an `Origin` (scripts,
//!   pymavlink, curl: not a browser), from the daemon's own page (the
//!   origin `http://` + the request's Host), or from an origin listed in
//!   `--web-origins` (`*`: any, warned of at start);
//! - CORS headers go to listed origins only, and a preflight from any
//!   other origin is refused, so a Cockpit served from another port can
//!   read the answers and no other site can.
//!
//! Refusals are 403 with the reason and the flag that would allow it, before
//! the upgrade and before any byte of the body is read. Each connection is
//! logged once: its peer, origin and host, accepted or refused.
//!
//! In: the request's method and headers, the connection's [`Conn`]. Out:
//! the request passed on (with CORS headers on its answer) or refused.

use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use axum::extract::{ConnectInfo, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::serve::{IncomingStream, Listener};

/// Who may use the browser end, from `--web-origins` and `--web-hosts`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Access {
    /// Origins allowed besides the daemon's own page, as browsers write
    /// them (`http://127.0.0.1:8080`: scheme, host, port; no path), lowercase.
    origins: Vec<String>,
    /// `*` was listed: any origin.
    any_origin: bool,
    /// Host names (without port) allowed besides IP addresses and localhost.
    hosts: Vec<String>,
}

/// Why a request was refused: the status line's reason, for the pilot.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal(pub String);

impl Access {
    /// The lists as given; an origin with a path, or a host with a scheme,
    /// is refused with the reason.
    pub fn new(origins: &[String], hosts: &[String]) -> Result<Access, String> {
        let mut a = Access::default();
        for o in origins.iter().flat_map(|o| o.split(',')).map(str::trim) {
            if o.is_empty() {
                continue;
            }
            if o == "*" {
                a.any_origin = true;
                continue;
            }
            let lower = o.trim_end_matches('/').to_ascii_lowercase();
            let ok = lower == "null"
                || ["http://", "https://"].iter().any(|s| {
                    lower
                        .strip_prefix(s)
                        .is_some_and(|r| !r.is_empty() && !r.contains('/'))
                });
            if !ok {
                return Err(format!(
                    "--web-origins {o}: an origin is scheme://host[:port] (as a browser's Origin header), or *"
                ));
            }
            a.origins.push(lower);
        }
        for h in hosts.iter().flat_map(|h| h.split(',')).map(str::trim) {
            if h.is_empty() {
                continue;
            }
            if h.contains('/') || h.contains(':') {
                return Err(format!(
                    "--web-hosts {h}: a host name alone (rov.local), without scheme or port"
                ));
            }
            a.hosts.push(h.to_ascii_lowercase());
        }
        Ok(a)
    }

    /// Any origin is allowed (`*`): the daemon warns at start.
    pub fn any_origin(&self) -> bool {
        self.any_origin
    }

    /// Whether this daemon answers to `host` (a Host header: name or
    /// address, with or without a port).
    pub fn host_ok(&self, host: &str) -> bool {
        let name = host_name(host);
        if name.parse::<IpAddr>().is_ok() {
            return true;
        }
        let name = name.trim_end_matches('.').to_ascii_lowercase();
        name == "localhost" || name.ends_with(".localhost") || self.hosts.contains(&name)
    }

    /// Whether `origin` is in the list (or the list is `*`).
    pub fn listed(&self, origin: &str) -> bool {
        self.any_origin || self.origins.contains(&origin.to_ascii_lowercase())
    }

    /// The verdict on a request: `Ok(cors)` with the origin to allow in
    /// CORS headers (a listed one), or the refusal.
    pub fn check(
        &self,
        method: &Method,
        headers: &HeaderMap,
    ) -> Result<Option<HeaderValue>, Refusal> {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
        if let Some(h) = host {
            if !self.host_ok(h) {
                return Err(Refusal(format!(
                    "this daemon does not answer to the host {h:?}: add it to --web-hosts (web_hosts in the config)"
                )));
            }
        }
        let Some(origin) = headers.get(header::ORIGIN) else {
            return Ok(None);
        };
        let origin_text = origin.to_str().unwrap_or("");
        let own = host.is_some_and(|h| origin_text.eq_ignore_ascii_case(&format!("http://{h}")));
        let listed = self.listed(origin_text);
        let preflight = method == Method::OPTIONS
            && headers.contains_key(header::ACCESS_CONTROL_REQUEST_METHOD);
        if (changes_state(method, headers) || preflight) && !own && !listed {
            return Err(Refusal(format!(
                "the page at {origin_text:?} may not command this vehicle: add its origin to --web-origins (web_origins in the config)"
            )));
        }
        Ok(listed.then(|| origin.clone()))
    }
}

/// A WebSocket upgrade, or any method but GET, HEAD and OPTIONS.
fn changes_state(method: &Method, headers: &HeaderMap) -> bool {
    let upgrade = headers
        .get(header::UPGRADE)
        .and_then(|u| u.to_str().ok())
        .is_some_and(|u| u.eq_ignore_ascii_case("websocket"));
    upgrade || !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// The name or address of a Host header, without its port.
fn host_name(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match host.rsplit_once(':') {
        Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name,
        _ => host,
    }
}

/// One TCP connection to the browser end: its peer, and whether it has been
/// logged as accepted or as refused (each once).
#[derive(Debug, Clone)]
pub struct Conn {
    pub peer: SocketAddr,
    logged: Arc<[AtomicBool; 2]>,
}

impl Conn {
    pub fn new(peer: SocketAddr) -> Conn {
        Conn {
            peer,
            logged: Arc::default(),
        }
    }

    /// True the first time this connection is logged with this verdict.
    fn first(&self, refused: bool) -> bool {
        !self.logged[usize::from(refused)].swap(true, Ordering::Relaxed)
    }
}

impl axum::extract::connect_info::Connected<IncomingStream<'_, NoDelayListener>> for Conn {
    fn connect_info(stream: IncomingStream<'_, NoDelayListener>) -> Conn {
        Conn::new(*stream.remote_addr())
    }
}

/// The web server's listener: each connection with TCP_NODELAY, so frames
/// go out as they come (without it, a reply queued behind unacknowledged
/// telemetry waits for the browser's delayed ACK: the page's TIMESYNC round
/// trip measured 40-50 ms instead of 1-2 ms).
pub struct NoDelayListener(pub tokio::net::TcpListener);

impl Listener for NoDelayListener {
    type Io = tokio::net::TcpStream;
    type Addr = SocketAddr;

    async fn accept(&mut self) -> (Self::Io, Self::Addr) {
        let (io, addr) = Listener::accept(&mut self.0).await;
        if let Err(e) = io.set_nodelay(true) {
            tracing::debug!("web: TCP_NODELAY: {e}");
        }
        (io, addr)
    }

    fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.0.local_addr()
    }
}

/// The middleware: refuses what [`Access::check`] refuses, answers a
/// preflight it allows, and adds the CORS headers to a listed origin's
/// answers.
pub async fn guard(
    State(access): State<Arc<Access>>,
    ConnectInfo(conn): ConnectInfo<Conn>,
    req: Request,
    next: Next,
) -> Response {
    let verdict = access.check(req.method(), req.headers());
    // (A borrow of the request must not live across the await below: the
    // body is not Sync, and the future must be Send.)
    let (origin, host) = {
        let show = |h: header::HeaderName| {
            req.headers()
                .get(h)
                .and_then(|v| v.to_str().ok())
                .unwrap_or("-")
                .to_string()
        };
        (show(header::ORIGIN), show(header::HOST))
    };
    let cors = match verdict {
        Err(Refusal(why)) => {
            if conn.first(true) {
                tracing::warn!(
                    "web: {} (origin {origin}, host {host}) refused: {why}",
                    conn.peer
                );
            }
            return (StatusCode::FORBIDDEN, why).into_response();
        }
        Ok(cors) => cors,
    };
    if conn.first(false) {
        tracing::info!("web: {} (origin {origin}, host {host}) accepted", conn.peer);
    }
    let preflight = req.method() == Method::OPTIONS
        && req
            .headers()
            .contains_key(header::ACCESS_CONTROL_REQUEST_METHOD);
    let asked_headers = req
        .headers()
        .get(header::ACCESS_CONTROL_REQUEST_HEADERS)
        .cloned();
    let mut res = if preflight && cors.is_some() {
        StatusCode::NO_CONTENT.into_response()
    } else {
        next.run(req).await
    };
    if let Some(origin) = cors {
        let h = res.headers_mut();
        h.insert(header::ACCESS_CONTROL_ALLOW_ORIGIN, origin);
        h.append(header::VARY, HeaderValue::from_static("Origin"));
        if preflight {
            h.insert(
                header::ACCESS_CONTROL_ALLOW_METHODS,
                HeaderValue::from_static("GET, POST, OPTIONS"),
            );
            if let Some(asked) = asked_headers {
                h.insert(header::ACCESS_CONTROL_ALLOW_HEADERS, asked);
            }
            h.insert(
                header::ACCESS_CONTROL_MAX_AGE,
                HeaderValue::from_static("600"),
            );
        }
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(
                header::HeaderName::from_bytes(k.as_bytes()).unwrap(),
                HeaderValue::from_str(v).unwrap(),
            );
        }
        h
    }

    fn access(origins: &[&str], hosts: &[&str]) -> Access {
        let o: Vec<String> = origins.iter().map(|s| s.to_string()).collect();
        let h: Vec<String> = hosts.iter().map(|s| s.to_string()).collect();
        Access::new(&o, &h).unwrap()
    }

    #[test]
    fn hosts_are_addresses_localhost_or_listed() {
        let a = access(&[], &["rov.local"]);
        for ok in [
            "127.0.0.1:6040",
            "127.0.0.1",
            "[::1]:6040",
            "192.168.2.2:6040",
            "localhost:6040",
            "LOCALHOST",
            "cockpit.localhost:6040",
            "rov.local:6040",
            "ROV.LOCAL.",
        ] {
            assert!(a.host_ok(ok), "{ok}");
        }
        for bad in [
            "evil.example:6040",
            "evil.example",
            "localhost.evil.example",
            "rov.local.evil",
        ] {
            assert!(!a.host_ok(bad), "{bad}");
        }
    }

    #[test]
    fn commands_need_no_origin_the_own_page_or_a_listed_one() {
        let a = access(&["http://127.0.0.1:8080/"], &[]);
        let post = Method::POST;
        let host = ("host", "127.0.0.1:6040");
        // A script: no Origin.
        assert_eq!(a.check(&post, &headers(&[host])), Ok(None));
        // The daemon's own page.
        let own = headers(&[host, ("origin", "http://127.0.0.1:6040")]);
        assert_eq!(a.check(&post, &own), Ok(None));
        // A listed origin gets its CORS origin back.
        let listed = headers(&[host, ("origin", "http://127.0.0.1:8080")]);
        assert_eq!(
            a.check(&post, &listed),
            Ok(Some(HeaderValue::from_static("http://127.0.0.1:8080")))
        );
        // Any other page: refused for a POST and an upgrade, not for a GET
        // (which it cannot read without CORS headers).
        let evil = headers(&[host, ("origin", "http://evil.example")]);
        assert!(a.check(&post, &evil).is_err());
        assert_eq!(a.check(&Method::GET, &evil), Ok(None));
        let upgrade = headers(&[
            host,
            ("origin", "http://evil.example"),
            ("upgrade", "websocket"),
        ]);
        assert!(a.check(&Method::GET, &upgrade).is_err());
        let preflight = headers(&[
            host,
            ("origin", "http://evil.example"),
            ("access-control-request-method", "POST"),
        ]);
        assert!(a.check(&Method::OPTIONS, &preflight).is_err());
        // A sandboxed frame's "null" is not the own page.
        let null = headers(&[host, ("origin", "null")]);
        assert!(a.check(&post, &null).is_err());
        // A rebinding page: its Host is its own name.
        let rebind = headers(&[
            ("host", "evil.example:6040"),
            ("origin", "http://evil.example:6040"),
        ]);
        assert!(a.check(&post, &rebind).is_err());
        assert!(a.check(&Method::GET, &rebind).is_err());
    }

    #[test]
    fn star_allows_any_origin_and_bad_lists_are_refused() {
        let a = access(&["*"], &[]);
        assert!(a.any_origin());
        let evil = headers(&[
            ("host", "127.0.0.1:6040"),
            ("origin", "http://evil.example"),
        ]);
        assert!(a.check(&Method::POST, &evil).is_ok());
        let bad = |o: &str| Access::new(&[o.to_string()], &[]).is_err();
        assert!(bad("127.0.0.1:8080"));
        assert!(bad("http://host/path"));
        assert!(bad("http://"));
        assert!(Access::new(&[], &["http://rov.local".to_string()]).is_err());
        assert!(Access::new(&[], &["rov.local:80".to_string()]).is_err());
        // Lists may come comma-separated (a config file's one string).
        let a = access(&["http://a.local:1, http://b.local:2"], &[]);
        assert!(a.listed("http://b.local:2"));
    }
}
