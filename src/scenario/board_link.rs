//! The links a scenario is played over, and the one it takes by default.
//!
//! In: a daemon configuration (without its board) and the simulated board.
//! Out: a [`Player`]: one lock-step sample at a time (the plant advances,
//! the board's frames go to the daemon, its thruster command is awaited) and
//! a ground station's commands, acknowledged, in between.
//!
//! [`BoardLink::Hub`] (the default) runs the daemon on a single-threaded
//! runtime owned by the player, with the simulated board and the ground
//! station as links of its hub, as `run --sitl --speed max` does: every frame
//! is still encoded, routed, recorded and decoded as MAVLink, but no byte
//! crosses the kernel and no thread is woken. [`BoardLink::Pty`] and
//! [`BoardLink::Unix`] ([`super::wire`]) put the board on a pseudo-terminal or
//! a Unix socket and the ground station on UDP, to exercise those paths.

use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::*;
use mavlink::MessageData;
use tokio::sync::mpsc;

use super::run::RunError;
use crate::daemon::{self, BoardSpec, RunConfig};
use crate::gcs_client::{ack_result, gcs_heartbeat, note_depth, note_text};
use crate::link::{new_link_id, HubEvent, HubTx, LinkCounters, LinkId, LinkTx, Role, LINK_QUEUE};
use crate::mav::{Encoder, Frame};
use crate::sitl::board::SitlBoard;

/// The byte stream between the simulated board and the daemon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BoardLink {
    /// In-process (`hub`): the board and the ground station are links of the
    /// daemon's hub in this thread, as with `run --sitl --speed max`.
    #[default]
    Hub,
    /// A pseudo-terminal the daemon opens as a serial port (`serial:`), as
    /// a USB serial board would be.
    Pty,
    /// A Unix-domain stream socket the daemon connects to (`unix:`): the same
    /// framing, splitter and queues, without the tty layer's latency.
    Unix,
}

/// A `--link` a scenario cannot be played over.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--link `{0}`: with --scenario, expected hub (in-process, the default), pty or unix")]
pub struct UnknownLink(pub String);

impl std::str::FromStr for BoardLink {
    type Err = UnknownLink;

    fn from_str(s: &str) -> Result<BoardLink, UnknownLink> {
        match s {
            "hub" | "in-process" => Ok(BoardLink::Hub),
            "pty" => Ok(BoardLink::Pty),
            "unix" => Ok(BoardLink::Unix),
            _ => Err(UnknownLink(s.to_string())),
        }
    }
}

/// How long the daemon may take to answer a sample or a command.
pub(super) const ANSWER_TIMEOUT: Duration = Duration::from_secs(1);

/// RC_CHANNELS_OVERRIDE's message id: the daemon's thruster command.
pub(super) const THRUSTER_CMD_ID: u32 = 70;

/// Both ends of a lock-step run, as the scenario player drives them.
pub(super) trait Player: Send {
    /// The simulated board.
    fn sim(&mut self) -> &mut SitlBoard;
    /// One sample: the plant advances, the board's frames go out, and the
    /// daemon's thruster command is awaited (false if none came).
    fn step(&mut self) -> bool;
    /// Says hello as a ground station and waits for the vehicle's heartbeat.
    fn wait_vehicle(&mut self) -> Result<(), RunError>;
    /// Sends a message from the ground station, without waiting.
    fn send(&mut self, m: &MavMessage) -> Result<(), RunError>;
    /// Sends a COMMAND_LONG and returns its ack's result; everything the
    /// ground station sent before it has then been handled.
    fn command(&mut self, cmd: MavCmd, p: [f32; 4]) -> Result<u8, RunError>;
    /// Reads what the vehicle sent the ground station so far.
    fn drain(&mut self);
    /// Every STATUSTEXT the autopilot sent the ground station.
    fn statustexts(&self) -> &[String];
    /// The depth the autopilot last reported (AHRS2), m.
    fn reported_depth_m(&self) -> Option<f64>;
}

/// The whole chain of an error, `outer: inner: ...`.
pub(super) fn error_chain(e: &dyn std::error::Error) -> String {
    let mut why = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        why = format!("{why}: {s}");
        src = s.source();
    }
    why
}

/// The in-process player: the daemon on a runtime this player owns, driven
/// only while the player waits for it.
pub(super) struct HubPlayer {
    rt: tokio::runtime::Runtime,
    hub: HubTx,
    board_id: LinkId,
    board_rx: mpsc::Receiver<Frame>,
    gcs_id: LinkId,
    gcs_rx: mpsc::Receiver<Frame>,
    /// The ground station's encoder (system 255, component 190).
    enc: Encoder,
    sim: SitlBoard,
    sys_id: u8,
    statustexts: Vec<String>,
    depth_m: Option<f64>,
    /// Frames for the hub, in order, put in its queue from inside the
    /// runtime at the next wait (a send from outside would wake the runtime
    /// through the kernel).
    outbox: Vec<HubEvent>,
}

/// Puts `outbox` in the hub's queue, in order, waiting while it is full;
/// false if the hub has stopped.
async fn flush(hub: &HubTx, outbox: &mut Vec<HubEvent>) -> bool {
    for ev in outbox.drain(..) {
        if hub.send(ev).await.is_err() {
            return false;
        }
    }
    true
}

impl HubPlayer {
    /// Starts the daemon of `cfg` with `sim` as its board.
    pub(super) fn start(mut cfg: RunConfig, sim: SitlBoard) -> Result<HubPlayer, RunError> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| RunError::Setup(format!("async runtime: {e}")))?;
        let (attach_tx, mut attach_rx) = mpsc::unbounded_channel();
        cfg.board = BoardSpec::InProcess(attach_tx);
        let daemon = rt.spawn(daemon::run(cfg, std::future::pending()));
        let Some(hub) = rt.block_on(attach_rx.recv()) else {
            let why = match rt.block_on(daemon) {
                Ok(Err(e)) => error_chain(&e),
                Ok(Ok(())) => "it stopped".into(),
                Err(e) => e.to_string(),
            };
            return Err(RunError::Setup(format!("scenario daemon: {why}")));
        };
        let link = |name: &str, role: Role| {
            let (tx, rx) = mpsc::channel(LINK_QUEUE);
            let id = new_link_id();
            let up = HubEvent::LinkUp {
                id,
                name: name.into(),
                cfg: role.into(),
                tx: LinkTx::Queue(tx),
                counters: Arc::new(LinkCounters::default()),
            };
            (id, rx, up)
        };
        let (board_id, board_rx, board_up) = link("sitl (scenario, in-process)", Role::Board);
        let (gcs_id, gcs_rx, gcs_up) = link("scenario ground station", Role::Gcs);
        for up in [board_up, gcs_up] {
            rt.block_on(hub.send(up))
                .map_err(|_| RunError::Setup("scenario daemon: the hub has stopped".into()))?;
        }
        Ok(HubPlayer {
            rt,
            hub,
            board_id,
            board_rx,
            gcs_id,
            gcs_rx,
            enc: Encoder::new(255, 190),
            sim,
            sys_id: 1,
            statustexts: Vec::new(),
            depth_m: None,
            outbox: Vec::with_capacity(8),
        })
    }

    /// Sends the outbox, then runs the daemon until the ground station hears
    /// a frame `pred` accepts (or `limit` passes).
    fn wait_gcs(&mut self, limit: Duration, mut pred: impl FnMut(&Frame) -> bool) -> Option<Frame> {
        let (hub, outbox) = (&self.hub, &mut self.outbox);
        let (rx, texts, depth) = (&mut self.gcs_rx, &mut self.statustexts, &mut self.depth_m);
        self.rt.block_on(async {
            if !flush(hub, outbox).await {
                return None;
            }
            tokio::time::timeout(limit, async {
                while let Some(f) = rx.recv().await {
                    note_text(&f, texts);
                    note_depth(&f, depth);
                    if pred(&f) {
                        return Some(f);
                    }
                }
                None
            })
            .await
            .ok()
            .flatten()
        })
    }
}

impl Player for HubPlayer {
    fn sim(&mut self) -> &mut SitlBoard {
        &mut self.sim
    }

    fn step(&mut self) -> bool {
        while let Ok(f) = self.board_rx.try_recv() {
            self.sim.handle(&f);
        }
        let id = self.board_id;
        self.outbox.extend(
            self.sim
                .step()
                .into_iter()
                .map(|frame| HubEvent::Frame { id, frame }),
        );
        let (hub, outbox) = (&self.hub, &mut self.outbox);
        let (rx, sim) = (&mut self.board_rx, &mut self.sim);
        let answered = self.rt.block_on(async {
            if !flush(hub, outbox).await {
                return false;
            }
            tokio::time::timeout(ANSWER_TIMEOUT, async {
                while let Some(f) = rx.recv().await {
                    sim.handle(&f);
                    if f.msg_id() == THRUSTER_CMD_ID {
                        return true;
                    }
                }
                false
            })
            .await
            .unwrap_or(false)
        });
        self.drain();
        answered
    }

    fn wait_vehicle(&mut self) -> Result<(), RunError> {
        self.send(&gcs_heartbeat())?;
        // The daemon's first heartbeat went out before this link was up, and
        // the next is a second away: ask for one (any system id).
        self.send(&crate::vehicle::commands::command_long(
            0,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [0.0; 4],
        ))?;
        let hb = self
            .wait_gcs(Duration::from_secs(10), |f| {
                f.msg_id() == HEARTBEAT_DATA::ID && f.comp_id() == 1
            })
            .ok_or_else(|| RunError::NoAnswer("no HEARTBEAT from the vehicle".into()))?;
        self.sys_id = hb.sys_id();
        Ok(())
    }

    fn send(&mut self, m: &MavMessage) -> Result<(), RunError> {
        let frame = self.enc.encode(m);
        if self.hub.is_closed() {
            return Err(RunError::NoAnswer("the hub has stopped".into()));
        }
        self.outbox.push(HubEvent::Frame {
            id: self.gcs_id,
            frame,
        });
        Ok(())
    }

    fn command(&mut self, cmd: MavCmd, p: [f32; 4]) -> Result<u8, RunError> {
        self.drain();
        self.send(&crate::vehicle::commands::command_long(self.sys_id, cmd, p))?;
        self.wait_gcs(2 * ANSWER_TIMEOUT, |f| ack_result(f, cmd).is_some())
            .and_then(|f| ack_result(&f, cmd))
            .ok_or_else(|| RunError::NoAnswer(format!("no COMMAND_ACK for {cmd:?}")))
    }

    fn drain(&mut self) {
        while let Ok(f) = self.gcs_rx.try_recv() {
            note_text(&f, &mut self.statustexts);
            note_depth(&f, &mut self.depth_m);
        }
    }

    fn statustexts(&self) -> &[String] {
        &self.statustexts
    }

    fn reported_depth_m(&self) -> Option<f64> {
        self.depth_m
    }
}
