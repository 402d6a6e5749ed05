//! Exact timing (docs/ARCHITECTURE.md, the time model): the plant integrates
//! exactly to every sampling and actuation instant, whatever the substep.
//! On a rotor (constant inertia, no gravity, no friction) every recorded
//! state equals the closed form of the double integrator q̈ = τ/I with the
//! torque switching at the trace's own `t_actuate` instants.

mod common;

use common::{Trace, run_text};

/// The rotor of `configs/examples/rotor-timing.toml`, without its timing.
const ROTOR: &str = concat!(
    r#"
[run]
name = "rotor"
duration = 0.2
seed = 5

[timing]
period = "1ms"
substep = "1ms"
integrator = "rk4"

"#,
    include_str!("common/rotor.toml")
);

/// Inertia about the joint: Izz + m r² = 0.1 + 2·0.25².
const I: f64 = 0.1 + 2.0 * 0.0625;

fn run(text: &str, sets: &[&str]) -> Trace {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    run_text("rotor", text, &sets)
}

/// Checks every row's (q, q̇) at `t_sample` against the double integrator
/// started from row 0, with torque 0 until the first `t_actuate` and then
/// each row's `tau_act` from its `t_actuate` on (dropped rows excluded).
fn assert_closed_form(tr: &Trace, what: &str) {
    let (ts, q, qd) = (tr.col("t_sample"), tr.col("q1"), tr.col("qd1"));
    let (tau, ta, dropped) = (tr.col("tau_act1"), tr.col("t_actuate"), tr.col("dropped"));
    let switches: Vec<(f64, f64)> = (0..ts.len()).filter(|&k| dropped[k] == 0.0).map(|k| (ta[k], tau[k])).collect();
    assert!(switches.windows(2).all(|w| w[0].0 <= w[1].0), "{what}: actuations out of order");
    let (mut x, mut v, mut t) = (q[0], qd[0], ts[0]);
    let mut u = 0.0;
    let mut next = 0;
    for k in 0..ts.len() {
        // Integrate exactly from t to t_sample(k), switching the torque at each t_actuate.
        loop {
            while next < switches.len() && switches[next].0 <= t {
                u = switches[next].1;
                next += 1;
            }
            let end = if next < switches.len() { switches[next].0.min(ts[k]) } else { ts[k] };
            if end <= t {
                break;
            }
            let (a, dt) = (u / I, end - t);
            x += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            t = end;
        }
        assert!((q[k] - x).abs() < 1e-12, "{what}: step {k}: q = {} but the closed form gives {x} (Δ {:e})", q[k], q[k] - x);
        assert!((qd[k] - v).abs() < 1e-12, "{what}: step {k}: q̇ = {} but the closed form gives {v} (Δ {:e})", qd[k], qd[k] - v);
    }
}

#[test]
fn off_grid_latency_and_jitter_match_the_closed_form_at_every_step() {
    for sets in [
        &["timing.latency=0.3ms"][..],
        &["timing.latency=2.7ms"],
        &["timing.latency=16.62ms"],
        &["timing.jitter=0.4ms", "run.seed=11"],
        &["timing.jitter=0.4ms", "timing.latency=0.3ms", "run.seed=12"],
    ] {
        let what = sets.join(" ");
        let tr = run(ROTOR, sets);
        assert_closed_form(&tr, &what);
        let (t, ts, ta, lat) = (tr.col("t"), tr.col("t_sample"), tr.col("t_actuate"), tr.col("latency"));
        for k in 0..t.len() {
            assert!((t[k] - k as f64 * 1e-3).abs() < 1e-12, "{what}: t is the nominal instant kT");
            assert!((lat[k] - (ta[k] - ts[k])).abs() < 1e-12, "{what}: step {k}: latency column is not t_actuate − t_sample");
        }
        if let Some(l) = sets.iter().find_map(|s| s.strip_prefix("timing.latency=")) {
            let l: f64 = l.trim_end_matches("ms").parse::<f64>().unwrap() * 1e-3;
            assert!(lat.iter().all(|x| (x - l).abs() < 1e-12), "{what}: latency applied is not the one asked");
        }
        if sets.iter().any(|s| s.starts_with("timing.jitter")) {
            let j: Vec<f64> = (0..t.len()).map(|k| ts[k] - t[k]).collect();
            assert!(j.iter().all(|x| (-1e-12..0.0004).contains(x)), "{what}: jitter outside [0, 0.4 ms)");
            // Off the substep grid: not a multiple of 1 ms, nor of 0.1 ms.
            let off = j.iter().filter(|x| ((**x * 1e4).round() - *x * 1e4).abs() > 1e-3).count();
            assert!(off > j.len() / 2, "{what}: the jitter looks quantised ({off} of {} off the 0.1 ms grid)", j.len());
        }
    }
}

#[test]
fn latencies_within_one_substep_give_different_trajectories() {
    let a = run(ROTOR, &["timing.latency=0.3ms"]);
    let b = run(ROTOR, &["timing.latency=0.6ms"]);
    let (qa, qb) = (a.col("q1"), b.col("q1"));
    assert!(qa.iter().zip(&qb).any(|(x, y)| (x - y).abs() > 1e-9), "0.3 ms and 0.6 ms latency gave the same trajectory");
}

#[test]
fn the_result_does_not_depend_on_the_substep() {
    for sets in [&["timing.latency=2.7ms"][..], &["timing.jitter=0.4ms", "timing.latency=16.62ms", "run.seed=4"]] {
        let runs: Vec<Trace> = ["1ms", "0.1ms", "0.01ms"]
            .iter()
            .map(|h| {
                let sub = format!("timing.substep={h}");
                let mut all = sets.to_vec();
                all.push(&sub);
                run(ROTOR, &all)
            })
            .collect();
        for r in &runs[1..] {
            assert_eq!(r.cols, runs[0].cols);
            for (k, (x, y)) in runs[0].rows.iter().zip(&r.rows).enumerate() {
                for (c, (a, b)) in x.iter().zip(y).enumerate() {
                    let same = (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-12;
                    assert!(same, "{}: step {k} column {}: {a} vs {b}", sets.join(" "), runs[0].cols[c]);
                }
            }
        }
    }
}

#[test]
fn per_link_timing_adds_up_and_is_exact() {
    let tr = run(include_str!("../../configs/examples/rotor-timing.toml"), &["run.duration=0.2"]);
    assert_closed_form(&tr, "rotor-timing");
    let (ts, ta, lat) = (tr.col("t_sample"), tr.col("t_actuate"), tr.col("latency"));
    // 2.3 + 0.1 + 0.05 + 0.25 ms fixed, plus link jitter in [0, 0.02 + 0.1 ms), in order.
    for k in 0..ts.len() {
        assert!((2.7e-3 - 1e-12..2.82e-3).contains(&lat[k]), "step {k}: latency {} outside [2.7, 2.82) ms", lat[k]);
        assert!((ta[k] - ts[k] - lat[k]).abs() < 1e-12);
    }
    let distinct: std::collections::BTreeSet<i64> = lat.iter().map(|l| (l * 1e9).round() as i64).collect();
    assert!(distinct.len() > 50, "link jitter does not vary the latency ({} values)", distinct.len());
    // Without any link or jitter the sum is what is applied.
    let text = include_str!("../../configs/examples/rotor-timing.toml");
    let fixed = run(text, &["run.duration=0.05", "timing.jitter=0", "timing.link.observer.jitter=0", "timing.link.controller.jitter=0"]);
    assert!(fixed.col("latency").iter().all(|l| (l - 2.7e-3).abs() < 1e-12), "the link latencies do not add up to 2.7 ms");
}

#[test]
fn check_notes_what_cannot_be_exact() {
    let l = supervisor::scenario::load("rotor", ROTOR, &[]).unwrap();
    assert!(supervisor::timing::notes(&l.scenario, false).is_empty());
    assert!(supervisor::timing::notes(&l.scenario, true).is_empty(), "nothing to honour, nothing to note");
    let l = supervisor::scenario::load("rotor", ROTOR, &["timing.latency=1ms".into()]).unwrap();
    assert!(supervisor::timing::notes(&l.scenario, false).is_empty());
    assert!(supervisor::timing::notes(&l.scenario, true).iter().any(|n| n.contains("--realtime")));
    let sets = ["timing.jitter=0.2ms".to_string(), "observer.kind=levant".into()];
    let l = supervisor::scenario::load("rotor", ROTOR, &sets).unwrap();
    let notes = supervisor::timing::notes(&l.scenario, false);
    assert!(notes.iter().any(|n| n.contains("observer levant")), "{notes:?}");
    // A delay the plant's actuation queue cannot hold is refused, naming the field.
    let e = supervisor::scenario::load("rotor", ROTOR, &["timing.latency=70ms".into()]).unwrap_err();
    assert_eq!(e.error.path, "timing.latency", "{e}");
    let e = supervisor::scenario::load("rotor", ROTOR, &["timing.link.sensor.jitter=-1ms".into()]).unwrap_err();
    assert_eq!(e.error.path, "timing.link.sensor.jitter", "{e}");
}

/// A bias fault with onset and end off the grid.
const FAULT: &str = "\n[[fault]]\ntarget = \"actuator\"\nbias = 0.8\nstart = 0.5003\nend = 0.7517\n";
/// (bias, start, end) of [`FAULT`] (s): the documented switching instants.
const BIAS: (f64, f64, f64) = (0.8, 0.5003, 0.7517);
/// A disturbance step off the grid.
const STEP: &str = "\n[[disturbance.step]]\nvalue = [0.7]\nat = 0.3007\nuntil = 0.6111\n";
/// (value, at, until) of [`STEP`] (s).
const DIST: (f64, f64, f64) = (0.7, 0.3007, 0.6111);

/// The double integrator `I q̈ = τ(t) − D(t)` in closed form from row 0,
/// with `τ(t)` the trace's `tau_cmd` of the last actuation with
/// `t_actuate ≤ t` (0 before the first) plus `bias` on `[start, end)`, and
/// `D(t)` the disturbance step `value` on `[at, until)`: the input switches
/// at each `t_actuate` and at each documented fault and disturbance instant,
/// and is constant in between. Checks every row's (q, q̇) at `t_sample` and
/// that `tau_act` is the command through the fault at `t_actuate`.
fn assert_switched_closed_form(tr: &Trace, what: &str, bias: (f64, f64, f64), dist: (f64, f64, f64)) {
    let (ts, q, qd) = (tr.col("t_sample"), tr.col("q1"), tr.col("qd1"));
    let (cmd, act, ta, dropped) = (tr.col("tau_cmd1"), tr.col("tau_act1"), tr.col("t_actuate"), tr.col("dropped"));
    let on = |(v, a, b): (f64, f64, f64), t: f64| if a <= t && t < b { v } else { 0.0 };
    let acts: Vec<(f64, f64)> = (0..ts.len()).filter(|&k| dropped[k] == 0.0).map(|k| (ta[k], cmd[k])).collect();
    for &(t, c) in &acts {
        let want = c + on(bias, t);
        assert!((act.iter().zip(&ta).find(|(_, x)| **x == t).unwrap().0 - want).abs() < 1e-12, "{what}: tau_act at {t}");
    }
    let mut instants: Vec<f64> = acts.iter().map(|a| a.0).chain([bias.1, bias.2, dist.1, dist.2]).collect();
    instants.sort_by(f64::total_cmp);
    let input = |t: f64| {
        let c = acts.iter().rev().find(|a| a.0 <= t).map_or(0.0, |a| a.1 + on(bias, t));
        c - on(dist, t)
    };
    let (mut x, mut v, mut t) = (q[0], qd[0], ts[0]);
    let mut next = 0;
    for k in 0..ts.len() {
        while t < ts[k] {
            while next < instants.len() && instants[next] <= t {
                next += 1;
            }
            let end = instants.get(next).map_or(ts[k], |e| e.min(ts[k]));
            let (a, dt) = (input(t) / I, end - t);
            x += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            t = end;
        }
        assert!((q[k] - x).abs() < 1e-12, "{what}: step {k}: q = {} but the closed form gives {x} (Δ {:e})", q[k], q[k] - x);
        assert!((qd[k] - v).abs() < 1e-12, "{what}: step {k}: q̇ = {} but the closed form gives {v} (Δ {:e})", qd[k], qd[k] - v);
    }
}

const NONE: (f64, f64, f64) = (0.0, f64::INFINITY, f64::INFINITY);

#[test]
fn fault_onset_and_end_off_the_grid_are_exact_instants() {
    let text = format!("{ROTOR}{FAULT}");
    for sets in [
        &["run.duration=0.8"][..],
        &["run.duration=0.8", "timing.latency=2.7ms"],
        &["run.duration=0.8", "timing.jitter=0.4ms", "timing.latency=0.3ms", "run.seed=12"],
    ] {
        let what = sets.join(" ");
        let tr = run(&text, sets);
        assert_switched_closed_form(&tr, &what, BIAS, NONE);
        let fault = tr.col("fault");
        assert!(fault.iter().any(|f| *f != 0.0), "{what}: the fault never acted");
    }
}

#[test]
fn disturbance_steps_off_the_grid_are_exact_instants() {
    let text = format!("{ROTOR}{STEP}");
    let tr = run(&text, &["run.duration=0.8"]);
    assert_switched_closed_form(&tr, "disturbance step", NONE, DIST);
    let text = format!("{ROTOR}{STEP}{FAULT}");
    let tr = run(&text, &["run.duration=0.8", "timing.jitter=0.4ms", "run.seed=3"]);
    assert_switched_closed_form(&tr, "disturbance step and fault", BIAS, DIST);
}

#[test]
fn fault_and_disturbance_instants_do_not_depend_on_the_substep() {
    let text = format!("{ROTOR}{STEP}{FAULT}");
    let runs: Vec<Trace> = ["1ms", "0.1ms", "0.01ms"]
        .iter()
        .map(|h| run(&text, &["run.duration=0.8", "timing.latency=0.45ms", &format!("timing.substep={h}")]))
        .collect();
    for r in &runs[1..] {
        assert_eq!(r.cols, runs[0].cols);
        for (k, (x, y)) in runs[0].rows.iter().zip(&r.rows).enumerate() {
            for (c, (a, b)) in x.iter().zip(y).enumerate() {
                let same = (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-12;
                assert!(same, "step {k} column {}: {a} vs {b}", runs[0].cols[c]);
            }
        }
    }
}

#[test]
fn live_link_latency_beyond_the_actuation_queue_is_refused() {
    use supervisor::boundary::{Boundary, Sampler};
    use supervisor::faults::{FaultSpec, Target};
    use supervisor::live::{At, Live, LiveCommand, encode};
    use supervisor::units::Secs;
    // 1 ms period, 10 ms scheduled latency: 52 ms of room are left (62 periods).
    let mut b = Boundary::new(vec![], 10_000_000, Sampler::new(1_000_000, 0, 1), 1, 1, 7);
    let mut live = Live::default();
    let at = At { run: 7, step: 100, t: 100_000_000, period: 1_000_000, dof: 1, end: 10_000_000_000 };
    let inject = |latency: f64, jitter: Option<f64>| {
        encode(&LiveCommand::Inject(FaultSpec { latency: Some(Secs(latency)), jitter: jitter.map(Secs), ..FaultSpec::new(Target::Link) }))
    };
    let ans = live.handle(at, 7, &inject(0.053, None), &mut b);
    assert!(!ans.accepted && ans.text.starts_with("latency:") && ans.text.contains("62 periods"), "{}", ans.text);
    let ans = live.handle(at, 7, &inject(0.05, Some(0.003)), &mut b);
    assert!(!ans.accepted, "latency + jitter beyond the queue: {}", ans.text);
    let ans = live.handle(at, 7, &inject(0.05, None), &mut b);
    assert!(ans.accepted, "{}", ans.text);
    // The accepted one counts: another 3 ms would exceed the room.
    let ans = live.handle(at, 7, &inject(0.003, None), &mut b);
    assert!(!ans.accepted, "{}", ans.text);
    assert_eq!(b.max_delay(), 60_000_000);
}

#[test]
fn check_notes_more_fault_instants_than_an_actuation_carries() {
    let mut text = ROTOR.to_string();
    for (i, start) in [0.1001, 0.1002, 0.1003].iter().enumerate() {
        text += &format!("\n[[fault]]\ntarget = \"actuator\"\nbias = {}\nstart = {start}\nend = {}\n", i + 1, start + 0.0005);
    }
    let l = supervisor::scenario::load("rotor", &text, &[]).unwrap();
    let notes = supervisor::timing::notes(&l.scenario, false);
    assert!(notes.iter().any(|n| n.contains("more than 4 actuator fault onsets")), "{notes:?}");
    let l = supervisor::scenario::load("rotor", &format!("{ROTOR}{FAULT}"), &[]).unwrap();
    assert!(supervisor::timing::notes(&l.scenario, false).is_empty(), "two instants 0.25 s apart need no note");
}
