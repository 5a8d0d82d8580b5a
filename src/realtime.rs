//! The control loop's thread ahead of everything else on the computer: the
//! hub, the board's link and the built-in board all run on the thread that
//! calls [`raise`], so a build or a browser on the topside computer cannot
//! hold up a control cycle.
//!
//! Where the system allows it (root, `CAP_SYS_NICE`, or an `RLIMIT_RTPRIO`
//! as the systemd unit's `LimitRTPRIO` grants), the thread runs under
//! `SCHED_FIFO` at the priority asked (ArduPilot's Linux main loop runs at
//! 12); the kernel's real-time throttling still leaves the rest of the
//! system 5 % of a core should it ever spin. Otherwise it asks for a nice
//! value of -10 (`RLIMIT_NICE`), and otherwise says why it runs at the
//! normal priority. Either way with `SCHED_RESET_ON_FORK`, so the threads
//! and processes it starts later (the web server, the parameter writer, a
//! child process) run at the normal priority.
//!
//! In: the priority asked. Out: what the thread got, for the log.

/// ArduPilot's Linux HAL main-loop priority, the default.
pub const DEFAULT_RT_PRIORITY: u8 = 12;

/// The nice value asked for when real-time scheduling is not allowed.
pub const FALLBACK_NICE: i32 = -10;

/// What the calling thread runs at after [`raise`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Priority {
    /// `SCHED_FIFO` at this priority.
    Fifo(u8),
    /// The normal policy at this nice value (real time was refused).
    Nice(i32),
    /// As it was: not asked (`0`), or refused both (the reason).
    Normal(String),
}

impl std::fmt::Display for Priority {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Priority::Fifo(p) => write!(f, "real-time priority {p} (SCHED_FIFO)"),
            Priority::Nice(n) => write!(
                f,
                "nice {n} (SCHED_FIFO was refused: grant CAP_SYS_NICE or LimitRTPRIO for real time)"
            ),
            Priority::Normal(why) => write!(f, "the normal priority ({why})"),
        }
    }
}

/// Raises the calling thread: `SCHED_FIFO` at `rt_priority` (1-99), else
/// nice [`FALLBACK_NICE`]; `0` leaves it as it is.
pub fn raise(rt_priority: u8) -> Priority {
    if rt_priority == 0 {
        return Priority::Normal("--rt-priority 0".into());
    }
    let prio = i32::from(rt_priority.min(99));
    // SAFETY: sched_setscheduler reads the sched_param we pass for the
    // calling thread (pid 0); it keeps no pointer.
    let fifo = unsafe {
        let param = libc::sched_param {
            sched_priority: prio,
        };
        libc::sched_setscheduler(0, libc::SCHED_FIFO | libc::SCHED_RESET_ON_FORK, &param)
    };
    if fifo == 0 {
        return Priority::Fifo(prio as u8);
    }
    let fifo_err = std::io::Error::last_os_error();
    // SAFETY: as above, for the normal policy (priority 0), so the nice
    // value set next is reset for children; then setpriority on this
    // thread's id, which Linux takes for the thread alone.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER | libc::SCHED_RESET_ON_FORK, &param);
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        if libc::setpriority(libc::PRIO_PROCESS, tid, FALLBACK_NICE) == 0 {
            return Priority::Nice(FALLBACK_NICE);
        }
    }
    let nice_err = std::io::Error::last_os_error();
    Priority::Normal(format!(
        "SCHED_FIFO: {fifo_err}; nice {FALLBACK_NICE}: {nice_err}"
    ))
}

/// What the calling thread runs at now, for a test or the log.
pub fn current() -> Priority {
    // SAFETY: both calls only read the calling thread's scheduling.
    unsafe {
        let policy = libc::sched_getscheduler(0);
        if policy & !libc::SCHED_RESET_ON_FORK == libc::SCHED_FIFO {
            let mut p = libc::sched_param { sched_priority: 0 };
            libc::sched_getparam(0, &mut p);
            return Priority::Fifo(p.sched_priority as u8);
        }
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        *libc::__errno_location() = 0;
        let nice = libc::getpriority(libc::PRIO_PROCESS, tid);
        if nice != 0 {
            return Priority::Nice(nice);
        }
    }
    Priority::Normal("not raised".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_thread_keeps_its_children_at_the_normal_priority() {
        // In a thread of its own, so the test runner's thread is left alone.
        std::thread::spawn(|| {
            let got = raise(DEFAULT_RT_PRIORITY);
            match &got {
                // Root or CAP_SYS_NICE: real time, as asked.
                Priority::Fifo(p) => assert_eq!(*p, DEFAULT_RT_PRIORITY),
                Priority::Nice(n) => assert_eq!(*n, FALLBACK_NICE),
                Priority::Normal(why) => assert!(why.contains("SCHED_FIFO"), "{why}"),
            }
            if !matches!(got, Priority::Normal(_)) {
                assert_eq!(current(), got);
            }
            // A thread it starts is back at the normal priority.
            let child = std::thread::spawn(current).join().unwrap();
            assert!(matches!(child, Priority::Normal(_)), "{child:?}");
        })
        .join()
        .unwrap();
        assert_eq!(raise(0), Priority::Normal("--rt-priority 0".into()));
    }
}
