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
const ROTOR: &str = r#"
[run]
name = "rotor"
duration = 0.2

[timing]
period = "1ms"
substep = "0.1ms"
integrator = "rk4"

[robot]
model = "chain"

[robot.chain]
link = [{ a = 0.5, mass = 2.0, com = [-0.25, 0.0, 0.0], inertia = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0] }]

[initial]
q = [0.3]

[reference]
kind = "sine"
amplitude = 0.2
omega = 3.0

[controller]
kind = "pd"
kp = 40.0
kd = 4.0
"#;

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
