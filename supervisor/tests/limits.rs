//! A URDF's position and velocity limits as the safety limits: a reference
//! that leaves the first joint's range (and its speed limit) of
//! supervisor/tests/common/limited-arm.urdf sets the `safety` bits exactly
//! on the steps where the traced true state is beyond a limit (recomputed
//! from the trace), counts them in the summary, and the policy acts:
//! saturate only records, safe torque off zeroes the torque from the first
//! such step, abort stops there. A scenario's own limits override the URDF's.

mod common;

use plant::PerJoint;
use std::path::Path;

use supervisor::run::run_to_memory;
use supervisor::safety::flag;
use supervisor::scenario::load;

fn scenario() -> (String, String) {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/common/limited-arm.urdf");
    let text = format!(
        "[run]\nname = \"limits\"\nduration = 2.0\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\
         [robot]\nurdf = \"{}\"\n[reference]\nkind = \"sine\"\namplitude = [0.5, 0.1]\nomega = [2.0, 1.0]\n\
         [controller]\nkind = \"ctc\"\n[metrics]\nwindow_start = 0.0\n",
        urdf.display()
    );
    ("limits.toml".into(), text)
}

/// The bits the limits of limited-arm.urdf give each row of `t`.
fn expected(t: &common::Trace) -> Vec<u32> {
    let (q1, qd1, qd2) = (t.col("q1"), t.col("qd1"), t.col("qd2"));
    (0..q1.len())
        .map(|k| {
            let pos = if !(-0.3..=0.35).contains(&q1[k]) { flag::POSITION } else { 0 };
            let vel = if qd1[k].abs() > 0.8 || qd2[k].abs() > 3.0 { flag::VELOCITY } else { 0 };
            pos | vel
        })
        .collect()
}

#[test]
fn the_urdf_position_and_velocity_limits_are_the_safety_limits_unless_the_scenario_sets_its_own() {
    let (src, text) = scenario();
    let l = load(&src, &text, &[]).unwrap_or_else(|e| panic!("{e}"));
    let inf = f64::INFINITY;
    assert_eq!(l.scenario.safety.position_limit, [[-0.3, 0.35], [-inf, inf]]);
    assert_eq!(l.scenario.safety.velocity_limit, [0.8, 3.0]);
    assert_eq!(l.scenario.safety.torque_limit, PerJoint::from([50.0, 20.0]));
    // config.toml shows them and loads back to the same limits.
    let again = load("<resolved>", &supervisor::run::resolved_toml(&l.scenario), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.scenario.safety, l.scenario.safety);
    let own = load(&src, &text, &["safety.position_limit=[[-1, 1], [-2, 2]]".into(), "safety.velocity_limit=[5, 6]".into()]).unwrap();
    assert_eq!(own.scenario.safety.position_limit, [[-1.0, 1.0], [-2.0, 2.0]]);
    assert_eq!(own.scenario.safety.velocity_limit, [5.0, 6.0]);
    for (set, what) in [
        ("safety.position_limit=[[1, -1], [-2, 2]]", "not a range"),
        ("safety.position_limit=[[-1, 1]]", "has 1 pairs but the robot has 2 joints"),
        ("safety.velocity_limit=[0, 1]", "must be > 0"),
    ] {
        let e = load(&src, &text, &[set.into()]).err().unwrap_or_else(|| panic!("{set} accepted")).to_string();
        assert!(e.contains(what), "{set}: {e}");
    }
}

#[test]
fn under_saturate_a_state_beyond_its_limits_is_flagged_and_counted_and_nothing_else_changes() {
    let (src, text) = scenario();
    let t = common::run_text(&src, &text, &[]);
    let want = expected(&t);
    let safety = t.col("safety");
    let pos = want.iter().filter(|b| *b & flag::POSITION != 0).count() as u64;
    let vel = want.iter().filter(|b| *b & flag::VELOCITY != 0).count() as u64;
    // The reference reaches 0.5 rad at 1 rad/s on joint 1: well past both.
    assert!(pos > 200 && vel > 200, "position {pos}, velocity {vel} steps beyond");
    for (k, (s, w)) in safety.iter().zip(&want).enumerate() {
        assert_eq!(*s as u32 & (flag::POSITION | flag::VELOCITY), *w, "row {k}");
    }
    let f = run_to_memory(&load(&src, &text, &[]).unwrap(), "limits").unwrap();
    assert_eq!((f.safety.position_steps, f.safety.velocity_steps), (pos, vel));
    // The motion is the one without state limits: saturate only records.
    let free = common::run_text(
        &src,
        &text,
        &["safety.position_limit=[[-inf, inf], [-inf, inf]]".into(), "safety.velocity_limit=[inf, inf]".into()],
    );
    assert!(free.col("safety").iter().all(|s| *s as u32 & (flag::POSITION | flag::VELOCITY) == 0));
    for c in ["q1", "q2", "tau_act1", "tau_act2"] {
        assert_eq!(t.col(c), free.col(c), "{c}");
    }
}

#[test]
fn safe_torque_off_latches_at_the_first_state_beyond_a_limit_and_abort_stops_there() {
    let (src, text) = scenario();
    let t = common::run_text(&src, &text, &["safety.policy=\"safe_torque_off\"".into()]);
    let first = expected(&t).iter().position(|b| *b != 0).expect("a limit is hit");
    assert!(first > 0, "the initial state is inside the limits");
    let safety = t.col("safety");
    for k in 0..t.rows.len() {
        let off = safety[k] as u32 & flag::TORQUE_OFF != 0;
        assert_eq!(off, k >= first, "row {k}");
        if k >= first {
            assert_eq!((t.col("tau_act1")[k], t.col("tau_act2")[k]), (0.0, 0.0), "row {k}");
        }
    }
    let (f, a) = common::run_any(&src, &text, &["safety.policy=\"abort\"".into()]);
    assert_eq!(f.outcome.status, supervisor::engine::Status::Aborted);
    let why = f.outcome.reason.unwrap();
    assert!(why.contains(&format!("at step {first} (safety policy: abort)")) && why.contains("joint 1"), "{why}");
    assert_eq!(a.rows.len(), first, "rows before the abort");
    assert_eq!(f.safety.first, Some(first as u64));
}
