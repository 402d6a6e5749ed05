//! The futex wake-up behaves as an iceoryx2 event: a notification before the
//! wait is kept, a timed wait without one times out, a blocked listener is
//! woken by a notifier in another thread.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use node::service::FutexIpc;

fn event(tag: &str) -> (Node<FutexIpc>, iceoryx2::service::port_factory::event::PortFactory<FutexIpc>) {
    node::transport::quiet_iceoryx();
    let node = NodeBuilder::new().create::<FutexIpc>().unwrap();
    let name = ServiceName::new(&format!("cosim-test/futex/{tag}/{}", std::process::id())).unwrap();
    let ev = node.service_builder(&name).event().event_id_max_value(0).open_or_create().unwrap();
    (node, ev)
}

/// A thread with its own node that notifies `ev` after `delay`.
fn notify_later(ev: &iceoryx2::service::port_factory::event::PortFactory<FutexIpc>, delay: Duration) -> std::thread::JoinHandle<()> {
    let name = *ev.name();
    std::thread::spawn(move || {
        let node = NodeBuilder::new().create::<FutexIpc>().unwrap();
        let ev = node.service_builder(&name).event().open().unwrap();
        let notifier = ev.notifier_builder().create().unwrap();
        std::thread::sleep(delay);
        notifier.notify().unwrap();
    })
}

#[test]
fn a_notification_before_the_wait_is_delivered() {
    let (_node, ev) = event("early");
    let listener = ev.listener_builder().create().unwrap();
    let notifier = ev.notifier_builder().create().unwrap();
    notifier.notify().unwrap();
    let mut ids = Vec::new();
    listener.timed_wait(|a| ids.push(a.id), Duration::from_secs(5)).unwrap();
    assert_eq!(ids, vec![EventId::new(0)]);
    // Consumed: a second try finds nothing.
    let mut more = 0;
    listener.try_wait(|_| more += 1).unwrap();
    assert_eq!(more, 0);
}

#[test]
fn a_timed_wait_without_notification_times_out() {
    let (_node, ev) = event("timeout");
    let listener = ev.listener_builder().create().unwrap();
    let t0 = Instant::now();
    let mut n = 0;
    listener.timed_wait(|_| n += 1, Duration::from_millis(30)).unwrap();
    assert_eq!(n, 0);
    assert!(t0.elapsed() >= Duration::from_millis(30), "returned after {:?}", t0.elapsed());
}

#[test]
fn a_blocked_listener_is_woken_from_another_thread() {
    let (_node, ev) = event("wake");
    let listener = ev.listener_builder().create().unwrap();
    let t = notify_later(&ev, Duration::from_millis(20));
    let mut n = 0;
    while n == 0 {
        listener.blocking_wait(|_| n += 1).unwrap();
    }
    t.join().unwrap();
    assert_eq!(n, 1);
}

/// A clock in ticks as this process's threads get them: a thread that,
/// at `from`, runs `first` and then sleeps
/// [`TICK`](node::futex_event::TICK) at a time and counts. A wake-up that
/// the scheduler delays delays this count alike, so a bound in these ticks
/// holds on a busy machine, where one in milliseconds does not.
struct TickClock {
    count: std::sync::Arc<std::sync::atomic::AtomicU32>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl TickClock {
    fn from(from: Instant, first: impl FnOnce() + Send + 'static) -> TickClock {
        use std::sync::atomic::Ordering::SeqCst;
        let (count, stop) =
            (std::sync::Arc::new(std::sync::atomic::AtomicU32::new(0)), std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)));
        let (c, s) = (std::sync::Arc::clone(&count), std::sync::Arc::clone(&stop));
        std::thread::spawn(move || {
            std::thread::sleep(from.saturating_duration_since(Instant::now()));
            first();
            while !s.load(SeqCst) {
                std::thread::sleep(node::futex_event::TICK);
                c.fetch_add(1, SeqCst);
            }
        });
        TickClock { count, stop }
    }

    /// Ticks counted so far.
    fn ticks(&self) -> u32 {
        self.count.load(std::sync::atomic::Ordering::SeqCst)
    }
}

impl Drop for TickClock {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::SeqCst);
    }
}

#[test]
fn a_long_timed_wait_ends_by_the_ticker_within_two_ticks() {
    use node::futex_event::TICKED_FROM;
    let (_node, ev) = event("ticked");
    let listener = ev.listener_builder().create().unwrap();
    let timeout = TICKED_FROM + Duration::from_millis(30);
    let t0 = Instant::now();
    let clock = TickClock::from(t0 + timeout, || ());
    let mut n = 0;
    listener.timed_wait(|_| n += 1, timeout).unwrap();
    let (took, late) = (t0.elapsed(), clock.ticks());
    assert_eq!(n, 0);
    assert!(took >= timeout, "returned early, after {took:?}");
    // Two ticks after the timeout at most, plus one for the race of this
    // thread's wake-up with the clock's.
    assert!(late <= 3, "returned {late} ticks after the timeout ({took:?} in all)");
}

#[test]
fn a_notification_ends_a_long_timed_wait_at_once() {
    let (_node, ev) = event("ticked-wake");
    let listener = ev.listener_builder().create().unwrap();
    // The clock's thread notifies 20 ms into the wait, then counts.
    let name = *ev.name();
    let clock = TickClock::from(Instant::now() + Duration::from_millis(20), move || {
        let node = NodeBuilder::new().create::<FutexIpc>().unwrap();
        node.service_builder(&name).event().open().unwrap().notifier_builder().create().unwrap().notify().unwrap();
    });
    // One wait of 60 s: it ends by the notification (n = 1), not by its
    // timeout, and within a tick of it (the 60 s are a hang guard).
    let mut n = 0;
    listener.timed_wait(|_| n += 1, Duration::from_secs(60)).unwrap();
    let late = clock.ticks();
    assert_eq!(n, 1, "the wait ended without the notification");
    assert!(late <= 1, "woken {late} ticks after the notification");
}

/// iceoryx2 names an event's shared memory after `type_name` of its state,
/// so the wake event's Rust path is part of the node protocol: a node whose
/// path differs from its supervisor's opens another event and each side
/// wakes only at the end of a wait slice (docs/protocol.md, "Versioning").
#[test]
fn the_wake_events_type_path_is_part_of_the_protocol_version() {
    assert_eq!(
        (bus::PROTOCOL_VERSION, std::any::type_name::<node::futex_event::FutexWord>()),
        (5, "node::futex_event::FutexWord"),
        "the wake event's type path changed: bump bus::PROTOCOL_VERSION (docs/protocol.md, \"Versioning\") and write the new pair here"
    );
}
