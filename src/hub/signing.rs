//! The hub's side of MAVLink 2 signing: the gate every frame passes before
//! it is recorded or routed, signing on the way out, SETUP_SIGNING from
//! trusted links, and the thread that writes keys and timestamp
//! reservations to disk (an fsync never delays a control cycle).

use std::path::PathBuf;
use std::sync::atomic::Ordering;

use mavlink::dialects::ardupilotmega::{MavMessage, MavSeverity};

use crate::link::LinkCounters;
use crate::mav::sign::SecretKey;
use crate::mav::Frame;
use crate::signing::{keyfile, now_ticks, SignPolicy, Signer, Verdict};

/// Where the signing state lives on disk.
#[derive(Debug, Clone)]
pub struct SigningFiles {
    /// The key file (written by SETUP_SIGNING).
    pub key: PathBuf,
    /// The timestamp reservation.
    pub reservation: PathBuf,
}

enum Write {
    Key(Option<SecretKey>),
    Reservation(u64),
}

/// The signer with its writer thread.
pub struct Signing {
    pub signer: Signer,
    writes: std::sync::mpsc::Sender<Write>,
}

impl Signing {
    /// Starts the writer thread; the error is the OS's when it cannot.
    pub fn new(signer: Signer, files: SigningFiles) -> std::io::Result<Signing> {
        let (writes, rx) = std::sync::mpsc::channel::<Write>();
        std::thread::Builder::new()
            .name("signing-writer".into())
            .spawn(move || {
                while let Ok(w) = rx.recv() {
                    let r = match w {
                        Write::Key(k) => keyfile::save_key(&files.key, k.as_ref()),
                        Write::Reservation(t) => keyfile::save_reservation(&files.reservation, t),
                    };
                    if let Err(e) = r {
                        tracing::error!("signing: {e}");
                    }
                }
            })?;
        Ok(Signing { signer, writes })
    }

    pub fn key_set(&self) -> bool {
        self.signer.key().is_some()
    }

    /// Whether a frame that came in under `policy` may go on; refusals are
    /// counted on the link, and the first one of each link is logged.
    pub fn admit(
        &mut self,
        policy: SignPolicy,
        frame: &Frame,
        counters: &LinkCounters,
        name: &str,
    ) -> bool {
        // The clock matters only for a signed frame on a link that checks
        // signatures: most frames are not read against it.
        let now = if policy != SignPolicy::Off && frame.is_signed() {
            now_ticks()
        } else {
            0
        };
        let verdict = self.signer.admit(policy, frame, now);
        let counter = match verdict {
            Verdict::Accept => return true,
            Verdict::Unsigned => &counters.unsigned,
            Verdict::BadSignature => &counters.bad_signature,
            Verdict::Replay => &counters.replays,
        };
        if counter.fetch_add(1, Ordering::Relaxed) == 0 {
            tracing::warn!(
                "{name}: {verdict:?} frame refused (msg {}); counting the rest",
                frame.msg_id()
            );
        }
        false
    }

    /// `frame` signed for a link, when that link signs and there is a key.
    pub fn outgoing(&mut self, policy: SignPolicy, frame: &Frame, link_id: u8) -> Option<Frame> {
        if policy == SignPolicy::Off || !self.key_set() {
            return None;
        }
        self.signer.sign(frame, link_id, now_ticks())
    }

    /// Writes a new timestamp reservation when one is due.
    pub fn reserve(&mut self) {
        if let Some(t) = self.signer.take_reservation() {
            let _ = self.writes.send(Write::Reservation(t));
        }
    }

    /// Handles SETUP_SIGNING from a link; returns the STATUSTEXT to send.
    /// An all-zero key turns signing off, as MAVProxy's `signing remove` does.
    pub fn setup(&mut self, frame: &Frame, trusted: bool, name: &str) -> (MavSeverity, String) {
        let Ok(MavMessage::SETUP_SIGNING(d)) = frame.decode() else {
            return (
                MavSeverity::MAV_SEVERITY_WARNING,
                "SETUP_SIGNING: bad payload".into(),
            );
        };
        if !trusted {
            tracing::warn!("{name}: SETUP_SIGNING refused, the link is not marked trusted");
            return (
                MavSeverity::MAV_SEVERITY_WARNING,
                "SETUP_SIGNING refused: link not trusted".into(),
            );
        }
        let key = (d.secret_key != [0u8; 32]).then_some(d.secret_key);
        self.signer.set_key(key, d.initial_timestamp);
        let _ = self.writes.send(Write::Key(key));
        self.reserve();
        tracing::info!(
            "{name}: signing key {}",
            if key.is_some() { "set" } else { "removed" }
        );
        match key {
            Some(_) => (MavSeverity::MAV_SEVERITY_INFO, "Signing key set".into()),
            None => (MavSeverity::MAV_SEVERITY_INFO, "Signing disabled".into()),
        }
    }
}
