//! The futex wake-up behaves as an iceoryx2 event: a notification before the
//! wait is kept, a timed wait without one times out, a blocked listener is
//! woken by a notifier in another thread.

use std::time::{Duration, Instant};

use graph::service::FutexIpc;
use iceoryx2::prelude::*;

fn event(tag: &str) -> (Node<FutexIpc>, iceoryx2::service::port_factory::event::PortFactory<FutexIpc>) {
    graph::transport::quiet_iceoryx();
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

#[test]
fn a_long_timed_wait_ends_by_the_ticker_within_two_ticks() {
    use graph::futex_event::{TICK, TICKED_FROM};
    let (_node, ev) = event("ticked");
    let listener = ev.listener_builder().create().unwrap();
    let timeout = TICKED_FROM + Duration::from_millis(30);
    let t0 = Instant::now();
    let mut n = 0;
    listener.timed_wait(|_| n += 1, timeout).unwrap();
    let took = t0.elapsed();
    assert_eq!(n, 0);
    assert!(took >= timeout, "returned early, after {took:?}");
    // Two ticks late at most, plus scheduling slack on a shared machine.
    assert!(took < timeout + 2 * TICK + Duration::from_millis(500), "returned after {took:?}");
}

#[test]
fn a_notification_ends_a_long_timed_wait_at_once() {
    let (_node, ev) = event("ticked-wake");
    let listener = ev.listener_builder().create().unwrap();
    let t = notify_later(&ev, Duration::from_millis(20));
    let t0 = Instant::now();
    let mut n = 0;
    while n == 0 && t0.elapsed() < Duration::from_secs(30) {
        listener.timed_wait(|_| n += 1, Duration::from_secs(30)).unwrap();
    }
    t.join().unwrap();
    assert_eq!(n, 1);
    assert!(t0.elapsed() < Duration::from_secs(10), "woken after {:?}", t0.elapsed());
}
