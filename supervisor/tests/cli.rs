//! The `cosim` command line on good and bad scenarios (real binary).

use std::path::PathBuf;
use std::process::Command;

fn cosim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &str = include_str!("../../configs/examples/puma560-ctc.toml");

/// A bad variant of GOOD: `(name, edit, expected field, expected line)`.
fn bad_cases() -> Vec<(&'static str, String, &'static str, Option<usize>)> {
    let line_of = |needle: &str| GOOD.lines().position(|l| l.starts_with(needle)).map(|i| i + 1);
    vec![
        ("unknown key", GOOD.replace("duration = 20.0", "duration = 20.0\ndurration = 3"), "run.durration", line_of("duration").map(|l| l + 1)),
        ("wrong type", GOOD.replace("duration = 20.0", "duration = [1, 2]"), "run.duration", line_of("duration")),
        ("negative period", GOOD.replace("period = \"1ms\"", "period = -0.001"), "timing.period", line_of("period")),
        ("zero period", GOOD.replace("period = \"1ms\"", "period = 0"), "timing.period", line_of("period")),
        (
            "substep larger than period",
            GOOD.replace("period = \"1ms\"", "period = \"1ms\"\nsubstep = \"2ms\""),
            "timing.substep",
            line_of("period").map(|l| l + 1),
        ),
        (
            "DOF mismatch of controller gains",
            GOOD.replace("kind = \"ctc\"", "kind = \"ctc\"\nkp = [150.0, 150.0]"),
            "controller.kp",
            GOOD.lines().position(|l| l == "kind = \"ctc\"").map(|i| i + 2),
        ),
        ("syntax error", GOOD.replace("[robot]", "[robot"), "", line_of("[robot")),
    ]
}

#[test]
fn bad_scenarios_name_field_and_line_and_exit_2() {
    let dir = tmp("bad");
    for (name, text, field, line) in bad_cases() {
        let f = dir.join(format!("{}.toml", name.replace(' ', "_")));
        std::fs::write(&f, &text).unwrap();
        let out_dir = dir.join(format!("out-{}", name.replace(' ', "_")));
        let out = cosim().args(["run", "--in-process", "--out"]).arg(&out_dir).arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: exit code, stderr: {err}");
        assert!(err.contains(field), "{name}: message does not name {field:?}: {err}");
        if let Some(l) = line {
            assert!(err.contains(&format!(".toml:{l}:")), "{name}: message does not give line {l}: {err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "{name}: one clear message, got: {err}");
        assert!(!out_dir.exists(), "{name}: an output directory was created for a bad scenario");
        // `check` agrees.
        let chk = cosim().arg("check").arg(&f).output().unwrap();
        assert_eq!(chk.status.code(), Some(2), "{name}: check exit code");
    }
}

#[test]
fn run_writes_the_run_directory_and_set_overrides_apply() {
    let dir = tmp("good");
    let f = dir.join("puma.toml");
    std::fs::write(&f, GOOD).unwrap();
    let out = dir.join("run");
    let st = cosim()
        .args(["run", "--in-process", "--set", "run.duration=0.5", "--out"])
        .arg(&out)
        .arg(&f)
        .status()
        .unwrap();
    assert!(st.success());
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["engine"], "in-process");
    assert_eq!(summary["steps"], 501);
    assert!(summary["wall_time_s"].as_f64().unwrap() > 0.0);
    for key in ["rmse", "max_abs_error", "settling_time", "rms_torque", "max_abs_torque", "chattering"] {
        assert!(summary["metrics"][0].get(key).is_some(), "summary metric {key} missing");
    }
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 502);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("duration = 0.5"), "resolved config has the override: {config}");
    // The resolved config is itself a valid scenario.
    assert!(cosim().arg("check").arg(out.join("config.toml")).status().unwrap().success());
    // An existing run directory is refused without --force.
    let again = cosim().args(["run", "--in-process", "--out"]).arg(&out).arg(&f).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    // A --set with a bad value is validated like the file.
    let bad = cosim().args(["check", "--set", "timing.period=-1"]).arg(&f).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("timing.period"));
}
