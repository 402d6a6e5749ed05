//! The metrics of summary.json recomputed from the trace, as an audit
//! would: short windows, empty windows, NaN samples, commanded and
//! applied torques.

#[allow(dead_code)]
mod common;

use bus::{Actuation, Command, Header, Sensors};
use common::{Trace, run_any};
use supervisor::record::{JointMetrics, Metrics, Settling, WindowReport};

fn file(rel: &str) -> (String, String) {
    let path = format!("{}/../configs/{rel}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// Every metric of joint `j` recomputed from the trace rows sampled in
/// [a, b] (`t_sample`, the actual sampling instant, equals `t` without jitter).
fn recompute(tr: &Trace, j: usize, a: f64, b: f64, band: f64) -> JointMetrics {
    let t = tr.col("t_sample");
    let (e, cmd, act) = (tr.col(&format!("e{j}")), tr.col(&format!("tau_cmd{j}")), tr.col(&format!("tau_act{j}")));
    let w: Vec<usize> = (0..t.len()).filter(|&k| t[k] + 1e-9 >= a && t[k] <= b + 1e-9).collect();
    let n = w.len() as f64;
    let rms = |x: &[f64]| (w.iter().map(|&k| x[k] * x[k]).sum::<f64>() / n).sqrt();
    let max = |x: &[f64]| w.iter().map(|&k| x[k].abs()).fold(0.0, f64::max);
    let span = (t[*w.last().unwrap()] - t[w[0]]).max(1e-3);
    let chat = |x: &[f64]| w.windows(2).map(|p| (x[p[1]] - x[p[0]]).abs()).sum::<f64>() / span;
    let settling = last_exit(&t, &e, b, band);
    JointMetrics {
        rmse: rms(&e),
        max_abs_error: max(&e),
        settling_time: settling,
        rms_torque_cmd: rms(&cmd),
        max_abs_torque_cmd: max(&cmd),
        chattering_cmd: chat(&cmd),
        rms_torque_act: rms(&act),
        max_abs_torque_act: max(&act),
        chattering_act: chat(&act),
    }
}

/// The settling time recomputed from trace columns `t`, `e`: the sample
/// after the last one with |e| > `band` among every sample up to `end`
/// (the run's first if none), `Never` if that last one is the last.
fn last_exit(t: &[f64], e: &[f64], end: f64, band: f64) -> Settling {
    let upto: Vec<usize> = (0..t.len()).filter(|&k| t[k] <= end + 1e-9).collect();
    match upto.iter().rposition(|&k| !(e[k].abs() <= band)) {
        None => Settling::Settled(t[upto[0]]),
        Some(i) if i + 1 < upto.len() => Settling::Settled(t[upto[i + 1]]),
        Some(_) => Settling::Never,
    }
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

fn same(got: &JointMetrics, want: &JointMetrics, what: &str) {
    for name in JointMetrics::NAMES {
        let (g, w) = (got.get(name).unwrap(), want.get(name).unwrap());
        assert!(near(g, w) || (g.is_nan() && w.is_nan()), "{what}: {name} = {g}, recomputed {w}");
    }
    assert_eq!(got.settling_time.time().is_nan(), want.settling_time.time().is_nan(), "{what}: {:?}", got.settling_time);
}

#[test]
fn settling_is_defined_within_a_short_window() {
    let (path, text) = file("003-cafntsm-ftc/s2-cafntsm-ftc.toml");
    let (f, tr) = run_any(&path, &text, &sets(&["run.duration=12.5", "metrics.window_start=0", "metrics.window_end=12"]));
    let band = supervisor::scenario::load(&path, &text, &[]).unwrap().scenario.metrics.settling_band;
    for j in 1..=3 {
        same(&f.metrics[j - 1], &recompute(&tr, j, 0.0, 12.0, band), &format!("S2 joint {j}, window [0, 12]"));
    }
    assert!(
        f.metrics.iter().all(|m| matches!(m.settling_time, Settling::Settled(t) if t < 1.0)),
        "every joint settles early in [0, 12] s: {:?}",
        f.metrics.iter().map(|m| m.settling_time).collect::<Vec<_>>()
    );
    // Under jitter the settling time is the next sample's actual time.
    let (f, tr) =
        run_any(&path, &text, &sets(&["run.duration=3", "metrics.window_start=0", "metrics.window_end=2", "timing.jitter=0.3ms"]));
    let t = tr.col("t_sample");
    assert!(t.iter().enumerate().any(|(k, x)| *x != k as f64 * 1e-3), "jitter moved no sample");
    for j in 1..=3 {
        let want = recompute(&tr, j, 0.0, 2.0, band);
        assert_eq!(f.metrics[j - 1].settling_time, want.settling_time, "joint {j} under jitter");
    }
}

/// The default run (window from 2 s): each joint's error last leaves the
/// 0.01 rad band at about 0.21, 0.16 and 0.19 s, which is its settling
/// time, not the window's start.
#[test]
fn settling_is_the_last_exit_from_the_band_since_the_runs_start_not_the_window_start() {
    let text = supervisor::scenario::DEFAULT_SCENARIO;
    let (f, tr) = run_any("<embedded default>", text, &[]);
    let s = supervisor::scenario::load("<embedded default>", text, &[]).unwrap().scenario;
    assert_eq!(s.metrics.window_start, 2.0);
    let t = tr.col("t_sample");
    let end = *t.last().unwrap();
    for (j, about) in [0.21, 0.16, 0.19].into_iter().enumerate() {
        let want = last_exit(&t, &tr.col(&format!("e{}", j + 1)), end, s.metrics.settling_band);
        assert_eq!(f.metrics[j].settling_time, want, "joint {}", j + 1);
        assert!((want.time() - about).abs() < 0.01, "joint {}: settles at {want:?}, the trace says about {about} s", j + 1);
    }
    // A window ending before the last exit: the run has not settled by then.
    let (f, tr) = run_any("<embedded default>", text, &sets(&["run.duration=3", "metrics.window_start=0.1", "metrics.window_end=0.15"]));
    let t = tr.col("t_sample");
    for j in 0..3 {
        let want = last_exit(&t, &tr.col(&format!("e{}", j + 1)), 0.15, s.metrics.settling_band);
        assert_eq!(f.metrics[j].settling_time, want, "joint {} over [0.1, 0.15] s", j + 1);
    }
}

#[test]
fn an_empty_window_is_null_with_its_reason() {
    let (path, text) = file("000-fnn-ppcm/fnn-ppcm.toml");
    let (f, tr) = run_any(&path, &text, &sets(&["timing.latency=1ms", "timing.substep=0.1ms", "safety.torque_limit=inf"]));
    assert_eq!(f.outcome.status, supervisor::engine::Status::Diverged);
    let last = *tr.col("t").last().unwrap();
    assert!(last < 2.0, "diverged at {last} s, before the window");
    for m in &f.metrics {
        assert_eq!(m.settling_time, Settling::EmptyWindow);
        for name in JointMetrics::NAMES {
            assert!(m.get(name).unwrap().is_nan(), "{name} of an empty window is {:?}", m.get(name));
        }
    }
    assert_eq!(f.window.samples, 0);
    assert!(f.window.null_reason.as_deref().is_some_and(|r| r.contains("empty window")), "{:?}", f.window);
    // In summary.json: null metrics, "empty_window" settling, and the reason.
    let json = serde_json::to_value(&f.metrics[0]).unwrap();
    assert!(json["rmse"].is_null() && json["max_abs_torque_act"].is_null());
    assert_eq!(json["settling_time"], "empty_window");
}

fn step(k: u64, e: f64, cmd: f64, act: f64) -> (Sensors, Command, Actuation) {
    let h = Header::new(1, k, k as i64 * 1_000_000);
    let mut s = Sensors { h, dof: 2, ..Default::default() };
    s.q[0] = e;
    s.q[1] = 0.001 * k as f64;
    let mut c = Command { h, dof: 2, ..Default::default() };
    c.tau[0] = cmd;
    c.tau[1] = 1.0;
    let mut a = Actuation { h, dof: 2, apply_at: h.t, ..Default::default() };
    a.tau[0] = act;
    a.tau[1] = 1.0;
    (s, c, a)
}

fn metrics_of(samples: &[(f64, f64, f64)]) -> (Vec<JointMetrics>, WindowReport) {
    let mut m = Metrics::new(2, 0.0, 1.0, 0.01);
    for (k, (e, c, a)) in samples.iter().enumerate() {
        let (s, c, a) = step(k as u64, *e, *c, *a);
        m.add(&s, &c, &a);
    }
    m.finish(1e-3)
}

#[test]
fn a_window_holding_nan_samples_gives_nan_metrics_and_counts_them() {
    let nan = f64::NAN;
    // A NaN command at steps 3 and 5: the commanded-torque metrics are NaN, the rest are not.
    let (m, w) = metrics_of(&[(0.1, 1.0, 1.0), (0.0, 2.0, 2.0), (0.0, 3.0, 3.0), (0.0, nan, 0.0), (0.0, 4.0, 4.0), (0.0, nan, 0.0)]);
    assert!(m[0].rms_torque_cmd.is_nan() && m[0].max_abs_torque_cmd.is_nan() && m[0].chattering_cmd.is_nan(), "{:?}", m[0]);
    assert_eq!(m[0].max_abs_torque_act, 4.0);
    assert!(near(m[0].rms_torque_act, (30.0f64 / 6.0).sqrt()));
    assert!(near(m[0].rmse, (0.01f64 / 6.0).sqrt()));
    assert_eq!(m[0].max_abs_error, 0.1);
    assert_eq!(m[0].settling_time, Settling::Settled(0.001));
    assert_eq!(m[1].max_abs_torque_cmd, 1.0, "joint 2 holds no NaN");
    assert_eq!((w.nan_samples, w.first_nan_step), (2, Some(3)));
    assert!(w.null_reason.is_some());
    // A NaN error: rmse and max |e| NaN (not the largest finite one), settling not computable.
    let (m, w) = metrics_of(&[(0.5, 1.0, 1.0), (nan, 1.0, 1.0), (0.0, 1.0, 1.0)]);
    assert!(m[0].rmse.is_nan() && m[0].max_abs_error.is_nan(), "{:?}", m[0]);
    assert_eq!(m[0].settling_time, Settling::NotComputable);
    assert_eq!(m[0].max_abs_torque_cmd, 1.0);
    assert_eq!((w.nan_samples, w.first_nan_step), (1, Some(1)));
    // The last sample outside the band: never settled.
    let (m, _) = metrics_of(&[(0.0, 1.0, 1.0), (0.5, 1.0, 1.0)]);
    assert_eq!(m[0].settling_time, Settling::Never);
    assert_eq!(serde_json::to_value(m[0].settling_time).unwrap(), "never");
    assert_eq!(serde_json::to_value(Settling::Settled(0.25)).unwrap(), serde_json::json!({"settled": 0.25}));
}

#[test]
fn commanded_and_applied_torque_metrics_are_each_recomputed_from_the_trace() {
    // Safe torque off on a PD blow-up: the command grows, the plant gets 0.
    let (path, text) = file("examples/puma560-ctc.toml");
    for extra in [
        &["safety.torque_limit=[5, 5, 5]", "safety.policy=safe_torque_off", "run.duration=1"][..],
        &["safety.torque_limit=[5, 5, 5]", "safety.policy=saturate", "run.duration=1", "metrics.window_start=0.2"],
    ] {
        let (f, tr) = run_any(&path, &text, &sets(extra));
        let s = supervisor::scenario::load(&path, &text, &sets(extra)).unwrap().scenario;
        let (a, b) = (s.metrics.window_start, s.metrics.window_end.unwrap_or(s.run.duration.0));
        for (j, m) in f.metrics.iter().enumerate() {
            same(m, &recompute(&tr, j + 1, a, b, s.metrics.settling_band), &format!("{extra:?} joint {}", j + 1));
            assert!(m.max_abs_torque_act <= 5.0, "applied torque beyond the limit: {}", m.max_abs_torque_act);
        }
        assert!(f.metrics.iter().any(|m| m.max_abs_torque_cmd > 5.0), "{extra:?}: the command never exceeds the limit");
    }
}
