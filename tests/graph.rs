//! The process graph with real processes: equivalence with the in-process
//! engine, step checking, concurrent graphs, clean shutdown, `cosim ps`.

use std::time::{Duration, Instant};

use cosim_tests::*;

#[test]
fn distributed_traces_equal_in_process_traces_for_every_scenario() {
    let dir = scratch("equiv");
    let files = all_scenarios();
    assert!(files.len() >= 20);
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
    // One with the observer, one with an NN controller, one on puma560 (all are in configs/).
    assert!(kinds.iter().any(|k| k.ends_with("/levant")), "{kinds:?}");
    assert!(kinds.iter().any(|k| k.starts_with("fnn_ppcm/") || k.starts_with("aftsmc_wnn/")), "{kinds:?}");
    assert!(kinds.iter().any(|k| k.starts_with("cafntsm_ftc/")), "{kinds:?}");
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
    wait_until("cosim ps to show the graph", Duration::from_secs(10), || {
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
    wait_until("cosim ps to show the graph paused", Duration::from_secs(10), || {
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
    wait_until("node processes to exit", Duration::from_secs(2), || node_processes(&run_id).is_empty());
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
    let o = cosim().args(["bench", "--steps", "300", "--reps", "1", "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["traces_equal"], true);
    let rows = r["rows"].as_array().unwrap();
    // 23 rows (telemetry off, 100 Hz and every step among them), then the
    // (e) external PD nodes that are built or installed; each one missing
    // is skipped with its reason.
    let skipped = r["skipped"].as_array().unwrap();
    assert_eq!(rows.len() + skipped.len(), 25, "{skipped:?}");
    assert!(rows[23..].iter().all(|row| row["name"].as_str().unwrap().starts_with("(e) ")), "{rows:?}");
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
    assert!(rt["deadline_misses"].as_u64().unwrap() <= 2501);
    let hops = rt["latency"].as_array().unwrap();
    assert_eq!(hops.len(), 5);
    for h in hops {
        let q: Vec<u64> = ["p50_us", "p90_us", "p99_us", "p999_us", "max_us"].iter().map(|k| h[*k].as_u64().unwrap()).collect();
        assert!(q.windows(2).all(|w| w[0] <= w[1]), "{h}");
    }
    let hist: u64 = rt["end_to_end_histogram_us"].as_array().unwrap().iter().map(|b| b[1].as_u64().unwrap()).sum();
    assert_eq!(hist, 2501);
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
