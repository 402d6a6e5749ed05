//! Helpers of the whole-graph tests: the `cosim` binary, scratch
//! directories, runs and traces.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `cosim` binary built with this test (same profile).
pub fn cosim_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe.parent().and_then(Path::parent).expect("target/<profile>");
    let bin = dir.join("cosim");
    assert!(bin.exists(), "{} not built: run the tests with `cargo test --workspace`", bin.display());
    bin
}

/// A `cosim` command.
pub fn cosim() -> Command {
    Command::new(cosim_bin())
}

/// A fresh scratch directory under the target's tmp directory (gone with `cargo clean`, reused by the next run).
pub fn scratch(name: &str) -> PathBuf {
    let d = cosim_bin().parent().and_then(Path::parent).expect("target/").join("tmp").join(format!("it-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The project's configs/ directory.
pub fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

/// Every scenario file under configs/, sorted.
pub fn all_scenarios() -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    let mut v = Vec::new();
    walk(&configs(), &mut v);
    v.sort();
    v
}

/// Runs `cosim run SCENARIO --out DIR args…` and returns its output.
pub fn run(scenario: &Path, out: &Path, args: &[&str]) -> Output {
    cosim().arg("run").arg(scenario).arg("--out").arg(out).arg("--force").args(args).output().unwrap()
}

/// The summary of a run directory.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The trace bytes of a run directory.
pub fn trace(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("trace.csv")).unwrap()
}

/// Process ids of `cosim node … --run RUN` processes still alive.
pub fn node_processes(run: &str) -> Vec<i32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else { continue };
        let args: Vec<String> = cmd.split(|b| *b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        let is_zombie = std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| s.contains(") Z "));
        if !is_zombie && args.iter().any(|a| a == "node") && args.windows(2).any(|w| w[0] == "--run" && w[1] == run) {
            out.push(pid);
        }
    }
    out
}

/// Whether iceoryx2 still knows a node or a service of run `run`.
pub fn run_leftovers(run: &str) -> (bool, bool) {
    graph::transport::quiet_iceoryx();
    let nodes = graph::discovery::list_nodes().iter().any(|n| n.run == run);
    (nodes, graph::discovery::run_has_services(run))
}

/// The pid of node `role` of run `run`, if alive.
pub fn node_pid(run: &str, role: &str) -> Option<i32> {
    node_processes(run)
        .into_iter()
        .find(|pid| std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| c.split(|b| *b == 0).any(|a| a == role.as_bytes())))
}

/// Waits up to `timeout` for `f`; panics naming `what` otherwise.
pub fn wait_until(what: &str, timeout: std::time::Duration, mut f: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !f() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Starts a long distributed run `run_id` (puma560 CTC, 600 s) into `out`.
pub fn start_long_run(run_id: &str, out: &Path, extra: &[&str]) -> std::process::Child {
    // puma560 CTC stays bounded for 600 s (the docs/papers/000.md path reaches its IK
    // singularity at t ≈ 85 s, about 2 s of wall time for a fast graph).
    start_long_run_of("examples/puma560-ctc.toml", run_id, out, extra)
}

/// Starts a long distributed run `run_id` of `configs/<scenario>` into `out`
/// and waits until it steps.
pub fn start_long_run_of(scenario: &str, run_id: &str, out: &Path, extra: &[&str]) -> std::process::Child {
    let f = configs().join(scenario);
    let child = cosim()
        .arg("run")
        .arg(&f)
        .args(["--set", "run.duration=600", "--name", run_id, "--out"])
        .arg(out)
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_until("the graph to step", std::time::Duration::from_secs(10), || {
        node_processes(run_id).len() == 3 && out.join("trace.csv").metadata().is_ok_and(|m| m.len() > 100_000)
    });
    child
}

/// Binary `bin` of the workspace example package `package`, built for this
/// test's profile when missing.
pub fn example_bin(bin: &str, package: &str) -> PathBuf {
    let path = cosim_bin().with_file_name(bin);
    if !path.exists() {
        let profile = cosim_bin().parent().unwrap().file_name().unwrap().to_string_lossy().to_string();
        let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        c.args(["build", "-p", package]);
        if profile == "release" {
            c.arg("--release");
        }
        assert!(c.status().unwrap().success(), "cannot build {bin}");
    }
    path
}

/// `ROLE.command = [...]` for `--set`.
pub fn node_command(role: &str, args: &[&str]) -> String {
    format!("{role}.command=[{}]", args.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", "))
}
