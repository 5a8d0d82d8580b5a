//! The built-in simulated vehicle (SITL): a board and its plant in software,
//! speaking the board link exactly as hardware would.
//!
//! [`board`] is pure: sensor models and the simulated board around a plant
//! from [`crate::model`]; this module runs a board in real
//! time over one of three transports: in-process as a link of the daemon's hub
//! (`rovpilot run --sitl`), over a pseudo-terminal the daemon opens as a serial
//! port, or over any endpoint URL (`rovpilot sitl --link ...`).

#[cfg(feature = "emulator")]
pub mod avr;
pub mod board;
#[cfg(feature = "emulator")]
pub mod firmware;
pub mod i2c_bus;
pub mod ihex;
pub mod mpu9250;
pub mod ms5837;
#[cfg(feature = "emulator")]
pub mod pins;
pub mod pty;
#[cfg(feature = "emulator")]
pub mod usart;
pub mod water;
pub mod world;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::mpsc;

use crate::link::{new_link_id, HubEvent, HubTx, LinkCounters, LinkTx, Role, LINK_QUEUE};
use crate::mav::Frame;
use board::SitlBoard;

pub use pty::run_pty;

/// How fast a simulated board runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// This many times real time (1 is real time).
    Times(f64),
    /// Lock-step: the next sample goes out as soon as the daemon has answered
    /// the last one with a thruster command (or after [`LOCKSTEP_FALLBACK`]
    /// without an answer, so a lost frame does not stop the run). Answers
    /// carry no sample number, so this needs a link that neither loses nor
    /// buffers old samples: the daemon's own hub (`run --sitl`), or the
    /// scenario runner, which owns both ends.
    LockStep,
}

impl std::str::FromStr for Pace {
    type Err = String;

    /// `max` or a positive number of times real time.
    fn from_str(s: &str) -> Result<Pace, String> {
        match s {
            "max" => Ok(Pace::LockStep),
            _ => match s.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(Pace::Times(v)),
                _ => Err(format!(
                    "`{s}`: expected max or a number of times real time (0 < N <= 1e6)"
                )),
            },
        }
    }
}

/// How long a lock-step board waits for an answer before it steps anyway.
pub const LOCKSTEP_FALLBACK: Duration = Duration::from_millis(500);

/// Runs `board` at `pace`: it steps the plant and sends what the board sends
/// through `send`; frames from `inbox` are applied as they arrive. Ends when
/// the inbox closes.
///
/// With `ordered`, a sample is never sent before the last one was answered
/// (up to [`LOCKSTEP_FALLBACK`]): at `Times(N)` with N > 1 a tick that comes
/// early waits for the answer, so however fast simulated time runs, each
/// command acts on the step after the sample it answers, as on the real
/// board at 1x. Only for the daemon's own hub, where nothing is buffered.
pub async fn run_paced(
    mut board: SitlBoard,
    mut inbox: mpsc::Receiver<Frame>,
    mut send: impl FnMut(Frame),
    pace: Pace,
    ordered: bool,
) {
    let period = Duration::from_micros(board.period_us());
    let (tick_every, wait) = match pace {
        Pace::Times(x) => (
            period.div_f64(x).max(Duration::from_micros(1)),
            ordered && x > 1.0,
        ),
        Pace::LockStep => (LOCKSTEP_FALLBACK, true),
    };
    // A sample is out and its answer not yet in. Only the first answer after
    // a sample counts (the daemon's keep-alive commands must not).
    let mut awaiting = false;
    // A paced tick came while the answer was outstanding.
    let mut due = false;
    let mut sent_at = tokio::time::Instant::now();
    let mut tick = tokio::time::interval(tick_every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    loop {
        let step_now = tokio::select! {
            f = inbox.recv() => match f {
                Some(f) => {
                    board.handle(&f);
                    if awaiting && board.answered() {
                        awaiting = false;
                        // Lock-step: the next sample at once (not through the
                        // timer, whose resolution is a millisecond); paced: if
                        // its tick has already come.
                        pace == Pace::LockStep || std::mem::take(&mut due)
                    } else {
                        false
                    }
                }
                None => return,
            },
            _ = tick.tick() => {
                if wait && awaiting && sent_at.elapsed() < LOCKSTEP_FALLBACK {
                    due = true;
                    false
                } else {
                    true
                }
            }
        };
        if step_now {
            for f in board.step() {
                send(f);
            }
            if pace == Pace::LockStep {
                tick.reset();
            }
            awaiting = true;
            due = false;
            sent_at = tokio::time::Instant::now();
        }
    }
}

/// Runs `board` as a link of the daemon's own hub (`rovpilot run --sitl`).
/// Frames are encoded and decoded as MAVLink on the way, as on a wire.
pub async fn run_in_process(board: SitlBoard, hub: HubTx, pace: Pace) {
    let id = new_link_id();
    let counters = Arc::new(LinkCounters::default());
    let (tx, rx) = mpsc::channel(LINK_QUEUE);
    let up = HubEvent::LinkUp {
        id,
        name: "sitl (in-process)".into(),
        cfg: Role::Board.into(),
        tx: LinkTx::Queue(tx),
        counters: counters.clone(),
    };
    if hub.send(up).await.is_err() {
        return;
    }
    let c = counters.clone();
    let (in_tx, in_rx) = mpsc::channel(LINK_QUEUE);
    // Count what the hub sends to the board on its way in.
    tokio::spawn(async move {
        let mut rx = rx;
        while let Some(f) = rx.recv().await {
            c.sent(f.bytes().len());
            if in_tx.send(f).await.is_err() {
                return;
            }
        }
    });
    run_paced(
        board,
        in_rx,
        move |frame| {
            counters
                .frames_in
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if hub.try_send(HubEvent::Frame { id, frame }).is_err() {
                counters
                    .drops
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        },
        pace,
        true,
    )
    .await;
}

/// The links of an endpoint and their outbound queues.
type Peers = Vec<(crate::link::LinkId, LinkTx, Arc<LinkCounters>)>;

/// Runs `board` behind an endpoint (`rovpilot sitl --link udpout:...` and
/// friends): every peer of the endpoint gets the board's frames.
pub async fn run_over_endpoint(
    board: SitlBoard,
    spec: crate::endpoint::EndpointSpec,
    pace: Pace,
) -> std::io::Result<()> {
    let (ev_tx, mut ev_rx) = mpsc::channel(crate::link::HUB_QUEUE);
    crate::endpoint::spawn(spec.into(), Role::Gcs, ev_tx).await?;
    let peers: Arc<Mutex<Peers>> = Arc::default();
    let (in_tx, in_rx) = mpsc::channel(LINK_QUEUE);
    let relay_peers = peers.clone();
    tokio::spawn(async move {
        while let Some(ev) = ev_rx.recv().await {
            match ev {
                HubEvent::LinkUp {
                    id, tx, counters, ..
                } => {
                    if let Ok(mut p) = relay_peers.lock() {
                        p.push((id, tx, counters));
                    }
                }
                HubEvent::LinkDown { id } => {
                    if let Ok(mut p) = relay_peers.lock() {
                        p.retain(|(i, _, _)| *i != id);
                    }
                }
                HubEvent::Frame { frame, .. } => {
                    if in_tx.send(frame).await.is_err() {
                        return;
                    }
                }
                HubEvent::Frames { frames, .. } => {
                    for frame in frames {
                        if in_tx.send(frame).await.is_err() {
                            return;
                        }
                    }
                }
            }
        }
    });
    run_paced(
        board,
        in_rx,
        move |frame| {
            if let Ok(p) = peers.lock() {
                for (_, tx, counters) in p.iter() {
                    tx.send(&frame, counters);
                    tx.flush();
                }
            }
        },
        pace,
        false,
    )
    .await;
    Ok(())
}
