//! Closed-loop properties of the in-process engine.

use supervisor::run::run_to_memory;
use supervisor::scenario::load;

fn run(text: &str, sets: &[&str]) -> (supervisor::engine::Outcome, Vec<supervisor::record::JointMetrics>, Vec<u8>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = load("test", text, &sets).unwrap_or_else(|e| panic!("{e}"));
    let f = run_to_memory(&loaded, "test").unwrap();
    (f.outcome, f.metrics, f.trace)
}

#[test]
fn ctc_on_puma560_tracks_to_1e_3_with_an_exact_model() {
    let (out, m, _) = run(include_str!("../../configs/examples/puma560-ctc.toml"), &[]);
    assert_eq!(out.status, supervisor::engine::Status::Ok);
    for (i, j) in m.iter().enumerate() {
        assert!(j.rmse < 1e-3, "joint {}: RMSE {} ≥ 1e-3 rad", i + 1, j.rmse);
    }
}

/// A rotor (one link about the vertical axis through its centre of mass:
/// inertia J = izz, no gravity torque) with viscous friction b only, under
/// PD at a 10 ms period: a linear plant ẋ = A x + B τ, A = [0 1; 0 −b/J],
/// B = [0; 1/J], with τ held over each period.
const ROTOR: &str = r#"
[run]
name = "rotor-viscous"
duration = 1.0
[timing]
period = "10ms"
[robot]
model = "chain"
[robot.chain]
link = [{ a = 0.5, mass = 2.0, com = [-0.5, 0.0, 0.0], inertia = [0.15, 0.15, 0.25, 0.0, 0.0, 0.0] }]
[friction]
viscous = [10.0]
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

/// The worst one-period error of `method` at substep `h` against the
/// closed form of the rotor: from each traced state (q, q̇) at t_k under
/// the torque applied at t_k, the matrix exponential's
/// q̇(T) = τ/b + (q̇ − τ/b) e^{−λT}, q(T) = q + τT/b + (q̇ − τ/b)(1 − e^{−λT})/λ,
/// λ = b/J, against the traced state at t_k+1.
fn one_period_error(method: &str, h: &str) -> f64 {
    let (j, b, period): (f64, f64, f64) = (0.25, 10.0, 0.01);
    let lambda = b / j;
    let (_, _, trace) = run(ROTOR, &[&format!("timing.integrator={method}"), &format!("timing.substep={h}")]);
    let text = String::from_utf8(trace).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| cols.iter().position(|c| *c == n).unwrap();
    let (q, qd, tau, t, t_act) = (at("q1"), at("qd1"), at("tau_act1"), at("t"), at("t_actuate"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 101);
    let decay = (-lambda * period).exp();
    let mut worst: f64 = 0.0;
    for w in rows.windows(2) {
        let (x, next) = (&w[0], &w[1]);
        assert_eq!(x[t_act], x[t], "the torque acts from its sample instant");
        let v = x[tau] / b;
        let qd_t = v + (x[qd] - v) * decay;
        let q_t = x[q] + v * period + (x[qd] - v) * (1.0 - decay) / lambda;
        worst = worst.max((next[q] - q_t).abs()).max((next[qd] - qd_t).abs());
    }
    worst
}

#[test]
fn rk4_is_fourth_order_and_euler_first_order() {
    let order = |method: &str, hs: [&str; 3]| {
        let e: Vec<f64> = hs.iter().map(|h| one_period_error(method, h)).collect();
        ((e[0] / e[1]).log2(), (e[1] / e[2]).log2(), e)
    };
    let (a, b, e) = order("rk4", ["0.005", "0.0025", "0.00125"]);
    eprintln!("RK4 orders {a:.3} {b:.3}, errors {e:?}");
    assert!((3.7..4.3).contains(&a) && (3.7..4.3).contains(&b), "RK4 observed orders {a:.2}, {b:.2} (errors {e:?})");
    let (a, b, e) = order("euler", ["0.0025", "0.00125", "0.000625"]);
    eprintln!("Euler orders {a:.3} {b:.3}, errors {e:?}");
    assert!((0.85..1.15).contains(&a) && (0.85..1.15).contains(&b), "Euler observed orders {a:.2}, {b:.2} (errors {e:?})");
    // dopri5 (adaptive, tolerance-controlled) is far closer than either.
    let d = one_period_error("dopri5", "0.01");
    assert!(d < e[2] * 1e-3, "dopri5's one-period error {d:e}");
}

#[test]
fn in_process_runs_are_deterministic() {
    let text = include_str!("../../configs/examples/srs4-pd-gravity.toml");
    let (_, _, a) = run(text, &["run.duration=1.0"]);
    let (_, _, b) = run(text, &["run.duration=1.0"]);
    assert_eq!(a, b);
}
