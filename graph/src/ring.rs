//! The bench rings of `cosim bench`: N processes passing a 256-byte token
//! along fixed hops, over the same iceoryx2 pieces as the graph (or plain
//! ones), so that the lockstep can be compared with its own transport.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::reader::EntryHandle;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::writer::EntryHandleMut;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::blackboard::BlackboardOpenError;

use crate::service::FutexIpc;
use crate::transport::{RecvError, quiet_iceoryx, transport};

/// The 256-byte payload of the bench ring.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::RingToken")]
pub struct RingToken {
    /// Payload bytes.
    pub bytes: [u8; 256],
}

/// The wake-up of a bench ring's events.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RingEvent {
    /// iceoryx2's default (`ipc::Service`: a Unix datagram socket).
    Socket,
    /// iceoryx2's shared-memory semaphore (waits with `blocking_wait`: its
    /// `timed_wait` polls with sleeps).
    Semaphore,
    /// cosim's futex ([`crate::service::FutexIpc`]) with one event id: the
    /// graph's own wake-up.
    Futex,
    /// The futex wake-up with one-entry blackboards instead of
    /// publish-subscribe: the graph's own step channels.
    Board,
}

type RingOut<S> = (usize, Publisher<S, RingToken, ()>, Notifier<S>);

struct RingPorts<S: iceoryx2::service::Service> {
    out: Vec<RingOut<S>>,
    inp: Vec<(usize, Subscriber<S, RingToken, ()>)>,
    listener: Listener<S>,
}

/// A ring member's iceoryx2 node, under the graph's per-user root
/// (crate::root), so that `cosim clean` finds what a killed member leaves.
fn ring_node<S: iceoryx2::service::Service>() -> Result<Node<S>, RecvError> {
    quiet_iceoryx();
    NodeBuilder::new()
        .config(crate::root::config().map_err(RecvError::Transport)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(transport)
}

/// The name of hop `i`'s data service in ring `tag`.
fn hop_name(tag: &str, i: usize) -> Result<ServiceName, RecvError> {
    ServiceName::new(&format!("cosim-bench/{tag}/hop/{i}")).map_err(transport)
}

/// The wake event of member `who`; `one_id` is the graph's own setting.
fn wake_event<S: iceoryx2::service::Service>(
    node: &Node<S>,
    tag: &str,
    who: usize,
    one_id: bool,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<S>, RecvError> {
    let n = ServiceName::new(&format!("cosim-bench/{tag}/wake/{who}")).map_err(transport)?;
    let b = node.service_builder(&n).event();
    let b = if one_id { b.event_id_max_value(0) } else { b };
    b.open_or_create().map_err(transport)
}

/// Lets every member connect, runs one warm-up cycle, then times `cycles`
/// cycles of `run(first, count)`; µs per cycle.
fn time_cycles(cycles: u64, mut run: impl FnMut(u64, u64) -> Result<(), RecvError>) -> Result<f64, RecvError> {
    std::thread::sleep(Duration::from_millis(300));
    run(0, 1)?;
    let t0 = Instant::now();
    run(1, cycles)?;
    Ok(t0.elapsed().as_secs_f64() * 1e6 / cycles as f64)
}

fn ring_ports<S: iceoryx2::service::Service>(
    node: &Node<S>,
    event: RingEvent,
    tag: &str,
    me: usize,
    hops: &[(usize, usize)],
) -> Result<RingPorts<S>, RecvError> {
    // The graph's own setting (one event id) only with the graph's own event.
    let event = |who: usize| wake_event(node, tag, who, event == RingEvent::Futex);
    // Another member may be creating the same service: its open then sees
    // it half-made (DoesNotExist, or ServiceInCorruptedState while the
    // static config is being written) for a moment, longer on a loaded
    // machine.
    let topic = |i: usize| -> Result<_, RecvError> {
        use iceoryx2::service::builder::publish_subscribe::{PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError as E};
        let start = Instant::now();
        loop {
            match node.service_builder(&hop_name(tag, i)?).publish_subscribe::<RingToken>().open_or_create() {
                Err(
                    E::PublishSubscribeOpenError(
                        PublishSubscribeOpenError::DoesNotExist | PublishSubscribeOpenError::ServiceInCorruptedState,
                    )
                    | E::SystemInFlux,
                ) if start.elapsed() < Duration::from_secs(5) => std::thread::sleep(Duration::from_millis(1)),
                r => return r.map_err(transport),
            }
        }
    };
    let mut out = Vec::new();
    let mut inp = Vec::new();
    for (i, (from, to)) in hops.iter().enumerate() {
        if *from == me {
            out.push((
                i,
                topic(i)?.publisher_builder().create().map_err(transport)?,
                event(*to)?.notifier_builder().create().map_err(transport)?,
            ));
        }
        if *to == me {
            inp.push((i, topic(i)?.subscriber_builder().create().map_err(transport)?));
        }
    }
    let listener = event(me)?.listener_builder().create().map_err(transport)?;
    Ok(RingPorts { out, inp, listener })
}

fn ring_cycles<S: iceoryx2::service::Service>(
    p: &RingPorts<S>,
    event: RingEvent,
    me: usize,
    hops: &[(usize, usize)],
    cycles: u64,
) -> Result<(), RecvError> {
    let token = RingToken { bytes: [0; 256] };
    for _ in 0..cycles {
        for (i, (from, to)) in hops.iter().enumerate() {
            if *from == me {
                let (_, publisher, notifier) = p.out.iter().find(|o| o.0 == i).expect("own hop");
                publisher.send_copy(token).map_err(transport)?;
                notifier.notify().map_err(transport)?;
            }
            if *to == me {
                let (_, sub) = p.inp.iter().find(|o| o.0 == i).expect("own hop");
                loop {
                    if sub.receive().map_err(transport)?.is_some() {
                        break;
                    }
                    if event == RingEvent::Semaphore {
                        p.listener.blocking_wait(|_| {}).map_err(transport)?;
                    } else {
                        p.listener.timed_wait(|_| {}, Duration::from_secs(5)).map_err(transport)?;
                    }
                }
            }
        }
    }
    Ok(())
}

fn ring_run<S: iceoryx2::service::Service>(
    event: RingEvent,
    tag: &str,
    me: usize,
    hops: &[(usize, usize)],
    cycles: u64,
) -> Result<f64, RecvError> {
    let node = ring_node::<S>()?;
    let p = ring_ports(&node, event, tag, me, hops)?;
    time_cycles(cycles, |_, n| ring_cycles(&p, event, me, hops, n))
}

/// Member `me` of a bench ring (0 leads): one warm-up cycle, then `cycles`
/// cycles; µs per cycle.
pub fn ring_member(event: RingEvent, tag: &str, me: usize, hops: &[(usize, usize)], cycles: u64) -> Result<f64, RecvError> {
    match event {
        RingEvent::Socket => ring_run::<ipc::Service>(event, tag, me, hops, cycles),
        RingEvent::Semaphore => ring_run::<crate::service::SemaphoreIpc>(event, tag, me, hops, cycles),
        RingEvent::Futex => ring_run::<FutexIpc>(event, tag, me, hops, cycles),
        RingEvent::Board => board_run(tag, me, hops, cycles),
    }
}

/// A hop written by this member: its blackboard entry and the reader's wake-up.
type BoardOut = (usize, EntryHandleMut<FutexIpc, u64, RingToken>, Notifier<FutexIpc>);

struct BoardPorts {
    out: Vec<BoardOut>,
    inp: Vec<(usize, EntryHandle<FutexIpc, u64, RingToken>)>,
    listener: Listener<FutexIpc>,
}

fn board_ports(node: &Node<FutexIpc>, tag: &str, me: usize, hops: &[(usize, usize)]) -> Result<BoardPorts, RecvError> {
    let event = |who: usize| wake_event(node, tag, who, true);
    let name = |i: usize| hop_name(tag, i);
    let mut out = Vec::new();
    let mut inp = Vec::new();
    // Each hop's writer creates its blackboard; its reader opens it once it is there.
    for (i, (from, to)) in hops.iter().enumerate() {
        if *from == me {
            let board = node
                .service_builder(&name(i)?)
                .blackboard_creator::<u64>()
                .add::<RingToken>(0, RingToken { bytes: [0; 256] })
                .create()
                .map_err(transport)?;
            let entry = board.writer_builder().create().map_err(transport)?.entry::<RingToken>(&0).map_err(transport)?;
            out.push((i, entry, event(*to)?.notifier_builder().create().map_err(transport)?));
        }
    }
    let start = Instant::now();
    for (i, (_, to)) in hops.iter().enumerate() {
        if *to == me {
            let board = loop {
                match node.service_builder(&name(i)?).blackboard_opener::<u64>().open() {
                    Err(BlackboardOpenError::DoesNotExist | BlackboardOpenError::ServiceInCorruptedState)
                        if start.elapsed() < Duration::from_secs(5) =>
                    {
                        std::thread::sleep(Duration::from_millis(1))
                    }
                    r => break r.map_err(transport)?,
                }
            };
            inp.push((i, board.reader_builder().create().map_err(transport)?.entry::<RingToken>(&0).map_err(transport)?));
        }
    }
    let listener = event(me)?.listener_builder().create().map_err(transport)?;
    Ok(BoardPorts { out, inp, listener })
}

/// The cycle number a token carries (its first 8 bytes).
fn cycle_of(t: &RingToken) -> u64 {
    u64::from_le_bytes(t.bytes[..8].try_into().expect("8 bytes"))
}

/// Cycles `first .. first + cycles`; a token carries its cycle number plus
/// one (the blackboard starts out holding 0).
fn board_cycles(p: &BoardPorts, me: usize, hops: &[(usize, usize)], first: u64, cycles: u64) -> Result<(), RecvError> {
    let mut token = RingToken { bytes: [0; 256] };
    for c in first + 1..first + cycles + 1 {
        token.bytes[..8].copy_from_slice(&c.to_le_bytes());
        for (i, (from, to)) in hops.iter().enumerate() {
            if *from == me {
                let (_, entry, notifier) = p.out.iter().find(|o| o.0 == i).expect("own hop");
                entry.update_with_copy(token);
                notifier.notify().map_err(transport)?;
            }
            if *to == me {
                let (_, entry) = p.inp.iter().find(|o| o.0 == i).expect("own hop");
                while cycle_of(&entry.get()) != c {
                    p.listener.timed_wait(|_| {}, Duration::from_secs(5)).map_err(transport)?;
                }
            }
        }
    }
    Ok(())
}

fn board_run(tag: &str, me: usize, hops: &[(usize, usize)], cycles: u64) -> Result<f64, RecvError> {
    let node = ring_node::<FutexIpc>()?;
    let p = board_ports(&node, tag, me, hops)?;
    time_cycles(cycles, |first, n| board_cycles(&p, me, hops, first, n))
}
