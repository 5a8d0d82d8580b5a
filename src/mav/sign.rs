//! MAVLink 2 message signing on wire bytes: the 13-byte signature block
//! (link id, 48-bit timestamp, 48-bit SHA-256 signature) read off a frame,
//! checked against a key, or added to an unsigned frame.
//!
//! The signature is the first six bytes of
//! `SHA-256(key ‖ header ‖ payload ‖ CRC ‖ link id ‖ timestamp)`, where the
//! header starts at the start byte and the timestamp counts 10 µs since
//! 2015-01-01 00:00:00 UTC (<https://mavlink.io/en/guide/message_signing.html>).
//! Policy (who must sign, replay windows) lives in [`crate::signing`].

use sha2::{Digest, Sha256};

use super::frame::{crc_x25, info, Frame, Version, IFLAG_SIGNED, MAX_FRAME_LEN};

/// Bytes a signature adds after the CRC.
pub const SIGNATURE_LEN: usize = 13;

/// A 32-byte MAVLink signing secret.
pub type SecretKey = [u8; 32];

/// The signature block of a signed frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signature {
    pub link_id: u8,
    /// 10 µs units since 2015-01-01 (48 bits on the wire).
    pub timestamp: u64,
    pub value: [u8; 6],
}

/// The six signature bytes for `signed_part` (start byte to CRC, inclusive)
/// sent on `link_id` at `timestamp`.
pub fn compute(key: &SecretKey, signed_part: &[u8], link_id: u8, timestamp: u64) -> [u8; 6] {
    let mut h = Sha256::new();
    h.update(key);
    h.update(signed_part);
    h.update([link_id]);
    h.update(&timestamp.to_le_bytes()[..6]);
    let d = h.finalize();
    let mut out = [0u8; 6];
    out.copy_from_slice(&d[..6]);
    out
}

impl Frame {
    /// The signature block, for a signed MAVLink 2 frame.
    pub fn signature(&self) -> Option<Signature> {
        if !self.is_signed() {
            return None;
        }
        let b = self.bytes();
        let s = &b[b.len() - SIGNATURE_LEN..];
        let mut ts = [0u8; 8];
        ts[..6].copy_from_slice(&s[1..7]);
        let mut value = [0u8; 6];
        value.copy_from_slice(&s[7..13]);
        Some(Signature {
            link_id: s[0],
            timestamp: u64::from_le_bytes(ts),
            value,
        })
    }

    /// Whether this frame carries a signature made with `key`.
    pub fn signature_matches(&self, key: &SecretKey) -> bool {
        let Some(sig) = self.signature() else {
            return false;
        };
        let b = self.bytes();
        compute(
            key,
            &b[..b.len() - SIGNATURE_LEN],
            sig.link_id,
            sig.timestamp,
        ) == sig.value
    }

    /// This frame signed with `key` as sent on `link_id` at `timestamp`.
    /// `None` for MAVLink 1 frames, frames already signed, and messages
    /// outside the dialect (their CRC cannot be redone with the signed flag).
    pub fn signed(&self, key: &SecretKey, link_id: u8, timestamp: u64) -> Option<Frame> {
        if self.version() != Version::V2 || self.is_signed() {
            return None;
        }
        let crc_extra = info(self.msg_id())?.crc_extra;
        let n = self.bytes().len();
        let mut buf = [0u8; MAX_FRAME_LEN];
        buf[..n].copy_from_slice(self.bytes());
        // The incompatibility flags are covered by the CRC, so it is redone.
        buf[2] |= IFLAG_SIGNED;
        let mut crc = crc_x25(0xFFFF, &buf[1..n - 2]);
        crc = crc_x25(crc, &[crc_extra]);
        buf[n - 2..n].copy_from_slice(&crc.to_le_bytes());
        let value = compute(key, &buf[..n], link_id, timestamp);
        buf[n] = link_id;
        buf[n + 1..n + 7].copy_from_slice(&timestamp.to_le_bytes()[..6]);
        buf[n + 7..n + 13].copy_from_slice(&value);
        Some(Frame::from_wire(&buf[..n + SIGNATURE_LEN]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::{Encoder, Splitter};
    use mavlink::dialects::ardupilotmega::*;

    fn heartbeat() -> Frame {
        Encoder::new(1, 1).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()))
    }

    #[test]
    fn a_signed_frame_parses_verifies_and_decodes() {
        let key = [7u8; 32];
        let f = heartbeat().signed(&key, 3, 0x0000_1234_5678_9abc).unwrap();
        assert!(f.is_signed());
        assert_eq!(f.bytes().len(), heartbeat().bytes().len() + SIGNATURE_LEN);
        let sig = f.signature().unwrap();
        assert_eq!((sig.link_id, sig.timestamp), (3, 0x1234_5678_9abc));
        assert!(f.signature_matches(&key));
        assert!(!f.signature_matches(&[8u8; 32]));
        // The splitter accepts it (the CRC was redone) and it still decodes.
        let mut got = Vec::new();
        Splitter::new().push(f.bytes(), |g| got.push(g));
        assert_eq!(got.len(), 1);
        assert!(matches!(got[0].decode(), Ok(MavMessage::HEARTBEAT(_))));
        // Signing twice is refused.
        assert!(f.signed(&key, 3, 1).is_none());
    }

    #[test]
    fn any_changed_byte_breaks_the_signature() {
        let key = [1u8; 32];
        let f = heartbeat().signed(&key, 0, 42).unwrap();
        for i in 0..f.bytes().len() {
            let mut b = f.bytes().to_vec();
            b[i] ^= 0x10;
            let g = Frame::from_wire(&b);
            if g.is_signed() {
                assert!(!g.signature_matches(&key), "byte {i}");
            }
        }
    }

    #[test]
    fn agrees_with_rust_mavlink_signing() {
        // rust-mavlink's own signer makes the same bytes for the same frame.
        let key = [0x5a; 32];
        let sd =
            mavlink::SigningData::from_config(mavlink::SigningConfig::new(key, 9, true, false));
        let header = mavlink::MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: 0,
        };
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let mut wire = Vec::new();
        mavlink::write_v2_msg_signed(&mut wire, header, &msg, Some(&sd)).unwrap();
        let theirs = Frame::from_wire(&wire);
        assert!(theirs.signature_matches(&key));
        let sig = theirs.signature().unwrap();
        assert_eq!(sig.link_id, 9);
        let ours = heartbeat()
            .signed(&key, sig.link_id, sig.timestamp)
            .unwrap();
        assert_eq!(ours.bytes(), &wire[..]);
    }
}
