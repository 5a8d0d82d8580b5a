//! Which of the hub's sources woke it.
//!
//! The hub waits on several sources at once (the shutdown signal, the
//! board's queue, its timer, the parameter writer, each ground-station
//! socket and the endpoint tasks' queue). Polled with one waker, every
//! source would be polled on every wake-up to find the one that fired,
//! then every source again before the hub sleeps. Here each source gets a
//! waker of its own that marks it woken before it wakes the hub: the hub
//! polls a source only when it was woken, when it has not yet been polled,
//! or when it was last ready (it may hold more, and a waker is used up
//! once it fires).
//!
//! In: the hub's waker at each poll, and the sources' wakes (from any
//! thread). Out: which sources are due, and a [`Context`] for each.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::task::{Context, Poll, Wake, Waker};

/// Sources from this index on share the last bit, and are due at every poll.
const SHARED_BIT: usize = 63;

/// What the sources' wakers share with the hub.
#[derive(Default)]
struct Shared {
    /// One bit per source woken since the hub last looked.
    woken: AtomicU64,
    /// The hub's own waker, as of its last poll.
    hub: Mutex<Option<Waker>>,
}

/// The waker of one source.
struct SourceWaker {
    shared: Arc<Shared>,
    bit: u64,
}

impl Wake for SourceWaker {
    fn wake(self: Arc<Self>) {
        self.wake_by_ref();
    }

    fn wake_by_ref(self: &Arc<Self>) {
        self.shared.woken.fetch_or(self.bit, Ordering::AcqRel);
        let hub = self
            .shared
            .hub
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some(w) = hub.as_ref() {
            w.wake_by_ref();
        }
    }
}

/// The wakers of the hub's sources, and which sources are due a poll.
pub(super) struct Wakers {
    shared: Arc<Shared>,
    /// The hub's waker as last stored in `shared` (compared without a lock).
    hub: Option<Waker>,
    wakers: Vec<Waker>,
    /// Bit `i`: source `i` is to be polled at the next chance.
    due: u64,
}

fn bit(source: usize) -> u64 {
    1 << source.min(SHARED_BIT)
}

impl Wakers {
    /// Wakers for `sources` sources, every one due (none has been polled).
    pub(super) fn new(sources: usize) -> Wakers {
        let shared = Arc::new(Shared::default());
        let wakers = (0..sources)
            .map(|i| {
                Waker::from(Arc::new(SourceWaker {
                    shared: shared.clone(),
                    bit: bit(i),
                }))
            })
            .collect();
        Wakers {
            shared,
            hub: None,
            wakers,
            due: u64::MAX,
        }
    }

    /// Starts a poll of the hub: keeps its waker for the sources to wake,
    /// and takes the sources woken since the last poll.
    pub(super) fn begin(&mut self, cx: &Context<'_>) {
        if !self.hub.as_ref().is_some_and(|w| w.will_wake(cx.waker())) {
            let w = cx.waker().clone();
            *self
                .shared
                .hub
                .lock()
                .unwrap_or_else(PoisonError::into_inner) = Some(w.clone());
            self.hub = Some(w);
        }
        self.due |= self.shared.woken.swap(0, Ordering::AcqRel);
    }

    /// Every source due again: after the sources changed places, so that
    /// each is polled (and registers its new waker) before the hub sleeps.
    pub(super) fn all_due(&mut self) {
        self.due = u64::MAX;
    }

    /// Polls source `i` with its own waker if it is due; `Pending` if not.
    /// A source that is ready stays due: it may hold more, and the waker it
    /// had is spent.
    pub(super) fn poll<T>(
        &mut self,
        i: usize,
        f: impl FnOnce(&mut Context<'_>) -> Poll<T>,
    ) -> Poll<T> {
        let b = bit(i);
        if self.due & b == 0 {
            return Poll::Pending;
        }
        if i < SHARED_BIT {
            self.due &= !b;
        }
        let r = f(&mut Context::from_waker(&self.wakers[i]));
        if r.is_ready() {
            self.due |= b;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    /// A waker counting its wakes, standing in for the runtime's.
    struct Count(AtomicUsize);

    impl Wake for Count {
        fn wake(self: Arc<Self>) {
            self.wake_by_ref();
        }
        fn wake_by_ref(self: &Arc<Self>) {
            self.0.fetch_add(1, Ordering::SeqCst);
        }
    }

    /// Polls every source with `ready[i]` as its answer; which were polled.
    fn pass(w: &mut Wakers, hub: &Waker, ready: &[bool]) -> Vec<usize> {
        w.begin(&Context::from_waker(hub));
        let mut polled = Vec::new();
        for (i, r) in ready.iter().enumerate() {
            let _ = w.poll(i, |_| {
                polled.push(i);
                if *r {
                    Poll::Ready(())
                } else {
                    Poll::Pending
                }
            });
        }
        polled
    }

    #[test]
    fn only_woken_or_ready_sources_are_polled_again() {
        let count = Arc::new(Count(AtomicUsize::new(0)));
        let hub = Waker::from(count.clone());
        let mut w = Wakers::new(4);
        assert_eq!(
            pass(&mut w, &hub, &[false, true, false, false]),
            [0, 1, 2, 3]
        );
        // Source 1 was ready: polled again, the others keep their wakers.
        assert_eq!(pass(&mut w, &hub, &[false; 4]), [1]);
        assert!(pass(&mut w, &hub, &[false; 4]).is_empty());
        // Source 2's waker fires (from another thread): the hub is woken and
        // polls source 2 alone.
        let w2 = w.wakers[2].clone();
        std::thread::spawn(move || w2.wake()).join().unwrap();
        assert_eq!(count.0.load(Ordering::SeqCst), 1);
        assert_eq!(pass(&mut w, &hub, &[false; 4]), [2]);
        w.all_due();
        assert_eq!(pass(&mut w, &hub, &[false; 4]), [0, 1, 2, 3]);
    }

    #[test]
    fn sources_past_the_last_bit_are_polled_every_time() {
        let hub = Waker::from(Arc::new(Count(AtomicUsize::new(0))));
        let mut w = Wakers::new(66);
        let all: Vec<usize> = (0..66).collect();
        assert_eq!(pass(&mut w, &hub, &[false; 66]), all);
        assert_eq!(pass(&mut w, &hub, &[false; 66]), [63, 64, 65]);
        w.wakers[5].wake_by_ref();
        assert_eq!(pass(&mut w, &hub, &[false; 66]), [5, 63, 64, 65]);
    }

    #[test]
    fn wakes_reach_the_hubs_newest_waker() {
        let count = Arc::new(Count(AtomicUsize::new(0)));
        let hub = Waker::from(count.clone());
        let mut w = Wakers::new(2);
        assert_eq!(pass(&mut w, &hub, &[false, false]), [0, 1]);
        // The hub is polled by a new waker (moved to another task): the
        // sources' wakes reach the new one.
        let count2 = Arc::new(Count(AtomicUsize::new(0)));
        let hub2 = Waker::from(count2.clone());
        assert!(pass(&mut w, &hub2, &[false, false]).is_empty());
        w.wakers[0].wake_by_ref();
        assert_eq!(
            (
                count.0.load(Ordering::SeqCst),
                count2.0.load(Ordering::SeqCst)
            ),
            (0, 1)
        );
        assert_eq!(pass(&mut w, &hub2, &[false, false]), [0]);
    }
}
