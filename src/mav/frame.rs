//! One MAVLink frame held as its wire bytes, with accessors for the header and
//! the routing fields, and the encoder for frames the daemon originates.

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavlinkVersion, Message};

use super::msg_table::{MsgInfo, MSG_TABLE};

/// Largest frame on the wire: MAVLink 2 header, 255 payload bytes, CRC, signature.
pub const MAX_FRAME_LEN: usize = 10 + 255 + 2 + 13;

/// Start bytes of the two wire versions.
pub const STX_V1: u8 = 0xFE;
pub const STX_V2: u8 = 0xFD;

/// Flag in a MAVLink 2 `incompat_flags` byte: a 13-byte signature follows the CRC.
pub const IFLAG_SIGNED: u8 = 0x01;

/// Why a frame could not be decoded into a dialect message.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("message id {0} is not in the ardupilotmega dialect")]
    UnknownMessage(u32),
    #[error("payload of message {id} does not parse: {reason}")]
    BadPayload { id: u32, reason: String },
}

/// Wire version of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    V1,
    V2,
}

/// Ids below this are looked up by index ([`INFO_INDEX`]); the dialect's
/// all are.
const INDEXED_IDS: usize = 1 << 16;

/// For each message id below [`INDEXED_IDS`], its place in `MSG_TABLE`
/// plus one (0: not in the dialect). A lookup reads one entry, where a
/// binary search of the table reads about nine of its cache lines: every
/// frame is looked up as it is split and again as it is routed.
static INFO_INDEX: [u16; INDEXED_IDS] = {
    let mut index = [0u16; INDEXED_IDS];
    let mut i = 0;
    while i < MSG_TABLE.len() {
        let id = MSG_TABLE[i].id as usize;
        if id < INDEXED_IDS {
            index[id] = (i + 1) as u16;
        }
        i += 1;
    }
    index
};

/// Looks up a message's wire facts by id.
pub fn info(id: u32) -> Option<&'static MsgInfo> {
    match INFO_INDEX.get(id as usize) {
        Some(0) => None,
        Some(&i) => Some(&MSG_TABLE[i as usize - 1]),
        // Beyond the index (none of the dialect's ids are).
        None => MSG_TABLE
            .binary_search_by_key(&id, |m| m.id)
            .ok()
            .map(|i| &MSG_TABLE[i]),
    }
}

/// CRC-16/MCRF4XX of each byte value, for [`crc_x25`] (reflected
/// polynomial 0x8408).
static CRC_TABLE: [u16; 256] = {
    let mut table = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u16;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0x8408
            } else {
                c >> 1
            };
            bit += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// CRC-16/MCRF4XX ("X.25") as MAVLink uses it, accumulated over `data`,
/// a byte per table lookup.
pub fn crc_x25(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        crc = (crc >> 8) ^ CRC_TABLE[((crc ^ b as u16) & 0xff) as usize];
    }
    crc
}

/// A complete MAVLink frame, exactly as it travelled (or will travel) on a link.
#[derive(Clone)]
pub struct Frame {
    /// Number of valid bytes in `buf`.
    len: u16,
    /// The frame's bytes from the start byte to the end of CRC or signature.
    buf: [u8; MAX_FRAME_LEN],
}

impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Frame(v{} msg {} from {}/{} seq {} len {})",
            if self.version() == Version::V1 { 1 } else { 2 },
            self.msg_id(),
            self.sys_id(),
            self.comp_id(),
            self.seq(),
            self.len
        )
    }
}

impl Frame {
    /// Wraps bytes the splitter has already delimited. `bytes` must be a whole frame.
    pub(crate) fn from_wire(bytes: &[u8]) -> Frame {
        let mut buf = [0u8; MAX_FRAME_LEN];
        buf[..bytes.len()].copy_from_slice(bytes);
        Frame {
            len: bytes.len() as u16,
            buf,
        }
    }

    /// The frame's wire bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.buf[..self.len as usize]
    }

    pub fn version(&self) -> Version {
        if self.buf[0] == STX_V1 {
            Version::V1
        } else {
            Version::V2
        }
    }

    fn header_len(&self) -> usize {
        match self.version() {
            Version::V1 => 6,
            Version::V2 => 10,
        }
    }

    pub fn payload(&self) -> &[u8] {
        let h = self.header_len();
        &self.buf[h..h + self.buf[1] as usize]
    }

    pub fn seq(&self) -> u8 {
        match self.version() {
            Version::V1 => self.buf[2],
            Version::V2 => self.buf[4],
        }
    }

    /// The same frame with sequence number `seq`, its CRC recomputed: how a
    /// frame of our own gets each link's sequence. `None` for a signed frame
    /// (its signature covers the sequence) or a message not in the dialect
    /// (its CRC seed is unknown).
    pub fn with_seq(&self, seq: u8) -> Option<Frame> {
        if self.is_signed() {
            return None;
        }
        let extra = info(self.msg_id())?.crc_extra;
        let mut f = self.clone();
        let (seq_at, end) = match self.version() {
            Version::V1 => (2, 6 + self.buf[1] as usize),
            Version::V2 => (4, 10 + self.buf[1] as usize),
        };
        f.buf[seq_at] = seq;
        let crc = crc_x25(crc_x25(0xFFFF, &f.buf[1..end]), &[extra]);
        f.buf[end..end + 2].copy_from_slice(&crc.to_le_bytes());
        Some(f)
    }

    pub fn sys_id(&self) -> u8 {
        match self.version() {
            Version::V1 => self.buf[3],
            Version::V2 => self.buf[5],
        }
    }

    pub fn comp_id(&self) -> u8 {
        match self.version() {
            Version::V1 => self.buf[4],
            Version::V2 => self.buf[6],
        }
    }

    pub fn msg_id(&self) -> u32 {
        match self.version() {
            Version::V1 => self.buf[5] as u32,
            Version::V2 => u32::from_le_bytes([self.buf[7], self.buf[8], self.buf[9], 0]),
        }
    }

    /// True for a MAVLink 2 frame that carries a signature.
    pub fn is_signed(&self) -> bool {
        self.version() == Version::V2 && self.buf[2] & IFLAG_SIGNED != 0
    }

    /// The (system, component) a frame is addressed to; 0 means broadcast.
    /// Messages without target fields are broadcasts: (0, 0).
    /// A MAVLink 2 payload truncated before the field reads as 0, as the spec says.
    pub fn target(&self) -> (u8, u8) {
        let Some(mi) = info(self.msg_id()) else {
            return (0, 0);
        };
        let p = self.payload();
        let at = |ofs: u8| -> u8 {
            if ofs == 255 {
                0
            } else {
                p.get(ofs as usize).copied().unwrap_or(0)
            }
        };
        (at(mi.target_system_ofs), at(mi.target_component_ofs))
    }

    /// Decodes the payload with the ardupilotmega dialect (zero-extending
    /// truncated MAVLink 2 payloads).
    pub fn decode(&self) -> Result<MavMessage, FrameError> {
        let id = self.msg_id();
        let mi = info(id).ok_or(FrameError::UnknownMessage(id))?;
        let mut payload = [0u8; 255];
        let p = self.payload();
        payload[..p.len()].copy_from_slice(p);
        let n = (mi.max_len as usize).max(p.len());
        let version = match self.version() {
            Version::V1 => MavlinkVersion::V1,
            Version::V2 => MavlinkVersion::V2,
        };
        MavMessage::parse(version, id, &payload[..n]).map_err(|e| FrameError::BadPayload {
            id,
            reason: e.to_string(),
        })
    }
}

/// Builds frames for messages the daemon itself originates, with one sequence
/// counter per (system, component) identity, as MAVLink asks of a sender.
#[derive(Debug, Clone)]
pub struct Encoder {
    /// System id stamped on every frame.
    pub sys_id: u8,
    /// Component id stamped on every frame.
    pub comp_id: u8,
    /// Sequence number of the next frame.
    seq: u8,
}

impl Encoder {
    pub fn new(sys_id: u8, comp_id: u8) -> Encoder {
        Encoder {
            sys_id,
            comp_id,
            seq: 0,
        }
    }

    /// Encodes `msg` as a MAVLink 2 frame (payload zero-truncated, as the spec asks).
    pub fn encode(&mut self, msg: &MavMessage) -> Frame {
        let mut payload = [0u8; 255];
        let n = msg.ser(MavlinkVersion::V2, &mut payload);
        self.encode_raw(msg.message_id(), &payload[..n])
    }

    /// Encodes a payload laid out by hand (for fields the dialect's enums cannot
    /// hold, such as a COMMAND_ACK for a command number the dialect lacks).
    /// `id` must be in the dialect's table; its CRC seed is taken from there.
    pub fn encode_raw(&mut self, id: u32, payload: &[u8]) -> Frame {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let mut len = payload.len().min(255);
        while len > 1 && payload[len - 1] == 0 {
            len -= 1;
        }
        let payload = &payload[..len];
        buf[0] = STX_V2;
        buf[1] = len as u8;
        buf[2] = 0;
        buf[3] = 0;
        buf[4] = self.seq;
        buf[5] = self.sys_id;
        buf[6] = self.comp_id;
        buf[7..10].copy_from_slice(&id.to_le_bytes()[..3]);
        buf[10..10 + len].copy_from_slice(&payload[..len]);
        let mut crc = crc_x25(0xFFFF, &buf[1..10 + len]);
        crc = crc_x25(crc, &[info(id).map_or(0, |m| m.crc_extra)]);
        buf[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
        self.seq = self.seq.wrapping_add(1);
        Frame {
            len: (12 + len) as u16,
            buf,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::*;

    #[test]
    fn with_seq_restamps_and_the_frame_still_decodes() {
        let mut enc = Encoder::new(1, 1);
        let f = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        let g = f.with_seq(200).unwrap();
        assert_eq!((f.seq(), g.seq()), (0, 200));
        assert_eq!(g.decode().unwrap(), f.decode().unwrap());
        let mut split = crate::mav::Splitter::new();
        let mut seen = Vec::new();
        split.push(g.bytes(), |fr| seen.push(fr.seq()));
        assert_eq!(seen, vec![200], "the splitter accepts the new CRC");
        assert_eq!(g.with_seq(0).unwrap().bytes(), f.bytes());
    }

    #[test]
    fn table_agrees_with_rust_mavlink_crc_extra() {
        for m in MSG_TABLE {
            assert_eq!(MavMessage::extra_crc(m.id), m.crc_extra, "msg {}", m.id);
        }
    }

    #[test]
    fn crc_of_known_vector() {
        // CRC-16/MCRF4XX check value for "123456789".
        assert_eq!(crc_x25(0xFFFF, b"123456789"), 0x6F91);
    }

    /// MAVLink's own byte-at-a-time formula (`crc_accumulate` of its C
    /// library), the reference for the table.
    fn crc_accumulate(mut crc: u16, data: &[u8]) -> u16 {
        for &b in data {
            let mut tmp = b ^ (crc & 0xff) as u8;
            tmp ^= tmp << 4;
            crc = (crc >> 8) ^ ((tmp as u16) << 8) ^ ((tmp as u16) << 3) ^ ((tmp as u16) >> 4);
        }
        crc
    }

    #[test]
    fn crc_table_agrees_with_mavlinks_formula_for_every_byte_and_state() {
        for crc in (0..=u16::MAX).step_by(251) {
            for b in 0..=u8::MAX {
                assert_eq!(crc_x25(crc, &[b]), crc_accumulate(crc, &[b]));
            }
        }
        let data: Vec<u8> = (0..1000u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect();
        assert_eq!(crc_x25(0xFFFF, &data), crc_accumulate(0xFFFF, &data));
    }

    #[test]
    fn every_message_is_found_by_its_id_and_no_other_id_is() {
        for m in MSG_TABLE {
            assert_eq!(info(m.id).map(|i| i.id), Some(m.id));
        }
        for id in [1u32, 3, 65_535, 65_536, 52_002, 1 << 23] {
            let known = MSG_TABLE.iter().any(|m| m.id == id);
            assert_eq!(info(id).is_some(), known, "id {id}");
        }
    }

    #[test]
    fn encode_then_decode_round_trips_and_reads_target() {
        let mut enc = Encoder::new(255, 190);
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            ..Default::default()
        });
        let f = enc.encode(&msg);
        assert_eq!(f.version(), Version::V2);
        assert_eq!((f.sys_id(), f.comp_id(), f.msg_id()), (255, 190, 76));
        assert_eq!(f.target(), (1, 1));
        match f.decode().unwrap() {
            MavMessage::COMMAND_LONG(c) => assert_eq!(c.param1, 1.0),
            other => panic!("{other:?}"),
        }
        assert_eq!(enc.encode(&msg).seq(), 1);
    }

    #[test]
    fn heartbeat_is_a_broadcast() {
        let mut enc = Encoder::new(1, 1);
        let f = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        assert_eq!(f.target(), (0, 0));
    }
}
