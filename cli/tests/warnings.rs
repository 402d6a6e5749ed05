//! Warnings of a run that ends `ok` but is clearly broken, and the
//! default torque limit (real binary).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PUMA: &str = include_str!("../../configs/examples/puma560-ctc.toml");

fn run(name: &str, text: &str, sets: &[&str]) -> (PathBuf, Output) {
    let (out, o) = run_any(name, text, sets);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (out, o)
}

/// [`run`] of any exit code.
fn run_any(name: &str, text: &str, sets: &[&str]) -> (PathBuf, Output) {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("warn-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("s.toml");
    std::fs::write(&file, text).unwrap();
    let out = d.join("run");
    let mut c = Command::new(env!("CARGO_BIN_EXE_cosim"));
    c.args(["run", "--in-process", "--out"]).arg(&out).arg(&file);
    for s in sets {
        c.args(["--set", s]);
    }
    (out, c.output().unwrap())
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn warnings(dir: &Path) -> Vec<String> {
    summary(dir)["warnings"].as_array().expect("summary.json has warnings").iter().map(|w| w.as_str().unwrap().to_string()).collect()
}

/// A column of trace.csv.
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let i = lines.next().unwrap().split(',').position(|c| c == name).unwrap();
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

#[test]
fn a_healthy_run_has_no_warning_and_the_model_default_torque_limit() {
    let (dir, o) = run("healthy", PUMA, &["run.duration=2"]);
    assert_eq!(warnings(&dir), Vec::<String>::new());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"), "{}", String::from_utf8_lossy(&o.stderr));
    // The scenario sets no torque limit: puma560's default is filled in.
    let config: toml::Value = toml::from_str(&std::fs::read_to_string(dir.join("config.toml")).unwrap()).unwrap();
    assert_eq!(config["safety"]["torque_limit"].as_float(), Some(1e5));
}

/// The first row (t, index) of a column with |x| > `limit`.
fn first_over(t: &[f64], x: &[f64], limit: impl Fn(usize) -> f64) -> Option<(f64, usize)> {
    (0..x.len()).find(|&k| x[k].abs() > limit(k)).map(|k| (t[k], k))
}

#[test]
fn a_run_that_tracks_nothing_with_a_blown_up_command_ends_unstable_exit_4() {
    // A 500 rad sensor bias on joint 1 against a 50 N·m drive: the law
    // chases the bias with a saturated drive, the base joint spins away,
    // and nothing becomes non-finite.
    let text = format!("{PUMA}\n[[fault]]\ntarget = \"sensor\"\njoint = 1\nstart = 0.5\nbias = 500.0\n");
    let (dir, o) = run_any("broken", &text, &["run.duration=8", "safety.torque_limit=50"]);
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    let sum = summary(&dir);
    assert_eq!(sum["status"], "unstable");
    assert_eq!(sum["steps"], 8001, "an unstable run runs to its end");
    let w = warnings(&dir);
    let stderr = String::from_utf8_lossy(&o.stderr);
    for line in &w {
        assert!(stderr.contains(&format!("warning: {line}")), "{line} not on stderr: {stderr}");
    }
    // Recomputed from the trace: per joint, the first row whose |e| is over
    // 100 × the reference's range so far (at least 1), and the first whose
    // command is over 100 × the 50 N·m limit.
    let t = column(&dir, "t");
    let mut first: Option<(f64, usize, String)> = None;
    for j in 1..=3 {
        let e = column(&dir, &format!("e{j}"));
        let r = column(&dir, &format!("qref{j}"));
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let range: Vec<f64> = r
            .iter()
            .map(|&x| {
                (lo, hi) = (lo.min(x), hi.max(x));
                (hi - lo).max(1.0)
            })
            .collect();
        let e_over = first_over(&t, &e, |k| 100.0 * range[k]);
        let e_line = w.iter().find(|l| l.starts_with(&format!("joint {j}: max |e|")));
        assert_eq!(e_over.is_some(), e_line.is_some(), "joint {j}: {e_over:?}: {w:?}");
        let tau_over = first_over(&t, &column(&dir, &format!("tau_cmd{j}")), |_| 100.0 * 50.0);
        let tau_line = w.iter().find(|l| l.starts_with(&format!("joint {j}: max |tau_cmd|")));
        assert_eq!(tau_over.is_some(), tau_line.is_some(), "joint {j}: {tau_over:?}: {w:?}");
        for (over, line, what) in [(e_over, e_line, "e"), (tau_over, tau_line, "tau_cmd")] {
            if let (Some((at, k)), Some(line)) = (over, line) {
                assert!(line.contains(&format!(" s (step {k})")), "joint {j} {what}: crosses at row {k}: {line}");
                assert!((number_after(line, "from t = ") - at).abs() < 1e-9, "joint {j} {what}: crosses at {at} s: {line}");
                if first.as_ref().is_none_or(|f| k < f.1) {
                    first = Some((at, k, format!("joint {j}: max |{what}|")));
                }
            }
        }
    }
    assert!(w.iter().any(|l| l.starts_with("joint 1: max |e|")), "{w:?}");
    // The reason is the earliest crossing, with the others counted.
    let (at, k, lead) = first.expect("something crossed");
    let reason = sum["reason"].as_str().expect("an unstable run has a reason");
    assert!(reason.starts_with(&lead) && reason.contains(&format!(" s (step {k})")), "{reason}");
    assert!((number_after(reason, "from t = ") - at).abs() < 1e-9, "{reason}: first crossing at {at} s");
    assert!(reason.ends_with(&format!("({} more in the warnings)", w.iter().filter(|l| l.starts_with("joint")).count() - 1)), "{reason}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("unstable: 8001 steps"), "{}", String::from_utf8_lossy(&o.stdout));
}

const ELBOW3: &str = include_str!("../../configs/examples/elbow3-ctc.toml");
const OMFAT: &str = include_str!("../../configs/004-mfat/omfat.toml");

/// The trace's rows as (t, [qref1..3], [qdref1..3]).
fn rows(dir: &Path) -> Vec<(f64, [f64; 3], [f64; 3])> {
    let t = column(dir, "t");
    let q: Vec<Vec<f64>> = (1..=3).map(|j| column(dir, &format!("qref{j}"))).collect();
    let qd: Vec<Vec<f64>> = (1..=3).map(|j| column(dir, &format!("qdref{j}"))).collect();
    (0..t.len()).map(|k| (t[k], [q[0][k], q[1][k], q[2][k]], [qd[0][k], qd[1][k], qd[2][k]])).collect()
}

/// elbow3's forward kinematics with its default h, l2, l3 (docs/papers/000.md
/// §2.4), written out here.
fn elbow3_fk(q: [f64; 3]) -> [f64; 3] {
    let (h, l2, l3) = (0.25, 0.7, 0.6);
    let r = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos();
    [r * q[0].cos(), r * q[0].sin(), h + l2 * q[1].sin() + l3 * (q[1] + q[2]).sin()]
}

/// σmin/σmax of the central-difference Jacobian of [`elbow3_fk`] at `q`.
fn singular_ratio(q: [f64; 3]) -> f64 {
    let mut j = nalgebra::Matrix3::zeros();
    for c in 0..3 {
        let (mut a, mut b) = (q, q);
        a[c] += 1e-6;
        b[c] -= 1e-6;
        let (fa, fb) = (elbow3_fk(a), elbow3_fk(b));
        for r in 0..3 {
            j[(r, c)] = (fa[r] - fb[r]) / 2e-6;
        }
    }
    let sv = j.singular_values();
    sv.min() / sv.max()
}

/// The number after `key` in `line` (`t = 3.142 s` → 3.142).
fn number_after(line: &str, key: &str) -> f64 {
    let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key:?} not in {line}")) + key.len()..];
    rest.split(|c: char| c.is_whitespace() || c == ':' || c == ',').next().unwrap().parse().unwrap()
}

#[test]
fn a_cartesian_path_through_a_singularity_is_warned_about_with_its_time_and_configuration() {
    // A circle in y at x = 1.25 m, shoulder height: the reach peaks at
    // √(1.25² + 0.357²) = 1.29998 m of 1.3 at t = π, 5π s (ω = 0.5): the
    // elbow all but straight (|q3| ≈ 0.01 rad).
    let sets = ["reference.x0=1.25", "reference.vx=0", "reference.y0=0", "reference.ay=0.357", "reference.z0=0.25", "reference.az=0"];
    let (dir, o) = run("singular", ELBOW3, &sets);
    assert_eq!(summary(&dir)["status"], "ok");
    let w: Vec<String> = warnings(&dir).into_iter().filter(|l| l.contains("kinematic singularity")).collect();
    assert_eq!(w.len(), 1, "{:?}", warnings(&dir));
    assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("warning: {}", w[0])));
    // Recomputed from the trace with a Jacobian of our own: the worst
    // sample is below 0.01 and the warning names it (time and q).
    let rows = rows(&dir);
    let worst = rows.iter().map(|r| singular_ratio(r.1)).fold(f64::INFINITY, f64::min);
    assert!(worst < 0.01, "{worst}");
    let t = number_after(&w[0], "t = ");
    let named = rows.iter().find(|r| (r.0 - t).abs() < 5e-4).unwrap_or_else(|| panic!("no row at t = {t}"));
    assert!((singular_ratio(named.1) - worst).abs() <= 0.01 * worst, "t = {t}: {} vs the worst {worst}", singular_ratio(named.1));
    let q = format!("q = [{:.3}, {:.3}, {:.3}] rad", named.1[0], named.1[1], named.1[2]);
    assert!(w[0].contains(&q), "{q} not in {}", w[0]);
    assert!((t - std::f64::consts::PI).abs() < 2e-3 || (t - 5.0 * std::f64::consts::PI).abs() < 2e-3, "{t}");
}

#[test]
fn the_shipped_cartesian_path_stays_clear_of_singularities() {
    let (dir, _) = run("helix", ELBOW3, &[]);
    assert_eq!(warnings(&dir), Vec::<String>::new());
    let worst = rows(&dir).iter().map(|r| singular_ratio(r.1)).fold(f64::INFINITY, f64::min);
    assert!(worst > 0.01, "{worst}");
}

/// Per joint max |q̇_d| and max |q̈_d| (differences of q̇_d) from the trace.
fn speed_accel(rows: &[(f64, [f64; 3], [f64; 3])]) -> ([f64; 3], [f64; 3]) {
    let mut v = [0.0_f64; 3];
    let mut a = [0.0_f64; 3];
    for (k, r) in rows.iter().enumerate() {
        for j in 0..3 {
            v[j] = v[j].max(r.2[j].abs());
            if k > 0 {
                a[j] = a[j].max(((r.2[j] - rows[k - 1].2[j]) / (r.0 - rows[k - 1].0)).abs());
            }
        }
    }
    (v, a)
}

#[test]
fn a_finite_difference_filter_slower_than_the_reference_is_warned_about() {
    let fd = ["run.duration=8", "observer.kind=finite_difference"];
    for (cutoff, warned) in [(0.05, true), (50.0, false)] {
        let c = format!("observer.cutoff_hz={cutoff}");
        let sets = [fd[0], fd[1], c.as_str()];
        let (dir, _) = run(&format!("fd-{cutoff}"), PUMA, &sets);
        // τ_f·max|q̈_d| against max|q̇_d|, from the trace.
        let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff);
        let (v, a) = speed_accel(&rows(&dir));
        let lagging = (0..3).any(|j| tau * a[j] > v[j]);
        assert_eq!(lagging, warned, "cutoff {cutoff}: v {v:?}, a {a:?}");
        let w = warnings(&dir);
        assert_eq!(w.iter().any(|l| l.starts_with(&format!("observer.cutoff_hz = {cutoff}:"))), warned, "{w:?}");
    }
}

#[test]
fn a_levant_iota_below_the_references_jerk_is_warned_about_and_the_shipped_one_is_not() {
    // sup|q⃛_d| over the second half from second differences of q̇_d.
    let jerk = |dir: &Path| {
        let r = rows(dir);
        let half = r.last().unwrap().0 / 2.0;
        let mut m = 0.0_f64;
        for k in 2..r.len() {
            if r[k - 2].0 >= half {
                let h = r[k].0 - r[k - 1].0;
                for j in 0..3 {
                    m = m.max(((r[k].2[j] - 2.0 * r[k - 1].2[j] + r[k - 2].2[j]) / (h * h)).abs());
                }
            }
        }
        m
    };
    let (dir, _) = run("levant-jerk", PUMA, &["run.duration=8", "observer.kind=levant", "observer.iota=0.01"]);
    assert!(jerk(&dir) > 0.01, "{}", jerk(&dir));
    assert!(warnings(&dir).iter().any(|l| l.starts_with("observer.iota = 0.01: below sup|q⃛_d|")), "{:?}", warnings(&dir));
    // docs/papers/004.md's ι = 4.2 fails only during the start-up (A7).
    let (dir, _) = run("omfat", OMFAT, &[]);
    assert!(jerk(&dir) < 4.2, "{}", jerk(&dir));
    assert_eq!(warnings(&dir), Vec::<String>::new());
}

#[test]
fn a_levant_iota_too_large_for_the_period_is_warned_about() {
    let sets = ["run.duration=8", "observer.kind=levant", "observer.iota=2e4", "safety.torque_limit=100"];
    let (dir, _) = run("levant-chatter", PUMA, &sets);
    assert_eq!(summary(&dir)["status"], "ok");
    let w = warnings(&dir);
    assert!(w.iter().any(|l| l.starts_with("observer.iota = 20000: at the period T = 0.001 s")), "{w:?}");
    // 100 × 1.1ι·T² over the reference's speed, recomputed; and the
    // estimate does chatter: max |q̂̇ − q̇| (trace) beyond that speed.
    let (v, _) = speed_accel(&rows(&dir));
    let scale = v.iter().cloned().fold(0.1, f64::max);
    assert!(100.0 * 1.1 * 2e4 * 1e-6 > scale, "{scale}");
    let err = (1..=3)
        .flat_map(|j| column(&dir, &format!("qdhat{j}")).into_iter().zip(column(&dir, &format!("qd{j}"))).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    assert!(err > scale, "max |q̂̇ − q̇| = {err}, scale {scale}");
    // The default ι = 4.2 at the same period: none.
    let (dir, _) = run("levant-default", PUMA, &["run.duration=8", "observer.kind=levant"]);
    assert_eq!(warnings(&dir), Vec::<String>::new());
}
