//! A small blocking ground-station client for rovpilot's own tools (`tune
//! --apply`, `experiment`, the scenario runner): connects to a running
//! vehicle by URL, waits for its heartbeat, reads and sets parameters
//! (confirming each set by its PARAM_VALUE echo), sends commands, and can
//! record what it hears to a `.tlog`, as MAVProxy does.
//!
//! URLs: `tcp:HOST:PORT` / `tcpout:HOST:PORT` (the daemon's `tcpin:`,
//! 127.0.0.1:5760 by default), `udpin:ADDR:PORT` (listen where the daemon's
//! `udpout:` sends, 14550 by default), `udpout:ADDR:PORT` (send to a daemon's
//! `udpin:`). They are parsed by the daemon's own [`EndpointSpec`], so a URL
//! means the same to the tools as to `rovpilot run`.

use std::io::{Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;

use crate::endpoint::EndpointSpec;
use crate::mav::{Encoder, Frame, Splitter};

/// Why talking to the vehicle failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("`{0}`: expected tcp:HOST:PORT, udpin:ADDR:PORT or udpout:ADDR:PORT")]
    Url(String),
    #[error("{url}: {err}")]
    Io { url: String, err: std::io::Error },
    #[error("no HEARTBEAT from an autopilot on {0} within 10 s")]
    NoVehicle(String),
    #[error("no COMMAND_ACK for {0} within 2 s")]
    NoAck(String),
    #[error("{name}: no PARAM_VALUE echo within 3 s")]
    NoEcho { name: String },
    #[error("{name}: the vehicle kept {got} (asked for {wanted}){why}")]
    Refused {
        name: String,
        wanted: f32,
        got: f32,
        why: String,
    },
}

enum Link {
    Tcp(TcpStream),
    Udp {
        sock: UdpSocket,
        peer: Option<std::net::SocketAddr>,
    },
}

/// A connection to one vehicle.
pub struct Client {
    url: String,
    link: Link,
    enc: Encoder,
    split: Splitter,
    /// The vehicle's system id, from its heartbeat.
    pub sys_id: u8,
    /// Every STATUSTEXT the autopilot sent while this client was reading.
    pub statustexts: Vec<String>,
    /// The depth the autopilot last reported (AHRS2), m.
    pub depth_m: Option<f64>,
    /// Where every frame heard is recorded, if anywhere.
    tlog: Option<crate::tlog::TlogWriter>,
}

fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0)
}

/// A ground station's HEARTBEAT, as QGroundControl and MAVProxy send it.
pub fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        mavlink_version: 3,
        ..Default::default()
    })
}

/// The result of `f` if it is the autopilot's COMMAND_ACK for `cmd`.
pub fn ack_result(f: &Frame, cmd: MavCmd) -> Option<u8> {
    let id = (cmd as u16).to_le_bytes();
    (f.msg_id() == COMMAND_ACK_DATA::ID && f.payload().get(..2) == Some(&id[..]))
        .then(|| f.payload().get(2).copied().unwrap_or(0))
}

/// Keeps the text of an autopilot STATUSTEXT.
pub fn note_text(f: &Frame, out: &mut Vec<String>) {
    if f.msg_id() == STATUSTEXT_DATA::ID && f.comp_id() == 1 {
        if let Ok(MavMessage::STATUSTEXT(t)) = f.decode() {
            if let Ok(text) = t.text.to_str() {
                out.push(text.to_string());
            }
        }
    }
}

/// Notes the depth the autopilot reports (AHRS2 `altitude`, negative
/// below the surface), as a positive depth in m.
pub fn note_depth(f: &Frame, depth_m: &mut Option<f64>) {
    if f.msg_id() == AHRS2_DATA::ID && f.comp_id() == 1 {
        if let Ok(MavMessage::AHRS2(a)) = f.decode() {
            *depth_m = Some(-a.altitude as f64);
        }
    }
}

impl Client {
    /// Connects and waits for the autopilot's heartbeat.
    pub fn connect(url: &str) -> Result<Client, ClientError> {
        let mut c = Client::open(url)?;
        c.wait_vehicle(Duration::from_secs(10))?;
        Ok(c)
    }

    /// The local port of a UDP client (to tell a daemon where to send).
    pub fn local_port(&self) -> Option<u16> {
        match &self.link {
            Link::Udp { sock, .. } => sock.local_addr().ok().map(|a| a.port()),
            Link::Tcp(s) => s.local_addr().ok().map(|a| a.port()),
        }
    }

    /// Says hello (a GCS heartbeat, so a daemon's `udpin:` learns us) and
    /// waits for the autopilot's heartbeat.
    pub fn wait_vehicle(&mut self, timeout: Duration) -> Result<(), ClientError> {
        self.send(&gcs_heartbeat())?;
        let hb = self
            .wait(timeout, |f| {
                f.msg_id() == HEARTBEAT_DATA::ID && f.comp_id() == 1
            })?
            .ok_or_else(|| ClientError::NoVehicle(self.url.clone()))?;
        self.sys_id = hb.sys_id();
        Ok(())
    }

    /// Opens the link without waiting for anything.
    pub fn open(url: &str) -> Result<Client, ClientError> {
        let io = |e| ClientError::Io {
            url: url.to_string(),
            err: e,
        };
        let spec: EndpointSpec = url.parse().map_err(|_| ClientError::Url(url.into()))?;
        let link = match spec {
            EndpointSpec::TcpOut { host } => Link::Tcp(TcpStream::connect(host).map_err(io)?),
            EndpointSpec::UdpIn { addr, .. } => Link::Udp {
                sock: UdpSocket::bind(addr).map_err(io)?,
                peer: None,
            },
            EndpointSpec::UdpOut { addr } => {
                let any: std::net::SocketAddr = if addr.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                };
                Link::Udp {
                    sock: UdpSocket::bind(any).map_err(io)?,
                    peer: Some(addr),
                }
            }
            _ => return Err(ClientError::Url(url.into())),
        };
        Ok(Client {
            url: url.to_string(),
            link,
            enc: Encoder::new(255, 190),
            split: Splitter::new(),
            sys_id: 1,
            statustexts: Vec::new(),
            depth_m: None,
            tlog: None,
        })
    }

    /// Sends a message (to nobody yet on a `udpin:` that has not heard the vehicle).
    pub fn send(&mut self, m: &MavMessage) -> Result<(), ClientError> {
        let f = self.enc.encode(m);
        let r = match &mut self.link {
            Link::Tcp(s) => s.write_all(f.bytes()),
            Link::Udp {
                sock,
                peer: Some(p),
            } => sock.send_to(f.bytes(), *p).map(|_| ()),
            Link::Udp { peer: None, .. } => Ok(()),
        };
        r.map_err(|e| ClientError::Io {
            url: self.url.clone(),
            err: e,
        })
    }

    /// Records every frame heard from now on to `tlog`.
    pub fn record_to(&mut self, tlog: crate::tlog::TlogWriter) {
        self.tlog = Some(tlog);
    }

    /// Flushes the recording, if any.
    pub fn flush(&mut self) {
        if let Some(t) = self.tlog.as_mut() {
            let _ = t.flush();
        }
    }

    /// Notes texts and records one frame heard.
    fn heard(&mut self, f: &Frame) {
        note_text(f, &mut self.statustexts);
        note_depth(f, &mut self.depth_m);
        if let Some(t) = self.tlog.as_mut() {
            let _ = t.write(unix_us(), f);
        }
    }

    /// Reads what has arrived without waiting, handing each frame to `on`.
    pub fn poll(&mut self, mut on: impl FnMut(&Frame)) {
        let mut buf = [0u8; 65536];
        loop {
            let n = match &mut self.link {
                Link::Tcp(s) => {
                    let _ = s.set_nonblocking(true);
                    let r = s.read(&mut buf).ok();
                    let _ = s.set_nonblocking(false);
                    r
                }
                Link::Udp { sock, peer } => {
                    let _ = sock.set_nonblocking(true);
                    let r = sock.recv_from(&mut buf).ok().map(|(n, from)| {
                        peer.get_or_insert(from);
                        n
                    });
                    let _ = sock.set_nonblocking(false);
                    r
                }
            };
            let Some(n) = n.filter(|n| *n > 0) else {
                return;
            };
            let mut frames = Vec::new();
            self.split.push(&buf[..n], |f| frames.push(f));
            for f in &frames {
                self.heard(f);
                on(f);
            }
        }
    }

    /// Reads and discards what has arrived (keeping STATUSTEXTs): a client
    /// that stops reading lets forwarded traffic fill the socket's buffer
    /// until the kernel drops the next reply.
    pub fn drain(&mut self) {
        self.poll(|_| {});
    }

    /// Reads a parameter by name.
    pub fn get_param(&mut self, name: &str) -> Result<f32, ClientError> {
        self.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            target_system: self.sys_id,
            target_component: 1,
            param_id: name.into(),
            param_index: -1,
        }))?;
        match self
            .wait(Duration::from_secs(3), |f| {
                matches!(f.decode(), Ok(MavMessage::PARAM_VALUE(p)) if p.param_id.to_str() == Ok(name))
            })?
            .map(|f| f.decode())
        {
            Some(Ok(MavMessage::PARAM_VALUE(p))) => Ok(p.param_value),
            _ => Err(ClientError::NoEcho {
                name: name.to_string(),
            }),
        }
    }

    /// Sends a COMMAND_LONG to the autopilot and returns its ack's result.
    pub fn command(&mut self, cmd: MavCmd, p: [f32; 4]) -> Result<u8, ClientError> {
        self.drain();
        self.send(&crate::vehicle::commands::command_long(self.sys_id, cmd, p))?;
        self.wait(Duration::from_secs(2), |f| ack_result(f, cmd).is_some())?
            .and_then(|f| ack_result(&f, cmd))
            .ok_or_else(|| ClientError::NoAck(format!("{cmd:?}")))
    }

    /// Reads until `pred` accepts a frame or `timeout` passes.
    pub fn wait(
        &mut self,
        timeout: Duration,
        mut pred: impl FnMut(&Frame) -> bool,
    ) -> Result<Option<Frame>, ClientError> {
        let end = Instant::now() + timeout;
        let mut buf = [0u8; 65536];
        while Instant::now() < end {
            let left = end
                .saturating_duration_since(Instant::now())
                .max(Duration::from_millis(1));
            let n = match &mut self.link {
                Link::Tcp(s) => {
                    let _ = s.set_read_timeout(Some(left));
                    s.read(&mut buf).ok()
                }
                Link::Udp { sock, peer } => {
                    let _ = sock.set_read_timeout(Some(left));
                    sock.recv_from(&mut buf).ok().map(|(n, from)| {
                        peer.get_or_insert(from);
                        n
                    })
                }
            };
            let Some(n) = n.filter(|n| *n > 0) else {
                continue;
            };
            let mut frames = Vec::new();
            self.split.push(&buf[..n], |f| frames.push(f));
            let mut hit = None;
            for f in frames {
                self.heard(&f);
                if hit.is_none() && pred(&f) {
                    hit = Some(f);
                }
            }
            if hit.is_some() {
                return Ok(hit);
            }
        }
        Ok(None)
    }

    /// Sets a parameter and returns the value the vehicle echoed; an echo
    /// that differs from the request is an error carrying the vehicle's reason.
    pub fn set_param(&mut self, name: &str, value: f32) -> Result<f32, ClientError> {
        self.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            target_system: self.sys_id,
            target_component: 1,
            param_id: name.into(),
            param_value: value,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }))?;
        let mut why = String::new();
        let echo = self.wait(Duration::from_secs(3), |f| match f.decode() {
            Ok(MavMessage::PARAM_VALUE(p)) => p.param_id.to_str() == Ok(name),
            Ok(MavMessage::STATUSTEXT(t)) => {
                if let Ok(s) = t.text.to_str() {
                    why = format!(": {s}");
                }
                false
            }
            _ => false,
        })?;
        let got = match echo.map(|f| f.decode()) {
            Some(Ok(MavMessage::PARAM_VALUE(p))) => p.param_value,
            _ => {
                return Err(ClientError::NoEcho {
                    name: name.to_string(),
                })
            }
        };
        if (got - value).abs() > 1e-4 * value.abs().max(1.0) {
            return Err(ClientError::Refused {
                name: name.to_string(),
                wanted: value,
                got,
                why,
            });
        }
        Ok(got)
    }
}
