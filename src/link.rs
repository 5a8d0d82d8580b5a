//! What endpoints and the hub say to each other: a link comes up with its
//! outbound queue and counters, frames arrive on it, it goes down.
//!
//! One link is one peer: a serial port, a TCP client, one UDP address. Counters
//! are shared atomics, written by the link's tasks and read by the hub for the
//! status report. Only links and frames travel here: parameter writes report
//! to the hub through [`crate::params::persist`].
//!
//! A queue link ([`LinkTx::Queue`]) ends when the hub drops its sender: its
//! writer writes what is still queued, flushes, and stops. That is how the
//! daemon's clean stop gets its last frames (neutral thrusters, parameter
//! echoes) onto the wire.
//!
//! The UDP socket layer lives here too, below both sides: the hub sends a
//! UDP link's frames through its socket's send queue (`udp_out.rs`, in
//! [`LinkTx::Udp`]) and the UDP endpoints read through batched receives
//! (`udp_io.rs`). Nothing here imports the endpoints, which re-export it.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use tokio::sync::mpsc;

pub mod udp_io;
pub mod udp_out;

use crate::mav::{Frame, SplitStats};
pub use crate::router::LinkId;
use crate::signing::SignPolicy;
pub use udp_io::Reach;
pub use udp_out::UdpOut;

/// Capacity of the hub's event queue from ground stations, in events. An
/// event carries a read's frames (up to 32 datagrams), so this bounds the
/// backlog a flood can build ahead of another station's frame to a few
/// thousand frames, a few milliseconds of the hub's work.
pub const HUB_QUEUE: usize = 256;

/// Capacity of the hub's event queue from the board (its own queue, read
/// first: a ground-station flood can neither fill it nor get ahead of it).
pub const BOARD_QUEUE: usize = 1024;

/// Frames a link may have queued for sending before new ones are dropped.
pub const LINK_QUEUE: usize = 1024;

/// Room in a link's queue that frames routed from other links may not take:
/// kept for the vehicle's own frames (COMMAND_ACKs, parameter answers, its
/// heartbeat), so a flood forwarded from another station never crowds out
/// the answers a station is waiting for.
pub const OWN_FRAMES_ROOM: usize = LINK_QUEUE / 4;

/// Frames of a bulk transfer (a log download) a queue link may hold at
/// once: a sixteenth of [`OWN_FRAMES_ROOM`]. The transfer adds frames only
/// while fewer are queued, so on a slow link (a serial radio) it follows
/// the link's own pace, and what the vehicle sends next waits behind 16
/// frames at most.
pub const BULK_QUEUED_MAX: usize = OWN_FRAMES_ROOM / 16;

// A bulk transfer may never come near the vehicle's own room.
const _: () = assert!(BULK_QUEUED_MAX * 8 <= OWN_FRAMES_ROOM);

/// Next link id to hand out (0 is the vehicle).
static NEXT_LINK: AtomicU32 = AtomicU32::new(1);

/// A fresh link id.
pub fn new_link_id() -> LinkId {
    NEXT_LINK.fetch_add(1, Ordering::Relaxed)
}

/// Traffic counters of one link.
#[derive(Debug, Default)]
pub struct LinkCounters {
    pub frames_in: AtomicU64,
    pub bytes_in: AtomicU64,
    pub frames_out: AtomicU64,
    pub bytes_out: AtomicU64,
    /// Frames of known messages with a bad CRC.
    pub crc_errors: AtomicU64,
    /// Bytes that were not part of any frame.
    pub garbage_bytes: AtomicU64,
    /// Frames dropped because the link's queue was full or it was down.
    pub drops: AtomicU64,
    /// Unsigned frames refused on a link that requires signing.
    pub unsigned: AtomicU64,
    /// Frames refused for a signature that is not ours.
    pub bad_signature: AtomicU64,
    /// Signed frames refused as replays (not newer than their stream).
    pub replays: AtomicU64,
    /// Frames held back from a board that has not spoken yet or went
    /// silent (a board in its bootloader must hear nothing).
    pub held: AtomicU64,
}

impl LinkCounters {
    /// Adds what a splitter saw since `before`.
    pub fn add_split(&self, before: SplitStats, after: SplitStats, bytes: usize) {
        self.bytes_in.fetch_add(bytes as u64, Ordering::Relaxed);
        self.frames_in
            .fetch_add(after.frames - before.frames, Ordering::Relaxed);
        self.crc_errors
            .fetch_add(after.crc_errors - before.crc_errors, Ordering::Relaxed);
        self.garbage_bytes.fetch_add(
            after.garbage_bytes - before.garbage_bytes,
            Ordering::Relaxed,
        );
    }

    pub fn sent(&self, bytes: usize) {
        self.sent_frames(1, bytes);
    }

    /// `frames` frames of `bytes` in all went out (one datagram may carry
    /// several).
    pub fn sent_frames(&self, frames: u64, bytes: usize) {
        self.frames_out.fetch_add(frames, Ordering::Relaxed);
        self.bytes_out.fetch_add(bytes as u64, Ordering::Relaxed);
    }

    pub fn snapshot(&self) -> [u64; 11] {
        [
            &self.frames_in,
            &self.bytes_in,
            &self.frames_out,
            &self.bytes_out,
            &self.crc_errors,
            &self.garbage_bytes,
            &self.drops,
            &self.unsigned,
            &self.bad_signature,
            &self.replays,
            &self.held,
        ]
        .map(|c| c.load(Ordering::Relaxed))
    }
}

/// Names of the fields of [`LinkCounters::snapshot`], in order.
pub const COUNTER_NAMES: [&str; 11] = [
    "frames_in",
    "bytes_in",
    "frames_out",
    "bytes_out",
    "crc_errors",
    "garbage_bytes",
    "drops",
    "unsigned",
    "bad_signature",
    "replays",
    "held",
];

/// Whether a link talks to ground stations or to the vehicle's board.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Gcs,
    Board,
}

/// What the user said of an endpoint's links on its URL
/// (`tcpin:127.0.0.1:5760,sign=required,trusted`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkOpts {
    /// The signing policy; `None` is the default for the role (see
    /// [`LinkOpts::policy`]).
    pub sign: Option<SignPolicy>,
    /// SETUP_SIGNING is taken from this link (a local console, say).
    pub trusted: bool,
    /// The board's own frames (component 158: its heartbeat, its 50 Hz
    /// SCALED_IMU and SERVO_OUTPUT_RAW) reach this ground-station link
    /// (`board=forward`). Off by default: ground stations see one vehicle,
    /// component 1, which reports the board's IMU in its own SCALED_IMU.
    pub board_forward: bool,
    /// On a board's link: ground stations' frames addressed to the board (or
    /// broadcast) reach it (`gcs=forward`). Off by default: the board hears
    /// only the vehicle. Never, either way, a command that drives outputs
    /// ([`crate::router::is_actuator_command`]): only the vehicle, behind
    /// its arming, failsafes and limits, moves the thrusters.
    pub gcs_forward: bool,
    /// UDP only: each frame goes in a datagram of its own (`pack=off`).
    /// By default the frames of one hub batch for the same peer share
    /// datagrams of up to [`MAX_PACKED_DATAGRAM_BYTES`], as ArduPilot's own
    /// UDP ports send them.
    ///
    /// [`MAX_PACKED_DATAGRAM_BYTES`]: udp_out::MAX_PACKED_DATAGRAM_BYTES
    pub one_frame_per_datagram: bool,
}

impl LinkOpts {
    /// The policy in force on a link of `role` while a key `is_set` or not.
    /// Unless the URL says otherwise: a board link is a private wire (off);
    /// ground-station links require signatures once there is a key, except
    /// trusted ones, which also take unsigned frames (optional).
    pub fn policy(&self, role: Role, key_set: bool) -> SignPolicy {
        match (self.sign, role) {
            (Some(p), _) => p,
            (None, Role::Board) => SignPolicy::Off,
            (None, Role::Gcs) if !key_set => SignPolicy::Off,
            (None, Role::Gcs) if self.trusted => SignPolicy::Optional,
            (None, Role::Gcs) => SignPolicy::Required,
        }
    }
}

/// A link's role with the user's options for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkConfig {
    pub role: Role,
    pub opts: LinkOpts,
}

impl From<Role> for LinkConfig {
    fn from(role: Role) -> LinkConfig {
        LinkConfig {
            role,
            opts: LinkOpts::default(),
        }
    }
}

/// How frames reach a link.
#[derive(Debug, Clone)]
pub enum LinkTx {
    /// A queue drained by the link's own writer task (TCP, serial, in-process).
    Queue(mpsc::Sender<Frame>),
    /// A UDP peer: each frame becomes a datagram on the socket's send queue,
    /// without a task hop; the queue goes out, packed per peer, when the hub
    /// flushes ([`LinkTx::flush`]). When the socket's buffer is full the
    /// frame is dropped; while the kernel says the peer is unreachable
    /// (`reach`) frames for it are dropped before any system call.
    Udp {
        out: Arc<UdpOut>,
        to: SocketAddr,
        reach: Arc<Reach>,
    },
}

impl LinkTx {
    /// Queues a frame without waiting; a frame that cannot go is dropped
    /// and counted, so a slow peer never holds up the others. UDP frames
    /// leave at the next [`LinkTx::flush`] (or when their socket's queue is
    /// full).
    pub fn send(&self, frame: &Frame, counters: &Arc<LinkCounters>) {
        self.send_as(frame, counters, true);
    }

    /// As [`LinkTx::send`], for a frame routed from another link: it may not
    /// take the last [`OWN_FRAMES_ROOM`] places of a queue link.
    pub fn forward(&self, frame: &Frame, counters: &Arc<LinkCounters>) {
        self.send_as(frame, counters, false);
    }

    fn send_as(&self, frame: &Frame, counters: &Arc<LinkCounters>, own: bool) {
        let ok = match self {
            LinkTx::Queue(tx) if !own && tx.capacity() <= OWN_FRAMES_ROOM => false,
            LinkTx::Queue(tx) => tx.try_send(frame.clone()).is_ok(),
            LinkTx::Udp { reach, .. } if reach.is_quiet() => false,
            LinkTx::Udp { out, to, .. } => {
                out.push(*to, frame.bytes(), counters);
                true
            }
        };
        if !ok {
            counters.drops.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// How many frames of a bulk transfer the link takes now: up to
    /// [`BULK_QUEUED_MAX`] queued on a queue link; on a UDP link, which
    /// sends what it has at every flush, that many per flush, and none while
    /// the peer is unreachable.
    pub fn bulk_room(&self) -> usize {
        match self {
            LinkTx::Queue(tx) => {
                let queued = tx.max_capacity().saturating_sub(tx.capacity());
                BULK_QUEUED_MAX.saturating_sub(queued)
            }
            LinkTx::Udp { reach, .. } if reach.is_quiet() => 0,
            LinkTx::Udp { .. } => BULK_QUEUED_MAX,
        }
    }

    /// Sends what [`LinkTx::send`] left on a UDP socket's queue; nothing to
    /// do for a queue link (its writer task takes frames as they come).
    pub fn flush(&self) {
        if let LinkTx::Udp { out, .. } = self {
            out.flush();
        }
    }
}

/// Events into the hub.
// Frames travel inline: they are the hot path, and boxing would cost an
// allocation per frame; the other variants are rare.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum HubEvent {
    /// A link is ready; frames for it go to `tx`.
    LinkUp {
        id: LinkId,
        name: String,
        cfg: LinkConfig,
        tx: LinkTx,
        counters: Arc<LinkCounters>,
    },
    /// A link is gone; its routes are forgotten.
    LinkDown { id: LinkId },
    /// A frame arrived on a link (in-process sources: the SITL board).
    Frame { id: LinkId, frame: Frame },
    /// The frames of one read (a batch of datagrams, a read of a stream)
    /// from one link, in order: one event, one queue slot.
    Frames { id: LinkId, frames: Vec<Frame> },
}

impl HubEvent {
    /// Frames the event carries.
    pub fn frame_count(&self) -> usize {
        match self {
            HubEvent::Frame { .. } => 1,
            HubEvent::Frames { frames, .. } => frames.len(),
            _ => 0,
        }
    }
}

/// Emptied frame lists kept for reuse: the hub gives back the list of each
/// [`HubEvent::Frames`] it has handled, and the UDP endpoints it reads take
/// them again, so a read allocates nothing (a list of frames is over
/// 1 KiB as soon as it holds one, past the allocator's fast path).
#[derive(Debug, Default)]
pub struct FramePool(Vec<Vec<Frame>>);

impl FramePool {
    /// Lists kept at most: one per UDP peer of a batch is the usual need.
    const KEEP: usize = 64;

    /// An empty list, reused when one is kept.
    pub fn take(&mut self) -> Vec<Frame> {
        self.0.pop().unwrap_or_default()
    }

    /// Keeps `frames`' room for a later [`FramePool::take`].
    pub fn give(&mut self, mut frames: Vec<Frame>) {
        if self.0.len() < Self::KEEP && frames.capacity() > 0 {
            frames.clear();
            self.0.push(frames);
        }
    }
}

/// Sender half of the hub's event queue.
pub type HubTx = mpsc::Sender<HubEvent>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};

    #[test]
    fn a_queue_link_takes_bulk_frames_only_while_few_wait() {
        let (tx, mut rx) = mpsc::channel(LINK_QUEUE);
        let link = LinkTx::Queue(tx);
        let counters = Arc::new(LinkCounters::default());
        let f = Encoder::new(1, 1).encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        assert_eq!(link.bulk_room(), BULK_QUEUED_MAX);
        for _ in 0..10 {
            link.send(&f, &counters);
        }
        assert_eq!(link.bulk_room(), BULK_QUEUED_MAX - 10);
        for _ in 0..10 {
            link.send(&f, &counters);
        }
        assert_eq!(link.bulk_room(), 0);
        // The writer takes them: room again.
        while rx.try_recv().is_ok() {}
        assert_eq!(link.bulk_room(), BULK_QUEUED_MAX);
    }
}
