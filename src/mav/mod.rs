//! MAVLink on the wire, below the dialect: frames as raw bytes.
//!
//! Owns the frame type the whole daemon passes around ([`Frame`]), the streaming
//! splitter that finds frame boundaries in a byte stream ([`Splitter`]), the
//! per-message table of CRC seeds and target offsets ([`msg_table`]), the
//! encoder that turns a rust-mavlink message into a frame ([`Encoder`]), and
//! MAVLink 2 signatures read, checked and added on those bytes ([`sign`]).
//! Bytes flow in from endpoints and out to endpoints unchanged; only the
//! vehicle decodes payloads, through [`Frame::decode`].

mod frame;
pub mod msg_table;
pub mod sign;
mod splitter;

pub use frame::{crc_x25, info, Encoder, Frame, FrameError, Version, MAX_FRAME_LEN};
pub use splitter::{SplitStats, Splitter};

/// Component id the board speaks from (MAV_COMP_ID_PERIPHERAL): the simulated
/// board, the firmware, and whoever reads a board's frames from a log.
pub const BOARD_COMP_ID: u8 = 158;

/// The vehicle's component (MAV_COMP_ID_AUTOPILOT1): the only sender whose
/// thruster commands a board obeys.
pub const VEHICLE_COMP_ID: u8 = 1;

/// The text of a MAVLink char array (STATUSTEXT's `text`, a name): the bytes
/// before the first zero, as UTF-8 with bad sequences replaced. What follows
/// the zero is padding, or a sender's stale buffer, and never text.
pub fn text_until_nul(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end])
}

#[cfg(test)]
mod tests {
    use super::text_until_nul;

    #[test]
    fn text_ends_at_the_first_zero() {
        let mut b = [0u8; 50];
        b[..5].copy_from_slice(b"hello");
        b[6..10].copy_from_slice(b"junk");
        assert_eq!(text_until_nul(&b), "hello");
        assert_eq!(text_until_nul(b"full"), "full");
        assert_eq!(text_until_nul(&[0, b'x']), "");
        assert_eq!(text_until_nul(&[b'a', 0xff, 0]), "a\u{fffd}");
    }
}
