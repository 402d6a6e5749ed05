//! Issue 29, "nothing a user does destroys data or hangs", through the real
//! `cosim` binary: export never writes over its input or an existing file
//! (and a failed export leaves nothing under the output's name); URDF files
//! that are devices, FIFOs, huge or deeply nested are refused at once; bad
//! joint limits, too many faults, huge sweep grids, out-of-range `--wait`
//! and bad `--listen` endpoints are refused (exit 2) before anything starts
//! or is written; `cosim ps --all` lists stale graphs without removing them.
//!
//! Commands that the old code hung in run under a generous time limit, a
//! safety net only: every test waits for the command's exit or the event.

use crate::common::{cosim, text, tmp};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A command's output; a command still running after `limit` (a safety
/// net far above what a refusal takes) is killed and the test fails.
fn output_within(mut c: Command, limit: Duration) -> Output {
    let mut child = c.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let o = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.read_to_end(&mut v);
        v
    });
    let e = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = err.read_to_end(&mut v);
        v
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{c:?} still running after {limit:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Output { status, stdout: o.join().unwrap(), stderr: e.join().unwrap() }
}

const LIMIT: Duration = Duration::from_secs(120);

// ---------------------------------------------------------------- export

fn short_run(dir: &Path) -> PathBuf {
    let run = dir.join("run");
    let o = cosim()
        .args(["run", "--in-process", "--set", "run.duration=0.2", "--set", "metrics.window_start=0", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    run
}

fn export(args: &[&std::ffi::OsStr]) -> Output {
    output_within(
        {
            let mut c = cosim();
            c.arg("export").args(args);
            c
        },
        LIMIT,
    )
}

#[test]
fn export_refuses_an_output_that_is_one_of_its_inputs() {
    let d = tmp("export-input");
    let run = short_run(&d);
    let trace = std::fs::read(run.join("trace.csv")).unwrap();
    let config = std::fs::read(run.join("config.toml")).unwrap();
    std::fs::hard_link(run.join("trace.csv"), d.join("hard.csv")).unwrap();
    std::os::unix::fs::symlink(run.join("config.toml"), d.join("soft.toml")).unwrap();
    for out in [run.join("trace.csv"), run.join("./config.toml"), run.join("summary.json"), d.join("hard.csv"), d.join("soft.toml")] {
        let o = export(&[run.as_os_str(), "--out".as_ref(), out.as_os_str(), "--force".as_ref()]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "--out {}: {t}", out.display());
        assert!(t.contains("--out") && t.contains("input"), "--out {}: {t}", out.display());
    }
    assert_eq!(std::fs::read(run.join("trace.csv")).unwrap(), trace, "the trace changed");
    assert_eq!(std::fs::read(run.join("config.toml")).unwrap(), config, "config.toml changed");
}

#[test]
fn export_refuses_an_existing_output_without_force_and_a_failed_export_leaves_no_partial_file() {
    let d = tmp("export-existing");
    let run = short_run(&d);
    let good = d.join("good.mcap");
    let o = export(&[run.as_os_str(), "--out".as_ref(), good.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o));
    let bytes = std::fs::read(&good).unwrap();
    assert!(bytes.len() > 1000);
    // An existing file is not overwritten without --force.
    let o = export(&[run.as_os_str(), "--out".as_ref(), good.as_os_str()]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("exists") && t.contains("--force"), "{t}");
    assert_eq!(std::fs::read(&good).unwrap(), bytes);
    // The default output (RUN/run.mcap) likewise.
    assert!(export(&[run.as_os_str()]).status.success());
    let o = export(&[run.as_os_str()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(export(&[run.as_os_str(), "--force".as_ref()]).status.success());
    // A run whose trace ends mid-row: the export fails after writing part of
    // its output; nothing is left under the output's name, and the earlier
    // good file stays as it was.
    let bad = d.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    for f in ["config.toml", "summary.json"] {
        std::fs::copy(run.join(f), bad.join(f)).unwrap();
    }
    let trace = std::fs::read_to_string(run.join("trace.csv")).unwrap();
    let mid = trace.len() / 2;
    let row = mid + trace[mid..].find('\n').unwrap() + 1;
    let cut = row + trace[row..].match_indices(',').nth(2).unwrap().0 + 1;
    std::fs::write(bad.join("trace.csv"), &trace[..cut]).unwrap();
    let o = export(&[bad.as_os_str(), "--out".as_ref(), good.as_os_str(), "--force".as_ref()]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("trace.csv line"), "{t}");
    assert_eq!(std::fs::read(&good).unwrap(), bytes, "the failed export changed the earlier good file");
    let fresh = d.join("fresh.mcap");
    let o = export(&[bad.as_os_str(), "--out".as_ref(), fresh.as_os_str()]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(!fresh.exists(), "a failed export left {}", fresh.display());
    let mut names: Vec<String> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["bad", "good.mcap", "run"], "temporary files left behind");
}

// ---------------------------------------------------------------- URDF

/// The two-joint arm of plant/tests/urdf.rs.
const ARM: &str = include_str!("../../plant/tests/fixtures/two-joint-arm.urdf");

/// A scenario on the URDF at `urdf` (the `urdf = "…"` shorthand).
fn urdf_scenario(urdf: &Path) -> String {
    format!(
        "[run]\nname = \"arm\"\nduration = 0.2\n\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\n\
         [robot]\nurdf = {:?}\n\n\
         [reference]\nkind = \"sine\"\namplitude = 0.2\nomega = [1.0, 2.0]\n\n[controller]\nkind = \"ctc\"\n",
        urdf.display().to_string()
    )
}

/// `cosim check` and `cosim run` of a scenario on `urdf`: each refuses it
/// with exit 2 naming robot.urdf and `what`, in time, writing nothing.
fn refused(d: &Path, urdf: &Path, what: &str) {
    let s = d.join("s.toml");
    std::fs::write(&s, urdf_scenario(urdf)).unwrap();
    let mut c = cosim();
    c.arg("check").arg(&s);
    let o = output_within(c, LIMIT);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{}: {t}", urdf.display());
    assert!(t.contains("robot.urdf") && t.contains(what), "{}: {t}", urdf.display());
    let out = d.join("run");
    let mut c = cosim();
    c.arg("run").arg(&s).arg("--out").arg(&out);
    let o = output_within(c, LIMIT);
    assert_eq!(o.status.code(), Some(2), "{}: {}", urdf.display(), text(&o));
    assert!(!out.exists(), "run wrote {}", out.display());
}

#[test]
fn a_urdf_nested_100000_deep_is_refused_not_a_stack_overflow() {
    let d = tmp("urdf-deep");
    let f = d.join("deep.urdf");
    let n = 100_000;
    let body = format!("{}{}", "<a>".repeat(n), "</a>".repeat(n));
    std::fs::write(&f, ARM.replace("<link name=\"base\"/>", &format!("<link name=\"base\">{body}</link>"))).unwrap();
    refused(&d, &f, "nested");
}

#[test]
fn a_urdf_over_16_mib_is_refused_quickly() {
    let d = tmp("urdf-big");
    let f = d.join("big.urdf");
    let visual = "<visual><geometry><box size=\"0.1 0.1 0.1\"/></geometry></visual>\n";
    let many = visual.repeat((17 << 20) / visual.len());
    std::fs::write(&f, ARM.replace("<link name=\"base\"/>", &format!("<link name=\"base\">{many}</link>"))).unwrap();
    refused(&d, &f, "larger than the 16 MiB");
}

#[test]
fn a_urdf_fifo_is_refused_without_hanging() {
    let d = tmp("urdf-fifo");
    let f = d.join("arm.urdf");
    assert!(Command::new("mkfifo").arg(&f).status().unwrap().success());
    refused(&d, &f, "not a regular file");
}

#[test]
fn dev_zero_and_a_link_to_it_are_refused_as_urdf() {
    let d = tmp("urdf-zero");
    refused(&d, Path::new("/dev/zero"), "not a regular file");
    let link = d.join("zero.urdf");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    refused(&d, &link, "not a regular file");
}

#[test]
fn the_resolved_config_records_the_urdfs_sha256_and_a_changed_file_is_refused() {
    let d = tmp("urdf-sha");
    let f = d.join("arm.urdf");
    std::fs::write(&f, ARM).unwrap();
    let s = d.join("s.toml");
    std::fs::write(&s, urdf_scenario(&f)).unwrap();
    let run = d.join("run");
    let o = cosim().arg("run").arg(&s).args(["--in-process", "--out"]).arg(&run).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let config: toml::Value = toml::from_str(&std::fs::read_to_string(run.join("config.toml")).unwrap()).unwrap();
    let sum = Command::new("sha256sum").arg(&f).output().unwrap();
    let want = String::from_utf8_lossy(&sum.stdout).split_whitespace().next().unwrap().to_string();
    assert_eq!(config["robot"]["urdf"].get("sha256").and_then(|v| v.as_str()), Some(want.as_str()), "{config}");
    // The resolved config reruns while the file is the same …
    let o = cosim().arg("check").arg(run.join("config.toml")).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    // … and is refused, naming the key, once it changed.
    std::fs::write(&f, format!("{ARM}<!-- edited -->\n")).unwrap();
    let o = cosim().arg("check").arg(run.join("config.toml")).output().unwrap();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("robot.urdf.sha256") && t.contains("changed"), "{t}");
}

#[test]
fn bad_urdf_limits_are_refused_by_check_and_run_naming_joint_and_attribute() {
    let d = tmp("urdf-limits");
    let f = d.join("arm.urdf");
    let elbow = r#"<limit lower="-3" upper="3" effort="4" velocity="2"/>"#;
    let cases = [
        (r#"<limit lower="-3" upper="3" effort="nan" velocity="2"/>"#, "effort"),
        (r#"<limit lower="-3" upper="3" effort="-4" velocity="2"/>"#, "effort"),
        (r#"<limit lower="-3" upper="3" effort="4" velocity="-2"/>"#, "velocity"),
        (r#"<limit lower="1" upper="-1" effort="4" velocity="2"/>"#, "lower"),
        (r#"<limit lower="nan" upper="3" effort="4" velocity="2"/>"#, "lower"),
        (r#"<limit lower="-3" upper="nan" effort="4" velocity="2"/>"#, "upper"),
    ];
    for (limit, attr) in cases {
        assert!(ARM.contains(elbow));
        std::fs::write(&f, ARM.replace(elbow, limit)).unwrap();
        let s = d.join("s.toml");
        std::fs::write(&s, urdf_scenario(&f)).unwrap();
        let o = cosim().arg("check").arg(&s).output().unwrap();
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{limit}: {t}");
        assert!(t.contains("robot.urdf") && t.contains("joint `elbow`") && t.contains(attr), "{limit}: {t}");
        let out = d.join("run");
        let o = cosim().arg("run").arg(&s).arg("--out").arg(&out).output().unwrap();
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{limit}: {t}");
        assert!(t.contains("joint `elbow`") && t.contains(attr), "{limit}: {t}");
        assert!(!out.exists(), "{limit}: run wrote {}", out.display());
    }
}

// ---------------------------------------------------------------- faults

#[test]
fn a_scenario_too_large_for_the_configuration_message_is_refused_before_starting() {
    let d = tmp("faults");
    let mut s = include_str!("../../configs/000-fnn-ppcm/fnn-ppcm.toml").to_string();
    for i in 0..1500 {
        let t = 0.1 + i as f64 * 1e-3;
        s += &format!("\n[[fault]]\ntarget = \"actuator\"\njoint = 1\nbias = 0.01\nstart = {t}\nend = {}\n", t + 5e-4);
    }
    let f = d.join("many.toml");
    std::fs::write(&f, s).unwrap();
    let o = cosim().arg("check").arg(&f).output().unwrap();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("64 KiB") && t.contains("bytes"), "{t}");
    let out = d.join("run");
    let o = output_within(
        {
            let mut c = cosim();
            c.arg("run").arg(&f).arg("--out").arg(&out);
            c
        },
        LIMIT,
    );
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("64 KiB"), "{t}");
    assert!(!out.exists(), "run wrote {}", out.display());
}

// ---------------------------------------------------------------- sweep, watch, listen

#[test]
fn a_huge_sweep_grid_is_refused_before_allocating() {
    let d = tmp("sweep");
    let f = d.join("s.toml");
    std::fs::write(&f, include_str!("../../configs/000-fnn-ppcm/fnn-ppcm.toml")).unwrap();
    for vary in [
        vec!["timing.latency=0ms..1ms:1000000000000"],
        vec!["timing.latency=0ms..1ms:1000000000"],
        vec!["timing.latency=0ms..1ms:100000", "observer.l1=1..2:100000"],
    ] {
        let out = d.join("out");
        let mut c = cosim();
        c.arg("sweep").arg(&f).args(vary.iter().flat_map(|v| ["--vary", v])).arg("--out").arg(&out);
        let o = output_within(c, LIMIT);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{vary:?}: {t}");
        assert!(t.contains("cases") && t.contains("at most"), "{vary:?}: {t}");
        assert!(!out.exists(), "{vary:?}: sweep wrote {}", out.display());
    }
}

#[test]
fn watch_refuses_an_out_of_range_wait_naming_the_flag() {
    for v in ["1e300", "inf", "NaN", "-1", "86401"] {
        let mut c = cosim();
        c.args(["watch", "no-such-run", &format!("--wait={v}")]);
        let o = output_within(c, LIMIT);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "--wait {v}: {t}");
        assert!(t.contains("--wait") && !t.contains("panicked"), "--wait {v}: {t}");
    }
}

#[test]
fn a_bad_listen_endpoint_is_refused_before_writing_and_a_failed_listen_reads_cleanly() {
    let d = tmp("listen");
    for ep in ["tcp/999.1.1.1:7447", "garbage", "tcp/10.0.0.1", "tcp/10.0.0.1:99999", "udp/10.0.0.1:7447", "tcp/:7447"] {
        let out = d.join("run");
        let mut c = cosim();
        c.args(["run", "--place", "controller=remote", "--listen", ep, "--out"]).arg(&out);
        let o = output_within(c, LIMIT);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "--listen {ep}: {t}");
        assert!(t.contains("--listen") && !t.contains("iceoryx2") && !t.contains(".rs:"), "--listen {ep}: {t}");
        assert!(!out.exists(), "--listen {ep}: run wrote {}", out.display());
    }
    // Plain TCP is only for who asks for it by name; TLS needs keys.
    for (args, said) in [
        (&["--listen", "tcp/10.0.0.1:7447"][..], "neither authenticated nor encrypted"),
        (&["--listen", "quic/10.0.0.1:7447"][..], "needs --tls-dir DIR"),
        (&["--listen", "quic/10.0.0.1:7447", "--tls-dir", "/nonexistent"][..], "--tls-dir: /nonexistent"),
    ] {
        let out = d.join("run");
        let mut c = cosim();
        c.args(["run", "--place", "controller=remote"]).args(args).arg("--out").arg(&out);
        let o = output_within(c, LIMIT);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {t}");
        assert!(t.contains(said), "{args:?}: {t}");
        assert!(!out.exists(), "{args:?}: run wrote {}", out.display());
    }
    // A well-formed address that is not this machine's: zenoh cannot listen
    // on it. The message says so without iceoryx2's label or source paths,
    // and the run directory is not left behind.
    let out = d.join("run");
    let root = d.join("iox2");
    let mut c = cosim();
    c.env("COSIM_IOX2_ROOT", &root)
        .args(["run", "--place", "controller=remote", "--listen", "tcp/192.0.2.1:7447", "--insecure", "--out"])
        .arg(&out);
    let o = output_within(c, LIMIT);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("192.0.2.1:7447") && !t.contains("iceoryx2") && !t.contains(".rs:"), "{t}");
    assert!(!out.join("config.toml").exists(), "{t}");
}

// ---------------------------------------------------------------- ps

fn ps_all(root: &Path) -> serde_json::Value {
    let o = cosim().env("COSIM_IOX2_ROOT", root).args(["ps", "--all", "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn row<'a>(rows: &'a serde_json::Value, run: &str) -> Option<&'a serde_json::Value> {
    rows.as_array().unwrap().iter().find(|r| r["run"] == run)
}

/// Dead: gone, or a zombie no one reaps.
fn dead(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    let exists = unsafe { libc::kill(pid, 0) } == 0;
    !exists
        || std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|st| st.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')))
}

#[test]
fn ps_all_lists_a_stale_graph_without_removing_it_and_clean_removes_it() {
    let d = tmp("ps-stale");
    let root = d.join("iox2");
    let run_id = format!("stale-{}", std::process::id());
    let mut child = cosim()
        .env("COSIM_IOX2_ROOT", &root)
        .args(["run", "--realtime", "--set", "run.duration=150", "--name", &run_id, "--out"])
        .arg(d.join("run"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for the event: the graph publishes its progress (every node up).
    let start = Instant::now();
    let pids: Vec<i32> = loop {
        let o = cosim().env("COSIM_IOX2_ROOT", &root).args(["ps", "--json"]).output().unwrap();
        let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        if let Some(r) = row(&rows, &run_id).filter(|r| !r["step"].is_null() && r["nodes_alive"] == 4) {
            break r["nodes"].as_array().unwrap().iter().map(|n| n["pid"].as_i64().unwrap() as i32).collect();
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it showed in cosim ps");
        assert!(start.elapsed() < LIMIT, "the graph did not start within {LIMIT:?}");
        std::thread::sleep(Duration::from_millis(20));
    };
    // Every process of the graph dies at once: nothing cleans up after it.
    for &pid in &pids {
        // SAFETY: a pid of this test's graph.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
    }
    child.wait().unwrap();
    let start = Instant::now();
    while !pids.iter().all(|&p| dead(p)) {
        assert!(start.elapsed() < LIMIT, "the killed nodes did not die");
        std::thread::sleep(Duration::from_millis(10));
    }
    for pass in ["first", "second"] {
        let rows = ps_all(&root);
        let r = row(&rows, &run_id).unwrap_or_else(|| panic!("{pass} cosim ps --all: no row for {run_id} in {rows}"));
        assert_eq!(r["nodes_alive"], 0, "{pass}: {r}");
    }
    let o = cosim().env("COSIM_IOX2_ROOT", &root).arg("clean").output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let rows = ps_all(&root);
    assert!(row(&rows, &run_id).is_none(), "cosim clean left {run_id}: {rows}");
}
