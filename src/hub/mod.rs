//! The hub: the one task every frame passes through.
//!
//! In: [`HubEvent`]s from endpoints (links up and down, frames): a ground
//! station's UDP endpoints are read in the hub's own future (`input.rs`),
//! the others queue their events from tasks of their own; completions
//! of parameter writes from the [`Persister`], and the daemon's shutdown
//! signal. It records every frame to the `.tlog`, lets the
//! [`Router`] pick destinations (broadcasts other than heartbeats skip board
//! links; the board's own frames skip ground-station links unless their URL
//! says `board=forward`), queues frames on those links (dropping and
//! counting when a queue is full, so a slow peer never stalls the others),
//! hands the vehicle what is addressed to it, and routes what the vehicle sends
//! back. Parameter snapshots go to the [`Persister`] (a thread of its own, so
//! an fsync never delays a control cycle) and its completions back to the
//! vehicle, which echoes a set only once it is on disk. Before anything else
//! a frame passes the link's signing policy ([`signing`]); frames out to
//! signing links are signed. The loop that waits on all the sources is
//! `run.rs`, each source polled through a waker of its own (`wake.rs`) so
//! that a wake-up polls what woke the hub, and its periodic work on a
//! timerfd of its own (`timer.rs`); a batch is handled in `batch.rs`. LOG_*
//! requests go to the [`LogServer`] and its paced answers back to the link
//! that asked (`logs.rs`). The status file is `status.rs`; the clean stop on
//! the shutdown signal is `shutdown.rs`.

mod batch;
mod input;
mod logs;
mod run;
mod shutdown;
mod signing;
mod status;
mod timer;
mod wake;

pub use signing::SigningFiles;

pub use shutdown::SHUTDOWN_BUDGET;

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mavlink::dialects::ardupilotmega::{
    MavMessage, MavSeverity, HEARTBEAT_DATA, PARAM_REQUEST_LIST_DATA, PARAM_REQUEST_READ_DATA,
    PARAM_VALUE_DATA, SETUP_SIGNING_DATA, STATUSTEXT_DATA,
};
use mavlink::MessageData;
use tokio::sync::mpsc;

use crate::endpoint::UdpEndpoint;
use crate::link::{
    FramePool, HubEvent, LinkCounters, LinkId, LinkOpts, LinkTx, Role, COUNTER_NAMES,
};
use crate::logs::LogServer;
use crate::mav::Frame;
use crate::params::persist::{Persister, Written};
use crate::recorder::background::Background;
use crate::recorder::Recorder;
use crate::router::{Router, VEHICLE_LINK};
use crate::signing::Signer;
use crate::vehicle::{Vehicle, AUTOPILOT_COMP_ID};

/// Frames the hub takes from its queue before it handles them as one batch:
/// the bound on how long a board frame that arrives behind a ground-station
/// flood waits (a few hundred microseconds).
const BATCH_FRAMES: usize = 256;

/// One link as the hub knows it.
struct LinkEntry {
    id: LinkId,
    /// Human-readable name (endpoint URL and peer).
    name: String,
    role: Role,
    opts: LinkOpts,
    /// Where its frames go.
    tx: LinkTx,
    counters: Arc<LinkCounters>,
    /// Sequence number of the vehicle's next frame on this link: one counter
    /// per link, as ArduPilot keeps one per channel, so a ground station
    /// sees no gaps where the vehicle's frames went to other links.
    vehicle_seq: u8,
    /// A board's link: when a frame last arrived on it (daemon time, us).
    /// Nothing is sent to a board before it has spoken or after it has been
    /// silent for longer than it usually is ([`LinkEntry::board_awake`]):
    /// its bootloader must hear nothing.
    board_heard_us: Option<u64>,
    /// A board's link: the mean gap between its frames, us (a moving
    /// average over about 8 frames).
    board_gap_us: u64,
}

/// Board silence after which the hub sends it nothing more until it speaks,
/// at the least: five of its 20 ms samples. A board that resets (brown-out,
/// power, the USB port's DTR) starts in its bootloader, which a byte on the
/// line holds in its programming loop for seconds; the application's first
/// frame wakes the link again.
pub const BOARD_QUIET_US: u64 = 100_000;

/// A board that speaks less often (a peripheral with only a 1 Hz heartbeat)
/// is quiet after this many of its usual gaps instead.
pub const BOARD_QUIET_GAPS: u64 = 5;

/// [`Hub::frame_time_us`] from the hub's fields, for where a link of the
/// hub is borrowed: the batch's time, or the daemon's time now.
fn frame_time_us(batch_now_us: Option<u64>, start: Instant) -> u64 {
    batch_now_us
        .unwrap_or_else(|| Instant::now().saturating_duration_since(start).as_micros() as u64)
}

/// The vehicle's STATUSTEXTs go into the daemon's log too (a warning and
/// worse as a warning), so an operator reading it sees what the pilot saw:
/// `board rebooted: watchdog`, a refused mode, a failsafe.
fn log_vehicle_text(f: &Frame) {
    if f.msg_id() != STATUSTEXT_DATA::ID {
        return;
    }
    if let Ok(MavMessage::STATUSTEXT(t)) = f.decode() {
        let text = crate::mav::text_until_nul(&t.text[..]);
        if (t.severity as u8) <= MavSeverity::MAV_SEVERITY_WARNING as u8 {
            tracing::warn!("vehicle: {text}");
        } else {
            tracing::info!("vehicle: {text}");
        }
    }
}

impl LinkEntry {
    /// Whether a board's link may be sent to at `now_us`: it has spoken, and
    /// not been silent for longer than [`BOARD_QUIET_US`] or
    /// [`BOARD_QUIET_GAPS`] of its usual gaps, whichever is longer.
    fn board_awake(&self, now_us: u64) -> bool {
        let quiet_us = BOARD_QUIET_US.max(BOARD_QUIET_GAPS * self.board_gap_us);
        self.board_heard_us
            .is_some_and(|t| now_us.saturating_sub(t) <= quiet_us)
    }

    /// A frame arrived on a board's link at `now_us`.
    fn board_heard(&mut self, now_us: u64) {
        if let Some(t) = self.board_heard_us {
            let gap = now_us.saturating_sub(t).min(10_000_000);
            self.board_gap_us = (self.board_gap_us * 7 + gap) / 8;
        }
        self.board_heard_us = Some(now_us);
    }

    /// The MAVLink signing link id of this link.
    fn sign_link_id(&self) -> u8 {
        (self.id % 256) as u8
    }
}

/// Hub settings.
pub struct HubConfig {
    /// Records every frame to `.tlog`s, if on.
    pub recorder: Option<Recorder>,
    /// The log folder the recorder writes in, served by the LOG_* protocol.
    pub log_dir: Option<PathBuf>,
    /// JSON file rewritten every second with per-link counters, if any.
    pub status_path: Option<PathBuf>,
    /// How often counters are logged.
    pub stats_interval: Duration,
    /// The signing key and timestamp, and where they are kept.
    pub signer: Signer,
    pub signing_files: SigningFiles,
}

pub struct Hub {
    router: Router,
    vehicle: Vehicle,
    links: Vec<LinkEntry>,
    /// Ids of every link plus the vehicle, for the router.
    link_ids: Vec<LinkId>,
    config: HubConfig,
    /// The parameter writer.
    persister: Persister,
    /// Daemon start, the zero of the vehicle's clock.
    start: Instant,
    /// Scratch list of destinations.
    dests: Vec<LinkId>,
    /// Scratch list of events put after the board's.
    deferred: Vec<HubEvent>,
    /// The board's own event queue, if it has one ([`Hub::with_board_queue`]).
    board_rx: Option<mpsc::Receiver<HubEvent>>,
    /// Ground stations' UDP endpoints the hub reads itself ([`Hub::with_udp`]).
    udp: Vec<UdpEndpoint>,
    /// Frame lists of handled events, for the UDP endpoints to fill again.
    pool: FramePool,
    /// While set, the vehicle's PARAM_VALUEs go only to this link: the
    /// answers to its PARAM_REQUEST_LIST or _READ, as ArduPilot answers on
    /// the channel that asked (a list is 180 frames; a station that asks
    /// again and again must not flood every other link's queue).
    reply_to: Option<LinkId>,
    signing: signing::Signing,
    /// The LOG_* protocol over `config.log_dir`.
    logs: LogServer,
    /// `config.recorder` on its thread, and the file the log server was
    /// last told is being written.
    recorder: Option<Background>,
    recording: Option<PathBuf>,
    /// Scratch list of the log server's frames.
    log_frames: Vec<(LinkId, Frame)>,
    /// Frames routed since start.
    pub routed: u64,
    /// While a batch is handled: its time (see [`Hub::frame_time_us`]).
    batch_now_us: Option<u64>,
    /// The status JSON, published once a second ([`Hub::with_status_watch`]).
    status_watch: Option<tokio::sync::watch::Sender<Arc<str>>>,
    /// The status file's writer, started with the first status.
    status_writer: Option<status::StatusWriter>,
}

impl Hub {
    /// Builds the hub around the vehicle and the writer of its parameters;
    /// fails only when the signing writer's thread cannot be started.
    pub fn new(
        vehicle: Vehicle,
        mut config: HubConfig,
        persister: Persister,
    ) -> std::io::Result<Hub> {
        let mut router = Router::new();
        router.add_local((vehicle.sys_id(), AUTOPILOT_COMP_ID), VEHICLE_LINK);
        let signing = signing::Signing::new(config.signer.clone(), config.signing_files.clone())?;
        let recording = config.recorder.as_ref().map(|r| r.path().to_path_buf());
        let logs = LogServer::new(
            config.log_dir.clone(),
            recording.as_deref(),
            vehicle.sys_id(),
            AUTOPILOT_COMP_ID,
        );
        let recorder = config.recorder.take().map(Background::start).transpose()?;
        Ok(Hub {
            recorder,
            recording,
            signing,
            logs,
            log_frames: Vec::new(),
            router,
            vehicle,
            links: Vec::new(),
            link_ids: vec![VEHICLE_LINK],
            config,
            persister,
            start: Instant::now(),
            dests: Vec::new(),
            deferred: Vec::new(),
            board_rx: None,
            udp: Vec::new(),
            pool: FramePool::default(),
            reply_to: None,
            routed: 0,
            batch_now_us: None,
            status_watch: None,
            status_writer: None,
        })
    }

    fn now_us(&self) -> u64 {
        self.us_at(Instant::now())
    }

    /// `t` on the vehicle's clock (microseconds since the daemon started).
    fn us_at(&self, t: Instant) -> u64 {
        t.saturating_duration_since(self.start).as_micros() as u64
    }

    /// The time of the batch being handled (one clock read per batch, not
    /// per frame), or now.
    fn frame_time_us(&self) -> u64 {
        frame_time_us(self.batch_now_us, self.start)
    }

    /// Publishes the status JSON (the status file's) once a second on
    /// `tx` as well: the web page's link health.
    pub fn with_status_watch(mut self, tx: tokio::sync::watch::Sender<Arc<str>>) -> Hub {
        self.status_watch = Some(tx);
        self
    }

    /// Gives the board's links a queue of their own, read before the
    /// ground stations' (`rx` of [`Hub::run`]) and before the timers: a
    /// ground-station flood can neither fill it nor get ahead of it.
    pub fn with_board_queue(mut self, rx: mpsc::Receiver<HubEvent>) -> Hub {
        self.board_rx = Some(rx);
        self
    }

    /// Ground-station UDP endpoints the hub reads in its own future, beside
    /// the queue of [`Hub::run`]: a datagram is routed in the same wake-up
    /// that brought it, with no task or queue between.
    pub fn with_udp(mut self, udp: Vec<UdpEndpoint>) -> Hub {
        self.udp = udp;
        self
    }

    /// Sends what is queued on UDP links (a datagram per peer, or per 1,200 bytes).
    fn flush_links(&self) {
        for l in &self.links {
            l.tx.flush();
        }
    }

    fn on_event(&mut self, ev: HubEvent) {
        match ev {
            HubEvent::LinkUp {
                id,
                name,
                cfg,
                tx,
                counters,
            } => {
                tracing::debug!("link {id} up: {name}");
                self.links.push(LinkEntry {
                    id,
                    name,
                    role: cfg.role,
                    opts: cfg.opts,
                    tx,
                    counters,
                    vehicle_seq: 0,
                    board_heard_us: None,
                    board_gap_us: 0,
                });
                self.link_ids.push(id);
            }
            HubEvent::LinkDown { id } => {
                self.links.retain(|l| l.id != id);
                self.link_ids.retain(|l| *l != id);
                self.router.forget_link(id);
                self.logs.forget_link(id);
            }
            HubEvent::Frame { id, frame } => self.on_frame(id, &frame),
            HubEvent::Frames { id, frames } => {
                for frame in &frames {
                    self.on_frame(id, frame);
                }
                self.pool.give(frames);
            }
        }
    }

    /// Hands the end of a parameter write to the vehicle (which queues the
    /// echoes of the sets it carried).
    fn on_written(&mut self, w: Written) {
        let result = w.result.map_err(|e| {
            tracing::error!("parameter write failed: {e}");
            e.to_string()
        });
        self.vehicle.persisted(w.seq, result);
    }

    /// Hands `frame` to the recorder's thread (with the armed state: an
    /// arming starts the dive's own file).
    fn record(&mut self, frame: &Frame) {
        let Some(r) = self.recorder.as_mut() else {
            return;
        };
        let now = SystemTime::now();
        let us = now
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_micros() as u64)
            .unwrap_or(0);
        r.set_armed(self.vehicle.armed(), now);
        r.write(us, frame);
    }

    /// Tells the log server of a new file the recorder's thread started.
    fn follow_recording(&mut self) {
        let now = self.recorder.as_ref().and_then(Background::path);
        if now != self.recording {
            if let Some(p) = &now {
                self.logs.set_current(p);
            }
            self.recording = now;
        }
    }

    fn on_frame(&mut self, from: LinkId, frame: &Frame) {
        let key_set = self.signing.key_set();
        let Some(link) = self.links.iter_mut().find(|l| l.id == from) else {
            return;
        };
        if link.role == Role::Board {
            // Only the application speaks MAVLink (a bootloader never does):
            // the board is awake, and may be spoken to.
            link.board_heard(frame_time_us(self.batch_now_us, self.start));
        }
        let link = &*link;
        let policy = link.opts.policy(link.role, key_set);
        if !self
            .signing
            .admit(policy, frame, &link.counters, &link.name)
        {
            return;
        }
        let from_board = link.role == Role::Board;
        if frame.msg_id() == SETUP_SIGNING_DATA::ID
            && [0, self.vehicle.sys_id()].contains(&frame.target().0)
        {
            // Never routed: the key must not reach other links.
            let (trusted, name) = (link.opts.trusted, link.name.clone());
            let (severity, text) = self.signing.setup(frame, trusted, &name);
            self.vehicle.status_text(severity, &text);
            return;
        }
        self.record(frame);
        self.router.learn(from, frame);
        let to_vehicle = self.route(from, from_board, frame);
        if !from_board && crate::logs::is_request(frame.msg_id()) {
            self.on_log_request(from, frame);
        }
        if to_vehicle || from_board {
            let now = self.frame_time_us();
            let asks_params = !from_board
                && matches!(
                    frame.msg_id(),
                    PARAM_REQUEST_LIST_DATA::ID | PARAM_REQUEST_READ_DATA::ID
                );
            if asks_params {
                // What the vehicle had to say before goes to everyone.
                self.flush_vehicle();
                self.reply_to = Some(from);
            }
            self.vehicle.handle_frame(frame, from_board, now);
            if asks_params {
                self.flush_vehicle();
                self.reply_to = None;
            }
        }
    }

    /// Queues `frame` (from link `from`, a board link if `from_board`) on
    /// every destination link; returns whether the vehicle is one of them.
    fn route(&mut self, from: LinkId, from_board: bool, frame: &Frame) -> bool {
        let mut dests = std::mem::take(&mut self.dests);
        dests.clear();
        self.router
            .for_each_destination(from, frame, &self.link_ids, |l| dests.push(l));
        let mut to_vehicle = false;
        let key_set = self.signing.key_set();
        if let (Some(to), VEHICLE_LINK) = (self.reply_to, from) {
            if frame.msg_id() == PARAM_VALUE_DATA::ID {
                dests.retain(|d| *d == to);
            }
        }
        let chatter = frame.target().0 == 0 && frame.msg_id() != HEARTBEAT_DATA::ID;
        let from_gcs = from != VEHICLE_LINK && !from_board;
        let mut now_us = None;
        for &d in &dests {
            if d == VEHICLE_LINK {
                to_vehicle = true;
                continue;
            }
            if let Some(l) = self.links.iter_mut().find(|l| l.id == d) {
                // The board's link is a narrow serial line that carries the
                // control path: it gets what is addressed to it and the
                // vehicle's heartbeat, not every broadcast (PARAM_VALUE
                // storms, telemetry meant for ground stations).
                if l.role == Role::Board {
                    if chatter {
                        continue;
                    }
                    // Only the vehicle drives the thrusters: a ground
                    // station's frame reaches a board only when its URL
                    // opts in (`gcs=forward`), and never one that moves
                    // outputs, so nothing gets past arming and failsafes.
                    if from_gcs
                        && (!l.opts.gcs_forward || crate::router::is_actuator_command(frame))
                    {
                        continue;
                    }
                    let now =
                        *now_us.get_or_insert_with(|| frame_time_us(self.batch_now_us, self.start));
                    if !l.board_awake(now) {
                        l.counters.held.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                }
                // The board stays behind the vehicle: a ground station sees
                // one vehicle (component 1), unless its URL asks for the
                // board's raw frames (`board=forward`).
                if from_board && l.role == Role::Gcs && !l.opts.board_forward {
                    continue;
                }
                let restamped = if from == VEHICLE_LINK {
                    let f = frame.with_seq(l.vehicle_seq);
                    l.vehicle_seq = l.vehicle_seq.wrapping_add(1);
                    f
                } else {
                    None
                };
                let frame = restamped.as_ref().unwrap_or(frame);
                let policy = l.opts.policy(l.role, key_set);
                let out = self.signing.outgoing(policy, frame, l.sign_link_id());
                let frame = out.as_ref().unwrap_or(frame);
                if from == VEHICLE_LINK {
                    l.tx.send(frame, &l.counters);
                } else {
                    l.tx.forward(frame, &l.counters);
                }
            }
        }
        self.routed += 1;
        self.dests = dests;
        to_vehicle
    }

    /// Sends what the vehicle produced, and hands its writes to the writer.
    fn flush_vehicle(&mut self) {
        // Routing alone leaves the vehicle silent: most batches end here.
        if !self.vehicle.has_output() {
            return;
        }
        let frames: Vec<Frame> = self.vehicle.take_frames().collect();
        for f in frames {
            log_vehicle_text(&f);
            self.record(&f);
            self.route(VEHICLE_LINK, false, &f);
        }
        for p in self.vehicle.take_persist() {
            if !self.persister.submit(p.seq, p.store) {
                tracing::error!("parameter writer has stopped");
            }
        }
    }

    fn log_stats(&self) {
        for l in &self.links {
            let s = l.counters.snapshot();
            let fields: Vec<String> = COUNTER_NAMES
                .iter()
                .zip(s.iter())
                .map(|(n, v)| format!("{n}={v}"))
                .collect();
            tracing::info!("link {} {}: {}", l.id, l.name, fields.join(" "));
        }
    }
}
