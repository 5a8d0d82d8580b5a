//! MAVLink 2 signing policy: who must sign, which signed frames are let in,
//! and the timestamps on frames the daemon signs.
//!
//! In: frames from links with their [`SignPolicy`], the wall clock as a
//! signing timestamp. Out: a [`Verdict`] per frame, signed copies of
//! outgoing frames, and timestamp reservations to write to disk
//! ([`keyfile`]), so the timestamp only grows, across restarts too.
//!
//! Replay rules, as the MAVLink guide gives them: per stream (link id,
//! system, component) a timestamp must be newer than the last one accepted;
//! a stream not seen before must be no more than a minute behind the newest
//! timestamp known here.

pub mod keyfile;

use std::collections::HashMap;
use std::str::FromStr;
use std::time::{SystemTime, UNIX_EPOCH};

use crate::mav::sign::SecretKey;
use crate::mav::Frame;

/// Signing timestamps per second (the unit is 10 µs).
pub const TICKS_PER_S: u64 = 100_000;

/// How far behind the newest timestamp a new stream may start.
pub const NEW_STREAM_WINDOW: u64 = 60 * TICKS_PER_S;

/// How far ahead of the timestamps in use a reservation on disk reaches.
pub const RESERVATION: u64 = 60 * TICKS_PER_S;

/// Streams remembered for replay checks; the stalest is forgotten beyond this.
pub const MAX_STREAMS: usize = 256;

/// Unix time of 2015-01-01 00:00:00 UTC, the signing epoch.
const EPOCH_2015_S: u64 = 1_420_070_400;

/// Why a policy was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("`{0}`: expected sign=off, sign=optional or sign=required")]
pub struct PolicyError(pub String);

/// What a link demands of the frames that arrive on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignPolicy {
    /// Nothing is checked and nothing is signed (a router's pass-through).
    Off,
    /// Unsigned frames are let in; signed ones must verify and be fresh;
    /// outgoing frames are signed while there is a key.
    Optional,
    /// Only frames signed with the key and fresh are let in; without a key
    /// nothing is.
    Required,
}

impl FromStr for SignPolicy {
    type Err = PolicyError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "off" => Ok(SignPolicy::Off),
            "optional" => Ok(SignPolicy::Optional),
            "required" => Ok(SignPolicy::Required),
            _ => Err(PolicyError(s.to_string())),
        }
    }
}

impl std::fmt::Display for SignPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SignPolicy::Off => "off",
            SignPolicy::Optional => "optional",
            SignPolicy::Required => "required",
        })
    }
}

/// What happens to one incoming frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Accept,
    /// Unsigned on a link that requires signatures.
    Unsigned,
    /// Signed, but not with our key (or no key to check it against).
    BadSignature,
    /// Signed with our key, but not newer than its stream's last frame, or a
    /// new stream from too long ago.
    Replay,
}

/// The current time as a signing timestamp.
pub fn now_ticks() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_micros() as u64 / 10)
        .unwrap_or(0)
        .saturating_sub(EPOCH_2015_S * TICKS_PER_S)
}

/// The signing state of the daemon: the key, the newest timestamp, and the
/// last timestamp of each stream.
#[derive(Debug, Clone)]
pub struct Signer {
    key: Option<SecretKey>,
    /// Newest timestamp used or accepted.
    ts: u64,
    /// Timestamps below this are reserved on disk.
    reserved: u64,
    streams: HashMap<(u8, u8, u8), u64>,
}

impl Signer {
    /// A signer with `key`, continuing after the reservation `stored` read
    /// back from disk: every timestamp it makes is at least `stored`.
    pub fn new(key: Option<SecretKey>, stored: u64) -> Signer {
        Signer {
            key,
            ts: stored,
            reserved: stored,
            streams: HashMap::new(),
        }
    }

    pub fn key(&self) -> Option<&SecretKey> {
        self.key.as_ref()
    }

    /// Replaces the key (`None` turns signing off); streams start afresh and
    /// the timestamp moves up to `initial` if that is newer.
    pub fn set_key(&mut self, key: Option<SecretKey>, initial: u64) {
        self.key = key;
        self.streams.clear();
        self.ts = self.ts.max(initial);
    }

    /// The newest timestamp used or accepted.
    pub fn timestamp(&self) -> u64 {
        self.ts
    }

    /// Decides on a frame that arrived on a link with `policy` at `now`.
    pub fn admit(&mut self, policy: SignPolicy, frame: &Frame, now: u64) -> Verdict {
        if policy == SignPolicy::Off {
            return Verdict::Accept;
        }
        let Some(key) = self.key else {
            return match policy {
                SignPolicy::Required if frame.is_signed() => Verdict::BadSignature,
                SignPolicy::Required => Verdict::Unsigned,
                _ => Verdict::Accept,
            };
        };
        let Some(sig) = frame.signature() else {
            return if policy == SignPolicy::Required {
                Verdict::Unsigned
            } else {
                Verdict::Accept
            };
        };
        if !frame.signature_matches(&key) {
            return Verdict::BadSignature;
        }
        self.ts = self.ts.max(now);
        let stream = (sig.link_id, frame.sys_id(), frame.comp_id());
        let fresh = match self.streams.get(&stream) {
            Some(&last) => sig.timestamp > last,
            None => sig.timestamp + NEW_STREAM_WINDOW >= self.ts,
        };
        if !fresh {
            return Verdict::Replay;
        }
        if self.streams.len() >= MAX_STREAMS && !self.streams.contains_key(&stream) {
            if let Some(stalest) = self
                .streams
                .iter()
                .min_by_key(|(_, t)| **t)
                .map(|(k, _)| *k)
            {
                self.streams.remove(&stalest);
            }
        }
        self.streams.insert(stream, sig.timestamp);
        self.ts = self.ts.max(sig.timestamp);
        Verdict::Accept
    }

    /// `frame` signed for `link_id` with a new timestamp, if there is a key
    /// and the frame can be signed; otherwise `None` (send it as it is).
    pub fn sign(&mut self, frame: &Frame, link_id: u8, now: u64) -> Option<Frame> {
        let key = self.key?;
        if frame.is_signed() {
            return None;
        }
        let ts = (self.ts + 1).max(now);
        let signed = frame.signed(&key, link_id, ts)?;
        self.ts = ts;
        Some(signed)
    }

    /// A new reservation to write to disk, when the timestamps in use come
    /// within half a reservation of the one on disk.
    pub fn take_reservation(&mut self) -> Option<u64> {
        if self.key.is_some() && self.ts + RESERVATION / 2 >= self.reserved {
            self.reserved = self.ts + RESERVATION;
            Some(self.reserved)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod signing_tests;
