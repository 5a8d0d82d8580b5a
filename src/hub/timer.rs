//! The hub's timer: when its periodic work is next due.
//!
//! In: the instant of the next tick ([`HubTimer::reset`]). Out: readiness
//! once it has come ([`HubTimer::poll_due`]). It is a Linux timerfd read
//! through the runtime's I/O driver, not a `tokio::time::Sleep`: with the
//! hub's timer out of tokio's wheel the wheel is empty while the daemon only
//! routes, and each park of the runtime (one per wake-up, thousands per
//! second under traffic) skips the wheel's search and one of its clock
//! reads. Should the kernel refuse a timerfd (out of file descriptors), the
//! hub falls back to tokio's timer and says so.

use std::future::Future;
use std::io;
use std::os::fd::{AsFd, AsRawFd, RawFd};
use std::pin::Pin;
use std::task::{ready, Context, Poll};
use std::time::{Duration, Instant};

use nix::sys::time::TimeSpec;
use nix::sys::timerfd::{ClockId, Expiration, TimerFd, TimerFlags, TimerSetTimeFlags};
use tokio::io::unix::AsyncFd;
use tokio::io::Interest;

/// The timerfd as the runtime's I/O driver wants it.
pub(super) struct Fd(TimerFd);

impl AsRawFd for Fd {
    fn as_raw_fd(&self) -> RawFd {
        self.0.as_fd().as_raw_fd()
    }
}

/// The hub's one timer (see the module's documentation).
pub(super) enum HubTimer {
    Fd(AsyncFd<Fd>),
    Tokio(Pin<Box<tokio::time::Sleep>>),
}

impl HubTimer {
    /// A timer due at once (the hub's first tick).
    pub(super) fn new() -> HubTimer {
        let fd = TimerFd::new(
            ClockId::CLOCK_MONOTONIC,
            TimerFlags::TFD_NONBLOCK | TimerFlags::TFD_CLOEXEC,
        )
        .map_err(io::Error::from)
        .and_then(|t| {
            // SAFETY: the AsyncFd owns the timerfd, so its descriptor stays
            // open and names the same timer until the AsyncFd is dropped.
            unsafe { AsyncFd::register_with_interest(Fd(t), Interest::READABLE) }
                .map_err(io::Error::from)
        });
        let mut timer = match fd {
            Ok(fd) => HubTimer::Fd(fd),
            Err(e) => {
                tracing::warn!("no timerfd for the hub ({e}); using the runtime's timer");
                HubTimer::tokio()
            }
        };
        timer.reset(Instant::now());
        timer
    }

    /// The fallback: tokio's timer.
    fn tokio() -> HubTimer {
        HubTimer::Tokio(Box::pin(tokio::time::sleep(Duration::ZERO)))
    }

    /// Makes the timer due at `due` (at once if that has passed).
    pub(super) fn reset(&mut self, due: Instant) {
        match self {
            HubTimer::Fd(fd) => {
                // A zero expiry would disarm a timerfd: at least a nanosecond.
                let wait = due
                    .saturating_duration_since(Instant::now())
                    .max(Duration::from_nanos(1));
                let set = fd.get_ref().0.set(
                    Expiration::OneShot(TimeSpec::from_duration(wait)),
                    TimerSetTimeFlags::empty(),
                );
                if let Err(e) = set {
                    self.fall_back(io::Error::from(e));
                    self.reset(due);
                }
            }
            HubTimer::Tokio(sleep) => sleep.as_mut().reset(tokio::time::Instant::from_std(due)),
        }
    }

    /// `Ready` once the time set by the last [`HubTimer::reset`] has come.
    /// The hub resets it after every tick; until then a timerfd that fired
    /// stays quiet (a `Sleep` would stay ready).
    pub(super) fn poll_due(&mut self, cx: &mut Context<'_>) -> Poll<()> {
        let fd = match self {
            HubTimer::Fd(fd) => fd,
            HubTimer::Tokio(sleep) => return sleep.as_mut().poll(cx),
        };
        let read = loop {
            let mut guard = match ready!(fd.poll_read_ready(cx)) {
                Ok(guard) => guard,
                Err(e) => break Err(e),
            };
            // Not expired yet (`Err`): readiness cleared, wait for the next.
            if let Ok(read) = guard.try_io(|fd| fd.get_ref().0.wait().map_err(io::Error::from)) {
                break read;
            }
        };
        if let Err(e) = read {
            // Whether it expired is unknown: call it due, and go on with
            // tokio's timer.
            self.fall_back(e);
        }
        Poll::Ready(())
    }

    /// Goes on with tokio's timer, due at once, after the timerfd failed.
    fn fall_back(&mut self, e: io::Error) {
        tracing::warn!("hub timerfd: {e}; using the runtime's timer");
        *self = HubTimer::tokio();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::future::poll_fn;

    async fn due(t: &mut HubTimer) {
        poll_fn(|cx| t.poll_due(cx)).await
    }

    #[tokio::test]
    async fn fires_at_once_then_when_reset_to_and_not_before() {
        for mut t in [HubTimer::new(), HubTimer::tokio()] {
            let kind = if matches!(t, HubTimer::Fd(_)) {
                "timerfd"
            } else {
                "tokio"
            };
            // Due at once when made.
            tokio::time::timeout(Duration::from_millis(500), due(&mut t))
                .await
                .unwrap_or_else(|_| panic!("{kind}: a new timer is due at once"));
            let start = Instant::now();
            t.reset(start + Duration::from_millis(30));
            let early = tokio::time::timeout(Duration::from_millis(10), due(&mut t)).await;
            assert!(early.is_err(), "{kind}: not due before its time");
            due(&mut t).await;
            let took = start.elapsed();
            assert!(
                took >= Duration::from_millis(30),
                "{kind}: due after {took:?}"
            );
            // A time already past is due at once.
            t.reset(start);
            tokio::time::timeout(Duration::from_millis(500), due(&mut t))
                .await
                .unwrap_or_else(|_| panic!("{kind}: a past time is due at once"));
        }
    }
}
