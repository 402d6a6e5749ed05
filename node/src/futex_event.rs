//! A futex wake-up for iceoryx2 events: the trigger behind [`crate::service::FutexIpc`].
//!
//! iceoryx2 0.10 builds an event from an event state (which ids fired, in
//! shared memory) and a trigger (how a sleeping listener is woken). The
//! default trigger is a Unix datagram socket; this one is a 32-bit futex
//! word stored in the event's shared memory beside the state. A notifier
//! sets the word and, only when a listener sleeps, calls `FUTEX_WAKE`; a
//! listener sleeps in `FUTEX_WAIT`, so `timed_wait` costs what
//! `blocking_wait` costs (iceoryx2's semaphore trigger polls with sleeps in
//! `timed_wait`).
//!
//! Timeouts of [`TICKED_FROM`] or more do not arm a kernel timer: a timer
//! per wait cost 0.3–0.6 µs per lockstep hand-off on this VM (`cosim bench`,
//! blackboard ring). Such a listener sleeps without a timeout, registered
//! with its process's ticker thread, which wakes every registered word each
//! [`TICK`]; the listener then looks at the clock (from its first such
//! wake-up on). A timed wait so ends between its timeout and two ticks
//! later. Shorter timeouts use the kernel's own.
//!
//! The word is a shared (not process-private) futex: the event's memory is
//! mapped by every process of the graph.

use std::fmt::Debug;
use std::mem::MaybeUninit;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU32, Ordering::SeqCst};
use std::time::{Duration, Instant};

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_bb_system_types::file_name::FileName;
use iceoryx2_bb_system_types::path::Path;
use iceoryx2_cal::dynamic_storage::DynamicStorage;
use iceoryx2_cal::event::event_state::EventState;
use iceoryx2_cal::event::trigger::{Configuration, HandlerInterface, State, WaiterInterface};
use iceoryx2_cal::event::{ListenerCreateError, ListenerWaitError, NotifierNotifyError, NotifierOpenError};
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

/// Timed waits of at least this long are ended by the ticker, not by a
/// kernel timer.
pub const TICKED_FROM: Duration = Duration::from_millis(50);
/// The ticker's period: a ticked wait ends at most two of these late.
pub const TICK: Duration = Duration::from_millis(10);

/// Words of this process's listeners in a ticked wait.
static TICKED: [AtomicPtr<u32>; 64] = [const { AtomicPtr::new(std::ptr::null_mut()) }; 64];
/// Whether this process has its ticker thread (cleared in a forked child).
static TICKER: AtomicBool = AtomicBool::new(false);

/// A listener's place in [`TICKED`] for the length of one wait.
struct Ticked(usize);

impl Ticked {
    fn register(word: &AtomicU32) -> Option<Ticked> {
        if !start_ticker() {
            return None;
        }
        let p = word.as_ptr();
        (0..TICKED.len()).find(|i| TICKED[*i].compare_exchange(std::ptr::null_mut(), p, SeqCst, SeqCst).is_ok()).map(Ticked)
    }
}

impl Drop for Ticked {
    fn drop(&mut self) {
        TICKED[self.0].store(std::ptr::null_mut(), SeqCst);
    }
}

extern "C" fn ticker_forked() {
    // fork copies the calling thread only: a child needs its own ticker.
    TICKER.store(false, SeqCst);
}

/// Starts this process's ticker unless it runs; false if it cannot.
fn start_ticker() -> bool {
    if TICKER.load(SeqCst) || TICKER.swap(true, SeqCst) {
        return true;
    }
    static AT_FORK: std::sync::Once = std::sync::Once::new();
    // SAFETY: registers a child handler that only stores to an atomic.
    AT_FORK.call_once(|| unsafe {
        libc::pthread_atfork(None, None, Some(ticker_forked));
    });
    let spawned = std::thread::Builder::new().name("futex-ticker".into()).spawn(|| {
        loop {
            std::thread::sleep(TICK);
            for slot in &TICKED {
                let p = slot.load(SeqCst);
                if !p.is_null() {
                    let _ = futex_at(p, libc::FUTEX_WAKE, i32::MAX as u32, None);
                }
            }
        }
    });
    if spawned.is_err() {
        TICKER.store(false, SeqCst);
    }
    spawned.is_ok()
}

fn futex(word: &AtomicU32, op: i32, val: u32, timeout: Option<&libc::timespec>) -> Result<(), i32> {
    futex_at(word.as_ptr(), op, val, timeout)
}

/// The futex call on an address that may no longer be mapped: the kernel
/// then answers EFAULT (a stale wake-up of a reused address is spurious,
/// which every futex user tolerates).
fn futex_at(word: *mut u32, op: i32, val: u32, timeout: Option<&libc::timespec>) -> Result<(), i32> {
    let ts = timeout.map_or(std::ptr::null(), |t| t as *const libc::timespec);
    // SAFETY: the kernel reads `word` and the optional timespec; a bad
    // address is an error return, not a fault in this process.
    let r = unsafe { libc::syscall(libc::SYS_futex, word, op, val, ts, std::ptr::null::<u32>(), 0u32) };
    if r < 0 { Err(std::io::Error::last_os_error().raw_os_error().unwrap_or(0)) } else { Ok(()) }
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
        let ticked = match timeout {
            Some(d) if d >= TICKED_FROM => Ticked::register(&self.pending),
            _ => None,
        };
        // A ticked wait reads the clock first at its first wake-up without a
        // notification (most waits end by one and never read it).
        let mut deadline: Option<Instant> = None;
        // The kernel's timeout for a short wait (or a long one without a ticker).
        let ts = timeout
            .filter(|_| ticked.is_none())
            .map(|d| libc::timespec { tv_sec: d.as_secs() as libc::time_t, tv_nsec: d.subsec_nanos() as libc::c_long });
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
                // A tick, a wake-up whose notification another waiter took,
                // or a value change between the check and the sleep: sleep
                // again until the deadline (forever without one); with a
                // kernel timeout, let the caller look.
                _ => match (&ticked, timeout) {
                    (None, None) => continue,
                    (Some(_), Some(d)) => {
                        let now = Instant::now();
                        if now < *deadline.get_or_insert(now + d) {
                            continue;
                        }
                        return Ok(());
                    }
                    _ => return Ok(()),
                },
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

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> WaiterInterface<E, FutexWord, S> for FutexWaiter {
    const IS_FILE_DESCRIPTOR_BASED: bool = false;

    unsafe fn remove(_name: &FileName, _config: &Configuration) -> Result<bool, NamedConceptRemoveError> {
        Ok(true)
    }

    fn remove_path_hint(_value: &Path) -> Result<(), NamedConceptPathHintRemoveError> {
        Ok(())
    }

    fn create(_name: &FileName, _config: &Configuration, mgmt: &mut MaybeUninit<FutexWord>) -> Result<Self, ListenerCreateError> {
        let word = mgmt.write(FutexWord { pending: AtomicU32::new(0), sleepers: AtomicU32::new(0) });
        Ok(FutexWaiter { word: NonNull::from(word) })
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

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> HandlerInterface<E, FutexWord, S> for FutexNotifier {
    fn open(_name: &FileName, _config: &Configuration, mgmt: &FutexWord) -> Result<Self, NotifierOpenError> {
        Ok(FutexNotifier { word: NonNull::from(mgmt) })
    }

    fn notify(&self) -> Result<(), NotifierNotifyError> {
        // SAFETY: see the Send impl.
        unsafe { self.word.as_ref() }.notify();
        Ok(())
    }
}
