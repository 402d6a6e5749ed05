//! The node runtime shared by every process of a graph: open the run's
//! services, send a message and wake its receiver, wait for the next
//! message of an expected step. The graph's processes reach iceoryx2 only
//! through this module (the fault service, discovery and the bench rings
//! have their own modules).
//!
//! Each receiving role has one wake event, `cosim/<run>/wake/<role>`; every
//! sender notifies the receiver's event after publishing. A receiver looks
//! at its channel again after each wake-up, so a spurious or early wake-up
//! is harmless.
//!
//! The five step channels (Sensors … Actuation) are iceoryx2 blackboards
//! with one entry: the writer overwrites it, a reader copies it out. In the
//! lockstep a message is read before the next one of its channel is written,
//! so nothing has to queue, and a blackboard entry costs a copy and two
//! atomics where a publish-subscribe sample costs about 2,700 instructions
//! (loan, delivery, reclaim, receive). The header's `seq` numbers every
//! write, so an overwritten, unread message is an error, as a queue's gap
//! or repeat would be. Control, status, progress and faults keep
//! publish-subscribe: they must queue.

use std::time::{Duration, Instant};

use std::cell::Cell;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::blackboard::BlackboardOpenError;

use bus::names::{Channel, service};
use bus::{Header, Role, StepMessage};

/// The iceoryx2 service type of every cosim service.
pub type Svc = crate::service::FutexIpc;

/// What a message type must be to cross the boundary.
pub trait ZeroCopy: std::fmt::Debug + Copy + ZeroCopySend + 'static {}
impl<T: std::fmt::Debug + Copy + ZeroCopySend + 'static> ZeroCopy for T {}

/// How a receiver waits for its next message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// Block on the iceoryx2 event (the default; right for 4 processes on 2 cores).
    Block,
    /// Poll the subscription this many times, then block.
    SpinThenBlock(u32),
}

/// Why a receive failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecvError {
    /// Nothing arrived within the deadline.
    #[error("no message within {0:?}")]
    Timeout(Duration),
    /// A message of another step arrived.
    #[error("expected step {expected}, got step {got}{}", if *got < *expected { " (a repeat)" } else { " (a gap)" })]
    Step {
        /// The step expected.
        expected: u64,
        /// The step received.
        got: u64,
    },
    /// A message of another run arrived.
    #[error("message of another run (hash {0:#x})")]
    Run(u64),
    /// A step channel was written more than once since the last read.
    #[error("{unread} unread message(s) overwritten before step {got} (a repeat or a gap)")]
    Overwritten {
        /// Writes never read.
        unread: u64,
        /// The step of the newest write.
        got: u64,
    },
    /// The transport failed.
    #[error("iceoryx2: {0}")]
    Transport(String),
    /// The Zenoh link to the other host failed (the text says how, without
    /// zenoh's source locations: `remote::clean`).
    #[error("{0}")]
    Link(String),
    /// The wait was given up before the message came.
    #[error("{0}")]
    Stopped(StopReason),
    /// Every client slot of a service stayed taken for the whole timeout.
    #[error("busy: every one of the run's command slots stayed taken for {0:?}; retry")]
    Busy(Duration),
    /// A message or command does not fit its fixed-size slot.
    #[error("{what} is {bytes} bytes, more than {max}")]
    TooLarge {
        /// What did not fit.
        what: &'static str,
        /// Its size.
        bytes: usize,
        /// The slot's size.
        max: usize,
    },
    /// A node of this role is in the run already.
    #[error("a {role} node of run {run:?} is attached already (pid {pid}): a graph has one node per role")]
    RoleTaken {
        /// The run id.
        run: String,
        /// The role.
        role: Role,
        /// The attached node's process.
        pid: i32,
    },
}

/// A node that could not be created: iceoryx2's reason, and what to do
/// when the root's management segment is the cause.
pub fn node_failure(e: iceoryx2::node::NodeCreationFailure) -> RecvError {
    match e {
        iceoryx2::node::NodeCreationFailure::UnableToGenerateUniqueNodeId => RecvError::Transport(format!(
            "{e:?}: the management segment of iceoryx2 root {} is unusable (overwritten?); `cosim clean` removes it",
            crate::root::path().display()
        )),
        e => transport(e),
    }
}

/// Why a process stopped waiting for its next message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StopReason {
    /// The supervisor sent its stop.
    #[error("stopped by the supervisor")]
    Requested,
    /// The supervisor process is gone.
    #[error("the supervisor is gone")]
    SupervisorGone,
    /// A signal reached the supervisor.
    #[error("interrupted ({0})")]
    Interrupted(&'static str),
    /// A node reported an error.
    #[error("{role} node failed: {message}")]
    NodeFailed {
        /// The node.
        role: Role,
        /// Its message.
        message: String,
    },
    /// A node's process ended.
    #[error("{role} node {how}")]
    NodeExited {
        /// The node.
        role: Role,
        /// How it ended.
        how: String,
    },
    /// No graph of that run id can be reached.
    #[error("no running graph you can reach with run id {0:?} (see `cosim ps`)")]
    NoGraph(String),
}

/// An iceoryx2 error as a [`RecvError::Transport`].
pub fn transport(e: impl std::fmt::Debug) -> RecvError {
    RecvError::Transport(format!("{e:?}"))
}

/// Quiets iceoryx2's own logging unless `IOX2_LOG_LEVEL` asks otherwise.
pub fn quiet_iceoryx() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// One process's membership of a run's graph.
pub struct Graph {
    /// The iceoryx2 node.
    pub node: Node<Svc>,
    run: String,
    role: Role,
}

/// Publishers of one message type with the wake-up of their receivers.
pub struct Outbox<T: ZeroCopy> {
    publisher: Publisher<Svc, T, ()>,
    wake: Wakes,
}

/// The wake-ups of a sender's receivers.
struct Wakes(Vec<Notifier<Svc>>);

impl Wakes {
    fn notify(&self) -> Result<(), RecvError> {
        self.0.iter().try_for_each(|n| n.notify().map(|_| ()).map_err(transport))
    }
}

/// A subscription.
pub struct Inbox<T: ZeroCopy> {
    subscriber: Subscriber<Svc, T, ()>,
}

/// The writer of a step channel with the wake-up of its receivers.
pub struct StepOut<T: StepMessage> {
    entry: EntryHandleMut<Svc, u64, T>,
    wake: Wakes,
    seq: Cell<u64>,
}

/// A reader of a step channel.
pub struct StepIn<T: StepMessage> {
    entry: EntryHandle<Svc, u64, T>,
    seen: Cell<u64>,
}

/// The wake event a role waits on.
pub struct Waiter {
    listener: Listener<Svc>,
    wake: Wake,
    /// A wait outside [`Waiter::recv`] may have taken a data message's
    /// notification: the next `recv` looks before it waits.
    look_first: Cell<bool>,
    /// A wait saw [`LIVE_REQUEST`].
    live: Cell<bool>,
    /// Failed waits in a row.
    failures: Failures,
}

/// Failed waits in a row after which the listener counts as broken (a
/// failing wait returns at once: going on would spin until a deadline and
/// then blame the peer).
pub const LISTENER_FAILURES: u32 = 3;

/// The count of a listener's failed waits in a row.
#[derive(Debug, Default)]
struct Failures(Cell<u32>);

impl Failures {
    /// Takes the result of one wait: a signal (EINTR) is a spurious
    /// wake-up, any other failure counts, [`LISTENER_FAILURES`] in a row are
    /// an error naming it; a wait that worked resets the count.
    fn note(&self, r: Result<u64, ListenerWaitError>) -> Result<(), RecvError> {
        match r {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {
                self.0.set(0);
                Ok(())
            }
            Err(e) => {
                let n = self.0.get() + 1;
                self.0.set(n);
                if n >= LISTENER_FAILURES {
                    Err(RecvError::Transport(format!("the wake-up listener failed {n} times in a row ({e})")))
                } else {
                    tracing::debug!("the wake-up listener failed ({e}); waiting again");
                    Ok(())
                }
            }
        }
    }
}

impl Graph {
    /// Joins run `run` as `role` (node name `cosim/<run>/<role>`).
    pub fn join(run: &str, role: Role) -> Result<Self, RecvError> {
        let name = NodeName::new(&format!("{}/{run}/{}", bus::names::PREFIX, role.as_str())).map_err(transport)?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(crate::root::config().map_err(RecvError::Transport)?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(node_failure)?;
        Ok(Graph { node, run: run.to_string(), role })
    }

    /// This process's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The run id.
    pub fn run(&self) -> &str {
        &self.run
    }

    fn pubsub<T: ZeroCopy>(
        &self,
        ch: Channel,
    ) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>, RecvError> {
        pubsub_builder::<T>(&self.node, &self.run, ch)?.open_or_create().map_err(transport)
    }

    fn event(&self, role: Role) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, RecvError> {
        wake_event(&self.node, &self.run, role)
    }

    fn board<T: StepMessage>(&self, ch: Channel) -> Result<iceoryx2::service::port_factory::blackboard::PortFactory<Svc, u64>, RecvError> {
        let name = ServiceName::new(&service(&self.run, ch)).map_err(transport)?;
        let open = || self.node.service_builder(&name).blackboard_opener::<u64>().max_readers(4).max_nodes(16).open();
        let create =
            || self.node.service_builder(&name).blackboard_creator::<u64>().max_readers(4).max_nodes(16).add_with_default::<T>(0).create();
        let start = Instant::now();
        loop {
            let board = match open() {
                // Created by another process in the meantime if this fails.
                Err(BlackboardOpenError::DoesNotExist) => create().or_else(|_| open()),
                r => r,
            };
            match board {
                // iceoryx2 0.10 marks a blackboard's static config complete
                // before it creates the board's memory; an opener in between
                // is told the service is corrupted. Wait for the creator, as
                // iceoryx2 waits for a dynamic config being created.
                Err(BlackboardOpenError::ServiceInCorruptedState) if start.elapsed() < self.node.config().global.creation_timeout => {
                    std::thread::yield_now()
                }
                r => return r.map_err(transport),
            }
        }
    }

    /// Notifiers of the wake events of `to`.
    fn wakes(&self, to: &[Role]) -> Result<Wakes, RecvError> {
        to.iter().map(|r| self.event(*r)?.notifier_builder().create().map_err(transport)).collect::<Result<_, _>>().map(Wakes)
    }

    /// The writer of step channel `ch`; it wakes `to` after each message.
    pub fn step_out<T: StepMessage>(&self, ch: Channel, to: &[Role]) -> Result<StepOut<T>, RecvError> {
        let writer = self.board::<T>(ch)?.writer_builder().create().map_err(transport)?;
        let entry = writer.entry::<T>(&0).map_err(transport)?;
        let wake = self.wakes(to)?;
        Ok(StepOut { entry, wake, seq: Cell::new(0) })
    }

    /// A reader of step channel `ch`.
    pub fn step_in<T: StepMessage>(&self, ch: Channel) -> Result<StepIn<T>, RecvError> {
        let reader = self.board::<T>(ch)?.reader_builder().create().map_err(transport)?;
        let entry = reader.entry::<T>(&0).map_err(transport)?;
        let seen = Cell::new(entry.get().header().seq);
        Ok(StepIn { entry, seen })
    }

    /// A publisher on `ch` that wakes `to` after each message.
    pub fn outbox<T: ZeroCopy>(&self, ch: Channel, to: &[Role]) -> Result<Outbox<T>, RecvError> {
        let publisher = self.pubsub::<T>(ch)?.publisher_builder().create().map_err(transport)?;
        let wake = self.wakes(to)?;
        Ok(Outbox { publisher, wake })
    }

    /// A subscription on `ch`.
    pub fn inbox<T: ZeroCopy>(&self, ch: Channel) -> Result<Inbox<T>, RecvError> {
        let subscriber = self.pubsub::<T>(ch)?.subscriber_builder().buffer_size(8).create().map_err(transport)?;
        Ok(Inbox { subscriber })
    }

    /// The wake event of this process's role.
    pub fn waiter(&self, wake: Wake) -> Result<Waiter, RecvError> {
        let listener = self.event(self.role)?.listener_builder().create().map_err(transport)?;
        Ok(Waiter { listener, wake, look_first: Cell::new(true), live: Cell::new(false), failures: Failures::default() })
    }
}

/// The event id a `cosim fault` client notifies the supervisor's wake event
/// with: a live request is waiting (the step channels use id 0).
pub const LIVE_REQUEST: EventId = EventId::new(1);

/// The wake event of `role` in run `run`, with the settings every opener
/// must agree on.
fn wake_event(node: &Node<Svc>, run: &str, role: Role) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, RecvError> {
    let name = ServiceName::new(&format!("{}/{run}/wake/{}", bus::names::PREFIX, role.as_str())).map_err(transport)?;
    // As few event ids as needed: a listener's wait drains every id's
    // counter (256 by default, about 1.5 µs per wake-up here). The
    // supervisor's event has a second one for live requests.
    let max_id = if role == Role::Supervisor { LIVE_REQUEST.as_value() } else { 0 };
    node.service_builder(&name)
        .event()
        .event_id_max_value(max_id)
        .max_notifiers(8)
        .max_listeners(4)
        .max_nodes(16)
        .open_or_create()
        .map_err(transport)
}

/// Tells the supervisor of a run that a live request is waiting, so that it
/// serves the fault service at its next step boundary.
pub struct Nudge(Notifier<Svc>);

impl Nudge {
    /// A nudge of the supervisor of run `run`.
    pub fn new(node: &Node<Svc>, run: &str) -> Result<Self, RecvError> {
        Ok(Nudge(wake_event(node, run, Role::Supervisor)?.notifier_builder().create().map_err(transport)?))
    }

    /// Nudges the supervisor.
    pub fn send(&self) -> Result<(), RecvError> {
        self.0.notify_with_custom_event_id(LIVE_REQUEST).map(|_| ()).map_err(transport)
    }
}

/// The publish-subscribe service of `ch` in run `run`, with the settings
/// every opener must agree on.
pub(crate) fn pubsub_builder<T: ZeroCopy>(
    node: &Node<Svc>,
    run: &str,
    ch: Channel,
) -> Result<iceoryx2::service::builder::publish_subscribe::Builder<T, (), Svc>, RecvError> {
    let name = ServiceName::new(&service(run, ch)).map_err(transport)?;
    let history = matches!(ch, Channel::Progress) as usize;
    // As few ports as the channel needs: iceoryx2 visits every port slot
    // on each send and receive. A step channel has one publisher, its
    // receivers and room for taps (iceoryx2's own tools).
    let (publishers, subscribers) = match ch {
        Channel::Status => (4, 2),
        Channel::Progress => (1, 8),
        Channel::Control | Channel::Fault => (1, 4),
        Channel::Sensors | Channel::Measurement | Channel::Estimate | Channel::Command | Channel::Actuation => {
            return Err(RecvError::Transport(format!("{} is a step channel (a blackboard), not publish-subscribe", ch.as_str())));
        }
    };
    Ok(node
        .service_builder(&name)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(8)
        .history_size(history)
        .max_publishers(publishers)
        .max_subscribers(subscribers)
        .max_nodes(16))
}

impl<T: ZeroCopy> Outbox<T> {
    /// Publishes `msg` and wakes the receivers; the header's `stamp` is set
    /// to now, before the send, and returned.
    pub fn send(&self, mut msg: T, header: impl Fn(&mut T) -> &mut Header) -> Result<u64, RecvError> {
        let stamp = bus::monotonic_ns();
        header(&mut msg).stamp = stamp;
        self.publisher.send_copy(msg).map_err(transport)?;
        self.wake.notify()?;
        Ok(stamp)
    }
}

impl<T: ZeroCopy> Inbox<T> {
    /// The next message, if any.
    pub fn try_recv(&self) -> Result<Option<T>, RecvError> {
        Ok(self.subscriber.receive().map_err(transport)?.map(|s| *s))
    }
}

impl<T: StepMessage> StepOut<T> {
    /// Writes `msg` (stamped with the time now and the next `seq`) and wakes
    /// the receivers; returns the stamp.
    pub fn send(&self, mut msg: T) -> Result<u64, RecvError> {
        let stamp = bus::monotonic_ns();
        self.seq.set(self.seq.get() + 1);
        let h = msg.header_mut();
        h.stamp = stamp;
        h.seq = self.seq.get();
        self.entry.update_with_copy(msg);
        self.wake.notify()?;
        Ok(stamp)
    }
}

impl<T: StepMessage> StepIn<T> {
    /// The message written since the last call, if any; an error if more
    /// than one was.
    pub fn try_recv(&self) -> Result<Option<T>, RecvError> {
        let m = *self.entry.get();
        let (seq, seen) = (m.header().seq, self.seen.get());
        if seq == seen {
            return Ok(None);
        }
        self.seen.set(seq);
        if seq != seen + 1 {
            return Err(RecvError::Overwritten { unread: seq.wrapping_sub(seen + 1), got: m.header().step });
        }
        Ok(Some(m))
    }
}

impl Waiter {
    fn saw(&self, id: EventId) {
        if id == LIVE_REQUEST {
            self.live.set(true);
        }
    }

    /// True once after a wait saw a live request's notification.
    pub fn take_live_request(&self) -> bool {
        self.live.replace(false)
    }

    /// Waits up to `slice` for a wake-up (spinning first if so configured
    /// and `ready` says nothing is there yet).
    pub fn wait(&self, slice: Duration) -> Result<(), RecvError> {
        let waited = self.listener.timed_wait(|a| self.saw(a.id), slice);
        self.look_first.set(true);
        self.failures.note(waited)
    }

    /// Waits for the next message of `inbox`, which must be step `step` of
    /// run `run`, for at most `deadline`. Whenever a wait of at most `slice`
    /// ends without a message, `alive()` is asked whether to go on (it looks
    /// at control messages and peer liveness).
    pub fn recv<T: StepMessage>(
        &self,
        inbox: &StepIn<T>,
        run: u64,
        step: u64,
        deadline: Duration,
        slice: Duration,
        mut alive: impl FnMut() -> Result<(), RecvError>,
    ) -> Result<T, RecvError> {
        let check = |m: T| {
            let h = *m.header();
            if h.run != run {
                Err(RecvError::Run(h.run))
            } else if h.step != step {
                Err(RecvError::Step { expected: step, got: h.step })
            } else {
                Ok(m)
            }
        };
        if let Wake::SpinThenBlock(n) = self.wake {
            for _ in 0..n {
                if let Some(m) = inbox.try_recv()? {
                    return check(m);
                }
                std::hint::spin_loop();
            }
        }
        // Blocking: wait first. In the lockstep every message is followed by
        // a notification of its receiver, and a pending notification makes
        // the wait return at once; that skips an empty receive per hop.
        // After a wait elsewhere (handshake, control) look first: that wait
        // may have taken the notification of a message already here.
        let mut look = !matches!(self.wake, Wake::Block) || self.look_first.replace(false);
        // The clock is read only once a wait ends empty (not on every hop):
        // the deadline runs from then, so a hang is declared up to one slice
        // late, never early.
        let mut start: Option<Instant> = None;
        loop {
            if look && let Some(m) = inbox.try_recv()? {
                return check(m);
            }
            look = true;
            let left = start.map_or(deadline, |s| deadline.saturating_sub(s.elapsed()));
            if left.is_zero() {
                return Err(RecvError::Timeout(deadline));
            }
            // A wait interrupted by a signal (EINTR) is a spurious wake-up:
            // the liveness check below says what happened.
            self.failures.note(self.listener.timed_wait(|a| self.saw(a.id), left.min(slice)))?;
            if let Some(m) = inbox.try_recv()? {
                return check(m);
            }
            start.get_or_insert_with(Instant::now);
            alive()?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Injected failures (a real listener cannot be made to fail on
    /// demand): a signal is never one, a failure is tolerated once or twice,
    /// and the third in a row is an error naming it.
    #[test]
    fn a_listener_that_keeps_failing_is_an_error() {
        let f = Failures::default();
        for _ in 0..10 {
            assert_eq!(f.note(Err(ListenerWaitError::InterruptSignal)), Ok(()));
        }
        assert_eq!(f.note(Err(ListenerWaitError::InternalFailure)), Ok(()));
        assert_eq!(f.note(Ok(1)), Ok(()), "a wait that works resets the count");
        for _ in 1..LISTENER_FAILURES {
            assert_eq!(f.note(Err(ListenerWaitError::InternalFailure)), Ok(()));
        }
        let e = f.note(Err(ListenerWaitError::InternalFailure)).unwrap_err().to_string();
        assert!(e.contains("listener failed 3 times in a row") && e.contains("InternalFailure"), "{e}");
    }
}
