//! Endpoints: the transports frames enter and leave by, named by URLs in the
//! style MAVProxy and mavlink-router users know.
//!
//! | URL | what it is |
//! | --- | --- |
//! | `serial:/dev/ttyUSB0:115200` | a serial port (baud optional, 115200); reopened when it comes back |
//! | `udpin:0.0.0.0:14550` | a UDP server; every peer that sends to it is a link, forgotten after a silence |
//! | `udpout:127.0.0.1:14550` | a UDP client sending to one address (QGroundControl listens there) |
//! | `tcpin:127.0.0.1:5760` | a TCP server; every client is a link |
//! | `tcpout:HOST:PORT` | a TCP client; reconnects when the connection drops |
//! | `unix:PATH` | a client of a Unix-domain stream socket; reconnects |
//!
//! Each driver turns its transport into links: it announces a link to the hub
//! with [`HubEvent::LinkUp`], feeds it the frames it reads, writes the frames
//! the hub queues for it, and says [`HubEvent::LinkDown`] when the peer is gone.

mod serial;
mod stream;
mod tcp;
mod udp;
mod unix;

use std::net::SocketAddr;
use std::str::FromStr;
use std::time::Duration;

use crate::link::{HubTx, Role};

pub use stream::run_stream;

/// Why an endpoint URL was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EndpointError {
    #[error("`{0}`: expected serial:PATH[:BAUD], udpin:ADDR:PORT, udpout:ADDR:PORT, tcpin:ADDR:PORT, tcpout:HOST:PORT or unix:PATH")]
    Scheme(String),
    #[error("`{url}`: {what}")]
    Address { url: String, what: String },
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

/// How long a UDP server remembers a peer that has gone silent.
pub const UDP_PEER_TIMEOUT: Duration = Duration::from_secs(30);

impl FromStr for EndpointSpec {
    type Err = EndpointError;

    fn from_str(url: &str) -> Result<Self, Self::Err> {
        let (scheme, rest) = url
            .split_once(':')
            .ok_or_else(|| EndpointError::Scheme(url.to_string()))?;
        let sock = |s: &str| -> Result<SocketAddr, EndpointError> {
            s.parse().map_err(|_| EndpointError::Address {
                url: url.to_string(),
                what: format!("`{s}` is not an IP address and port"),
            })
        };
        match scheme {
            "serial" => {
                let (path, baud) = match rest.rsplit_once(':') {
                    Some((p, b)) if !p.is_empty() && b.chars().all(|c| c.is_ascii_digit()) => {
                        let baud = b.parse().map_err(|_| EndpointError::Address {
                            url: url.to_string(),
                            what: format!("`{b}` is not a baud rate"),
                        })?;
                        (p.to_string(), baud)
                    }
                    _ => (rest.to_string(), 115_200),
                };
                if path.is_empty() {
                    return Err(EndpointError::Address {
                        url: url.to_string(),
                        what: "no device path".into(),
                    });
                }
                Ok(EndpointSpec::Serial { path, baud })
            }
            "udpin" | "udp" => Ok(EndpointSpec::UdpIn {
                addr: sock(rest)?,
                peer_timeout: UDP_PEER_TIMEOUT,
            }),
            "udpout" => Ok(EndpointSpec::UdpOut { addr: sock(rest)? }),
            "tcpin" => Ok(EndpointSpec::TcpIn { addr: sock(rest)? }),
            "tcpout" | "tcp" => {
                if rest
                    .rsplit_once(':')
                    .is_none_or(|(h, p)| h.is_empty() || p.parse::<u16>().is_err())
                {
                    return Err(EndpointError::Address {
                        url: url.to_string(),
                        what: "expected HOST:PORT".into(),
                    });
                }
                Ok(EndpointSpec::TcpOut {
                    host: rest.to_string(),
                })
            }
            "unix" if !rest.is_empty() => Ok(EndpointSpec::Unix {
                path: rest.to_string(),
            }),
            "unix" => Err(EndpointError::Address {
                url: url.to_string(),
                what: "no socket path".into(),
            }),
            _ => Err(EndpointError::Scheme(url.to_string())),
        }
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

/// Binds or opens an endpoint and runs it in the background. Listening
/// sockets are bound before this returns, so a bad address is reported at once.
pub async fn spawn(spec: EndpointSpec, role: Role, hub: HubTx) -> std::io::Result<()> {
    match spec {
        EndpointSpec::Serial { path, baud } => {
            tokio::spawn(serial::run(path, baud, role, hub));
        }
        EndpointSpec::UdpIn { addr, peer_timeout } => {
            let sock = tokio::net::UdpSocket::bind(addr).await?;
            tokio::spawn(udp::run_server(sock, peer_timeout, role, hub));
        }
        EndpointSpec::UdpOut { addr } => {
            let bind: SocketAddr = if addr.is_ipv4() {
                "0.0.0.0:0".parse().expect("literal address")
            } else {
                "[::]:0".parse().expect("literal address")
            };
            let sock = tokio::net::UdpSocket::bind(bind).await?;
            tokio::spawn(udp::run_client(sock, addr, role, hub));
        }
        EndpointSpec::TcpIn { addr } => {
            let l = tokio::net::TcpListener::bind(addr).await?;
            tokio::spawn(tcp::run_server(l, role, hub));
        }
        EndpointSpec::TcpOut { host } => {
            tokio::spawn(tcp::run_client(host, role, hub));
        }
        EndpointSpec::Unix { path } => {
            tokio::spawn(unix::run_client(path, role, hub));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
