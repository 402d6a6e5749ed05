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

/// Final joint state (from the last trace row) of a smooth closed loop:
/// planar2 under CTC, no friction, 10 ms control period, substep `h`.
fn final_state(method: &str, h: &str) -> Vec<f64> {
    let text = include_str!("../../configs/examples/planar2-ctc.toml");
    let (_, _, trace) = run(
        text,
        &[
            &format!("timing.integrator={method}"),
            "timing.period=0.01",
            &format!("timing.substep={h}"),
            "run.duration=2.0",
            "friction.viscous=[0.0, 0.0]",
            "friction.coulomb=[0.0, 0.0]",
        ],
    );
    let text = String::from_utf8(trace).unwrap();
    let last = text.lines().last().unwrap();
    last.split(',').skip(1).take(4).map(|v| v.parse().unwrap()).collect()
}

fn err(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn rk4_is_fourth_order_and_euler_first_order() {
    let exact = final_state("dopri5", "0.00125");
    let order = |method: &str, hs: [&str; 3]| {
        let e: Vec<f64> = hs.iter().map(|h| err(&final_state(method, h), &exact)).collect();
        ((e[0] / e[1]).log2(), (e[1] / e[2]).log2(), e)
    };
    let (a, b, e) = order("rk4", ["0.01", "0.005", "0.0025"]);
    eprintln!("RK4 orders {a:.3} {b:.3}, errors {e:?}");
    assert!((3.5..4.5).contains(&a) && (3.5..4.5).contains(&b), "RK4 observed orders {a:.2}, {b:.2} (errors {e:?})");
    let (a, b, e) = order("euler", ["0.0025", "0.00125", "0.000625"]);
    eprintln!("Euler orders {a:.3} {b:.3}, errors {e:?}");
    assert!((0.8..1.2).contains(&a) && (0.8..1.2).contains(&b), "Euler observed orders {a:.2}, {b:.2} (errors {e:?})");
}

#[test]
fn in_process_runs_are_deterministic() {
    let text = include_str!("../../configs/examples/srs4-pd-gravity.toml");
    let (_, _, a) = run(text, &["run.duration=1.0"]);
    let (_, _, b) = run(text, &["run.duration=1.0"]);
    assert_eq!(a, b);
}
