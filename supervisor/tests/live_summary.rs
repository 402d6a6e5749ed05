//! Live commands as summary.json records them: structured JSON (not a Rust
//! Debug string), and times in messages at the step's resolution.

use supervisor::boundary::{Boundary, Sampler};
use supervisor::faults::{FaultSpec, Target};
use supervisor::live::{At, Live, LiveCommand, encode};

const RUN: u64 = 0xfeed;
const PERIOD: i64 = 1_000_000;

fn at(k: u64) -> At {
    At { run: RUN, step: k, t: k as i64 * PERIOD, period: PERIOD, dof: 3, end: 1 << 50 }
}

#[test]
fn live_commands_are_json_objects_and_times_read_as_the_step_grid() {
    // The trace's t = k × 1e-9 reads 88.46300000000001 here: the messages must not.
    assert_eq!(format!("{}", bus::secs(88_463_000_000)), "88.46300000000001");
    let mut b = Boundary::new(Vec::new(), 0, Sampler::new(PERIOD, 0, 1), 1, 3, RUN);
    let mut live = Live::default();
    let k = 88_463;
    let pause = live.handle(at(k), RUN, &encode(&LiveCommand::Pause), &mut b);
    assert_eq!(pause.text, "paused before step 88463 (t = 88.463 s)");
    let fault = FaultSpec { joint: Some(2), loss: Some(0.4), ramp: Some(5.0), ..FaultSpec::new(Target::Actuator) };
    let inject = live.handle(at(k), RUN, &encode(&LiveCommand::Inject(fault.clone())), &mut b);
    assert_eq!(inject.text, "fault 1 takes effect at step 88463 (t = 88.463 s)");
    live.handle(at(k), RUN, &encode(&LiveCommand::Clear { target: Some(Target::Link), joint: None }), &mut b);
    live.handle(at(k), RUN, b"\xff\xff", &mut b);

    let json = serde_json::to_value(&live.events).unwrap();
    assert_eq!(json[0]["command"], serde_json::json!({ "kind": "pause" }));
    assert_eq!(json[1]["command"], serde_json::json!({ "kind": "inject", "target": "actuator", "joint": 2, "ramp": 5.0, "loss": 0.4 }));
    assert_eq!(json[1]["applied_t"].to_string(), "88.463");
    assert_eq!(json[2]["command"], serde_json::json!({ "kind": "clear", "target": "link" }));
    assert_eq!(json[3]["command"], serde_json::Value::Null, "an undecodable request has no command");
    // And back: summary.json reads again into the same commands.
    let back: Vec<supervisor::live::LiveEvent> = serde_json::from_value(json).unwrap();
    assert_eq!(back[1].command, Some(LiveCommand::Inject(fault)));
    assert_eq!(back[2].command, Some(LiveCommand::Clear { target: Some(Target::Link), joint: None }));
}

/// A status query (`cosim fault --status`, `cosim watch`'s polls) is
/// answered but not recorded: summary.json and the MCAP `/events` hold
/// only the commands that act on the run.
#[test]
fn a_status_query_is_answered_and_not_recorded() {
    let mut b = Boundary::new(Vec::new(), 0, Sampler::new(PERIOD, 0, 1), 1, 3, RUN);
    let mut live = Live::default();
    for k in [10, 20, 30] {
        let ans = live.handle(at(k), RUN, &encode(&LiveCommand::Status), &mut b);
        assert!(ans.accepted && ans.text.starts_with(&format!("running at step {k}")), "{}", ans.text);
    }
    assert!(live.events.is_empty(), "status polls recorded: {:?}", live.events);
    live.handle(at(40), RUN, &encode(&LiveCommand::Pause), &mut b);
    live.handle(at(40), RUN, &encode(&LiveCommand::Status), &mut b);
    assert_eq!(live.events.len(), 1);
    assert_eq!(live.events[0].command, Some(LiveCommand::Pause));
}

/// The status names each active fault's start and end (or that it has none).
#[test]
fn the_status_gives_each_active_faults_start_and_end() {
    let mut b = Boundary::new(Vec::new(), 0, Sampler::new(PERIOD, 0, 1), 1, 3, RUN);
    let mut live = Live::default();
    let ending = FaultSpec { joint: Some(2), loss: Some(0.4), start: Some(0.5), end: Some(2.25), ..FaultSpec::new(Target::Actuator) };
    let lasting = FaultSpec { joint: Some(1), bias: Some(3.0), ..FaultSpec::new(Target::Actuator) };
    for f in [ending, lasting] {
        assert!(live.handle(at(500), RUN, &encode(&LiveCommand::Inject(f)), &mut b).accepted);
    }
    let ans = live.handle(at(1000), RUN, &encode(&LiveCommand::Status), &mut b);
    assert_eq!(
        ans.text,
        "running at step 1000 (t = 1 s); active faults: 1 (actuator joint 2 loss=0.4, from 0.5 s, until 2.25 s); \
         2 (actuator joint 1 bias=3, from 0.5 s, no end)"
    );
}
