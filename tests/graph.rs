//! The process graph with real processes: equivalence with the in-process
//! engine, step checking, concurrent graphs, clean shutdown, `cosim ps`.

use std::time::{Duration, Instant};

use cosim_tests::*;

/// The folders of configs/, each with a test below that runs every scenario
/// in it (one test per folder, so that the harness runs them side by side).
const SCENARIO_FOLDERS: [&str; 6] = ["000-fnn-ppcm", "001-pt-ntsmc", "002-aftsmc-wnn", "003-cafntsm-ftc", "004-mfat", "examples"];

/// Runs every scenario of `configs/<folder>` in process and as a process
/// graph and asserts that the traces are byte for byte equal, and that one of
/// them ran a controller/observer pair whose name contains `kind`.
fn distributed_equals_in_process(folder: &str, kind: Option<&str>) {
    assert!(SCENARIO_FOLDERS.contains(&folder), "{folder} is not in SCENARIO_FOLDERS");
    let dir = scratch(&format!("equiv-{folder}"));
    let files: Vec<_> = all_scenarios().into_iter().filter(|f| f.starts_with(configs().join(folder))).collect();
    assert!(files.len() >= 3, "{folder}: {} scenarios", files.len());
    let mut kinds = std::collections::BTreeSet::new();
    for f in files {
        let name = f.file_stem().unwrap().to_string_lossy().to_string();
        // An external controller has no in-process engine (tests/external.rs covers it).
        if std::fs::read_to_string(&f).unwrap().contains("kind = \"external\"") {
            continue;
        }
        let (a, b) = (dir.join(format!("{name}-in")), dir.join(format!("{name}-dist")));
        let ia = run(&f, &a, &["--in-process"]);
        assert!(ia.status.success(), "{name} in-process: {}", String::from_utf8_lossy(&ia.stderr));
        let ib = run(&f, &b, &["--name", &format!("eq-{name}-{}", std::process::id())]);
        assert!(ib.status.success(), "{name} distributed: {}", String::from_utf8_lossy(&ib.stderr));
        assert_eq!(summary(&b)["engine"], "distributed");
        assert!(trace(&a) == trace(&b), "{name}: distributed trace differs from the in-process trace");
        let s = summary(&a);
        kinds.insert(format!("{}/{}", s["controller"].as_str().unwrap(), s["observer"].as_str().unwrap()));
    }
    assert!(kind.is_none_or(|k| kinds.iter().any(|x| x.contains(k))), "{folder}: no {kind:?} in {kinds:?}");
}

#[test]
fn every_scenario_folder_has_an_equivalence_test() {
    let mut found: Vec<String> = std::fs::read_dir(configs())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    found.sort();
    assert_eq!(found, SCENARIO_FOLDERS, "configs/ has other folders than the equivalence tests below");
    assert!(all_scenarios().len() >= 20);
}

/// One test of [`distributed_equals_in_process`] per folder.
macro_rules! equivalence_tests {
    ($($name:ident: $folder:literal, $kind:expr;)*) => {$(
        #[test]
        fn $name() {
            distributed_equals_in_process($folder, $kind);
        }
    )*};
}

equivalence_tests! {
    distributed_traces_equal_in_process_traces_000_fnn_ppcm: "000-fnn-ppcm", Some("fnn_ppcm/");
    distributed_traces_equal_in_process_traces_001_pt_ntsmc: "001-pt-ntsmc", Some("pt_ntsmc/");
    distributed_traces_equal_in_process_traces_002_aftsmc_wnn: "002-aftsmc-wnn", Some("aftsmc_wnn/");
    distributed_traces_equal_in_process_traces_003_cafntsm_ftc: "003-cafntsm-ftc", Some("cafntsm_ftc/");
    // The one folder with Levant's observer.
    distributed_traces_equal_in_process_traces_004_mfat: "004-mfat", Some("/levant");
    // Other robots: puma560, panda, exo3, srs4, rotor.
    distributed_traces_equal_in_process_traces_examples: "examples", None;
}

#[test]
fn a_skipped_or_repeated_step_is_reported_with_node_and_step() {
    let dir = scratch("hooks");
    let f = configs().join("000-fnn-ppcm/fnn-ppcm.toml");
    for (hook, who, step) in
        [("observer:skip:100", "observer", "100"), ("plant:repeat:50", "plant", "50"), ("controller:skip:7", "controller", "7")]
    {
        let out = dir.join(hook.replace(':', "-"));
        let run_id = format!("hook-{}-{}", hook.replace(':', "-"), std::process::id());
        let o = cosim()
            .env("COSIM_TEST_HOOK", hook)
            .arg("run")
            .arg(&f)
            .args(["--set", "run.duration=1", "--set", "metrics.window_start=0", "--out"])
            .arg(&out)
            .args(["--name", &run_id])
            .output()
            .unwrap();
        assert!(!o.status.success(), "{hook}: the run succeeded");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{hook}");
        let why = s["reason"].as_str().unwrap();
        assert!(why.contains(who) && why.contains(step), "{hook}: reason {why:?} names neither {who} nor step {step}");
        assert!(why.contains("a gap") || why.contains("a repeat"), "{hook}: {why}");
        assert!(node_processes(&run_id).is_empty(), "{hook}: node processes left");
        assert_eq!(run_leftovers(&run_id), (false, false), "{hook}: iceoryx2 resources left");
    }
}

#[test]
fn two_graphs_at_once_do_not_cross_talk() {
    let dir = scratch("two");
    let a = configs().join("003-cafntsm-ftc/s2-cafntsm-ftc.toml");
    let b = configs().join("002-aftsmc-wnn/aftsmc-wnn.toml");
    let solo_a = dir.join("solo-a");
    let solo_b = dir.join("solo-b");
    assert!(run(&a, &solo_a, &["--in-process"]).status.success());
    assert!(run(&b, &solo_b, &["--in-process"]).status.success());
    let (da, db) = (dir.join("a"), dir.join("b"));
    let spawn = |f: &std::path::Path, d: &std::path::Path| {
        cosim().arg("run").arg(f).arg("--out").arg(d).arg("--force").stdout(std::process::Stdio::null()).spawn().unwrap()
    };
    let (mut pa, mut pb) = (spawn(&a, &da), spawn(&b, &db));
    assert!(pa.wait().unwrap().success());
    assert!(pb.wait().unwrap().success());
    assert!(trace(&da) == trace(&solo_a), "graph A's trace differs from its solo run");
    assert!(trace(&db) == trace(&solo_b), "graph B's trace differs from its solo run");
}

#[test]
fn ps_shows_a_running_graph_and_sigint_leaves_nothing_behind() {
    let dir = scratch("sigint");
    let run_id = format!("sigint-{}", std::process::id());
    // A scenario that stays bounded for 600 s (docs/papers/000.md diverges at t ≈ 85 s).
    let f = configs().join("examples/puma560-ctc.toml");
    let mut child = cosim()
        .arg("run")
        .arg(&f)
        .args(["--set", "run.duration=600", "--name", &run_id, "--out"])
        .arg(dir.join("run"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // `cosim ps` lists it: header, then a line starting with the run id.
    wait_until("cosim ps to show the graph", Duration::from_secs(120), || {
        let o = cosim().arg("ps").output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        let mut lines = text.lines();
        lines.next().is_some_and(|h| h.starts_with("RUN"))
            && lines.any(|l| l.starts_with(&run_id) && l.contains("4/4") && !l.contains(" - "))
    });
    let json: serde_json::Value = serde_json::from_slice(&cosim().args(["ps", "--json"]).output().unwrap().stdout).unwrap();
    let me = json.as_array().unwrap().iter().find(|r| r["run"] == run_id.as_str()).expect("run in ps --json");
    assert_eq!(me["nodes_alive"], 4);
    assert!(me["step"].as_u64().unwrap() > 0);
    let nodes = node_processes(&run_id);
    assert_eq!(nodes.len(), 3);
    // The lockstep default: every node under SCHED_BATCH, all on one and the same CPU.
    let cpus: Vec<String> = nodes.iter().map(|pid| allowed_cpus(*pid)).collect();
    assert!(cpus.iter().all(|c| *c == cpus[0] && !c.contains(',') && !c.contains('-')), "node CPUs {cpus:?}");
    for pid in &nodes {
        // SAFETY: sched_getscheduler on a pid has no preconditions.
        assert_eq!(unsafe { libc::sched_getscheduler(*pid) }, libc::SCHED_BATCH, "scheduling policy of node {pid}");
    }
    assert!(me["paused"] == false && me["eta_s"].as_f64().unwrap() > 0.0, "{me}");
    let percent = me["percent"].as_f64().unwrap();
    assert!(percent > 0.0 && percent < 100.0, "{me}");
    // Paused: ps says so, with the percentage and no ETA.
    let pause = cosim().args(["fault", &run_id, "--pause"]).output().unwrap();
    assert!(pause.status.success(), "{}", String::from_utf8_lossy(&pause.stderr));
    wait_until("cosim ps to show the graph paused", Duration::from_secs(120), || {
        let text = String::from_utf8_lossy(&cosim().arg("ps").output().unwrap().stdout).to_string();
        text.lines().any(|l| l.starts_with(&run_id) && l.contains(" paused ") && l.contains('%'))
    });
    let json: serde_json::Value = serde_json::from_slice(&cosim().args(["ps", "--json"]).output().unwrap().stdout).unwrap();
    let me = json.as_array().unwrap().iter().find(|r| r["run"] == run_id.as_str()).unwrap().clone();
    assert!(me["paused"] == true && me["eta_s"].is_null() && me["percent"].as_f64().unwrap() < 100.0, "{me}");
    // SAFETY: getuid has no preconditions.
    assert_eq!(me["uid"], unsafe { libc::getuid() });
    assert!(cosim().args(["fault", &run_id, "--resume"]).output().unwrap().status.success());
    // SIGINT to cosim run: the graph stops, the summary says aborted.
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let st = child.wait().unwrap();
    assert!(!st.success());
    let s = summary(&dir.join("run"));
    assert_eq!(s["status"], "aborted");
    assert!(s["reason"].as_str().unwrap().contains("SIGINT"), "reason: {}", s["reason"]);
    // The live commands as JSON objects; the metrics window is the one simulated.
    let kinds: Vec<&str> = s["live_commands"].as_array().unwrap().iter().map(|c| c["command"]["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["pause", "resume"]);
    let text = String::from_utf8(trace(&dir.join("run"))).unwrap();
    let last_t: f64 = text.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    let (end, sim) = (s["window"][1].as_f64().unwrap(), s["sim_time_s"].as_f64().unwrap());
    assert!(end < 600.0 && end == sim && (sim - last_t).abs() < 1e-9, "window end {end}, sim time {sim}, last trace t {last_t}");
    wait_until("node processes to exit", Duration::from_secs(120), || node_processes(&run_id).is_empty());
    assert_eq!(run_leftovers(&run_id), (false, false), "iceoryx2 resources of the run remain");
}

#[test]
fn a_normal_run_leaves_no_process_and_no_resource() {
    let dir = scratch("normal");
    let run_id = format!("normal-{}", std::process::id());
    let f = configs().join("examples/puma560-ctc.toml");
    let o = run(&f, &dir.join("run"), &["--set", "run.duration=0.5", "--name", &run_id]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(node_processes(&run_id).is_empty());
    assert_eq!(run_leftovers(&run_id), (false, false));
}

#[test]
fn bench_smoke_runs_and_traces_still_agree() {
    // The external rows: the examples' Rust PD node (built here when
    // missing) and the Python one (`$COSIM_PYTHON`, else the tests' venv
    // when it has the package); each one that cannot run is a shown skip.
    example_bin("custom-pd", "custom-controller");
    let mut bench = cosim();
    bench.args(["bench", "--steps", "300", "--reps", "1", "--json"]);
    let venv = skips_file().with_file_name("pyenv/bin/python");
    let has_cosim =
        |py: &std::path::Path| std::process::Command::new(py).args(["-c", "import cosim"]).output().is_ok_and(|o| o.status.success());
    if std::env::var_os("COSIM_PYTHON").is_none() && has_cosim(&venv) {
        bench.env("COSIM_PYTHON", &venv);
    }
    let o = bench.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["traces_equal"], true);
    let rows = r["rows"].as_array().unwrap();
    // 23 rows (telemetry off, 100 Hz and every step among them), then the
    // (e) external PD nodes that are built or installed; each one missing
    // is skipped with its reason.
    let skipped = r["skipped"].as_array().unwrap();
    assert_eq!(rows.len() + skipped.len(), 25, "{skipped:?}");
    let external: Vec<&str> = rows[23..].iter().map(|row| row["name"].as_str().unwrap()).collect();
    assert!(external.iter().all(|n| n.starts_with("(e) ")), "{rows:?}");
    assert!(external.iter().any(|n| n.ends_with("Rust PD node")), "the built Rust PD node has no row: {skipped:?}");
    for why in skipped {
        skip(&format!("bench row {}", why.as_str().unwrap()));
    }
    for row in rows {
        let m = row["median_us"].as_f64().unwrap();
        assert!(m.is_finite() && m > 0.0, "{row}");
    }
}

#[test]
fn a_realtime_run_is_paced_reports_latencies_and_keeps_the_trace() {
    let dir = scratch("rt");
    let f = configs().join("000-fnn-ppcm/fnn-ppcm.toml");
    let t0 = Instant::now();
    let o = run(&f, &dir.join("rt"), &["--realtime", "--set", "run.duration=2.5"]);
    let wall = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(wall >= 2.5, "a paced 2.5 s run took {wall} s");
    let s = summary(&dir.join("rt"));
    let rt = &s["realtime"];
    assert_eq!(rt["steps"], 2501);
    let hops = rt["latency"].as_array().unwrap();
    assert_eq!(hops.len(), 5);
    for h in hops {
        let q: Vec<u64> = ["p50_us", "p90_us", "p99_us", "p999_us", "max_us"].iter().map(|k| h[*k].as_u64().unwrap()).collect();
        assert!(q.windows(2).all(|w| w[0] <= w[1]), "{h}");
    }
    let hist: Vec<(u64, u64)> =
        rt["end_to_end_histogram_us"].as_array().unwrap().iter().map(|b| (b[0].as_u64().unwrap(), b[1].as_u64().unwrap())).collect();
    assert_eq!(hist.iter().map(|b| b.1).sum::<u64>(), 2501);
    // A miss is a step whose release → actuation took more than the 1 ms
    // period. The log2 buckets bound their count independently: every
    // step of a bucket above [512, 1024) µs missed; of that bucket at most
    // its whole count did.
    let from = |lower: u64| hist.iter().filter(|(upper, _)| *upper > lower).map(|b| b.1).sum::<u64>();
    let misses = rt["deadline_misses"].as_u64().unwrap();
    assert!((from(1024)..=from(512)).contains(&misses), "{misses} misses against the histogram {hist:?}");
    assert_eq!(rt["misses_network"], 0, "one host: no miss is the network's");
    assert_eq!(rt["misses_other"].as_u64(), Some(misses));
    // Pacing changes wall time only: the trace is the in-process one.
    assert!(run(&f, &dir.join("ip"), &["--in-process", "--set", "run.duration=2.5"]).status.success());
    assert!(trace(&dir.join("rt")) == trace(&dir.join("ip")));
    // The report has the latency histogram.
    assert!(cosim().arg("report").arg(dir.join("rt")).status().unwrap().success());
    let html = std::fs::read_to_string(dir.join("rt/report.html")).unwrap();
    assert!(html.contains("Real-time end-to-end latency"));
}

/// The `Cpus_allowed_list` of process `pid`.
fn allowed_cpus(pid: i32) -> String {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status.lines().find_map(|l| l.strip_prefix("Cpus_allowed_list:")).unwrap().trim().to_string()
}

#[test]
fn wake_spin_and_free_cpus_keep_the_default_trace() {
    // How the nodes wait (spin first, then block) and where they run are
    // transport choices: the trace is the default run's, byte for byte.
    let dir = scratch("wake-cpus");
    let f = configs().join("003-cafntsm-ftc/s2-cafntsm-ftc.toml");
    let short = ["--set", "run.duration=1.5", "--set", "metrics.window_start=0"];
    assert!(run(&f, &dir.join("default"), &short).status.success());
    let base = trace(&dir.join("default"));
    assert!(base.len() > 100_000, "a trace of {} bytes", base.len());
    for (name, extra) in [("spin", &["--wake", "spin:200"][..]), ("spin0", &["--wake", "spin:0"]), ("free", &["--cpus", "free"])] {
        let out = dir.join(name);
        let o = run(&f, &out, &[&short[..], extra].concat());
        assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(summary(&out)["engine"], "distributed", "{extra:?}");
        assert!(trace(&out) == base, "{extra:?}: the trace differs from the default run's");
    }
}

#[test]
fn overrun_skip_drops_the_releases_a_stalled_step_missed() {
    // A paced 3 s run whose controller the test stops for 300 ms about a
    // third in: under `--overrun skip` the releases that fell in the stall
    // are dropped (counted), the loop resumes at the next period boundary,
    // so the paced wall time is the steps plus the skipped releases; the
    // trace is the unpaced one.
    let dir = scratch("overrun-skip");
    let run_id = format!("overrun-skip-{}", std::process::id());
    let out = dir.join("run");
    let f = configs().join("000-fnn-ppcm/fnn-ppcm.toml");
    let mut sup = cosim()
        .arg("run")
        .arg(&f)
        .args(["--realtime", "--overrun", "skip", "--set", "run.duration=3", "--name", &run_id, "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_past_step(&run_id, 1000);
    let pid = node_pid(&run_id, "controller").expect("controller alive");
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    let stopped = Instant::now();
    std::thread::sleep(Duration::from_millis(300));
    let stalled = stopped.elapsed();
    // SAFETY: as above.
    unsafe { libc::kill(pid, libc::SIGCONT) };
    assert!(sup.wait().unwrap().success(), "the paced run failed");
    let rt = &summary(&out)["realtime"];
    assert_eq!(rt["overrun"], "skip");
    assert_eq!(rt["steps"], 3001);
    // At least the whole periods of the stall the test measured were skipped.
    let skipped = rt["skipped_releases"].as_u64().unwrap();
    let whole = (stalled.as_secs_f64() / 1e-3) as u64;
    assert!(skipped + 2 >= whole, "{skipped} releases skipped in a stall of {stalled:?}");
    // Step k is released at t0 + (k + skipped before it) T: the loop lasts
    // at least (3000 + skipped) periods.
    let wall = rt["wall_s"].as_f64().unwrap();
    assert!(wall >= (3000 + skipped) as f64 * 1e-3, "paced loop {wall} s with {skipped} skipped releases");
    assert!(run(&f, &dir.join("ip"), &["--in-process", "--set", "run.duration=3"]).status.success());
    assert!(trace(&out) == trace(&dir.join("ip")), "pacing changed the trace");
}
