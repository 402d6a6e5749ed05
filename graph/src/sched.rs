//! Scheduling policy of the calling thread (Linux `sched_setscheduler`).
//!
//! The lockstep graph runs under `SCHED_BATCH` by default. In a lockstep
//! hand-off the sender wakes the receiver and then blocks at once. Under
//! `SCHED_OTHER` the woken process preempts its waker on the way back from
//! `FUTEX_WAKE`, so the waker is switched in again just to block: two context
//! switches per hand-off. A `SCHED_BATCH` process does not preempt on wake-up,
//! so the waker runs on into its own wait. Pipes get the same effect from
//! the kernel's synchronous wake-up hint, which futexes do not have.
//! `SCHED_BATCH` needs no privilege and children inherit it.

/// A scheduling policy a graph may run under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// `SCHED_OTHER`, the default of every process.
    Normal,
    /// `SCHED_BATCH`: a woken process does not preempt the running one.
    Batch,
}

impl Policy {
    fn raw(self) -> libc::c_int {
        match self {
            Policy::Normal => libc::SCHED_OTHER,
            Policy::Batch => libc::SCHED_BATCH,
        }
    }

    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Policy::Normal => "normal",
            Policy::Batch => "batch",
        }
    }
}

/// The calling thread's policy, if it is one of [`Policy`].
pub fn current() -> Option<Policy> {
    // SAFETY: sched_getscheduler has no preconditions.
    match unsafe { libc::sched_getscheduler(0) } {
        libc::SCHED_OTHER => Some(Policy::Normal),
        libc::SCHED_BATCH => Some(Policy::Batch),
        _ => None,
    }
}

/// Puts the calling thread (and the processes and threads it starts from
/// now on) under `p`; false if the kernel refuses.
pub fn set(p: Policy) -> bool {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: sched_setscheduler reads a valid sched_param.
    unsafe { libc::sched_setscheduler(0, p.raw(), &param) == 0 }
}

/// Runs under a policy until dropped, then restores the one before.
pub struct Scoped(Option<Policy>);

impl Scoped {
    /// Switches the calling thread to `p`.
    pub fn new(p: Policy) -> Self {
        let before = current();
        if before != Some(p) && !set(p) {
            tracing::warn!("cannot switch to the {} scheduling policy", p.as_str());
        }
        Scoped(before)
    }
}

impl Drop for Scoped {
    fn drop(&mut self) {
        if let Some(p) = self.0.filter(|p| current() != Some(*p)) {
            set(p);
        }
    }
}
