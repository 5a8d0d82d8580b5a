//! Endpoint URLs (`serial:`, `udpin:`, `udpout:`, `tcpin:`, `tcpout:`,
//! `unix:`, with `,option` suffixes) parsed into [`Endpoint`]s and printed
//! back: pure, shared by the daemon's transports and the blocking
//! ground-station client of the tools ([`crate::gcs_client`]).
//!
//! In: a URL. Out: its [`EndpointSpec`] and [`LinkOpts`]. The scheme picks
//! a transport of the table ([`super::registry`]), whose own file parses
//! the rest (through [`UrlParts`]); the options are parsed here.

use std::net::SocketAddr;
use std::str::FromStr;
use std::time::Duration;

use super::registry;
use crate::link::LinkOpts;
use crate::signing::SignPolicy;

/// Why an endpoint URL was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EndpointError {
    #[error("`{url}`: expected {usages}", url = .0, usages = registry::usages())]
    Scheme(String),
    #[error("`{url}`: {what}")]
    Address { url: String, what: String },
    #[error("`{url}`: unknown option `{opt}`; expected sign=off|optional|required, trusted, board=forward|off, gcs=forward|off, (udp) pack=on|off or (udpin) peer_timeout=SECONDS")]
    Option { url: String, opt: String },
    #[error("`{url}`: option `{opt}`: {what}")]
    BadValue {
        url: String,
        opt: String,
        what: String,
    },
}

/// Longest `peer_timeout` taken: a day.
pub const MAX_PEER_TIMEOUT: Duration = Duration::from_secs(86_400);

/// Shortest `peer_timeout` taken: below a tenth of a second a ground
/// station's 1 Hz heartbeat would not keep it.
pub const MIN_PEER_TIMEOUT: Duration = Duration::from_millis(100);

/// Parses `peer_timeout`'s seconds.
fn peer_timeout_s(v: &str) -> Result<Duration, String> {
    let s: f64 = v
        .parse()
        .map_err(|_| format!("`{v}` is not a number of seconds"))?;
    if !s.is_finite() {
        return Err(format!("`{v}` is not a number of seconds"));
    }
    let (lo, hi) = (
        MIN_PEER_TIMEOUT.as_secs_f64(),
        MAX_PEER_TIMEOUT.as_secs_f64(),
    );
    if !(lo..=hi).contains(&s) {
        return Err(format!("{s} s is outside {lo} s to {hi} s"));
    }
    Ok(Duration::from_secs_f64(s))
}

/// An endpoint URL with the options for its links.
#[derive(Debug, Clone, PartialEq)]
pub struct Endpoint {
    pub spec: EndpointSpec,
    pub opts: LinkOpts,
}

impl FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(url: &str) -> Result<Self, Self::Err> {
        let mut parts = url.split(',');
        let mut spec: EndpointSpec = parts.next().unwrap_or("").parse()?;
        let mut opts = LinkOpts::default();
        for opt in parts {
            let bad = || EndpointError::Option {
                url: url.to_string(),
                opt: opt.to_string(),
            };
            let bad_value = |what: String| EndpointError::BadValue {
                url: url.to_string(),
                opt: opt.to_string(),
                what,
            };
            match opt.split_once('=') {
                Some(("peer_timeout", v)) => match &mut spec {
                    EndpointSpec::UdpIn { peer_timeout, .. } => {
                        *peer_timeout = peer_timeout_s(v).map_err(bad_value)?;
                    }
                    _ => {
                        return Err(bad_value(
                            "only a udpin endpoint has peers to forget".into(),
                        ))
                    }
                },
                Some(("sign", p)) => opts.sign = Some(p.parse::<SignPolicy>().map_err(|_| bad())?),
                Some(("board", "forward")) => opts.board_forward = true,
                Some(("board", "off")) => opts.board_forward = false,
                Some(("gcs", "forward")) => opts.gcs_forward = true,
                Some(("gcs", "off")) => opts.gcs_forward = false,
                Some(("pack", v)) => {
                    if !matches!(
                        spec,
                        EndpointSpec::UdpIn { .. } | EndpointSpec::UdpOut { .. }
                    ) {
                        return Err(bad_value(
                            "only UDP endpoints send datagrams; streams carry frames back to back"
                                .into(),
                        ));
                    }
                    opts.one_frame_per_datagram = match v {
                        "on" => false,
                        "off" => true,
                        _ => return Err(bad_value(format!("`{v}`: expected on or off"))),
                    };
                }
                None if opt == "trusted" => opts.trusted = true,
                _ => return Err(bad()),
            }
        }
        Ok(Endpoint { spec, opts })
    }
}

impl From<EndpointSpec> for Endpoint {
    fn from(spec: EndpointSpec) -> Endpoint {
        Endpoint {
            spec,
            opts: LinkOpts::default(),
        }
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.spec)?;
        if let EndpointSpec::UdpIn { peer_timeout, .. } = self.spec {
            if peer_timeout != UDP_PEER_TIMEOUT {
                write!(f, ",peer_timeout={}", peer_timeout.as_secs_f64())?;
            }
        }
        if let Some(p) = self.opts.sign {
            write!(f, ",sign={p}")?;
        }
        if self.opts.trusted {
            write!(f, ",trusted")?;
        }
        if self.opts.board_forward {
            write!(f, ",board=forward")?;
        }
        if self.opts.gcs_forward {
            write!(f, ",gcs=forward")?;
        }
        if self.opts.one_frame_per_datagram {
            write!(f, ",pack=off")?;
        }
        Ok(())
    }
}

/// A parsed endpoint URL.
#[derive(Debug, Clone, PartialEq)]
pub enum EndpointSpec {
    Serial {
        path: String,
        baud: u32,
    },
    UdpIn {
        addr: SocketAddr,
        peer_timeout: Duration,
    },
    UdpOut {
        addr: SocketAddr,
    },
    TcpIn {
        addr: SocketAddr,
    },
    TcpOut {
        host: String,
    },
    Unix {
        path: String,
    },
}

/// How long a UDP server remembers a peer that has gone silent, unless its
/// URL says `peer_timeout=SECONDS`.
pub const UDP_PEER_TIMEOUT: Duration = Duration::from_secs(30);

impl FromStr for EndpointSpec {
    type Err = EndpointError;

    fn from_str(url: &str) -> Result<Self, Self::Err> {
        let scheme_error = || EndpointError::Scheme(url.to_string());
        let (scheme, rest) = url.split_once(':').ok_or_else(scheme_error)?;
        let transport = registry::lookup(scheme).ok_or_else(scheme_error)?;
        (transport.parse)(&UrlParts { url, rest })
    }
}

/// A URL being parsed, for a transport's parser: the whole of it (which
/// its errors name) and the rest after `scheme:`.
pub struct UrlParts<'a> {
    pub url: &'a str,
    pub rest: &'a str,
}

impl UrlParts<'_> {
    /// The URL refused for `what`.
    pub fn bad(&self, what: impl Into<String>) -> EndpointError {
        EndpointError::Address {
            url: self.url.to_string(),
            what: what.into(),
        }
    }

    /// The rest as an address to listen on: `ADDR:PORT`, or a bare port,
    /// which listens on loopback only.
    pub fn listen_addr(&self) -> Result<SocketAddr, EndpointError> {
        match self.rest.parse::<u16>() {
            Ok(port) => Ok(SocketAddr::from(([127, 0, 0, 1], port))),
            Err(_) => self.peer_addr(),
        }
    }

    /// The rest as an IP address and port.
    pub fn peer_addr(&self) -> Result<SocketAddr, EndpointError> {
        let s = self.rest;
        s.parse()
            .map_err(|_| self.bad(format!("`{s}` is not an IP address and port")))
    }
}

impl std::fmt::Display for EndpointSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndpointSpec::Serial { path, baud } => write!(f, "serial:{path}:{baud}"),
            EndpointSpec::UdpIn { addr, .. } => write!(f, "udpin:{addr}"),
            EndpointSpec::UdpOut { addr } => write!(f, "udpout:{addr}"),
            EndpointSpec::TcpIn { addr } => write!(f, "tcpin:{addr}"),
            EndpointSpec::TcpOut { host } => write!(f, "tcpout:{host}"),
            EndpointSpec::Unix { path } => write!(f, "unix:{path}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::Role;

    #[test]
    fn parses_the_usual_urls() {
        assert_eq!(
            "serial:/dev/ttyUSB0:57600".parse::<EndpointSpec>().unwrap(),
            EndpointSpec::Serial {
                path: "/dev/ttyUSB0".into(),
                baud: 57600
            }
        );
        assert_eq!(
            "serial:/dev/ttyACM0".parse::<EndpointSpec>().unwrap(),
            EndpointSpec::Serial {
                path: "/dev/ttyACM0".into(),
                baud: 115200
            }
        );
        assert!(matches!(
            "udpin:0.0.0.0:14550".parse::<EndpointSpec>().unwrap(),
            EndpointSpec::UdpIn { .. }
        ));
        assert_eq!(
            "tcpout:localhost:5760"
                .parse::<EndpointSpec>()
                .unwrap()
                .to_string(),
            "tcpout:localhost:5760"
        );
        assert_eq!(
            "udpout:127.0.0.1:14550"
                .parse::<EndpointSpec>()
                .unwrap()
                .to_string(),
            "udpout:127.0.0.1:14550"
        );
        assert_eq!(
            "unix:/tmp/board.sock".parse::<EndpointSpec>().unwrap(),
            EndpointSpec::Unix {
                path: "/tmp/board.sock".into()
            }
        );
    }

    #[test]
    fn refuses_bad_urls_with_a_reason() {
        for bad in [
            "",
            "ftp:x",
            "udpin:nohost",
            "udpin:1.2.3.4:99999",
            "tcpout::5",
            "serial:",
            "unix:",
        ] {
            assert!(bad.parse::<EndpointSpec>().is_err(), "{bad}");
        }
        let e = "udpout:localhost:1".parse::<EndpointSpec>().unwrap_err();
        assert!(e.to_string().contains("not an IP address"));
    }

    #[test]
    fn a_bare_port_listens_on_loopback_only() {
        assert_eq!(
            "tcpin:5760".parse::<EndpointSpec>().unwrap().to_string(),
            "tcpin:127.0.0.1:5760"
        );
        assert_eq!(
            "udpin:14550".parse::<EndpointSpec>().unwrap().to_string(),
            "udpin:127.0.0.1:14550"
        );
        assert!("udpout:14550".parse::<EndpointSpec>().is_err());
    }

    #[test]
    fn options_follow_the_url() {
        let e: Endpoint = "tcpin:127.0.0.1:5760,sign=required,trusted"
            .parse()
            .unwrap();
        assert_eq!(e.opts.sign, Some(SignPolicy::Required));
        assert!(e.opts.trusted);
        assert_eq!(e.to_string(), "tcpin:127.0.0.1:5760,sign=required,trusted");
        let plain: Endpoint = "serial:/dev/ttyUSB0:57600".parse().unwrap();
        assert_eq!(plain.opts, LinkOpts::default());
        for bad in [
            "tcpin:5760,sign=maybe",
            "tcpin:5760,signed",
            "udpin:1,trusted=yes",
            "udpin:1,board=",
            "udpin:1,board=yes",
            "udpin:1,board",
        ] {
            let e = bad.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.contains("option"), "{bad}: {e}");
            assert!(e.contains(bad), "the error names the URL: {e}");
        }
    }

    #[test]
    fn pack_is_a_udp_option() {
        let e: Endpoint = "udpin:127.0.0.1:14550,pack=off".parse().unwrap();
        assert!(e.opts.one_frame_per_datagram);
        assert_eq!(e.to_string(), "udpin:127.0.0.1:14550,pack=off");
        let e: Endpoint = "udpout:127.0.0.1:14550,pack=on".parse().unwrap();
        assert!(!e.opts.one_frame_per_datagram);
        assert_eq!(e.to_string(), "udpout:127.0.0.1:14550");
        let e = "tcpin:127.0.0.1:5760,pack=off"
            .parse::<Endpoint>()
            .unwrap_err();
        assert!(e.to_string().contains("only UDP endpoints"), "{e}");
        let e = "udpin:127.0.0.1:1,pack=yes"
            .parse::<Endpoint>()
            .unwrap_err();
        assert!(e.to_string().contains("expected on or off"), "{e}");
    }

    #[test]
    fn peer_timeout_is_a_udpin_option_in_seconds() {
        let e: Endpoint = "udpin:127.0.0.1:14550,peer_timeout=5".parse().unwrap();
        assert_eq!(
            e.spec,
            EndpointSpec::UdpIn {
                addr: "127.0.0.1:14550".parse().unwrap(),
                peer_timeout: Duration::from_secs(5)
            }
        );
        assert_eq!(e.to_string(), "udpin:127.0.0.1:14550,peer_timeout=5");
        let half: Endpoint = "udpin:14550,peer_timeout=0.5,sign=off".parse().unwrap();
        assert!(
            matches!(half.spec, EndpointSpec::UdpIn { peer_timeout, .. } if peer_timeout == Duration::from_millis(500))
        );
        assert_eq!(
            half.to_string(),
            "udpin:127.0.0.1:14550,peer_timeout=0.5,sign=off"
        );
        let plain: Endpoint = "udpin:14550".parse().unwrap();
        assert_eq!(plain.to_string(), "udpin:127.0.0.1:14550");
        for (bad, why) in [
            ("udpin:1,peer_timeout=", "not a number"),
            ("udpin:1,peer_timeout=five", "not a number"),
            ("udpin:1,peer_timeout=NaN", "not a number"),
            ("udpin:1,peer_timeout=inf", "not a number"),
            ("udpin:1,peer_timeout=0", "outside"),
            ("udpin:1,peer_timeout=-3", "outside"),
            ("udpin:1,peer_timeout=1e9", "outside"),
            ("udpout:127.0.0.1:1,peer_timeout=5", "only a udpin"),
            ("tcpin:1,peer_timeout=5", "only a udpin"),
        ] {
            let e = bad.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
            assert!(e.contains(bad), "the error names the URL: {e}");
            assert!(
                e.contains("peer_timeout"),
                "the error names the option: {e}"
            );
        }
    }

    #[test]
    fn board_frames_stay_behind_unless_forwarded() {
        let plain: Endpoint = "udpout:127.0.0.1:14550".parse().unwrap();
        assert!(!plain.opts.board_forward);
        let fwd: Endpoint = "udpout:127.0.0.1:14550,board=forward,sign=off"
            .parse()
            .unwrap();
        assert!(fwd.opts.board_forward);
        assert_eq!(fwd.opts.sign, Some(SignPolicy::Off));
        assert_eq!(
            fwd.to_string(),
            "udpout:127.0.0.1:14550,sign=off,board=forward"
        );
        let off: Endpoint = "udpout:127.0.0.1:14550,board=off".parse().unwrap();
        assert!(!off.opts.board_forward);
    }

    #[test]
    fn default_policies_fit_a_topside_computer() {
        let plain = LinkOpts::default();
        let trusted = LinkOpts {
            trusted: true,
            ..plain
        };
        assert_eq!(plain.policy(Role::Gcs, false), SignPolicy::Off);
        assert_eq!(plain.policy(Role::Gcs, true), SignPolicy::Required);
        assert_eq!(trusted.policy(Role::Gcs, true), SignPolicy::Optional);
        assert_eq!(plain.policy(Role::Board, true), SignPolicy::Off);
        let said = LinkOpts {
            sign: Some(SignPolicy::Optional),
            ..plain
        };
        assert_eq!(said.policy(Role::Gcs, true), SignPolicy::Optional);
    }
}
