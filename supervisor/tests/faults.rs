//! Faults and timing effects at the boundary, checked sample by sample.

mod common;

use common::{Trace, run_text};

fn run(text: &str, sets: &[&str]) -> Trace {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    run_text("test", text, &sets)
}

const PUMA: &str = include_str!("../../configs/examples/puma560-ctc.toml");

fn with_fault(fault: &str) -> String {
    format!("{PUMA}\n[[fault]]\n{fault}\n")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn actuator_faults_transform_the_torque_exactly() {
    #[allow(clippy::type_complexity)]
    let cases: [(&str, Box<dyn Fn(f64, f64) -> f64>); 6] = [
        ("target = \"actuator\"\njoint = 2\nstart = 0.5\nloss = 0.3", Box::new(|_, tau| 0.7 * tau)),
        (
            "target = \"actuator\"\njoint = 2\nstart = 0.5\nbias = 5.0\nbias_amplitude = 2.0\nbias_omega = 3.0",
            Box::new(|t, tau| tau + 5.0 + 2.0 * (3.0 * t).sin()),
        ),
        ("target = \"actuator\"\njoint = 2\nstart = 0.5\nstuck = 7.5", Box::new(|_, _| 7.5)),
        ("target = \"actuator\"\njoint = 2\nstart = 0.5\ntotal = true", Box::new(|_, _| 0.0)),
        ("target = \"actuator\"\njoint = 2\nstart = 0.5\nsaturation = 20.0", Box::new(|_, tau: f64| tau.clamp(-20.0, 20.0))),
        (
            "target = \"actuator\"\njoint = 2\nstart = 0.5\nramp = 8.0\nloss = 0.5",
            Box::new(|t, tau| tau * (1.0 - 0.5 * (1.0 - (-8.0 * (t - 0.5)).exp()))),
        ),
    ];
    for (fault, f) in cases {
        let tr = run(&with_fault(&format!("{fault}\nend = 1.5")), &["run.duration=2"]);
        let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd2"), tr.col("tau_act2"));
        let (cmd1, act1) = (tr.col("tau_cmd1"), tr.col("tau_act1"));
        let flag = tr.col("fault");
        for k in 0..t.len() {
            let active = t[k] >= 0.5 && t[k] < 1.5;
            let want = if active { f(t[k], cmd[k]) } else { cmd[k] };
            assert!(close(act[k], want), "{fault}\nt = {}: applied {} want {}", t[k], act[k], want);
            assert!(close(act1[k], cmd1[k]), "{fault}: joint 1 was touched");
            assert_eq!(flag[k] as u64 & 1, active as u64, "{fault}: fault column at t = {}", t[k]);
        }
    }
}

/// A deadband zeroes the commands smaller than its width and passes the
/// rest (d is the median command of the unfaulted run, so both occur).
#[test]
fn an_actuator_deadband_zeroes_exactly_the_small_commands() {
    let window = |tr: &Trace| -> Vec<(f64, f64, f64)> {
        let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd2"), tr.col("tau_act2"));
        (0..t.len()).filter(|&k| t[k] >= 0.5 && t[k] < 1.5).map(|k| (t[k], cmd[k], act[k])).collect()
    };
    let mut nominal: Vec<f64> = window(&run(PUMA, &["run.duration=2"])).iter().map(|s| s.1.abs()).collect();
    nominal.sort_by(f64::total_cmp);
    let d = nominal[nominal.len() / 2];
    assert!(d > 0.0);
    let fault = format!("target = \"actuator\"\njoint = 2\nstart = 0.5\nend = 1.5\ndeadband = {d}");
    let tr = run(&with_fault(&fault), &["run.duration=2"]);
    let (mut zeroed, mut passed) = (0, 0);
    for (t, cmd, act) in window(&tr) {
        let want = if cmd.abs() < d { 0.0 } else { cmd };
        assert_eq!(act.to_bits(), want.to_bits(), "t = {t}: command {cmd}, applied {act}, deadband {d}");
        if cmd.abs() < d { zeroed += 1 } else { passed += 1 }
    }
    assert!(zeroed > 10 && passed > 10, "the window must hold commands on both sides of d: {zeroed} zeroed, {passed} passed");
    let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd2"), tr.col("tau_act2"));
    for k in (0..t.len()).filter(|&k| t[k] < 0.5 || t[k] >= 1.5) {
        assert_eq!(act[k], cmd[k], "t = {}: the deadband acts outside [start, end)", t[k]);
    }
}

#[test]
fn sensor_faults_transform_the_measurement_exactly() {
    let base = "target = \"sensor\"\njoint = 1\nstart = 0.2\nend = 0.8";
    // Bias and quantisation: exact.
    let tr = run(&with_fault(&format!("{base}\nbias = 0.01")), &["run.duration=1"]);
    let (t, q, qh) = (tr.col("t"), tr.col("q1"), tr.col("qhat1"));
    for k in 0..t.len() {
        let want = if (0.2..0.8).contains(&t[k]) { q[k] + 0.01 } else { q[k] };
        assert!(close(qh[k], want), "bias at t = {}", t[k]);
    }
    let tr = run(&with_fault(&format!("{base}\nquantization = 0.001")), &["run.duration=1"]);
    let (t, q, qh) = (tr.col("t"), tr.col("q1"), tr.col("qhat1"));
    for k in 0..t.len() {
        let want = if (0.2..0.8).contains(&t[k]) { (q[k] / 0.001).round() * 0.001 } else { q[k] };
        assert!(close(qh[k], want), "quantisation at t = {}", t[k]);
    }
    // Noise: seeded (the same run twice is identical) with the stated σ.
    let a = run(&with_fault(&format!("{base}\nnoise_std = 0.002")), &["run.duration=1"]);
    let b = run(&with_fault(&format!("{base}\nnoise_std = 0.002")), &["run.duration=1"]);
    assert_eq!(a.rows, b.rows, "noise is not reproducible");
    let (t, q, qh) = (a.col("t"), a.col("q1"), a.col("qhat1"));
    let d: Vec<f64> = (0..t.len()).filter(|&k| (0.2..0.8).contains(&t[k])).map(|k| qh[k] - q[k]).collect();
    let sd = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    assert!((sd - 0.002).abs() < 0.0003, "noise σ measured {sd}");
    // Dropout with probability 1: the sample before the fault is held.
    let tr = run(&with_fault(&format!("{base}\ndropout = 1.0")), &["run.duration=1"]);
    let (t, qh) = (tr.col("t"), tr.col("qhat1"));
    let held = qh[(0..t.len()).rev().find(|&k| t[k] < 0.2).unwrap()];
    for k in 0..t.len() {
        if (0.2..0.8).contains(&t[k]) {
            assert_eq!(qh[k], held, "dropout must hold the last sample at t = {}", t[k]);
        }
    }
}

/// A single link rotating about a vertical axis: M = I constant, no gravity,
/// no Coriolis, so RK4 is exact for a torque held over each substep.
const ROTOR: &str = concat!(
    r#"
[run]
name = "rotor"
duration = 0.2

[timing]
period = "1ms"
substep = "0.1ms"
integrator = "rk4"

"#,
    include_str!("common/rotor.toml")
);

/// Inertia about the joint: Izz + m r² = 0.1 + 2·0.25².
const I_ROTOR: f64 = 0.1 + 2.0 * 0.0625;

#[test]
fn latency_shifts_the_applied_torque_by_exactly_l() {
    for (latency, whole) in [(0.0003, 0u64), (0.0025, 2)] {
        let tr = run(ROTOR, &[&format!("timing.latency={latency}")]);
        let (qd, act, lat) = (tr.col("qd1"), tr.col("tau_act1"), tr.col("latency"));
        let frac = latency - whole as f64 * 0.001;
        for k in 0..qd.len() {
            assert!(close(lat[k], latency), "latency column {} at step {k}", lat[k]);
        }
        // Over [t_k, t_k+1): torque of step k−whole−1 until t_k + frac, then of step k−whole.
        for k in (whole as usize + 1)..qd.len() - 1 {
            let old = act[k - whole as usize - 1];
            let new = act[k - whole as usize];
            let dv = (old * frac + new * (0.001 - frac)) / I_ROTOR;
            assert!((qd[k + 1] - qd[k] - dv).abs() < 1e-12, "L = {latency}: step {k}: Δq̇ {} want {}", qd[k + 1] - qd[k], dv);
        }
    }
}

#[test]
fn jitter_samples_follow_the_seeded_sequence() {
    let tr = run(ROTOR, &["timing.jitter=0.0004", "run.seed=11"]);
    let t = tr.col("t_sample");
    let mut s = supervisor::boundary::Sampler::new(1_000_000, 400_000, 11);
    for (k, tk) in t.iter().enumerate() {
        let want = bus::secs(s.instant(k as u64));
        assert!(close(*tk, want), "step {k}: sampled at {tk}, sequence says {want}");
        let j = tk - k as f64 * 0.001;
        assert!((-1e-12..0.0004).contains(&j), "jitter {j} outside [0, 0.4 ms)");
    }
}

#[test]
fn dropped_commands_hold_the_last_torque_and_link_jitter_varies_the_latency() {
    // Every command dropped from 0.1 s to 0.15 s: the plant holds the last one.
    let text = format!("{ROTOR}\n[[fault]]\ntarget = \"link\"\nstart = 0.1\nend = 0.15\ndrop = 1.0\n");
    let tr = run(&text, &[]);
    let (t, qd, act, dropped) = (tr.col("t"), tr.col("qd1"), tr.col("tau_act1"), tr.col("dropped"));
    let last = (0..t.len()).rev().find(|&k| t[k] < 0.1).unwrap();
    for k in 0..t.len() - 1 {
        let active = (0.1..0.15).contains(&t[k]);
        assert_eq!(dropped[k], active as u8 as f64, "dropped column at t = {}", t[k]);
        if active {
            assert_eq!(act[k], act[last], "t = {}: tau_act must be the torque the plant kept", t[k]);
            let dv = act[last] * 0.001 / I_ROTOR;
            assert!((qd[k + 1] - qd[k] - dv).abs() < 1e-12, "t = {}: the held torque is not the last one", t[k]);
        }
    }
    // Link jitter: a seeded extra latency in [0, 0.5 ms).
    let text = format!("{ROTOR}\n[[fault]]\ntarget = \"link\"\njitter = \"0.5ms\"\n");
    let a = run(&text, &[]);
    let lat = a.col("latency");
    assert!(lat.iter().all(|l| (0.0..0.0005).contains(l)), "latency outside [0, 0.5 ms)");
    let distinct: std::collections::BTreeSet<u64> = lat.iter().map(|l| (l * 1e9) as u64).collect();
    assert!(distinct.len() > 50, "link jitter does not vary ({} values)", distinct.len());
    assert_eq!(a.rows, run(&text, &[]).rows, "link jitter is not reproducible");
}

fn rotor_with(extra: &str) -> String {
    format!("{ROTOR}\n{extra}\n")
}

fn actuator(joint: &str, body: &str) -> String {
    format!("[[fault]]\ntarget = \"actuator\"\n{joint}{body}\n")
}

#[test]
fn the_drive_limit_acts_on_the_torque_after_the_faults() {
    // Saturate: τa = clamp(τ − 5, ±10) at every step; flag 1 exactly where it clipped.
    let text = rotor_with(&format!("[safety]\ntorque_limit = [10]\npolicy = \"saturate\"\n{}", actuator("", "bias = -5.0")));
    let tr = run(&text, &[]);
    let (cmd, act, flag) = (tr.col("tau_cmd1"), tr.col("tau_act1"), tr.col("safety"));
    let mut clipped = 0;
    for k in 0..cmd.len() {
        let faulted = cmd[k] + -5.0;
        assert_eq!(act[k], faulted.clamp(-10.0, 10.0), "step {k}");
        assert!(act[k].abs() <= 10.0, "step {k}: applied {} beyond the limit", act[k]);
        assert_eq!(flag[k] == 1.0, faulted.abs() > 10.0, "step {k}: safety flag {}", flag[k]);
        clipped += (faulted.abs() > 10.0) as usize;
    }
    assert!(clipped > 0, "the scenario never reaches the limit");
    // Safe torque off: a stuck torque beyond the limit switches the drive off at step 0.
    let text = rotor_with(&format!("[safety]\ntorque_limit = [3]\npolicy = \"safe_torque_off\"\n{}", actuator("", "stuck = 5.0")));
    let tr = run(&text, &[]);
    assert!(tr.col("tau_act1").iter().all(|v| *v == 0.0), "torque off must apply 0");
    assert!(tr.col("safety").iter().all(|v| *v == 2.0), "torque off latched from step 0");
    // A stuck torque within the limit is applied although the command exceeds it.
    let text = rotor_with(&format!("[safety]\ntorque_limit = [3]\npolicy = \"safe_torque_off\"\n{}", actuator("", "stuck = 1.0")));
    let tr = run(&text, &[]);
    assert!(tr.col("tau_cmd1").iter().any(|v| v.abs() > 3.0), "the command should exceed the limit");
    assert!(tr.col("tau_act1").iter().all(|v| *v == 1.0) && tr.col("safety").iter().all(|v| *v == 0.0));
    // Abort is decided on the applied torque: a 0.9 loss keeps it within the limit…
    let lim = "[safety]\ntorque_limit = [10]\npolicy = \"abort\"\n";
    let free = run(&rotor_with(&actuator("", "bias = -5.0")), &[]);
    let (f, _) = common::run_any("t", &rotor_with(&format!("{lim}{}", actuator("", "loss = 0.9"))), &[]);
    assert_eq!(f.outcome.status, supervisor::engine::Status::Ok, "{:?}", f.outcome.reason);
    // …and a −5 bias aborts at the first step whose applied torque is beyond it.
    let first = free.col("tau_act1").iter().position(|v| v.abs() > 10.0).expect("the bias pushes past the limit");
    let (f, tr) = common::run_any("t", &rotor_with(&format!("{lim}{}", actuator("", "bias = -5.0"))), &[]);
    assert_eq!(f.outcome.status, supervisor::engine::Status::Aborted);
    assert_eq!(tr.rows.len(), first, "abort at step {first}: {:?}", f.outcome.reason);
    assert_eq!(f.safety.first, Some(first as u64));
}

/// The documented composition of the actuator faults of one joint.
#[derive(Clone, Copy)]
enum Kind {
    Loss(f64),
    Bias(f64, f64, f64),
    Saturation(f64),
    Stuck(f64),
    Total,
}

impl Kind {
    fn toml(&self) -> String {
        match self {
            Kind::Loss(l) => format!("loss = {l}"),
            Kind::Bias(b, a, w) => format!("bias = {b}\nbias_amplitude = {a}\nbias_omega = {w}"),
            Kind::Saturation(s) => format!("saturation = {s}"),
            Kind::Stuck(s) => format!("stuck = {s}"),
            Kind::Total => "total = true".into(),
        }
    }
}

/// τa = fixed if stuck/total, else clamp(τ·Π(1 − loss), ±min sat) + Σ f(t).
fn compose(kinds: &[Kind], t: f64, tau: f64) -> f64 {
    let (mut gain, mut lim, mut add, mut fixed) = (1.0, f64::INFINITY, 0.0, None);
    for k in kinds {
        match *k {
            Kind::Loss(l) => gain *= 1.0 - l,
            Kind::Bias(b, a, w) => add += b + a * (w * t).sin(),
            Kind::Saturation(s) => lim = f64::min(lim, s),
            Kind::Stuck(s) => fixed = Some(s),
            Kind::Total => fixed = Some(0.0),
        }
    }
    fixed.unwrap_or((tau * gain).clamp(-lim, lim) + add)
}

#[test]
fn two_faults_on_a_joint_compose_in_one_order_whatever_the_file_order() {
    let kinds = [Kind::Loss(0.5), Kind::Bias(1.0, 0.5, 4.0), Kind::Saturation(3.0), Kind::Stuck(2.0), Kind::Total, Kind::Loss(0.2)];
    for i in 0..kinds.len() {
        for j in i + 1..kinds.len() {
            let (a, b) = (kinds[i], kinds[j]);
            if matches!((a, b), (Kind::Stuck(_), Kind::Total)) {
                continue; // refused: they contradict each other
            }
            let mut traces = Vec::new();
            for (x, y) in [(a, b), (b, a)] {
                let text = rotor_with(&format!(
                    "{}{}",
                    actuator("joint = 1\n", &format!("start = 0.05\n{}", x.toml())),
                    actuator("", &format!("start = 0.05\n{}", y.toml()))
                ));
                let tr = run(&text, &[]);
                let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd1"), tr.col("tau_act1"));
                for k in 0..t.len() {
                    let want = if t[k] >= 0.05 { compose(&[x, y], t[k], cmd[k]) } else { cmd[k] };
                    assert!(close(act[k], want), "{} then {}: t = {}: applied {} want {want}", x.toml(), y.toml(), t[k], act[k]);
                }
                traces.push(tr.rows);
            }
            assert_eq!(traces[0], traces[1], "{} and {}: the file order changed the trace", a.toml(), b.toml());
        }
    }
}

#[test]
fn a_ramp_starting_on_a_step_keeps_its_saturation_quantisation_and_dropout() {
    // Saturation with a ramp that starts exactly on step 500 clips from step 500 on.
    let tr = run(&with_fault("target = \"actuator\"\njoint = 2\nstart = 0.5\nramp = 5.0\nsaturation = 0.05"), &["run.duration=0.6"]);
    let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd2"), tr.col("tau_act2"));
    let k500 = t.iter().position(|x| *x == 0.5).expect("a step at 0.5 s");
    for k in 0..t.len() {
        let want = if k >= k500 { cmd[k].clamp(-0.05, 0.05) } else { cmd[k] };
        assert_eq!(act[k], want, "t = {}", t[k]);
    }
    assert!(cmd[k500].abs() > 0.05, "the command at 0.5 s should be beyond the saturation");
    // A ramped loss with saturation: the ramp scales the loss only.
    let tr =
        run(&with_fault("target = \"actuator\"\njoint = 2\nstart = 0.5\nramp = 5.0\nloss = 0.5\nsaturation = 0.05"), &["run.duration=0.6"]);
    let (t, cmd, act) = (tr.col("t"), tr.col("tau_cmd2"), tr.col("tau_act2"));
    for k in k500..t.len() {
        let beta = 1.0 - (-5.0 * (t[k] - 0.5)).exp();
        assert!(close(act[k], (cmd[k] * (1.0 - beta * 0.5)).clamp(-0.05, 0.05)), "t = {}", t[k]);
    }
    // Sensor quantisation and dropout act at the ramp's first step too.
    let base = "target = \"sensor\"\njoint = 1\nstart = 0.5\nramp = 5.0\nnoise_std = 0.001";
    let tr = run(&with_fault(&format!("{base}\nquantization = 0.01")), &["run.duration=0.6"]);
    let qh = tr.col("qhat1");
    assert_eq!(qh[k500], (tr.col("q1")[k500] / 0.01).round() * 0.01, "quantised at the ramp's start");
    let tr = run(&with_fault(&format!("{base}\ndropout = 1.0")), &["run.duration=0.6"]);
    let qh = tr.col("qhat1");
    assert_eq!(qh[k500], qh[k500 - 1], "dropped (held) at the ramp's start");
}

#[test]
fn contradictory_fault_entries_are_refused_with_the_field_named() {
    for (fault, field) in [
        ("stuck = 1.0\nbias = 2.0", "fault.1.bias"),
        ("stuck = 1.0\nloss = 0.5", "fault.1.loss"),
        ("total = true\nloss = 0.3\nbias = 2.0", "fault.1.loss"),
        ("stuck = 1.0\nsaturation = 2.0", "fault.1.saturation"),
    ] {
        let text = rotor_with(&actuator("", fault));
        let err = supervisor::scenario::load("t", &text, &[]).err().unwrap_or_else(|| panic!("{fault}: accepted"));
        assert!(err.to_string().contains(field), "{fault}: {err}");
    }
}

#[test]
fn a_live_clear_on_a_joint_ends_every_fault_acting_on_it() {
    use supervisor::boundary::{Boundary, Sampler};
    use supervisor::faults::{FaultSpec, Target};
    use supervisor::live::{At, Live, LiveCommand, encode};
    let mut all = FaultSpec::new(Target::Actuator);
    all.loss = Some(0.5);
    let mut future = FaultSpec::new(Target::Actuator);
    future.joint = Some(1);
    future.start = Some(2.0);
    future.bias = Some(3.0);
    let mut b = Boundary::new(vec![all, future], 0, Sampler::new(1_000_000, 0, 1), 1, 2, 7);
    let mut live = Live::default();
    let at = At { run: 7, step: 1000, t: 1_000_000_000, period: 1_000_000, dof: 2, end: 10_000_000_000 };
    let clear = encode(&LiveCommand::Clear { target: None, joint: Some(1) });
    let ans = live.handle(at, 7, &clear, &mut b);
    assert!(ans.accepted, "{}", ans.text);
    let mut tau = [0.0; bus::MAX_DOF];
    for t in [0.5, 1.0, 1.5, 2.5] {
        tau[..2].copy_from_slice(&[4.0, 4.0]);
        b.drive(bus::from_secs(t), &mut tau);
        let j1 = if t < 1.0 { 2.0 } else { 4.0 };
        assert_eq!(tau[..2], [j1, 2.0], "t = {t}: joint 1 cleared at 1 s, joint 2 still at half effectiveness");
    }
    assert_eq!(b.flags(2.5), 1, "fault 1 still acts (on joint 2); fault 2 was removed");
    assert!(b.removed(1) && !b.removed(0));
    assert_eq!(b.cleared_joints(0), vec![(1, 1.0)]);
    assert_eq!(b.faults()[0].end, None);
    let msg = &live.events[0].message;
    assert!(msg.contains("fault 1 no longer acts on joint 1") && msg.contains("fault 2 removed"), "{msg}");
    // Clearing the other joint ends it.
    let ans =
        live.handle(At { step: 1500, t: 1_500_000_000, ..at }, 7, &encode(&LiveCommand::Clear { target: None, joint: Some(2) }), &mut b);
    assert!(ans.accepted && ans.text.contains("fault 1 ended"), "{}", ans.text);
    assert_eq!(b.faults()[0].end, Some(1.5));
    assert_eq!(b.flags(1.6), 0);
}

#[test]
fn faults_csv_ends_an_all_joints_fault_when_its_last_joint_is_cleared_and_lists_a_removed_one_empty() {
    use supervisor::boundary::{Boundary, Sampler};
    use supervisor::fault_log::FaultLog;
    use supervisor::faults::{FaultSpec, Target};
    use supervisor::live::{At, Live, LiveCommand, encode};
    let mut all = FaultSpec::new(Target::Actuator);
    all.loss = Some(0.5);
    all.start = Some(0.0105);
    let mut future = FaultSpec::new(Target::Actuator);
    future.joint = Some(1);
    future.start = Some(2.0);
    future.bias = Some(3.0);
    let mut b = Boundary::new(vec![all, future], 0, Sampler::new(1_000_000, 0, 1), 1, 2, 7);
    let mut log = FaultLog::new(2);
    let mut live = Live::default();
    for k in 0..=2000u64 {
        if k == 1000 || k == 1500 {
            let at = At { run: 7, step: k, t: k as i64 * 1_000_000, period: 1_000_000, dof: 2, end: 10_000_000_000 };
            let joint = if k == 1000 { 1 } else { 2 };
            assert!(live.handle(at, 7, &encode(&LiveCommand::Clear { target: None, joint: Some(joint) }), &mut b).accepted);
        }
        log.observe(&b, k, k as f64 * 1e-3);
    }
    // Fault 1 acts from step 11 (t = 0.011 ≥ 0.0105) until its second
    // joint is cleared at step 1500; fault 2 was removed before it started.
    assert_eq!(log.csv(&b), "fault,target,joint,kind,step_on,step_off\n1,actuator,all,loss,11,1500\n2,actuator,1,bias,,\n");
}
