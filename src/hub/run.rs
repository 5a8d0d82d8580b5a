//! The hub's loop: waits for its sources and hands each what it brought.
//!
//! In: the shutdown signal, the board's queue, the vehicle's timer, the
//! parameter writer's completions and the ground stations' input, each
//! polled through a waker of its own (`wake.rs`) in priority order. Out:
//! batches to [`Hub::on_batch`], the vehicle's ticks, the status file and
//! the counters in the log, and the clean stop (`shutdown.rs`).

use std::future::Future;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use tokio::sync::mpsc;

use super::batch::fill_batch;
use super::input::GcsInput;
use super::timer::HubTimer;
use super::wake::Wakers;
use super::{Hub, BATCH_FRAMES};
use crate::link::HubEvent;
use crate::params::persist::Written;

/// How often the status file is rewritten (and the `.tlog` flushed).
const STATUS_PERIOD: Duration = Duration::from_secs(1);

/// The hub's sources, in priority order: their indices in its [`Wakers`].
const SHUTDOWN: usize = 0;
const BOARD: usize = 1;
const TICK: usize = 2;
const WRITTEN: usize = 3;
/// The first of the ground stations' sources ([`GcsInput`]).
const GCS: usize = 4;

/// What woke the hub, with what it brought.
enum Turn {
    Shutdown,
    /// The board's events, in the batch.
    Board,
    BoardClosed,
    Tick,
    /// A parameter write done, or `None` once the writer stopped.
    Written(Option<Written>),
    /// Ground-station events, in the batch.
    Gcs,
}

/// The next event of an optional queue (`None` when it is closed).
fn poll_some(
    rx: &mut Option<mpsc::Receiver<HubEvent>>,
    cx: &mut Context<'_>,
) -> Poll<Option<HubEvent>> {
    match rx {
        Some(rx) => rx.poll_recv(cx),
        None => Poll::Ready(None),
    }
}

/// When the status file and the counters in the log are next due.
struct Timers {
    status: Instant,
    stats: Instant,
}

impl Hub {
    /// Runs until `shutdown` completes, then stops cleanly (see `shutdown.rs`);
    /// or until every source of events is gone (the senders of both queues,
    /// the UDP endpoints).
    ///
    /// Priorities, highest first: the shutdown signal, the board's queue, the
    /// vehicle's periodic work, parameter writes done, the status timers,
    /// then ground-station traffic, which thus gets what is left and never
    /// holds up a control cycle or a heartbeat.
    pub async fn run(mut self, rx: mpsc::Receiver<HubEvent>, shutdown: impl Future<Output = ()>) {
        // The vehicle's periodic work wakes the hub only when something is
        // due (a stream, the heartbeat, or a failsafe check every 100 ms),
        // not on a fixed fast tick: idle, the daemon sleeps. The status file
        // and the counters in the log ride on the same timer (one timer is
        // polled per turn of the loop, not three).
        let mut next_tick = HubTimer::new();
        // When the timer is due (it is due at once when made).
        let mut tick_due = Instant::now();
        // Both are due at once, as the intervals they replace were.
        let mut timers = Timers {
            status: Instant::now(),
            stats: Instant::now(),
        };
        let mut batch = Vec::with_capacity(BATCH_FRAMES);
        let mut board_rx = self.board_rx.take();
        let mut board_open = board_rx.is_some();
        let mut gcs = GcsInput::new(rx, std::mem::take(&mut self.udp));
        let mut wake = Wakers::new(GCS + gcs.sources());
        let mut written_open = true;
        tokio::pin!(shutdown);
        while gcs.is_open() || board_open {
            // The sources in priority order, each polled only when it is
            // due (`wake.rs`): a wake-up polls what woke the hub, not all.
            let turn = std::future::poll_fn(|cx| {
                wake.begin(cx);
                if wake
                    .poll(SHUTDOWN, |cx| shutdown.as_mut().poll(cx))
                    .is_ready()
                {
                    return Poll::Ready(Turn::Shutdown);
                }
                if board_open {
                    match wake.poll(BOARD, |cx| poll_some(&mut board_rx, cx)) {
                        Poll::Ready(Some(ev)) => {
                            if let Some(b) = board_rx.as_mut() {
                                fill_batch(ev, b, &mut batch, 0);
                            }
                            return Poll::Ready(Turn::Board);
                        }
                        Poll::Ready(None) => return Poll::Ready(Turn::BoardClosed),
                        Poll::Pending => {}
                    }
                }
                if wake.poll(TICK, |cx| next_tick.poll_due(cx)).is_ready() {
                    return Poll::Ready(Turn::Tick);
                }
                if written_open {
                    if let Poll::Ready(w) = wake.poll(WRITTEN, |cx| self.persister.poll_recv(cx)) {
                        return Poll::Ready(Turn::Written(w));
                    }
                }
                if gcs.is_open() {
                    let polled = gcs.poll_batch(&mut wake, GCS, &mut batch, &mut self.pool);
                    if polled.is_ready() {
                        return Poll::Ready(Turn::Gcs);
                    }
                }
                Poll::Pending
            })
            .await;
            match turn {
                Turn::Shutdown => return self.shutdown(gcs.into_queue(), board_rx).await,
                Turn::BoardClosed => board_open = false,
                Turn::Board => self.on_batch(&mut batch, None),
                Turn::Tick => {
                    tick_due = self.on_tick(&mut timers, &mut gcs, &mut batch);
                    next_tick.reset(tick_due);
                }
                Turn::Written(None) => written_open = false,
                Turn::Written(Some(w)) => {
                    self.on_written(w);
                    self.flush_vehicle();
                    self.flush_links();
                }
                Turn::Gcs => {
                    self.on_batch(&mut batch, gcs.read_at());
                    self.signing.reserve();
                }
            }
            // A log transfer a batch started is paced from the timer: bring
            // the timer forward to its first pump.
            if let Some(t) = self.logs_due(Instant::now()).filter(|t| *t < tick_due) {
                tick_due = t;
                next_tick.reset(t);
            }
        }
        self.log_stats();
    }

    /// The vehicle's periodic work, the status file, the counters in the
    /// log and the UDP servers' looks for silent peers, all at one time;
    /// returns when the hub's timer is next due.
    fn on_tick(
        &mut self,
        timers: &mut Timers,
        gcs: &mut GcsInput,
        batch: &mut Vec<HubEvent>,
    ) -> Instant {
        let now = Instant::now();
        let now_us = self.us_at(now);
        if now >= timers.status {
            // The vehicle reads no clock: it is told the wall time (for
            // SYSTEM_TIME) once a second, so a clock step shows within one.
            let unix_us = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_micros() as u64);
            self.vehicle.set_wall_clock(unix_us, now_us);
        }
        self.vehicle.tick(now_us);
        self.flush_vehicle();
        self.pump_logs(now_us);
        self.flush_links();
        if now >= timers.status {
            timers.status = now + STATUS_PERIOD;
            self.write_status(false);
            self.vehicle.next_cycle_window();
            if let Some(r) = self.recorder.as_mut() {
                r.tick(std::time::SystemTime::now());
            }
            self.follow_recording();
        }
        if now >= timers.stats {
            timers.stats = now + self.config.stats_interval;
            self.log_stats();
        }
        // Each UDP server looks for silent peers when its turn is due.
        gcs.sweep(now, batch);
        if !batch.is_empty() {
            self.on_batch(batch, Some(now));
        }
        let vehicle_wait_us = self.vehicle.next_tick_us(now_us).saturating_sub(now_us);
        let mut due = (now + Duration::from_micros(vehicle_wait_us))
            .min(timers.status)
            .min(timers.stats);
        if let Some(t) = self.logs_due(now) {
            due = due.min(t);
        }
        gcs.next_sweep().map_or(due, |t| due.min(t))
    }
}
