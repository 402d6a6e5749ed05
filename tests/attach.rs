//! `cosim run --attach ROLE` with real processes: the supervisor waits for
//! a node started by hand from the command it prints, and the graph runs
//! as if it had started the node itself; when nothing attaches, the run
//! ends cleanly.

use std::io::{BufRead, BufReader, Read};
use std::process::Stdio;

use cosim_tests::*;

/// Runs `cosim run --attach ROLE args…` into `out`, starts the command it
/// prints through `sh -c` and returns the run's exit success and stderr.
fn run_attached(role: &str, out: &std::path::Path, args: &[&str]) -> (bool, String) {
    let mut child = cosim()
        .arg("run")
        .args(["--attach", role, "--force", "--out"])
        .arg(out)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    let mut line = String::new();
    // The command is the line after "start it with:".
    loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no command printed: {seen}");
        seen.push_str(&line);
        if line.ends_with("start it with:\n") {
            break;
        }
    }
    line.clear();
    err.read_line(&mut line).unwrap();
    seen.push_str(&line);
    let command = line.strip_prefix("  ").unwrap_or_else(|| panic!("not a command line: {line:?}")).trim_end().to_string();
    let mut node = std::process::Command::new("sh").args(["-c", &command]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    err.read_to_string(&mut seen).unwrap();
    let ok = child.wait().unwrap().success();
    assert!(node.wait().unwrap().success(), "the attached node failed: {command}");
    (ok, seen)
}

/// A built-in controller and an external observer, each started by hand
/// from the printed command, write the trace of the graph cosim starts
/// itself, byte for byte.
#[test]
fn a_node_started_by_hand_from_the_printed_command_runs_the_same_graph() {
    let dir = scratch("attach");
    let id = std::process::id();
    let short = ["--set", "run.duration=2", "--set", "metrics.window_start=0"];

    // A built-in controller: `cosim node controller --run RUN`.
    let plain = dir.join("plain");
    let o =
        cosim().arg("run").args(short).args(["--force", "--name", &format!("attach-plain-{id}"), "--out"]).arg(&plain).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let attached = dir.join("attached");
    let run_id = format!("attach-ctl-{id}");
    let (ok, err) = run_attached("controller", &attached, &[&short[..], &["--name", &run_id]].concat());
    assert!(ok, "{err}");
    assert!(err.contains("for the controller node; start it with:"), "{err}");
    assert!(err.contains(&format!(" node controller --run {run_id}")), "{err}");
    assert!(trace(&plain) == trace(&attached), "the attached controller's trace differs");
    assert!(node_processes(&run_id).is_empty(), "node processes left");

    // An external observer: its own command with COSIM_RUN and COSIM_ROLE.
    let fd = dir.join("fd");
    let o = cosim()
        .arg("run")
        .args(short)
        .args(BUILTIN_FD_PD)
        .args(["--force", "--name", &format!("attach-fd-{id}"), "--out"])
        .arg(&fd)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bin = example_bin("custom-fd", "custom-observer");
    let cmd = node_command("observer", &[bin.to_str().unwrap(), "--cutoff-hz", "50"]);
    let ext = dir.join("external");
    let run_id = format!("attach-obs-{id}");
    let scenario = configs().join("examples/custom-fd.toml");
    let args = [&[scenario.to_str().unwrap()], &short[..], &["--set", &cmd, "--name", &run_id]].concat();
    let (ok, err) = run_attached("observer", &ext, &args);
    assert!(ok, "{err}");
    assert!(err.contains(&format!("COSIM_RUN={run_id} COSIM_ROLE=observer {} --cutoff-hz 50", bin.display())), "{err}");
    assert_eq!(summary(&ext)["observer"], "external");
    assert!(trace(&fd) == trace(&ext), "the attached external observer's trace differs from the built-in finite difference's");
}

/// When nothing attaches within --connect-timeout the run fails with a
/// message saying what it waited for, exits nonzero, and leaves no node
/// process, no iceoryx2 node or service of the run, and no trace.
#[test]
fn a_run_that_nothing_attaches_to_ends_cleanly() {
    let dir = scratch("attach-none");
    let run_id = format!("attach-none-{}", std::process::id());
    let o = cosim()
        .arg("run")
        .args(["--attach", "controller", "--connect-timeout", "1", "--force", "--name", &run_id, "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let err = assert_refused(&o, &run_id, "nothing attached as the controller node within 1s (start it with: ");
    assert!(err.contains(&format!("node controller --run {run_id})")), "{err}");
    assert!(!dir.join("run/trace.csv").exists(), "a trace was written");
    assert_eq!(run_leftovers(&run_id), (false, false), "iceoryx2 nodes or services of the run left");
}

/// A node placed on another host cannot also be attached here: refused
/// before anything starts, naming the placement.
#[test]
fn attaching_a_node_placed_on_another_host_is_refused_before_anything_starts() {
    let dir = scratch("attach-remote");
    let run_id = format!("attach-remote-{}", std::process::id());
    let o = cosim()
        .arg("run")
        .args([
            "--attach",
            "controller",
            "--place",
            "controller=remote",
            "--listen",
            "tcp/127.0.0.1:1",
            "--insecure",
            "--name",
            &run_id,
            "--out",
        ])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_refused(&o, &run_id, "--attach controller: the scenario's [placement] puts the controller on another host");
    assert!(!dir.join("run").exists(), "a run directory was made");
    assert_eq!(run_leftovers(&run_id), (false, false), "iceoryx2 nodes or services of the run left");
}
