//! The transports, one table: which URL schemes each answers, how it is
//! written (for the error that lists them), and the functions of its own
//! file that parse the rest of its URL and start its driver.
//!
//! In: a URL's scheme ([`lookup`], from [`EndpointSpec`]'s parser) or a
//! parsed spec ([`of`], from [`super::spawn`]). Out: its [`Transport`].
//! A new transport is its file (parse, start, driver) with its `mod` line
//! in `mod.rs`, a variant of [`EndpointSpec`] with its arm in that enum's
//! `Display`, and an entry here.

use std::future::Future;
use std::io;
use std::pin::Pin;

use super::url::{EndpointError, EndpointSpec, UrlParts};
use super::{serial, tcp, udp, unix};
use crate::link::{HubTx, LinkConfig};

/// A started endpoint: resolves once its sockets are bound (so a bad address
/// is reported at once), its driver running in the background.
pub type Start = Pin<Box<dyn Future<Output = io::Result<()>> + Send>>;

/// One transport of the table.
pub struct Transport {
    /// The URL schemes it answers; the first is the one it prints with.
    pub schemes: &'static [&'static str],
    /// How its URLs are written (`tcpout:HOST:PORT`).
    pub usage: &'static str,
    /// A URL of it, as it prints (for the tests and for help texts).
    pub example: &'static str,
    /// Parses the rest of the URL, after `scheme:`, up to the options.
    pub parse: fn(&UrlParts) -> Result<EndpointSpec, EndpointError>,
    /// Whether a spec is one of its own (one its `parse` makes).
    pub owns: fn(&EndpointSpec) -> bool,
    /// Binds or opens a spec it owns and runs its driver.
    pub start: fn(EndpointSpec, LinkConfig, HubTx) -> Start,
}

/// Every transport, in the order the scheme error lists them.
pub static TRANSPORTS: &[Transport] = &[
    Transport {
        schemes: &["serial"],
        usage: "serial:PATH[:BAUD]",
        example: "serial:/dev/ttyUSB0:57600",
        parse: serial::parse,
        owns: |s| matches!(s, EndpointSpec::Serial { .. }),
        start: serial::start,
    },
    Transport {
        schemes: &["udpin", "udp"],
        usage: "udpin:ADDR:PORT",
        example: "udpin:0.0.0.0:14550",
        parse: udp::parse_in,
        owns: |s| matches!(s, EndpointSpec::UdpIn { .. }),
        start: udp::start,
    },
    Transport {
        schemes: &["udpout"],
        usage: "udpout:ADDR:PORT",
        example: "udpout:127.0.0.1:14550",
        parse: udp::parse_out,
        owns: |s| matches!(s, EndpointSpec::UdpOut { .. }),
        start: udp::start,
    },
    Transport {
        schemes: &["tcpin"],
        usage: "tcpin:ADDR:PORT",
        example: "tcpin:127.0.0.1:5760",
        parse: tcp::parse_in,
        owns: |s| matches!(s, EndpointSpec::TcpIn { .. }),
        start: tcp::start_server,
    },
    Transport {
        schemes: &["tcpout", "tcp"],
        usage: "tcpout:HOST:PORT",
        example: "tcpout:localhost:5760",
        parse: tcp::parse_out,
        owns: |s| matches!(s, EndpointSpec::TcpOut { .. }),
        start: tcp::start_client,
    },
    Transport {
        schemes: &["unix"],
        usage: "unix:PATH",
        example: "unix:/tmp/board.sock",
        parse: unix::parse,
        owns: |s| matches!(s, EndpointSpec::Unix { .. }),
        start: unix::start,
    },
];

/// The transport answering `scheme`.
pub fn lookup(scheme: &str) -> Option<&'static Transport> {
    TRANSPORTS.iter().find(|t| t.schemes.contains(&scheme))
}

/// The transport a spec belongs to.
pub fn of(spec: &EndpointSpec) -> &'static Transport {
    TRANSPORTS
        .iter()
        .find(|t| (t.owns)(spec))
        .expect("every EndpointSpec has its transport in TRANSPORTS")
}

/// Every transport's usage, as the scheme error lists them: `a, b or c`.
pub fn usages() -> String {
    let all: Vec<&str> = TRANSPORTS.iter().map(|t| t.usage).collect();
    match all.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => last.to_string(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scheme_parses_and_prints_back() {
        for t in TRANSPORTS {
            let shown: EndpointSpec = t.example.parse().unwrap();
            assert_eq!(shown.to_string(), t.example, "the example prints as it is");
            let (_, rest) = t.example.split_once(':').unwrap();
            for scheme in t.schemes {
                let url = format!("{scheme}:{rest}");
                let spec: EndpointSpec = url.parse().unwrap();
                assert_eq!(spec, shown, "{url}");
                let printed = spec.to_string();
                assert!(printed.starts_with(&format!("{}:", t.schemes[0])));
                assert_eq!(printed.parse::<EndpointSpec>().unwrap(), spec, "{url}");
                assert!(std::ptr::eq(of(&spec), t), "{url} belongs to its entry");
                let owners = TRANSPORTS.iter().filter(|o| (o.owns)(&spec)).count();
                assert_eq!(owners, 1, "{url} has one owner");
            }
        }
    }

    #[test]
    fn every_scheme_looks_up_its_own_entry_and_no_other() {
        let mut seen = Vec::new();
        for t in TRANSPORTS {
            for scheme in t.schemes {
                assert!(std::ptr::eq(lookup(scheme).unwrap(), t), "{scheme}");
                assert!(!seen.contains(scheme), "{scheme} is in the table twice");
                seen.push(*scheme);
            }
        }
        assert!(lookup("ftp").is_none());
        assert!(lookup("").is_none());
    }

    #[test]
    fn the_scheme_error_lists_every_usage() {
        for url in ["ftp:x", "nothing", ""] {
            let e = url.parse::<EndpointSpec>().unwrap_err();
            assert_eq!(e, EndpointError::Scheme(url.to_string()));
            let msg = e.to_string();
            for t in TRANSPORTS {
                assert!(msg.contains(t.usage), "{msg} lacks {}", t.usage);
            }
        }
        assert_eq!(
            EndpointError::Scheme("ftp:x".into()).to_string(),
            "`ftp:x`: expected serial:PATH[:BAUD], udpin:ADDR:PORT, udpout:ADDR:PORT, tcpin:ADDR:PORT, tcpout:HOST:PORT or unix:PATH"
        );
    }
}
