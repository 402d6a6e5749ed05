//! Bring your own controller or observer (issue 16) with real processes:
//! the protocol version check, `kind = "external"` reproducing the built-in
//! PD and finite-difference observer byte for byte, and an external node
//! that dies, hangs or replies wrongly.

use cosim_tests::*;

/// A node announcing another protocol version is refused at the handshake,
/// with both versions named.
#[test]
fn a_node_of_another_protocol_version_is_refused() {
    let dir = scratch("version");
    let f = configs().join("000-fnn-ppcm/fnn-ppcm.toml");
    let run_id = format!("version-{}", std::process::id());
    let o = cosim()
        .env("COSIM_TEST_HOOK", "controller:version:99")
        .arg("run")
        .arg(&f)
        .args(["--set", "run.duration=1", "--set", "metrics.window_start=0", "--force", "--out"])
        .arg(dir.join("run"))
        .args(["--name", &run_id])
        .output()
        .unwrap();
    let expected = format!("controller node speaks node protocol version 99, this supervisor version {}", bus::PROTOCOL_VERSION);
    assert_refused(&o, &run_id, &expected);
}

/// `controller.command = [...]` for `--set`.
fn command(args: &[&str]) -> String {
    node_command("controller", args)
}

/// The example's own PD law through the node library writes the trace of
/// the built-in `pd` with the same gains, byte for byte, over the 20 s
/// default scenario (two independent implementations of the same law).
#[test]
fn the_custom_pd_example_reproduces_the_built_in_pd_byte_for_byte() {
    let dir = scratch("custom-pd");
    let (a, b) = (dir.join("builtin"), dir.join("external"));
    let id = std::process::id();
    let builtin = cosim()
        .arg("run")
        .args(["--set", "controller.kind=pd", "--set", "controller.kp=200", "--set", "controller.kd=30", "--force", "--out"])
        .arg(&a)
        .args(["--name", &format!("pd-builtin-{id}")])
        .output()
        .unwrap();
    assert!(builtin.status.success(), "{}", String::from_utf8_lossy(&builtin.stderr));
    let bin = example_bin("custom-pd", "custom-controller");
    let external = run(
        &configs().join("examples/custom-pd.toml"),
        &b,
        &["--set", &command(&[bin.to_str().unwrap(), "--kp", "200", "--kd", "30"]), "--name", &format!("pd-external-{id}")],
    );
    assert!(external.status.success(), "{}", String::from_utf8_lossy(&external.stderr));
    assert_eq!(summary(&b)["controller"], "external");
    assert_eq!(summary(&b)["steps"], summary(&a)["steps"]);
    assert_same_20s_trace(&a, &b, "the external PD");
}

/// An external controller that dies, hangs or replies with the wrong joint
/// count ends the run with the node and the step named; the trace up to the
/// failure is kept.
#[test]
fn a_failing_external_controller_ends_the_run_naming_node_and_step() {
    let dir = scratch("faulty");
    let f = configs().join("examples/custom-pd.toml");
    let bin = env!("CARGO_BIN_EXE_faulty-controller");
    for (mode, expect, extra) in [
        ("kill", "controller node was killed (SIGKILL) at step 300", &[][..]),
        ("sleep", "controller node: no Command(300) within the step deadline 1s (hung?)", &["--step-deadline", "1"][..]),
        ("short", "controller node: Command(300) has 2 joint torques, the robot has 3 joints", &[][..]),
    ] {
        let run_id = format!("faulty-{mode}-{}", std::process::id());
        let cmd = command(&[bin, mode, "300"]);
        let mut args = vec!["--set", cmd.as_str()];
        args.extend(extra);
        assert_aborts(&f, &dir.join(mode), &run_id, &args, 300, expect, mode);
    }
}

/// The example's own filtered finite difference through the observer node
/// library writes the trace of the built-in `finite_difference` observer
/// with the same cut-off, byte for byte, over the 20 s default scenario
/// (the estimate columns `qdhat*` included).
#[test]
fn the_custom_fd_example_reproduces_the_built_in_finite_difference_byte_for_byte() {
    let dir = scratch("custom-fd");
    let (a, b) = (dir.join("builtin"), dir.join("external"));
    let id = std::process::id();
    let builtin = cosim()
        .arg("run")
        .args(BUILTIN_FD_PD)
        .args(["--set", "observer.cutoff_hz=50", "--force", "--out"])
        .arg(&a)
        .args(["--name", &format!("fd-builtin-{id}")])
        .output()
        .unwrap();
    assert!(builtin.status.success(), "{}", String::from_utf8_lossy(&builtin.stderr));
    let bin = example_bin("custom-fd", "custom-observer");
    let cmd = node_command("observer", &[bin.to_str().unwrap(), "--cutoff-hz", "50"]);
    let external = run(&configs().join("examples/custom-fd.toml"), &b, &["--set", &cmd, "--name", &format!("fd-external-{id}")]);
    assert!(external.status.success(), "{}", String::from_utf8_lossy(&external.stderr));
    assert_eq!(summary(&b)["observer"], "external");
    assert_eq!(summary(&a)["observer"], "finite_difference");
    assert_same_20s_trace(&a, &b, "the external observer");
}

/// An external observer that dies or replies with the wrong joint count or
/// a NaN ends the run with the node and the step named; the trace up to the
/// failure is kept. One announcing another protocol version is refused at
/// the handshake.
#[test]
fn a_failing_external_observer_ends_the_run_naming_node_and_step() {
    let dir = scratch("faulty-observer");
    let f = configs().join("examples/custom-fd.toml");
    let bin = env!("CARGO_BIN_EXE_faulty-observer");
    for (mode, expect) in [
        ("kill", "observer node was killed (SIGKILL) at step 300"),
        ("short", "observer node: Estimate(300) has 2 joints, the robot has 3 joints"),
        ("nan", "observer node: Estimate(300) has a non-finite q̂̇ of joint 2: NaN"),
    ] {
        let run_id = format!("faulty-obs-{mode}-{}", std::process::id());
        let cmd = node_command("observer", &[bin, mode, "300"]);
        assert_aborts(&f, &dir.join(mode), &run_id, &["--set", &cmd], 300, expect, mode);
    }
    let run_id = format!("faulty-obs-version-{}", std::process::id());
    let cmd = node_command("observer", &[bin, "kill", "100000"]);
    let o = cosim()
        .env("COSIM_TEST_HOOK", "observer:version:99")
        .arg("run")
        .arg(&f)
        .args(["--set", "run.duration=1", "--set", "metrics.window_start=0", "--set", &cmd, "--force", "--name", &run_id, "--out"])
        .arg(dir.join("version"))
        .output()
        .unwrap();
    let expected = format!("observer node speaks node protocol version 99, this supervisor version {}", bus::PROTOCOL_VERSION);
    assert_refused(&o, &run_id, &expected);
}

/// A user's law reports diagnostics through `run_law` (its `aux_names`):
/// the READY names them, `Command.aux` carries them and the trace records
/// them under those names, with the values t² and q̂ − q_ref recomputed
/// here from the trace's own `t`, `qhat*` and `qref*` columns.
#[test]
fn an_external_laws_diagnostics_are_recorded_under_their_names() {
    let dir = scratch("aux-law").join("run");
    let cmd = command(&[env!("CARGO_BIN_EXE_aux-law")]);
    let o = run(
        &configs().join("examples/custom-pd.toml"),
        &dir,
        &[
            "--set",
            &cmd,
            "--set",
            "run.duration=1",
            "--set",
            "metrics.window_start=0",
            "--name",
            &format!("aux-law-{}", std::process::id()),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = trace_table(&dir);
    let col = |n: &str| names.iter().position(|c| c == n).unwrap_or_else(|| panic!("no column {n} in {names:?}"));
    let aux = ["t_sq", "ehat_1", "ehat_2", "ehat_3"];
    // The diagnostics sit after the joint columns and before `fault`, as a built-in law's.
    assert_eq!(names[col("s3") + 1..col("fault")], aux);
    assert_eq!(rows.len(), 1001);
    for r in &rows {
        assert_eq!(r[col("t_sq")].to_bits(), (r[col("t")] * r[col("t")]).to_bits(), "t = {}", r[0]);
        for j in 1..=3 {
            let e = r[col(&format!("qhat{j}"))] - r[col(&format!("qref{j}"))];
            assert_eq!(r[col(&format!("ehat_{j}"))].to_bits(), e.to_bits(), "joint {j} at t = {}", r[0]);
        }
    }
    assert!(rows.iter().any(|r| r[col("ehat_1")] != 0.0), "the error columns are all zero");
}
