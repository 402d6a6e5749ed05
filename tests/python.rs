//! The Python package (issue 16) with real processes: `pip install ./python`
//! into the tests' venv, then a Python PD that writes the built-in PD's trace
//! byte for byte, `cosim.run` with both engines, the NN example's
//! convergence, computed-torque control on `node.model()` against the
//! built-in `ctc`, and a Python node that dies, raises, hangs, replies
//! wrongly or speaks another protocol version.

use std::path::{Path, PathBuf};
use std::time::Duration;

use cosim_tests::*;

mod pyenv;

/// `command = [...]` for `--set`.
fn command(args: &[&str]) -> String {
    format!("controller.command=[{}]", args.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", "))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/python").join(name)
}

fn text(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The built-in `pd` with the example's gains over the 20 s default scenario.
fn builtin_pd(out: &Path, name: &str) {
    let o = cosim()
        .arg("run")
        .args(["--set", "controller.kind=pd", "--set", "controller.kp=200", "--set", "controller.kd=30", "--force", "--out"])
        .arg(out)
        .args(["--name", name])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// examples/python/pd.py through the package writes the built-in `pd`'s
/// trace byte for byte over the 20 s default scenario, distributed.
#[test]
fn the_python_pd_reproduces_the_built_in_pd_byte_for_byte() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-pd");
    let (a, b) = (dir.join("builtin"), dir.join("python"));
    let id = std::process::id();
    builtin_pd(&a, &format!("pd-builtin-py-{id}"));
    let cmd = command(&[&text(&py), &text(&example("pd.py")), "--kp", "200", "--kd", "30"]);
    let o = run(&configs().join("examples/python-pd.toml"), &b, &["--set", &cmd, "--name", &format!("pd-python-{id}")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&b)["controller"], "external");
    assert_same_20s_trace(&a, &b, "the Python PD");
}

/// `cosim.run` returns the summary and a structured trace equal to the run
/// directory's files (checked in Python against the csv module), for both
/// engines; the distributed trace equals `cosim run`'s for the same keys.
#[test]
fn cosim_run_returns_summary_and_trace_for_both_engines() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-run");
    let o = std::process::Command::new(&py).arg(pyenv::script("run_engines.py")).arg(&dir).output().unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    for l in &lines {
        assert_eq!(l["status"], "ok", "{l}");
        assert_eq!(l["steps"], 501, "{l}");
        assert_eq!(l["rows"], 501, "{l}");
    }
    let cli = dir.join("cli");
    let sets = ["run.duration=0.5", "metrics.window_start=0.1", "controller.kind=pd", "controller.kp=200", "controller.kd=[30, 30, 30]"];
    let mut c = cosim();
    c.arg("run").arg("--force").arg("--out").arg(&cli).args(["--name", &format!("py-cli-{}", std::process::id())]);
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(trace(&cli) == trace(&dir.join("distributed")), "cosim.run's distributed trace differs from cosim run's");
    assert!(trace(&cli) == trace(&dir.join("in-process")), "cosim.run's in-process trace differs from cosim run's");
}

/// The NN-augmented PD converges on elbow3: over the metrics window every
/// joint's RMSE is a tenth of the plain PD's or less, and the last second's
/// largest error is below 0.01 rad (recomputed from the trace).
#[test]
fn the_nn_example_converges_on_elbow3() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-nn");
    let (a, b) = (dir.join("pd"), dir.join("nn"));
    let id = std::process::id();
    builtin_pd(&a, &format!("nn-pd-{id}"));
    let cmd = command(&[&text(&py), &text(&example("nn_pd.py"))]);
    let o = run(&configs().join("examples/python-nn-pd.toml"), &b, &["--set", &cmd, "--name", &format!("nn-python-{id}")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (pd, nn) = (summary(&a), summary(&b));
    for j in 0..3 {
        let (p, n) = (pd["metrics"][j]["rmse"].as_f64().unwrap(), nn["metrics"][j]["rmse"].as_f64().unwrap());
        assert!(n <= p / 10.0, "joint {}: NN rmse {n} vs PD {p}", j + 1);
    }
    let csv = String::from_utf8_lossy(&trace(&b)).into_owned();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, e) = (col("t"), [col("e1"), col("e2"), col("e3")]);
    let mut worst = 0.0f64;
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        if v[t] >= 19.0 {
            worst = e.iter().fold(worst, |w, &i| w.max(v[i].abs()));
        }
    }
    assert!(worst < 0.01, "last second's max |e| = {worst}");
}

/// A Python node that is killed, raises in its law, sleeps past the step
/// deadline or replies with the wrong joint count ends the run with the
/// node and the step named; the trace up to the failure is kept.
#[test]
fn a_failing_python_controller_ends_the_run_naming_node_and_step() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-faulty");
    let f = configs().join("examples/python-pd.toml");
    let script = text(&pyenv::script("faulty_law.py"));
    for (mode, expect, extra) in [
        ("kill", "controller node was killed (SIGKILL) at step 300", &[][..]),
        (
            "raise",
            "controller node failed: step 300: Python exception ZeroDivisionError: division by zero (at faulty_law.py:25 in law)",
            &[][..],
        ),
        ("sleep", "controller node: no Command(300) within the step deadline 1s (hung?)", &["--step-deadline", "1"][..]),
        ("short", "controller node: Command(300) has 2 joint torques, the robot has 3 joints", &[][..]),
    ] {
        let run_id = format!("py-faulty-{mode}-{}", std::process::id());
        let cmd = command(&[&text(&py), &script, mode, "300"]);
        let mut args = vec!["--set", cmd.as_str()];
        args.extend(extra);
        assert_aborts(&f, &dir.join(mode), &run_id, &args, 300, expect, mode);
    }
}

/// A Python controller that starts a child process and prints: the child
/// ends with the run (the node's process group), and what the node printed
/// goes to `cosim run`'s standard error, so `--json` stays one JSON document.
#[test]
fn a_python_nodes_child_ends_with_the_run_and_its_output_stays_out_of_json() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-fork");
    let run_id = format!("py-fork-{}", std::process::id());
    let marker = format!("cosim-test-child-of-{run_id}");
    let cmd = command(&[&text(&py), &text(&pyenv::script("faulty_law.py")), "fork", "0", &marker]);
    // Files, not pipes: a child that outlived the run would hold a pipe open.
    let (stdout, stderr) = (dir.join("stdout"), dir.join("stderr"));
    let mut c = cosim()
        .arg("run")
        .arg(configs().join("examples/python-pd.toml"))
        .args(["--set", "run.duration=0.5", "--set", "metrics.window_start=0", "--set", &cmd, "--json", "--force", "--out"])
        .arg(dir.join("run"))
        .args(["--name", &run_id])
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .unwrap();
    wait_until("the run to end", Duration::from_secs(120), || c.try_wait().unwrap().is_some());
    let err = std::fs::read_to_string(&stderr).unwrap();
    assert!(c.wait().unwrap().success(), "{err}");
    let out = std::fs::read_to_string(&stdout).unwrap();
    let json: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}): {out}"));
    assert_eq!(json["status"], "ok", "{json}");
    assert!(err.contains("the controller's own output"), "{err}");
    let child_alive = || {
        std::fs::read_dir("/proc")
            .unwrap()
            .flatten()
            .any(|e| std::fs::read(e.path().join("cmdline")).is_ok_and(|c| c.split(|b| *b == 0).any(|a| a == marker.as_bytes())))
    };
    wait_until("the node's child to end with the run", Duration::from_secs(120), || !child_alive());
}

/// A Python node announcing another protocol version is refused at the
/// handshake with both versions named; the run does not start.
#[test]
fn a_python_node_of_another_protocol_version_is_refused() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-version");
    let run_id = format!("py-version-{}", std::process::id());
    let cmd = command(&[&text(&py), &text(&pyenv::script("faulty_law.py")), "none", "0"]);
    let o = cosim()
        .env("COSIM_TEST_HOOK", "controller:version:99")
        .arg("run")
        .arg(configs().join("examples/python-pd.toml"))
        .args(["--set", "run.duration=1", "--set", "metrics.window_start=0", "--set", &cmd, "--force", "--out"])
        .arg(dir.join("run"))
        .args(["--name", &run_id])
        .output()
        .unwrap();
    let expected = format!("controller node speaks node protocol version 99, this supervisor version {}", bus::PROTOCOL_VERSION);
    assert_refused(&o, &run_id, &expected);
}

/// examples/python/pass_through.py (cosim.ObserverNode) as the observer
/// node writes the built-in `pass_through` observer's trace byte for byte,
/// distributed.
#[test]
fn the_python_pass_through_observer_reproduces_the_built_in_one() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-observer");
    let (a, b) = (dir.join("builtin"), dir.join("python"));
    let id = std::process::id();
    let common = ["--set", "run.duration=5"];
    let o = cosim()
        .arg("run")
        .args(common)
        .args(["--set", "observer.kind=pass_through", "--force", "--out"])
        .arg(&a)
        .args(["--name", &format!("obs-builtin-py-{id}")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cmd = format!("observer.command=[{:?}, {:?}]", text(&py), text(&example("pass_through.py")));
    let o = cosim()
        .arg("run")
        .args(common)
        .args(["--set", "observer.kind=external", "--set", &cmd, "--force", "--out"])
        .arg(&b)
        .args(["--name", &format!("obs-python-{id}")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&b)["observer"], "external");
    let (ta, tb) = (trace(&a), trace(&b));
    assert_eq!(String::from_utf8_lossy(&ta).lines().count(), 5_002, "5 s at 1 ms plus the header");
    assert!(ta == tb, "the Python observer's trace differs from the built-in pass_through's");
}

/// Columns `names` of a trace, one row per step.
fn columns(dir: &Path, names: &[String]) -> Vec<Vec<f64>> {
    let csv = String::from_utf8(trace(dir)).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> = names.iter().map(|n| header.iter().position(|h| h == n).unwrap_or_else(|| panic!("no column {n}"))).collect();
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            at.iter().map(|&i| v[i]).collect()
        })
        .collect()
}

/// tests/python/ctc_model.py, computed-torque control in NumPy on
/// `node.model()` with the built-in `ctc`'s gains (Kp 150, Kd 20), follows
/// the built-in `ctc` over 3 s of the default scenario (elbow3, the true
/// plant 1.2 × nominal, friction, disturbance) with the nominal links
/// scaled by 0.85, distributed: q within 1e-12 rad and τ_cmd within
/// 1e-10 N·m at every step (|τ| up to 370 N·m). Not byte for byte: NumPy's
/// `M @ v` (BLAS, possibly fused multiply-adds) sums in another order than
/// nalgebra's column-by-column product, a few ulp of τ (measured 1.1e-13
/// N·m, q equal); the margin, over 100 ×, is for another BLAS kernel. The
/// script also checks every step's model against elbow3's closed form,
/// written out in NumPy from docs/papers/000.md §2.4 with masses and
/// inertias × 0.85 (the scaled nominal is computed by the DH chain, RNEA
/// and CRBA): M symmetric positive definite, M, C q̇ and G within 1e-12
/// (measured 1e-15).
#[test]
fn a_python_ctc_on_node_model_follows_the_built_in_ctc() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-ctc");
    let (a, b, report) = (dir.join("builtin"), dir.join("python"), dir.join("model.json"));
    let id = std::process::id();
    let common = ["--set", "run.duration=3", "--set", "metrics.window_start=1", "--set", "uncertainty.nominal_link_scale=0.85", "--force"];
    let o = cosim()
        .arg("run")
        .args(common)
        .args(["--set", "controller.kind=ctc", "--out"])
        .arg(&a)
        .args(["--name", &format!("ctc-builtin-py-{id}")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cmd = command(&[&text(&py), &text(&pyenv::script("ctc_model.py")), &text(&report), "--kp", "150", "--kd", "20"]);
    let o = cosim()
        .arg("run")
        .args(common)
        .args(["--set", "controller.kind=external", "--set", &cmd, "--out"])
        .arg(&b)
        .args(["--name", &format!("ctc-python-{id}")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&b)["controller"], "external");

    let names: Vec<String> = ["q", "tau_cmd"].iter().flat_map(|c| (1..=3).map(move |j| format!("{c}{j}"))).collect();
    let (ca, cb) = (columns(&a, &names), columns(&b, &names));
    assert_eq!(ca.len(), 3_001, "3 s at 1 ms");
    assert_eq!(cb.len(), ca.len());
    let (mut dq, mut dtau) = (0.0f64, 0.0f64);
    for (k, (ra, rb)) in ca.iter().zip(&cb).enumerate() {
        for j in 0..3 {
            dq = dq.max((ra[j] - rb[j]).abs());
            dtau = dtau.max((ra[3 + j] - rb[3 + j]).abs());
        }
        assert!(dq <= 1e-12 && dtau <= 1e-10, "step {k}: |Δq| {dq:e} rad, |Δτ| {dtau:e} N·m");
    }
    eprintln!("Python CTC vs built-in ctc over 3 s: max |Δq| {dq:e} rad, max |Δτ_cmd| {dtau:e} N·m");

    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let f = |k: &str| m[k].as_f64().unwrap_or_else(|| panic!("{k} in {m}"));
    assert_eq!(m["steps"], 3_001, "{m}");
    assert_eq!(f("nominal_link_scale"), 0.85, "{m}");
    assert!(f("asymmetry") == 0.0, "M not symmetric: {m}");
    assert!(f("min_eigenvalue") > 0.1, "M not positive definite: {m}");
    for k in ["m", "cqd", "g"] {
        assert!(f(k) <= 1e-12, "{k} differs from the closed form: {m}");
    }
}

/// A Python law names its diagnostics when it joins
/// (`ControllerNode(aux_names=…)`) and sends them with each reply: the trace
/// records them under those names, with the values t² and q̂ − q_ref
/// recomputed here from the trace's own `t`, `qhat*` and `qref*` columns.
#[test]
fn a_python_laws_diagnostics_are_recorded_under_their_names() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-aux").join("run");
    let cmd = command(&[&text(&py), &text(&pyenv::script("aux_law.py"))]);
    let o = run(
        &configs().join("examples/python-pd.toml"),
        &dir,
        &["--set", &cmd, "--set", "run.duration=1", "--set", "metrics.window_start=0", "--name", &format!("py-aux-{}", std::process::id())],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = trace_table(&dir);
    let col = |n: &str| names.iter().position(|c| c == n).unwrap_or_else(|| panic!("no column {n} in {names:?}"));
    assert_eq!(names[col("s3") + 1..col("fault")], ["t_sq", "ehat_1", "ehat_2", "ehat_3"]);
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

/// `cosim.run` checks its input as `cosim run` does, with the same code: it
/// keeps an existing run directory unless `force=True`, reads the scenario
/// through the bounded reader (`/dev/zero` and a FIFO are refused, not
/// read), and refuses a bad name, a bad step deadline and an external node
/// in-process with `cosim run`'s own words (the argument's Python name).
#[test]
fn cosim_run_checks_its_input_as_cosim_run_does() {
    let py = pyenv::cosim_python();
    let dir = scratch("python-checks");
    let fifo = dir.join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string; mkfifo has no other preconditions.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
    let external = configs().join("examples/custom-pd.toml");
    let mut child = std::process::Command::new(&py)
        .arg(pyenv::script("run_checks.py"))
        .args([&dir, &fifo, &external])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Reading the FIFO would block for ever: a guard against a hang, not a speed bound.
    wait_until("run_checks.py to finish", Duration::from_secs(600), || child.try_wait().unwrap().is_some());
    let o = child.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let said: std::collections::HashMap<String, String> = out
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .map(|v| (v["case"].as_str().unwrap().to_string(), v["text"].as_str().unwrap().to_string()))
        .collect();
    for case in ["first", "forced"] {
        assert_eq!(said[case], "ok", "{case}");
    }
    // What cosim run says for the same input (its argument names are flags).
    let cli = |args: &[&std::ffi::OsStr]| {
        let o = cosim().arg("run").args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "cosim run {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).trim().strip_prefix("error: ").unwrap().to_string()
    };
    let os = |s: &str| std::ffi::OsString::from(s);
    let kept = dir.join("kept");
    let ip = os("--in-process");
    let out_of = |p: &Path| [os("--out"), p.as_os_str().to_owned()];
    let cases: [(&str, Vec<std::ffi::OsString>, &str, &str); 6] = [
        ("again", [vec![ip.clone()], out_of(&kept).to_vec()].concat(), "", ""),
        ("zero", [vec![os("/dev/zero"), ip.clone()], out_of(&dir.join("zero")).to_vec()].concat(), "", ""),
        ("fifo", [vec![fifo.clone().into_os_string(), ip.clone()], out_of(&dir.join("fifo-run")).to_vec()].concat(), "", ""),
        ("name", [vec![ip.clone(), os("--name"), os("a b")], out_of(&dir.join("name")).to_vec()].concat(), "--name", "name"),
        (
            "deadline",
            [vec![os("--step-deadline"), os("0")], out_of(&dir.join("deadline")).to_vec()].concat(),
            "--step-deadline",
            "step_deadline",
        ),
        ("external", [vec![external.clone().into_os_string(), ip.clone()], out_of(&dir.join("external")).to_vec()].concat(), "", ""),
    ];
    for (case, args, flag, arg) in cases {
        let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        let mut want = cli(&args);
        if !flag.is_empty() {
            want = want.replacen(flag, arg, 1);
        }
        if case == "again" {
            want += " (in Python: force=True)";
        }
        assert_eq!(said[case], want, "{case}");
    }
    assert!(said["zero"].contains("not a regular file") && said["fifo"].contains("not a regular file"), "{said:?}");
}
