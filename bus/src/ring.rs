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

use crate::graph::{RecvError, quiet_iceoryx, transport};
use crate::service::FutexIpc;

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

fn ring_ports<S: iceoryx2::service::Service>(event: RingEvent, tag: &str, me: usize, hops: &[(usize, usize)]) -> Result<(Node<S>, RingPorts<S>), RecvError> {
    let node = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<S>().map_err(transport)?;
    let event = |who: usize| -> Result<_, RecvError> {
        let n = ServiceName::new(&format!("cosim-bench/{tag}/wake/{who}")).map_err(transport)?;
        let b = node.service_builder(&n).event();
        // The graph's own setting (one event id) only with the graph's own event.
        let b = if event == RingEvent::Futex { b.event_id_max_value(0) } else { b };
        b.open_or_create().map_err(transport)
    };
    let topic = |i: usize| -> Result<_, RecvError> {
        let n = ServiceName::new(&format!("cosim-bench/{tag}/hop/{i}")).map_err(transport)?;
        node.service_builder(&n).publish_subscribe::<RingToken>().open_or_create().map_err(transport)
    };
    let mut out = Vec::new();
    let mut inp = Vec::new();
    for (i, (from, to)) in hops.iter().enumerate() {
        if *from == me {
            out.push((i, topic(i)?.publisher_builder().create().map_err(transport)?, event(*to)?.notifier_builder().create().map_err(transport)?));
        }
        if *to == me {
            inp.push((i, topic(i)?.subscriber_builder().create().map_err(transport)?));
        }
    }
    let listener = event(me)?.listener_builder().create().map_err(transport)?;
    Ok((node, RingPorts { out, inp, listener }))
}

fn ring_cycles<S: iceoryx2::service::Service>(p: &RingPorts<S>, event: RingEvent, me: usize, hops: &[(usize, usize)], cycles: u64) -> Result<(), RecvError> {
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

fn ring_run<S: iceoryx2::service::Service>(event: RingEvent, tag: &str, me: usize, hops: &[(usize, usize)], cycles: u64) -> Result<f64, RecvError> {
    quiet_iceoryx();
    let (_node, p) = ring_ports::<S>(event, tag, me, hops)?;
    // Wait until every port of the ring is connected.
    std::thread::sleep(Duration::from_millis(300));
    ring_cycles(&p, event, me, hops, 1)?;
    let t0 = Instant::now();
    ring_cycles(&p, event, me, hops, cycles)?;
    Ok(t0.elapsed().as_secs_f64() * 1e6 / cycles as f64)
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
    let event = |who: usize| -> Result<_, RecvError> {
        let n = ServiceName::new(&format!("cosim-bench/{tag}/wake/{who}")).map_err(transport)?;
        node.service_builder(&n).event().event_id_max_value(0).open_or_create().map_err(transport)
    };
    let name = |i: usize| ServiceName::new(&format!("cosim-bench/{tag}/hop/{i}")).map_err(transport);
    let mut out = Vec::new();
    let mut inp = Vec::new();
    // Each hop's writer creates its blackboard; its reader opens it once it is there.
    for (i, (from, to)) in hops.iter().enumerate() {
        if *from == me {
            let board = node.service_builder(&name(i)?).blackboard_creator::<u64>().add::<RingToken>(0, RingToken { bytes: [0; 256] }).create().map_err(transport)?;
            let entry = board.writer_builder().create().map_err(transport)?.entry::<RingToken>(&0).map_err(transport)?;
            out.push((i, entry, event(*to)?.notifier_builder().create().map_err(transport)?));
        }
    }
    let start = Instant::now();
    for (i, (_, to)) in hops.iter().enumerate() {
        if *to == me {
            let board = loop {
                match node.service_builder(&name(i)?).blackboard_opener::<u64>().open() {
                    Err(BlackboardOpenError::DoesNotExist) if start.elapsed() < Duration::from_secs(5) => std::thread::sleep(Duration::from_millis(1)),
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

fn board_cycles(p: &BoardPorts, me: usize, hops: &[(usize, usize)], first: u64, cycles: u64) -> Result<(), RecvError> {
    let mut token = RingToken { bytes: [0; 256] };
    for c in first..first + cycles {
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
    quiet_iceoryx();
    let node = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<FutexIpc>().map_err(transport)?;
    let p = board_ports(&node, tag, me, hops)?;
    std::thread::sleep(Duration::from_millis(300));
    board_cycles(&p, me, hops, 1, 1)?;
    let t0 = Instant::now();
    board_cycles(&p, me, hops, 2, cycles)?;
    Ok(t0.elapsed().as_secs_f64() * 1e6 / cycles as f64)
}
