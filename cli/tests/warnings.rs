//! Warnings of a run that ends `ok` but is clearly broken, and the
//! default torque limit (real binary).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PUMA: &str = include_str!("../../configs/examples/puma560-ctc.toml");

fn run(name: &str, text: &str, sets: &[&str]) -> (PathBuf, Output) {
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
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (out, o)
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

#[test]
fn a_run_that_ends_ok_but_tracks_nothing_is_warned_about() {
    // A 500 rad sensor bias on joint 1 against a 50 N·m drive: the law
    // chases the bias with a saturated drive, the base joint spins away,
    // and nothing becomes non-finite.
    let text = format!("{PUMA}\n[[fault]]\ntarget = \"sensor\"\njoint = 1\nstart = 0.5\nbias = 500.0\n");
    let (dir, o) = run("broken", &text, &["run.duration=8", "safety.torque_limit=50"]);
    assert_eq!(summary(&dir)["status"], "ok");
    let w = warnings(&dir);
    let stderr = String::from_utf8_lossy(&o.stderr);
    for line in &w {
        assert!(stderr.contains(&format!("warning: {line}")), "{line} not on stderr: {stderr}");
    }
    // Recomputed from the trace: joint 1's error is over 100 × its
    // reference's scale, joint 2's is not; every commanded torque is over
    // 100 × the 50 N·m limit.
    let max_abs = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for j in 1..=3 {
        let e = max_abs(&column(&dir, &format!("e{j}")));
        let r = column(&dir, &format!("qref{j}"));
        let range = r.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - r.iter().cloned().fold(f64::INFINITY, f64::min);
        let tracks = e <= 100.0 * range.max(1.0);
        assert_eq!(tracks, !w.iter().any(|l| l.starts_with(&format!("joint {j}: max |e|"))), "joint {j}: e {e}, range {range}: {w:?}");
        let tau = max_abs(&column(&dir, &format!("tau_cmd{j}")));
        assert_eq!(tau > 100.0 * 50.0, w.iter().any(|l| l.starts_with(&format!("joint {j}: max |tau_cmd|"))), "joint {j}: {tau}: {w:?}");
    }
    assert!(w.iter().any(|l| l.starts_with("joint 1: max |e|")), "{w:?}");
}
