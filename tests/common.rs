//! Helpers of the whole-graph tests: the `cosim` binary, scratch
//! directories, runs and traces.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod cargo_env;
mod skip;
pub use cargo_env::outside_cargo_test;
pub use skip::{skip, skips_file};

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

/// The column `name` of a [`trace_table`].
pub fn column(table: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let j = table.0.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    table.1.iter().map(|r| r[j]).collect()
}

/// The built-in `[drive]`'s motor keys equal to the test drive FMUs'
/// parameters (tests/fmus/dcmotor, tests/fmus/motor).
pub const DCMOTOR_BUILT_IN: &str = "resistance = 1.2\ninductance = 2.0e-3\ntorque_constant = 0.2\nback_emf = 0.2\nefficiency = 0.9\nbus_voltage = 48\ncurrent_kp = 12.566370614359172\ncurrent_ki = 7539.822368615503\n";

/// The trace of a run directory as its column names and rows of numbers.
pub fn trace_table(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(String::from).collect();
    (names, lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect())
}

/// Checks the trace of the run in `dir` against a live actuator loss on
/// joint 2 that took effect at step `from` with applied = 0.6 × commanded:
/// before it, applied = commanded and no fault bit; from it on, the loss
/// and the bit. Returns the number of steps from `from` on.
pub fn assert_joint2_loss_from(dir: &Path, from: u64) -> usize {
    let csv = String::from_utf8(trace(dir)).unwrap();
    let mut lines = csv.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| cols.iter().position(|c| *c == n).unwrap();
    let (cmd, act, flag) = (at("tau_cmd2"), at("tau_act2"), at("fault"));
    let mut after = 0;
    for (k, row) in lines.enumerate() {
        let f: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        if (k as u64) < from {
            assert!(f[act] == f[cmd] && f[flag] == 0.0, "step {k}: changed before the fault");
        } else {
            assert!((f[act] - 0.6 * f[cmd]).abs() <= 1e-12 * f[cmd].abs().max(1.0), "step {k}: {} vs 0.6 × {}", f[act], f[cmd]);
            assert_eq!(f[flag], 1.0, "step {k}: the fault bit");
            after += 1;
        }
    }
    after
}

/// Runs `scenario` for 1 s into `out` as run `run_id` (plus `args`, which
/// start a node that fails at step `step`) and checks what the supervisor
/// makes of it: the run fails, `summary.json` says `aborted` with exactly
/// `reason`, steps 0 to `step` − 1 are in the trace, and no node process of
/// the run is left. `what` names the case in the messages.
pub fn assert_aborts(scenario: &Path, out: &Path, run_id: &str, args: &[&str], step: usize, reason: &str, what: &str) {
    let mut all = vec!["--set", "run.duration=1", "--set", "metrics.window_start=0", "--name", run_id];
    all.extend(args);
    let o = run(scenario, out, &all);
    assert!(!o.status.success(), "{what}: the run succeeded");
    let s = summary(out);
    assert_eq!(s["status"], "aborted", "{what}");
    assert_eq!(s["reason"].as_str().unwrap(), reason, "{what}");
    let rows = String::from_utf8_lossy(&trace(out)).lines().count() - 1;
    assert_eq!(rows, step, "{what}: trace rows");
    assert!(node_processes(run_id).is_empty(), "{what}: node processes left");
}

/// Checks that run `run_id`, whose output is `o`, failed with `expected` on
/// stderr and left no node process; its stderr.
pub fn assert_refused(o: &Output, run_id: &str, expected: &str) -> String {
    assert!(!o.status.success(), "the run succeeded");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains(expected), "{expected:?} not in {err}");
    assert!(node_processes(run_id).is_empty(), "node processes left");
    err
}

/// Runs `scenario` into `dir/never` and checks it is refused before a graph
/// starts: exit 2, `key` and `expected` in the message, no node process
/// and no trace. Returns the message.
pub fn assert_refused_before_start(dir: &Path, scenario: &Path, key: &str, expected: &str) -> String {
    let run_id = format!("refused-{}", std::process::id());
    let out = dir.join("never");
    let o = run(scenario, &out, &["--name", &run_id]);
    assert_eq!(o.status.code(), Some(2), "{}: {}", scenario.display(), String::from_utf8_lossy(&o.stderr));
    let err = assert_refused(&o, &run_id, expected);
    assert!(err.contains(key), "{}: {key} not in {err}", scenario.display());
    assert!(!out.join("trace.csv").exists(), "{}: a run started", scenario.display());
    err
}

/// `--set`s making the default scenario what configs/examples/custom-fd.toml
/// runs with an external observer: the built-in `finite_difference`
/// observer under the examples' PD (kp 200, kd 30).
pub const BUILTIN_FD_PD: [&str; 8] =
    ["--set", "observer.kind=finite_difference", "--set", "controller.kind=pd", "--set", "controller.kp=200", "--set", "controller.kd=30"];

/// Checks that run directories `a` and `b` hold the same trace, byte for
/// byte, of the default 20 s at 1 ms (20,001 rows and the header); `what`
/// names `b`'s side.
pub fn assert_same_20s_trace(a: &Path, b: &Path, what: &str) {
    let (ta, tb) = (trace(a), trace(b));
    assert_eq!(String::from_utf8_lossy(&ta).lines().count(), 20_002, "20 s at 1 ms plus the header");
    assert!(ta == tb, "{what}'s trace differs from the built-in one's");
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
    let nodes = graph::discovery::list_nodes().unwrap().iter().any(|n| n.run == run);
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

/// The step run `run` is at, from `cosim ps --json`; None while it is not listed.
pub fn ps_step(run: &str) -> Option<u64> {
    let o = cosim().args(["ps", "--json"]).output().unwrap();
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).ok()?;
    json.as_array()?.iter().find(|r| r["run"] == run)?["step"].as_u64()
}

/// Waits until run `run` has stepped past `step` (an event, not a sleep;
/// 60 s is only a hang guard).
pub fn wait_past_step(run: &str, step: u64) {
    wait_until(&format!("run {run} to pass step {step}"), Duration::from_secs(120), || ps_step(run).is_some_and(|k| k > step));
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
    // 60 s: a hang guard for a loaded machine, not a start-up bound.
    wait_until("the graph to step", std::time::Duration::from_secs(120), || {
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
        outside_cargo_test(&mut c).args(["build", "-p", package]);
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

/// tmux is there (`scripts/test` installs it where it is missing).
pub fn ensure_tmux() {
    let has = Command::new("tmux").arg("-V").output().is_ok_and(|o| o.status.success());
    assert!(has, "tmux is missing: run scripts/test, which installs Debian's tmux");
}

/// A tmux server of its own (socket `-L`), so the test meets no other session.
pub struct Tmux {
    socket: String,
    /// The session's name (the target of `send-keys -t`).
    pub session: String,
    /// Where the shell writes the command's exit status.
    status: PathBuf,
}

impl Tmux {
    /// Starts `command` in a detached 120×40 session `name` on a server of
    /// its own; the shell records its exit status in a file (tmux's
    /// `pane_dead_status` is sometimes left empty, and a dead pane's last
    /// output sometimes lost).
    pub fn start(name: &str, command: &str, dir: &std::path::Path) -> Tmux {
        let status = dir.join(format!("{name}.status"));
        let _ = std::fs::remove_file(&status);
        let t = Tmux { socket: format!("cosim-test-{}-{name}", std::process::id()), session: name.into(), status };
        // The shell stays a while so that the screen left behind can be read.
        let line = format!("{command}; echo $? > {}; sleep 60", t.status.display());
        t.run(&["new-session", "-d", "-s", name, "-x", "120", "-y", "40", &line]);
        t
    }

    /// Waits for the pane's process to exit (300 s: a hang guard, not a
    /// bound on the run); its exit status.
    pub fn wait_exit(&self, what: &str) -> i32 {
        let start = Instant::now();
        loop {
            if let Ok(s) = std::fs::read_to_string(&self.status)
                && let Ok(code) = s.trim().parse()
            {
                return code;
            }
            assert!(start.elapsed() < Duration::from_secs(300), "the command did not exit on {what}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn cmd(&self) -> Command {
        let mut c = Command::new("tmux");
        c.args(["-L", &self.socket]);
        c
    }

    /// Runs `tmux ARGS` on this server; its stdout.
    pub fn run(&self, args: &[&str]) -> String {
        let o = self.cmd().args(args).output().unwrap();
        assert!(o.status.success(), "tmux {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// The visible screen.
    pub fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", &self.session])
    }

    /// Polls the screen until `ok` holds (bounded); returns that screen.
    pub fn wait_screen(&self, what: &str, timeout: Duration, ok: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            assert!(start.elapsed() < timeout, "timed out waiting for {what}; the screen:\n{s}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd().arg("kill-server").output();
    }
}

/// The FMI 2.0 model description of a co-simulation FMU described by the
/// FMI 3.0 `xml` (its `Float64` variables as `Real` ones, the same value
/// references, causalities, units and starts), for `tests/fmus/fmi2/face.c`.
pub fn fmi2_description(xml: &str) -> String {
    let md = fmi::ModelDescription::parse(xml).unwrap();
    let id = md.co_simulation.clone().expect("a co-simulation FMU");
    let mut out = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\">\n<CoSimulation modelIdentifier=\"{id}\"/>\n<ModelVariables>\n",
        md.model_name, md.instantiation_token
    );
    for v in &md.float64 {
        let causality = match v.causality {
            fmi::Causality::Input => "input",
            fmi::Causality::Output => "output",
            fmi::Causality::Parameter => "parameter",
            fmi::Causality::Independent => "independent",
            fmi::Causality::Other => "local",
        };
        let unit = v.unit.as_ref().map(|u| format!(" unit=\"{u}\"")).unwrap_or_default();
        let start = v.start.map(|x| format!(" start=\"{x:e}\"")).unwrap_or_default();
        out += &format!(
            "<ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"{causality}\"><Real{unit}{start}/></ScalarVariable>\n",
            v.name, v.reference
        );
    }
    out + "</ModelVariables>\n<ModelStructure/>\n</fmiModelDescription>\n"
}

/// The C `sources` of an FMU written against FMI 3.0, described by the FMI
/// 3.0 `xml`, built as the FMI 2.0 co-simulation FMU `dir/<id>.fmu` with
/// `tests/fmus/fmi2/face.c` beside them.
pub fn fmi2_c_fmu(dir: &Path, id: &str, sources: &[PathBuf], xml: &str) -> PathBuf {
    let description = dir.join(format!("{id}.fmi2.xml"));
    std::fs::write(&description, fmi2_description(xml)).unwrap();
    let face = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/fmi2/face.c");
    let sources: Vec<PathBuf> = sources.iter().cloned().chain([face]).collect();
    c_fmu(dir, id, &[], &sources, &description)
}

/// Compiles the model in `model_dir` (`config.h`, `model.c`,
/// `FMI<version>.xml`) on the Reference FMUs' framework
/// (tests/fmus/reference, BSD-2-Clause) for FMI `version` (2 or 3), with
/// extra `defines`, into `dir/<id>.fmu`.
pub fn framework_fmu(dir: &Path, model_dir: &Path, id: &str, version: u8, defines: &[&str]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let framework = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/reference");
    let include = framework.join("include");
    let version_flag = format!("-DFMI_VERSION={version}");
    let mut flags: Vec<&std::ffi::OsStr> =
        vec![version_flag.as_ref(), "-DDISABLE_PREFIX".as_ref(), "-I".as_ref(), include.as_os_str(), "-I".as_ref(), model_dir.as_os_str()];
    flags.extend(defines.iter().map(std::ffi::OsStr::new));
    let functions = framework.join(format!("src/fmi{version}Functions.c"));
    let sources = [functions, framework.join("src/cosimulation.c"), model_dir.join("model.c")];
    c_fmu(dir, id, &flags, &sources, &model_dir.join(format!("FMI{version}.xml")))
}

/// Compiles the C `sources` (with `flags`) into a shared library and packs
/// it with `description` (modelDescription.xml) into `dir/<id>.fmu` as the
/// FMU `id` for x86_64 Linux; `CC` names the compiler (default `cc`).
pub fn c_fmu(dir: &Path, id: &str, flags: &[&std::ffi::OsStr], sources: &[PathBuf], description: &Path) -> PathBuf {
    let so = dir.join(format!("{id}.so"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .args(["-shared", "-fPIC", "-O2"])
        .args(flags)
        .args(sources)
        .args(["-lm", "-o"])
        .arg(&so)
        .output()
        .unwrap_or_else(|e| panic!("{cc}: {e}"));
    assert!(o.status.success(), "{cc} {id}: {}", String::from_utf8_lossy(&o.stderr));
    let xml = std::fs::read(description).unwrap();
    // FMI 2.0 names the platform linux64, FMI 3.0 x86_64-linux.
    let platform = if String::from_utf8_lossy(&xml).contains("fmiVersion=\"2.0\"") { "linux64" } else { "x86_64-linux" };
    let mut z = fmi::archive::Zip::default();
    z.add("modelDescription.xml", &xml, false).unwrap();
    z.add(&format!("binaries/{platform}/{id}.so"), &std::fs::read(&so).unwrap(), true).unwrap();
    let fmu = dir.join(format!("{id}.fmu"));
    std::fs::write(&fmu, z.finish().unwrap()).unwrap();
    fmu
}
