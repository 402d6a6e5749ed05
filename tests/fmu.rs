//! `cosim export-fmu`: cosim's plant as an FMI 3.0 co-simulation FMU,
//! stepped by FMPy (an independent master) under the applied torques of a
//! cosim run; its q and q̇ must be the run's trace to 1e-12 (they are equal
//! to the bit): a named robot, a URDF arm, a robot with `[drive]` and
//! drive faults, and disturbances. And the input refused.

use std::path::Path;
use std::process::Command;

use cosim_tests::*;

mod pyenv;

/// `cosim export-fmu` with the FMU library of this test build: `cargo test`
/// builds cosim-fmu's cdylib for its own tests, in `deps/`, and leaves it
/// there (only `cargo build` copies it beside `cosim`).
fn export_fmu() -> Command {
    let library = cosim_bin().with_file_name("deps").join("libcosim_fmu.so");
    assert!(library.is_file(), "{} not built: run the tests with `cargo test --workspace`", library.display());
    let mut c = cosim();
    c.arg("export-fmu").env("COSIM_FMU_LIBRARY", library);
    c
}

/// Runs `scenario` (distributed), exports its plant and replays the run in FMPy.
fn replay(name: &str, scenario: &Path, duration: &str) {
    let dir = scratch(&format!("fmu-{name}"));
    let o = run(scenario, &dir.join("run"), &["--set", &format!("run.duration={duration}")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&dir.join("run"))["engine"], "distributed");
    let fmu = dir.join("robot.fmu");
    let o = export_fmu().arg(scenario).arg("--out").arg(&fmu).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(pyenv::python())
        .arg(pyenv::script("fmu_replay.py"))
        .arg(&fmu)
        .arg(dir.join("run/trace.csv"))
        .arg("0.001")
        .output()
        .unwrap();
    assert!(o.status.success(), "fmu_replay.py: {}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["problems"], serde_json::json!([]), "FMPy's validator: {r}");
    assert_eq!(r["fmi_version"], "3.0");
    assert_eq!(r["rows"], r["trace_rows"], "{r}");
    let max = r["max_abs"].as_object().unwrap();
    assert!(!max.is_empty());
    for (column, d) in max {
        assert!(d.as_f64().unwrap() <= 1e-12, "{name}: FMPy's {column} differs from the trace by {d}");
    }
}

#[test]
fn fmpy_stepping_the_exported_elbow3_gives_the_runs_trace() {
    replay("elbow3", &configs().join("examples/elbow3-ctc.toml"), "2");
}

#[test]
fn fmpy_stepping_an_exported_urdf_arm_gives_the_runs_trace() {
    replay("panda", &configs().join("examples/panda-ctc.toml"), "2");
}

/// The drive's open phase on joint 2 at 10 s is inside the FMU.
#[test]
fn fmpy_stepping_an_exported_plant_with_drives_and_a_drive_fault_gives_the_runs_trace() {
    replay("drive", &configs().join("examples/drive-puma560-ctc.toml"), "12");
}

/// Seeded noise, a sine and a step that starts between two steps.
#[test]
fn fmpy_stepping_an_exported_plant_with_disturbances_gives_the_runs_trace() {
    let scenario = scratch("fmu-disturbed-scenario").join("disturbed.toml");
    let disturbance = "\n[disturbance.noise]\nband_hz = 20.0\nstd = [0.5, 0.3, 0.2]\n\n[[disturbance.sine]]\namplitude = [1.0, 0.5, 0.0]\nomega = 7.0\n\n[[disturbance.step]]\nat = 0.7005\nuntil = 1.2\nvalue = [2.0, -1.0, 0.5]\n";
    let text = std::fs::read_to_string(configs().join("examples/elbow3-ctc.toml")).unwrap();
    std::fs::write(&scenario, format!("{text}{disturbance}")).unwrap();
    replay("disturbed", &scenario, "2");
}

#[test]
fn export_fmu_refuses_a_bad_scenario_and_an_existing_output() {
    let dir = scratch("fmu-refused");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[run]\nname = \"x\"\nduration = -1.0\n").unwrap();
    let o = export_fmu().arg(&bad).arg("--out").arg(dir.join("x.fmu")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("x.fmu").exists());
    let out = dir.join("kept.fmu");
    std::fs::write(&out, "mine").unwrap();
    let o = export_fmu().arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), b"mine");
    let o = export_fmu().arg("--out").arg(&out).arg("--force").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(Path::new(&out).metadata().unwrap().len() > 1000);
    // Without the FMU's library: what to build.
    let o = cosim().arg("export-fmu").arg("--out").arg(dir.join("y.fmu")).env("COSIM_FMU_LIBRARY", dir.join("none.so")).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cargo build --release -p cosim-fmu"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("y.fmu").exists());
}
