//! A step channel (an iceoryx2 blackboard entry numbered by `seq`) delivers
//! each write once, wakes its receiver, and reports a write that was
//! overwritten before it was read instead of losing it silently.

use std::time::Duration;

use bus::Role;
use bus::names::{Channel, run_hash};
use bus::{Header, Measurement, Sensors, StepMessage};
use node::transport::{Graph, RecvError, StepIn, StepOut, Waiter, Wake};

fn run_id(tag: &str) -> String {
    node::transport::quiet_iceoryx();
    format!("steptest-{tag}-{}", std::process::id())
}

/// Two members of a fresh run joined by step channel `ch` (`from` → `to`),
/// with the receiver's waiter.
struct Link<T: StepMessage> {
    run: String,
    out: StepOut<T>,
    inbox: StepIn<T>,
    waiter: Waiter,
    _graphs: (Graph, Graph),
}

fn link<T: StepMessage>(tag: &str, ch: Channel, from: Role, to: Role) -> Link<T> {
    let run = run_id(tag);
    let (a, b) = (Graph::join(&run, from).unwrap(), Graph::join(&run, to).unwrap());
    let out = a.step_out::<T>(ch, &[to]).unwrap();
    let inbox = b.step_in::<T>(ch).unwrap();
    let waiter = b.waiter(Wake::Block).unwrap();
    Link { run, out, inbox, waiter, _graphs: (a, b) }
}

fn measurement(run: &str, step: u64) -> Measurement {
    Measurement { h: Header::new(run_hash(run), step, step as i64 * 1_000_000), dof: 2, ..Default::default() }
}

#[test]
fn each_write_is_read_once_and_wakes_the_receiver() {
    let Link { run, out, inbox, waiter, _graphs: _g } = link::<Measurement>("once", Channel::Measurement, Role::Supervisor, Role::Observer);
    assert!(inbox.try_recv().unwrap().is_none(), "nothing written yet");
    for k in 0..3 {
        let mut m = measurement(&run, k);
        m.q[0] = k as f64 + 0.5;
        out.send(m).unwrap();
        let got = waiter.recv(&inbox, run_hash(&run), k, Duration::from_secs(2), Duration::from_millis(100), || Ok(())).unwrap();
        assert_eq!(got.h.step, k);
        assert_eq!(got.h.seq, k + 1);
        assert_eq!(got.q[0], k as f64 + 0.5);
        assert!(inbox.try_recv().unwrap().is_none(), "step {k} read twice");
    }
}

#[test]
fn a_write_overwritten_before_it_was_read_is_an_error() {
    let Link { run, out, inbox, waiter: _, _graphs: _g } =
        link::<Measurement>("over", Channel::Measurement, Role::Supervisor, Role::Observer);
    out.send(measurement(&run, 7)).unwrap();
    out.send(measurement(&run, 7)).unwrap();
    match inbox.try_recv() {
        Err(e @ RecvError::Overwritten { unread: 1, got: 7 }) => assert!(e.to_string().contains("a repeat"), "{e}"),
        other => panic!("expected an overwritten message, got {other:?}"),
    }
    // The channel goes on from the newest write.
    out.send(measurement(&run, 8)).unwrap();
    assert_eq!(inbox.try_recv().unwrap().map(|m| m.h.step), Some(8));
}

#[test]
fn a_step_of_the_wrong_number_is_a_gap_or_a_repeat() {
    let Link { run, out, inbox, waiter, _graphs: _g } = link::<Sensors>("gap", Channel::Sensors, Role::Plant, Role::Supervisor);
    let recv = |k| waiter.recv(&inbox, run_hash(&run), k, Duration::from_secs(2), Duration::from_millis(100), || Ok(()));
    out.send(Sensors { h: Header::new(run_hash(&run), 5, 0), ..Default::default() }).unwrap();
    assert_eq!(recv(4).unwrap_err(), RecvError::Step { expected: 4, got: 5 });
    out.send(Sensors { h: Header::new(run_hash(&run), 5, 0), ..Default::default() }).unwrap();
    assert!(recv(6).unwrap_err().to_string().contains("a repeat"));
}

#[test]
fn a_step_channel_is_not_publish_subscribe() {
    let run = run_id("kind");
    let sup = Graph::join(&run, Role::Supervisor).unwrap();
    let err = sup.inbox::<Sensors>(Channel::Sensors).err().expect("a subscription to a step channel");
    assert!(err.to_string().contains("step channel"), "{err}");
}

#[test]
fn a_step_channel_opened_while_another_process_creates_it_is_opened() {
    // iceoryx2 0.10 marks a blackboard's static config complete before it
    // creates the board's memory, so that an opener in between is told
    // "ServiceInCorruptedState". A writer and three readers of many fresh
    // runs race here; each keeps its port until all have opened theirs (a
    // board whose last port is gone is destroyed).
    const ENDS: usize = 4;
    for k in 0..300 {
        let run = run_id(&format!("race{k}"));
        let (start, opened) = (std::sync::Arc::new(std::sync::Barrier::new(ENDS)), std::sync::Arc::new(std::sync::Barrier::new(ENDS)));
        let ends: Vec<_> = [Role::Supervisor, Role::Observer, Role::Controller, Role::Plant]
            .into_iter()
            .map(|role| {
                let (run, start, opened) = (run.clone(), start.clone(), opened.clone());
                std::thread::spawn(move || {
                    let g = Graph::join(&run, role).unwrap();
                    start.wait();
                    let port = if role == Role::Supervisor {
                        g.step_out::<Measurement>(Channel::Measurement, &[Role::Observer]).map(|p| Box::new(p) as Box<dyn std::any::Any>)
                    } else {
                        g.step_in::<Measurement>(Channel::Measurement).map(|p| Box::new(p) as Box<dyn std::any::Any>)
                    };
                    opened.wait();
                    port.map(|_| ())
                })
            })
            .collect();
        for (role, end) in ends.into_iter().enumerate() {
            let got = end.join().unwrap();
            assert!(got.is_ok(), "run {k}: end {role}: {got:?}");
        }
    }
}
