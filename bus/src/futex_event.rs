//! A futex wake-up for iceoryx2 events: the trigger behind [`crate::service::FutexIpc`].
//!
//! iceoryx2 0.10 builds an event from an event state (which ids fired, in
//! shared memory) and a trigger (how a sleeping listener is woken). The
//! default trigger is a Unix datagram socket; this one is a 32-bit futex
//! word stored in the event's shared memory beside the state. A notifier
//! sets the word and, only when a listener sleeps, calls `FUTEX_WAKE`; a
//! listener sleeps in `FUTEX_WAIT` with the kernel's own relative timeout,
//! so `timed_wait` costs what `blocking_wait` costs (iceoryx2's semaphore
//! trigger polls with sleeps in `timed_wait`).
//!
//! The word is a shared (not process-private) futex: the event's memory is
//! mapped by every process of the graph.

use std::fmt::Debug;
use std::mem::MaybeUninit;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::time::Duration;

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_bb_system_types::file_name::FileName;
use iceoryx2_bb_system_types::path::Path;
use iceoryx2_cal::dynamic_storage::DynamicStorage;
use iceoryx2_cal::event::event_state::EventState;
use iceoryx2_cal::event::trigger::{Configuration, HandlerInterface, State, WaiterInterface};
use iceoryx2_cal::event::{
    ListenerCreateError, ListenerWaitError, NotifierNotifyError, NotifierOpenError,
};
use iceoryx2_cal::named_concept::{NamedConceptPathHintRemoveError, NamedConceptRemoveError};

/// The futex word and the count of listeners asleep on it, in shared memory.
#[derive(Debug)]
#[repr(C)]
pub struct FutexWord {
    /// 1 when a notification is pending, 0 when consumed.
    pending: AtomicU32,
    /// Listeners inside `FUTEX_WAIT` (or about to enter it).
    sleepers: AtomicU32,
}

// SAFETY: two plain atomics, no pointers: valid in any process's mapping.
unsafe impl ZeroCopySend for FutexWord {}

fn futex(word: &AtomicU32, op: i32, val: u32, timeout: Option<&libc::timespec>) -> Result<(), i32> {
    let ts = timeout.map_or(std::ptr::null(), |t| t as *const libc::timespec);
    // SAFETY: `word` is a live, aligned u32; FUTEX_WAIT/FUTEX_WAKE read only it
    // and the optional timespec.
    let r = unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            op,
            val,
            ts,
            std::ptr::null::<u32>(),
            0u32,
        )
    };
    if r < 0 {
        Err(std::io::Error::last_os_error().raw_os_error().unwrap_or(0))
    } else {
        Ok(())
    }
}

impl FutexWord {
    fn notify(&self) {
        self.pending.store(1, SeqCst);
        // SeqCst order: a listener that registered after this load sees
        // `pending == 1` in FUTEX_WAIT's check and does not sleep.
        if self.sleepers.load(SeqCst) > 0 {
            let _ = futex(&self.pending, libc::FUTEX_WAKE, 1, None);
        }
    }

    fn take(&self) -> bool {
        self.pending.swap(0, SeqCst) != 0
    }

    /// Sleeps until notified, for at most `timeout` (`None`: forever).
    fn wait(&self, timeout: Option<Duration>) -> Result<(), ListenerWaitError> {
        if self.take() {
            return Ok(());
        }
        let ts = timeout.map(|d| libc::timespec {
            tv_sec: d.as_secs() as libc::time_t,
            tv_nsec: d.subsec_nanos() as libc::c_long,
        });
        loop {
            self.sleepers.fetch_add(1, SeqCst);
            let r = futex(&self.pending, libc::FUTEX_WAIT, 0, ts.as_ref());
            self.sleepers.fetch_sub(1, SeqCst);
            if self.take() {
                return Ok(());
            }
            match r {
                Err(libc::EINTR) => return Err(ListenerWaitError::InterruptSignal),
                Err(libc::ETIMEDOUT) => return Ok(()),
                // A wake-up whose notification another waiter took, or a
                // value change between the check and the sleep: sleep again
                // when waiting forever, otherwise let the caller look.
                _ if timeout.is_none() => continue,
                _ => return Ok(()),
            }
        }
    }
}

/// The listener side: a pointer to the word in the event's shared memory.
#[derive(Debug)]
pub struct FutexWaiter {
    word: NonNull<FutexWord>,
}

/// The notifier side.
#[derive(Debug)]
pub struct FutexNotifier {
    word: NonNull<FutexWord>,
}

// SAFETY: the word is atomics in shared memory that outlives both sides
// (iceoryx2's event keeps the storage alive beside the trigger).
unsafe impl Send for FutexWaiter {}
unsafe impl Sync for FutexWaiter {}
unsafe impl Send for FutexNotifier {}
unsafe impl Sync for FutexNotifier {}

impl Abandonable for FutexWaiter {
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl Abandonable for FutexNotifier {
    unsafe fn abandon_in_place(_this: NonNull<Self>) {}
}

impl FutexWaiter {
    fn word(&self) -> &FutexWord {
        // SAFETY: see the Send impl.
        unsafe { self.word.as_ref() }
    }
}

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> WaiterInterface<E, FutexWord, S>
    for FutexWaiter
{
    const IS_FILE_DESCRIPTOR_BASED: bool = false;

    unsafe fn remove(
        _name: &FileName,
        _config: &Configuration,
    ) -> Result<bool, NamedConceptRemoveError> {
        Ok(true)
    }

    fn remove_path_hint(_value: &Path) -> Result<(), NamedConceptPathHintRemoveError> {
        Ok(())
    }

    fn create(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &mut MaybeUninit<FutexWord>,
    ) -> Result<Self, ListenerCreateError> {
        let word = mgmt.write(FutexWord {
            pending: AtomicU32::new(0),
            sleepers: AtomicU32::new(0),
        });
        Ok(FutexWaiter {
            word: NonNull::from(word),
        })
    }

    fn try_wait(&self) -> Result<(), ListenerWaitError> {
        self.word().take();
        Ok(())
    }

    fn timed_wait(&self, timeout: Duration) -> Result<(), ListenerWaitError> {
        self.word().wait(Some(timeout))
    }

    fn blocking_wait(&self) -> Result<(), ListenerWaitError> {
        self.word().wait(None)
    }

    fn empty_buffer(&self) -> Result<(), ListenerWaitError> {
        self.word().take();
        Ok(())
    }
}

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> HandlerInterface<E, FutexWord, S>
    for FutexNotifier
{
    fn open(
        _name: &FileName,
        _config: &Configuration,
        mgmt: &FutexWord,
    ) -> Result<Self, NotifierOpenError> {
        Ok(FutexNotifier {
            word: NonNull::from(mgmt),
        })
    }

    fn notify(&self) -> Result<(), NotifierNotifyError> {
        // SAFETY: see the Send impl.
        unsafe { self.word.as_ref() }.notify();
        Ok(())
    }
}
