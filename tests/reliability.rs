//! Crashes, hangs and divergence with real processes.

use std::time::Duration;

use cosim_tests::*;

fn last_trace_step(dir: &std::path::Path) -> usize {
    std::fs::read_to_string(dir.join("trace.csv")).unwrap().lines().count() - 1
}

#[test]
fn a_node_killed_with_sigkill_aborts_the_run_cleanly() {
    for role in ["plant", "observer", "controller"] {
        let dir = scratch(&format!("kill-{role}"));
        let run_id = format!("kill-{role}-{}", std::process::id());
        let out = dir.join("run");
        // A step deadline of 60 s: only the process watch can notice the
        // kill sooner (the reason says which did).
        let mut sup = start_long_run(&run_id, &out, &["--step-deadline", "60"]);
        let pid = node_pid(&run_id, role).expect("node alive");
        let killed = bus::monotonic_ns();
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(pid, libc::SIGKILL) };
        let st = sup.wait().unwrap();
        assert!(!st.success(), "{role}: cosim run exited 0");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{role}");
        let why = s["reason"].as_str().unwrap();
        assert!(why.contains(role) && why.contains("SIGKILL") && why.contains("step"), "{role}: {why}");
        let detected = s["detected_monotonic_ns"].as_u64().unwrap();
        let delay_ms = (detected.saturating_sub(killed)) as f64 / 1e6;
        eprintln!("{role}: SIGKILL noticed after {delay_ms:.1} ms");
        // The trace holds every completed step, the summary agrees.
        assert_eq!(last_trace_step(&out) as u64, s["steps"].as_u64().unwrap(), "{role}");
        assert!(node_processes(&run_id).is_empty(), "{role}: nodes left");
        // Another test's `cosim run` starting meanwhile may be cleaning the
        // killed node's resources too (iceoryx2 lets one process at a time
        // clean a dead node): they are gone once it has finished.
        wait_until("the run's iceoryx2 resources to be gone", Duration::from_secs(120), || run_leftovers(&run_id) == (false, false));
    }
    // The next run starts cleanly without manual cleanup.
    let dir = scratch("after-kill");
    let o = run(&configs().join("examples/puma560-ctc.toml"), &dir.join("run"), &["--set", "run.duration=0.2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_stopped_node_is_caught_by_the_step_deadline() {
    let dir = scratch("sigstop");
    let run_id = format!("sigstop-{}", std::process::id());
    let out = dir.join("run");
    let mut sup = start_long_run(&run_id, &out, &["--step-deadline", "1.0"]);
    let pid = node_pid(&run_id, "controller").expect("controller alive");
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    let st = sup.wait().unwrap();
    assert!(!st.success());
    let s = summary(&out);
    assert_eq!(s["status"], "aborted");
    let why = s["reason"].as_str().unwrap();
    assert!(why.contains("controller") && why.contains("deadline"), "{why}");
    wait_until("the stopped node to be gone", Duration::from_secs(120), || node_processes(&run_id).is_empty());
    // The supervisor killed the stopped node; another test's `cosim run`
    // may be cleaning its resources meanwhile (one process at a time): they
    // are gone once it has finished. Failed at load 17 as an assert at once.
    wait_until("the run's iceoryx2 resources to be gone", Duration::from_secs(120), || run_leftovers(&run_id) == (false, false));
}

#[test]
fn nodes_exit_when_the_supervisor_dies() {
    let dir = scratch("supkill");
    let run_id = format!("supkill-{}", std::process::id());
    let mut sup = start_long_run(&run_id, &dir.join("run"), &[]);
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGKILL) };
    let _ = sup.wait();
    // A node waits for its next step without a deadline, watching its
    // parent every 100 ms: only that watch makes it exit (the 60 s are a
    // hang guard, not a latency bound).
    let t0 = std::time::Instant::now();
    wait_until("the nodes to exit", Duration::from_secs(120), || node_processes(&run_id).is_empty());
    eprintln!("nodes gone {:.0} ms after the supervisor", t0.elapsed().as_secs_f64() * 1e3);
    // The exiting nodes let iceoryx2 reclaim the dead supervisor's resources.
    wait_until("the run's resources to go", Duration::from_secs(120), || run_leftovers(&run_id) == (false, false));
}

#[test]
fn stale_resources_of_a_dead_graph_are_cleaned_by_the_next_run() {
    let dir = scratch("stale");
    let run_id = format!("stale-{}", std::process::id());
    let mut sup = start_long_run(&run_id, &dir.join("run"), &[]);
    // The whole graph dies at once: nobody is left to clean up.
    let mut pids = node_processes(&run_id);
    pids.push(sup.id() as i32);
    for pid in pids {
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(pid, libc::SIGKILL) };
    }
    let _ = sup.wait();
    wait_until("the nodes to die", Duration::from_secs(120), || node_processes(&run_id).is_empty());
    assert_eq!(run_leftovers(&run_id), (true, true), "SIGKILL of every process should leave stale resources");
    let o = run(&configs().join("examples/puma560-ctc.toml"), &dir.join("next"), &["--set", "run.duration=0.2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(run_leftovers(&run_id), (false, false), "stale resources survived the next run");
}

fn pd_blowup(policy: &str, extra: &[&str]) -> (std::process::Output, serde_json::Value, String) {
    let dir = scratch(&format!("blow-{policy}-{}", extra.len()));
    let out = dir.join("run");
    let mut args = vec![
        "--set",
        "controller.kind=pd",
        "--set",
        "controller.kp=1.7e308",
        "--set",
        "controller.kd=0",
        "--set",
        "initial.q_offset=[2, 2, 2]",
        "--set",
        "run.duration=0.05",
        "--set",
        "metrics.window_start=0",
    ];
    let p = format!("safety.policy={policy}");
    args.extend(["--set", p.as_str()]);
    args.extend_from_slice(extra);
    let o = run(&configs().join("000-fnn-ppcm/fnn-ppcm.toml"), &out, &args);
    let s = summary(&out);
    let t = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    (o, s, t)
}

#[test]
fn non_finite_commands_follow_the_safety_policy() {
    // kp = 1.7e308 with |e(0)| = 2: the PD torque overflows to −inf.
    let (o, s, _) = pd_blowup("abort", &[]);
    assert!(!o.status.success());
    assert_eq!(s["status"], "aborted");
    assert!(s["reason"].as_str().unwrap().contains("non-finite"), "{}", s["reason"]);
    assert_eq!(s["safety"]["first_step"], 0);

    // Torque off keeps the plant safe, but the command it refused was
    // infinite: the run is unstable (exit 4), not ok.
    let (o, s, t) = pd_blowup("safe_torque_off", &[]);
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(s["status"], "unstable");
    assert!(s["safety"]["events"].as_u64().unwrap() >= 1);
    let cols: Vec<&str> = t.lines().next().unwrap().split(',').collect();
    let (act, flag) = (cols.iter().position(|c| *c == "tau_act1").unwrap(), cols.iter().position(|c| *c == "safety").unwrap());
    for row in t.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[act].parse::<f64>().unwrap(), 0.0, "safe torque off applies zero torque");
        assert_ne!(f[flag].parse::<u32>().unwrap() & 2, 0, "the trace records torque off");
    }

    let (o, s, t) = pd_blowup("saturate", &["--set", "safety.torque_limit=[50, 50, 50]"]);
    assert_eq!(o.status.code(), Some(4), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(s["status"], "unstable");
    let cols: Vec<&str> = t.lines().next().unwrap().split(',').collect();
    let act = cols.iter().position(|c| *c == "tau_act2").unwrap();
    for row in t.lines().skip(1) {
        let v: f64 = row.split(',').nth(act).unwrap().parse().unwrap();
        assert!(v.abs() <= 50.0, "saturated torque {v}");
    }
}

#[test]
fn a_diverging_plant_ends_with_status_diverged() {
    let dir = scratch("diverge");
    let out = dir.join("run");
    // A 1e308 N·m disturbance from t = 0.5 s drives q̇ past the largest f64.
    let o = run(
        &configs().join("examples/planar2-ctc.toml"),
        &out,
        &["--set", "disturbance.step=[{value=[1e308, 1e308], at=0.5}]", "--set", "run.duration=2"],
    );
    assert!(!o.status.success());
    let s = summary(&out);
    assert_eq!(s["status"], "diverged", "{s}");
    let why = s["reason"].as_str().unwrap();
    assert!(why.contains("step"), "{why}");
    let t = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    for row in t.lines().skip(1) {
        let q1: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
        assert!(q1.is_finite(), "a non-finite state was recorded");
    }
}

#[test]
fn a_runs_shared_memory_is_private_to_its_user() {
    let dir = scratch("perm");
    let run_id = format!("perm-{}", std::process::id());
    let mut sup = start_long_run(&run_id, &dir.join("run"), &[]);
    let mut checked = 0;
    // SAFETY: geteuid has no preconditions.
    let home = format!("/dev/shm/cosim-{}", unsafe { libc::geteuid() });
    let prefix = graph::root::prefix_of(std::path::Path::new(&home)).expect("our root's shared-memory prefix");
    for root in ["/dev/shm".to_string(), format!("{home}/services"), format!("{home}/nodes")] {
        let Ok(entries) = std::fs::read_dir(&root) else { continue };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            // Every file of our prefix, the management segment too.
            if root == "/dev/shm" && !name.starts_with(&prefix) || root != "/dev/shm" && !name.starts_with("iox2_") {
                continue;
            }
            use std::os::unix::fs::PermissionsExt;
            // A file of a run that just ended may vanish between the listing and here.
            let Ok(md) = e.metadata() else { continue };
            let mode = md.permissions().mode() & 0o777;
            assert_eq!(mode & 0o077, 0, "{root}/{name} is accessible to other users (mode {mode:o})");
            checked += 1;
        }
    }
    assert!(checked > 10, "only {checked} iceoryx2 resources seen");
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();
}

#[test]
fn a_second_graph_under_a_running_name_is_refused_before_writing() {
    let dir = scratch("dup");
    let run_id = format!("dup-{}", std::process::id());
    let mut first = start_long_run(&run_id, &dir.join("first"), &[]);
    let sup_pid = first.id() as i32;
    let second = dir.join("second");
    let o = cosim()
        .arg("run")
        .arg(configs().join("examples/puma560-ctc.toml"))
        .args(["--name", &run_id, "--out"])
        .arg(&second)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("a graph named {run_id} is already running (pid {sup_pid})")), "{err}");
    assert!(!second.exists(), "the refused run created {}", second.display());
    // The first graph is undisturbed: it still has its three nodes.
    assert_eq!(node_processes(&run_id).len(), 3);
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup_pid, libc::SIGINT) };
    let _ = first.wait();
}

/// A long run `<name>-<pid>` in scratch directory `<name>`: its
/// supervisor, run id and run directory.
fn long_run(name: &str) -> (std::process::Child, String, std::path::PathBuf) {
    let run_id = format!("{name}-{}", std::process::id());
    let out = scratch(name).join("run");
    (start_long_run(&run_id, &out, &[]), run_id, out)
}

#[test]
fn thirty_two_parallel_fault_clients_all_get_an_answer() {
    use graph::live::MAX_CLIENTS;
    let (mut sup, run_id, out) = long_run("clients");
    let sup_pid = sup.id() as i32;
    let fault = |timeout: &str| {
        cosim()
            .args(["fault", &run_id, "--joint", "1", "--bias", "0.001", "--timeout", timeout])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    // A stopped supervisor answers nobody, so a client keeps its slot: the
    // The 16 slots docs/guide/reliability.md promises must all fill at once.
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup_pid, libc::SIGSTOP) };
    // A failing assertion must not leave the graph stopped for 600 s.
    struct EndIfPanicking(i32);
    impl Drop for EndIfPanicking {
        fn drop(&mut self) {
            if std::thread::panicking() {
                // SAFETY: kill with the supervisor's pid, not yet waited for.
                unsafe { libc::kill(self.0, libc::SIGCONT) };
                unsafe { libc::kill(self.0, libc::SIGINT) };
            }
        }
    }
    let _end = EndIfPanicking(sup_pid);
    let mut waiting: Vec<_> = (0..MAX_CLIENTS).map(|_| fault("600")).collect();
    let held = || graph::live::clients(&run_id).unwrap_or(0);
    wait_until(&format!("{MAX_CLIENTS} clients to hold a slot at once"), Duration::from_secs(120), || held() >= MAX_CLIENTS);
    assert_eq!(held(), MAX_CLIENTS, "more clients than slots");
    // Every slot is held and none can free: one more client is refused as
    // busy when its own timeout ends, with a message that says to retry.
    let refused = fault("1").wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(err.contains("busy") && err.contains("retry"), "not a clear refusal: {err}");
    // Fifteen more queue up for a slot; once the supervisor runs again,
    // every one of the 31 is answered and accepted.
    waiting.extend((0..32 - MAX_CLIENTS - 1).map(|_| fault("600")));
    // SAFETY: as above.
    unsafe { libc::kill(sup_pid, libc::SIGCONT) };
    for c in waiting {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "a waiting client was not served: {}", String::from_utf8_lossy(&o.stderr));
    }
    // SAFETY: as above.
    unsafe { libc::kill(sup_pid, libc::SIGINT) };
    let _ = sup.wait();
    // The supervisor's own record agrees: 31 accepted live commands.
    let s = summary(&out);
    let accepted = s["live_commands"].as_array().unwrap().iter().filter(|c| c["accepted"] == true).count();
    assert_eq!(accepted, 31, "{}", s["live_commands"]);
}

#[test]
fn waiting_fault_clients_end_when_their_run_ends() {
    let (mut sup, run_id, _) = long_run("clients-end");
    let sup_pid = sup.id() as i32;
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup_pid, libc::SIGSTOP) };
    // Sixteen clients hold a slot with their request sent; one more waits
    // for a slot. Each would wait 600 s for an answer.
    let mut clients: Vec<_> = (0..=graph::live::MAX_CLIENTS)
        .map(|_| {
            cosim()
                .args(["fault", &run_id, "--joint", "1", "--bias", "0.001", "--timeout", "600"])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    wait_until("every slot to be held", Duration::from_secs(120), || {
        graph::live::clients(&run_id).unwrap_or(0) == graph::live::MAX_CLIENTS
    });
    // The run ends (SIGINT, delivered when it continues): every client ends
    // with it, answered or told the supervisor is gone, long before 600 s.
    // SAFETY: as above.
    unsafe { libc::kill(sup_pid, libc::SIGINT) };
    unsafe { libc::kill(sup_pid, libc::SIGCONT) };
    let _ = sup.wait();
    wait_until("every client to end", Duration::from_secs(120), || clients.iter_mut().all(|c| c.try_wait().unwrap().is_some()));
    for c in clients {
        let o = c.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success() || err.contains("supervisor is gone") || err.contains("no running graph"), "{:?}: {err}", o.status);
    }
}

/// `cmd`'s output once it has exited on its own (a hang guard, not a bound).
fn ended(cmd: &mut std::process::Command) -> std::process::Output {
    let mut c = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    wait_until("the command to exit", Duration::from_secs(120), || c.try_wait().unwrap().is_some());
    c.wait_with_output().unwrap()
}

#[test]
fn a_node_for_a_run_that_is_not_there_or_a_role_already_taken_is_refused() {
    // No graph of that id: refused at once instead of waiting for ever.
    let nosuch = format!("nosuch-{}", std::process::id());
    let o = ended(cosim().args(["node", "controller", "--run", &nosuch]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains(&format!("no running graph you can reach with run id {nosuch:?}")), "{err}");
    // A second controller for a running graph: refused, naming the first.
    let (mut sup, run_id, _) = long_run("role-taken");
    let controller = node_processes(&run_id)
        .into_iter()
        .find(|pid| std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| c.split(|b| *b == 0).any(|a| a == b"controller")))
        .expect("the graph's controller node");
    let o = ended(cosim().args(["node", "controller", "--run", &run_id]));
    let err = String::from_utf8_lossy(&o.stderr);
    let want = format!("a controller node of run {run_id:?} is attached already (pid {controller}): a graph has one node per role");
    assert!(!o.status.success() && err.contains(&want), "{err}");
    // The graph goes on with its own three nodes.
    let at = ps_step(&run_id).expect("the run in cosim ps");
    wait_past_step(&run_id, at);
    assert_eq!(node_processes(&run_id).len(), 3);
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();
}

#[test]
fn a_bench_ring_member_that_exits_fails_the_bench_naming_it() {
    for (hook, ring) in [("ring:exit:2", "ring pipe"), ("ring:exit:1:futex", "ring futex"), ("ring:exit:3:semaphore", "ring semaphore")] {
        let dir = scratch("bench-exit");
        let t0 = std::time::Instant::now();
        let mut child = cosim()
            .args(["bench", "--steps", "200", "--reps", "1"])
            .current_dir(&dir)
            .env("COSIM_TEST_HOOK", hook)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let member = &hook[10..11];
        let st = loop {
            if let Some(st) = child.try_wait().unwrap() {
                break st;
            }
            if t0.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                panic!("{hook}: cosim bench still running after 60 s");
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(st.code(), Some(1), "{hook}: {err}");
        assert!(err.contains(&format!("member {member} (pid")) && err.contains("exit code 3") && err.contains(ring), "{hook}: {err}");
        assert!(err.contains("exiting early (COSIM_TEST_HOOK)"), "{hook}: the member's own error is shown: {err}");
        eprintln!("{hook}: failed after {:.1} s", t0.elapsed().as_secs_f64());
    }
}

#[test]
fn the_iceoryx2_root_is_per_user_mode_700_and_a_loose_or_foreign_one_is_refused() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("iox2-root");
    // A fresh root is created owner-only, and a graph runs under it.
    let fresh = dir.join("fresh");
    let out = dir.join("run");
    let o = cosim()
        .env("COSIM_IOX2_ROOT", &fresh)
        .args(["run", "--set", "run.duration=0.5", "--set", "metrics.window_start=0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777, 0o700);
    assert!(fresh.join("nodes").is_dir(), "the graph's node registry is under the root");
    // `cosim ps` says which root it reads.
    let ps = cosim().env("COSIM_IOX2_ROOT", &fresh).arg("ps").output().unwrap();
    assert!(String::from_utf8_lossy(&ps.stderr).contains(&fresh.display().to_string()));
    // A root open to other users is refused, naming it; nothing is left of the run.
    let loose = dir.join("loose");
    std::fs::create_dir(&loose).unwrap();
    std::fs::set_permissions(&loose, std::fs::Permissions::from_mode(0o777)).unwrap();
    let out2 = dir.join("run2");
    let o = cosim()
        .env("COSIM_IOX2_ROOT", &loose)
        .args(["run", "--set", "run.duration=0.5", "--set", "metrics.window_start=0", "--out"])
        .arg(&out2)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains(&loose.display().to_string()) && err.contains("mode 777"), "{err}");
    assert!(!out2.exists(), "the run directory of a graph that did not start is removed");
    let ps = cosim().env("COSIM_IOX2_ROOT", &loose).arg("ps").output().unwrap();
    assert!(!ps.status.success() && String::from_utf8_lossy(&ps.stderr).contains("mode 777"));
    // A root owned by another user (as root: chown to nobody) is refused.
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        let foreign = dir.join("foreign");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::set_permissions(&foreign, std::fs::Permissions::from_mode(0o700)).unwrap();
        std::os::unix::fs::chown(&foreign, Some(65534), Some(65534)).unwrap();
        let o = cosim().env("COSIM_IOX2_ROOT", &foreign).arg("ps").output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("owned by uid 65534"), "{err}");
    } else {
        skip("the foreign-owner case needs root to chown a directory");
    }
}

#[test]
fn a_pause_shifts_the_realtime_base_and_is_reported_apart() {
    use std::time::Instant;
    let dir = scratch("rt-pause");
    let run_id = format!("rt-pause-{}", std::process::id());
    let out = dir.join("run");
    let duration = 3.0;
    let t0 = Instant::now();
    let mut sup = cosim()
        .arg("run")
        .arg(configs().join("000-fnn-ppcm/fnn-ppcm.toml"))
        .args(["--realtime", "--set", &format!("run.duration={duration}"), "--name", &run_id, "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Pause about a third into the run (step 1000 of 3001 at 1 ms).
    wait_until("the paced run to reach step 1000", Duration::from_secs(120), || {
        let o = cosim().args(["ps", "--json"]).output().unwrap();
        let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_default();
        json.as_array().is_some_and(|a| a.iter().any(|r| r["run"] == run_id.as_str() && r["step"].as_u64().is_some_and(|s| s >= 1000)))
    });
    let fault = |arg: &str| {
        let o = cosim().args(["fault", &run_id, arg]).output().unwrap();
        assert!(o.status.success(), "{arg}: {}", String::from_utf8_lossy(&o.stderr));
    };
    let before_pause = Instant::now();
    fault("--pause");
    let paused = Instant::now();
    std::thread::sleep(Duration::from_millis(1000));
    let resuming = Instant::now();
    fault("--resume");
    let resumed = Instant::now();
    let st = sup.wait().unwrap();
    let wall = t0.elapsed().as_secs_f64();
    assert!(st.success(), "cosim run failed");
    let s = summary(&out);
    let rt = &s["realtime"];
    // The supervisor holds from serving --pause to serving --resume: within
    // the test's inner interval (ack of --pause received → --resume sent)
    // and its outer one (--pause sent → ack of --resume received), with 5 ms
    // for the paused loop's poll period.
    let (inner, outer) = ((resuming - paused).as_secs_f64(), (resumed - before_pause).as_secs_f64());
    let paused_s = rt["paused_s"].as_f64().unwrap();
    eprintln!("paused {paused_s:.4} s (test saw {inner:.4}..{outer:.4} s); wall {wall:.3} s; rt {rt}");
    assert!(paused_s >= inner - 0.005 && paused_s <= outer + 0.005, "paused_s {paused_s} outside [{inner}, {outer}]");
    assert_eq!(rt["pauses"], 1);
    // The base moved on by the pause: the paced loop lasts at least the
    // run's duration plus the pause (without the shift it raced through
    // the pause's 1000 releases, ending at ≈ the duration: 1 s short), and
    // less than the duration plus two pauses (a pause counted twice); the
    // half pause between is the slack of late steps on a loaded machine.
    let rt_wall = rt["wall_s"].as_f64().unwrap();
    assert!(
        rt_wall - paused_s >= duration && rt_wall - paused_s < duration + 0.5 * paused_s,
        "paced loop {rt_wall} s, paused {paused_s} s"
    );
    assert!(wall >= duration + paused_s, "the whole run took {wall} s");
    // No latency holds the pause: every release-to-actuation sample and
    // histogram bucket is below a quarter of it (a counted pause puts the
    // first step after the resume at ≈ 1 s and ~1000 steps behind it late).
    let e2e = rt["latency"].as_array().unwrap().iter().find(|h| h["hop"] == "release_to_actuation").unwrap();
    let max_us = e2e["max_us"].as_f64().unwrap();
    assert!(max_us < 0.25e6 * paused_s, "release_to_actuation max {max_us} µs");
    let hist = rt["end_to_end_histogram_us"].as_array().unwrap();
    assert!(hist.iter().all(|b| b[1] == 0 || b[0].as_f64().unwrap() <= 2.0 * max_us.max(1.0)), "{hist:?}");
    assert_eq!(hist.iter().map(|b| b[1].as_u64().unwrap()).sum::<u64>(), 3001);
    // Misses: fewer than half the ≈ pause/period (1000) steps that catching
    // up would add on top of the unpaused run's (both vary with the load of
    // the tests running beside this one).
    let base = dir.join("unpaused");
    let o = run(&configs().join("000-fnn-ppcm/fnn-ppcm.toml"), &base, &["--realtime", "--set", &format!("run.duration={duration}")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (misses, unpaused) = (rt["deadline_misses"].as_u64().unwrap(), summary(&base)["realtime"]["deadline_misses"].as_u64().unwrap());
    eprintln!("deadline misses: {misses} paused, {unpaused} unpaused");
    let pause_steps = (paused_s / 1e-3) as u64;
    assert!(misses < unpaused + pause_steps / 2, "{misses} misses with the pause, {unpaused} without, {pause_steps} paused steps");
    // The trace is the unpaused one: a pause changes wall time only.
    assert!(trace(&out) == trace(&base));
}

/// The files under iceoryx2 root `root` (`COSIM_IOX2_ROOT`) and the
/// shared-memory files of its prefix (crate graph::root), but the
/// machine-wide management segment, which holds no run data.
fn root_files(root: &std::path::Path) -> Vec<String> {
    let prefix = graph::root::prefix_of(root);
    let mut out = Vec::new();
    for sub in ["nodes", "services"] {
        for e in std::fs::read_dir(root.join(sub)).into_iter().flatten().flatten() {
            out.push(format!("{sub}/{}", e.file_name().to_string_lossy()));
        }
    }
    for e in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if prefix.as_ref().is_some_and(|p| name.starts_with(p)) && !name.ends_with("global_mgmt") {
            out.push(format!("/dev/shm/{name}"));
        }
    }
    out
}

/// `cosim clean` under `root`: (dead, half-created, services) removed.
fn clean_under(root: &std::path::Path) -> (usize, usize, usize) {
    let o = cosim().env("COSIM_IOX2_ROOT", root).arg("clean").output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
    let n: Vec<usize> = text.split(|c: char| !c.is_ascii_digit()).filter_map(|w| w.parse().ok()).collect();
    assert_eq!(n.len(), 5, "{text}");
    (n[0], n[1], n[2])
}

#[test]
fn a_graph_killed_during_start_up_leaves_nothing_after_cosim_clean() {
    let dir = scratch("startup-kill");
    // A root of its own: every file in it is this test's.
    let root = dir.join("root");
    let run_id = format!("startup-kill-{}", std::process::id());
    let out = dir.join("run");
    // The plant node killed at several moments of its start-up, then the
    // supervisor killed while its nodes join (it waits for --attach).
    for (victim, delay_ms) in
        [("plant", 0), ("plant", 2), ("plant", 5), ("plant", 20), ("plant", 60), ("supervisor", 0), ("supervisor", 30)]
    {
        let mut sup = cosim()
            .env("COSIM_IOX2_ROOT", &root)
            .arg("run")
            .arg(configs().join("examples/planar2-ctc.toml"))
            .args(["--attach", "controller", "--name", &run_id, "--force", "--out"])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        let plant = loop {
            if let Some(p) = node_pid(&run_id, "plant") {
                break p;
            }
            assert!(t0.elapsed() < Duration::from_secs(120), "no plant node started");
        };
        std::thread::sleep(Duration::from_millis(delay_ms));
        let pid = if victim == "plant" { plant } else { sup.id() as i32 };
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(pid, libc::SIGKILL) };
        if victim == "plant" {
            let st = sup.wait().unwrap();
            assert!(!st.success(), "{victim} killed after {delay_ms} ms: the run succeeded");
        } else {
            let _ = sup.wait();
        }
        let t1 = std::time::Instant::now();
        while !node_processes(&run_id).is_empty() {
            let left: Vec<String> = node_processes(&run_id)
                .iter()
                .map(|p| String::from_utf8_lossy(&std::fs::read(format!("/proc/{p}/cmdline")).unwrap_or_default()).replace('\0', " "))
                .collect();
            assert!(t1.elapsed() < Duration::from_secs(120), "{victim} killed after {delay_ms} ms: nodes still running: {left:?}");
            std::thread::sleep(Duration::from_millis(10));
        }
        eprintln!("{victim} killed {delay_ms} ms into its start-up: the nodes exited within {:.2} s", t1.elapsed().as_secs_f64());
    }
    let left = root_files(&root);
    eprintln!("before cosim clean: {} file(s) left under the root", left.len());
    // Past the grace a node's files may lack their token while it is created.
    std::thread::sleep(graph::discovery::GRACE + Duration::from_millis(100));
    let cleaned = clean_under(&root);
    eprintln!("cosim clean removed (dead, half-created, services) = {cleaned:?}");
    assert_eq!(root_files(&root), Vec::<String>::new(), "cosim clean left files of the run");
    // The next run under the same name works.
    let o = cosim()
        .env("COSIM_IOX2_ROOT", &root)
        .arg("run")
        .arg(configs().join("examples/planar2-ctc.toml"))
        .args(["--set", "run.duration=0.2", "--set", "metrics.window_start=0", "--name", &run_id, "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&out)["status"], "ok");
    assert_eq!(root_files(&root), Vec::<String>::new(), "a finished run left files");
}

#[test]
fn bench_rings_live_under_the_per_user_root_and_cosim_clean_removes_a_failed_ring() {
    let dir = scratch("bench-root");
    let root = dir.join("root");
    let o = cosim()
        .args(["bench", "--steps", "200", "--reps", "1"])
        .current_dir(&dir)
        .env("COSIM_IOX2_ROOT", &root)
        .env("COSIM_TEST_HOOK", "ring:exit:1:futex")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("ring futex") && err.contains("member 1"), "{err}");
    // Members 0, 2 and 3 of the failed ring had joined it under the root
    // (member 0 is the bench, which exited; 2 and 3 were killed).
    let left = root_files(&root);
    assert!(left.iter().any(|f| f.starts_with("nodes/")), "no ring node under {}: {left:?}", root.display());
    std::thread::sleep(graph::discovery::GRACE + Duration::from_millis(100));
    let (dead, broken, _) = clean_under(&root);
    assert!(dead + broken >= 1, "no ring node cleaned");
    // One clean is enough: a member killed while opening a ring service
    // leaves that service's static file empty, which goes too.
    assert_eq!(root_files(&root), Vec::<String>::new(), "cosim clean left files of the ring");
}

#[test]
fn another_user_cannot_write_our_management_segment_and_clean_removes_a_corrupted_one() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 || !std::path::Path::new("/usr/bin/setpriv").exists() {
        skip("needs root and /usr/bin/setpriv to write as uid 65534");
        return;
    }
    // Our default root's segment: its own prefix, ours alone.
    graph::root::config().unwrap();
    let prefix = graph::root::prefix_of(&graph::root::path()).expect("our root's prefix");
    let segments = graph::root::management_segments(&prefix);
    assert_eq!(segments.len(), 1, "{segments:?}");
    let md = std::fs::metadata(&segments[0]).unwrap();
    assert_eq!((md.uid(), md.permissions().mode() & 0o777), (0, 0o600), "{}", segments[0].display());
    // The attack of issue 29: another user writes 16 bytes into it.
    let o = std::process::Command::new("/usr/bin/setpriv")
        .args(["--reuid", "65534", "--regid", "65534", "--clear-groups", "--", "/bin/sh", "-c", "printf 0123456789abcdef > \"$1\"", "sh"])
        .arg(&segments[0])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("Permission denied"), "uid 65534 wrote into {}: {err}", segments[0].display());
    // Our own segment overwritten, in a root of its own (the other tests use
    // the default one): a run says what to do, `cosim clean` removes it, and
    // the next run works.
    let dir = scratch("corrupt-root");
    let root = dir.join("root");
    let run = |name: &str| {
        cosim()
            .env("COSIM_IOX2_ROOT", &root)
            .args(["run", "--set", "run.duration=0.2", "--set", "metrics.window_start=0", "--force", "--name"])
            .arg(format!("{name}-{}", std::process::id()))
            .arg("--out")
            .arg(dir.join(name))
            .output()
            .unwrap()
    };
    let o = run("before");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let segment = graph::root::management_segments(&graph::root::prefix_of(&root).unwrap()).pop().expect("the root's segment");
    std::fs::write(&segment, [0xffu8; 16]).unwrap();
    let o = run("broken");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("`cosim clean` removes it"), "{err}");
    let o = cosim().env("COSIM_IOX2_ROOT", &root).arg("clean").output().unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && said.contains("removed 1 corrupted iceoryx2 management segment"), "{said}");
    let o = run("after");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The hosts file of a two-host run that ended (no live node) goes too.
    std::fs::create_dir_all(root.join("hosts")).unwrap();
    std::fs::write(root.join("hosts/ended-run"), "observer hostb\n").unwrap();
    let o = cosim().env("COSIM_IOX2_ROOT", &root).arg("clean").output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("and 1 hosts file(s) of ended runs"), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(!root.join("hosts/ended-run").exists());
}

#[test]
fn another_users_graph_runs_beside_ours_under_its_own_root_and_cannot_reach_ours() {
    use std::os::unix::fs::PermissionsExt;
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 || !std::path::Path::new("/usr/bin/setpriv").exists() {
        skip("needs root and /usr/bin/setpriv to run a graph as uid 65534");
        return;
    }
    let dir = scratch("second-user");
    let home = dir.join("home");
    std::fs::create_dir_all(home.join("tmp")).unwrap();
    for d in [&dir, &home, &home.join("tmp")] {
        std::os::unix::fs::chown(d, Some(65534), Some(65534)).unwrap();
    }
    let as_other = |args: &[&str]| {
        let mut c = std::process::Command::new("/usr/bin/setpriv");
        c.args(["--reuid", "65534", "--regid", "65534", "--clear-groups", "--"])
            .arg(cosim_bin())
            .args(args)
            .env_remove("COSIM_IOX2_ROOT")
            .env("HOME", &home)
            .env("TMPDIR", home.join("tmp"))
            .current_dir(&home);
        c
    };
    let ours = format!("ours-{}", std::process::id());
    let theirs = format!("theirs-{}", std::process::id());
    let mut sup = start_long_run(&ours, &dir.join("ours"), &[]);
    let their_out = dir.join("theirs");
    let scenario = configs().join("examples/puma560-ctc.toml");
    let mut other = as_other(&["run", &scenario.display().to_string(), "--set", "run.duration=600", "--name", &theirs, "--out"])
        .arg(&their_out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_until("their graph to step", Duration::from_secs(120), || {
        node_processes(&theirs).len() == 3 && their_out.join("trace.csv").metadata().is_ok_and(|m| m.len() > 100_000)
    });
    // Both graphs step at once, each under its own root.
    assert_eq!(node_processes(&ours).len(), 3);
    let their_root = std::path::Path::new("/dev/shm/cosim-65534");
    let md = std::fs::metadata(their_root).unwrap();
    use std::os::unix::fs::MetadataExt;
    assert_eq!((md.uid(), md.permissions().mode() & 0o777), (65534, 0o700), "their root");
    // Each `cosim ps` shows its own graph only.
    let ps = cosim().arg("ps").output().unwrap();
    let text = String::from_utf8_lossy(&ps.stdout);
    assert!(text.contains(&ours) && !text.contains(&theirs), "our ps: {text}");
    let ps = as_other(&["ps"]).output().unwrap();
    let text = String::from_utf8_lossy(&ps.stdout);
    assert!(text.contains(&theirs) && !text.contains(&ours), "their ps: {text}");
    assert!(String::from_utf8_lossy(&ps.stderr).contains("/dev/shm/cosim-65534"), "their ps names their root");
    // Their `cosim fault` against our run reaches nothing, and says so.
    let o = as_other(&["fault", &ours, "--pause"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("no running graph you can reach") && !err.contains("InternalError"), "{err}");
    // A root that is not theirs, or open to others, is refused with a clear message.
    let foreign = dir.join("root-owned");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::set_permissions(&foreign, std::fs::Permissions::from_mode(0o777)).unwrap();
    let loose = dir.join("loose");
    std::fs::create_dir(&loose).unwrap();
    std::os::unix::fs::chown(&loose, Some(65534), Some(65534)).unwrap();
    std::fs::set_permissions(&loose, std::fs::Permissions::from_mode(0o777)).unwrap();
    for (root, why) in [(&foreign, "owned by uid 0"), (&loose, "mode 777")] {
        let o = as_other(&["ps"]).env("COSIM_IOX2_ROOT", root).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(why) && err.contains(&root.display().to_string()), "{why}: {err}");
    }
    // Both graphs still step; each ends on its own SIGINT.
    assert_eq!((node_processes(&ours).len(), node_processes(&theirs).len()), (3, 3));
    for pid in [sup.id(), other.id()] {
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(pid as i32, libc::SIGINT) };
    }
    let _ = sup.wait();
    let st = other.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut other.stderr.take().unwrap(), &mut err).unwrap();
    assert!(their_out.join("summary.json").exists(), "their run wrote no summary ({st}): {err}");
}

#[test]
fn a_service_segment_whose_creator_died_before_sizing_it_does_not_hang_cosim_clean() {
    let dir = scratch("stillborn");
    let root = dir.join("root");
    let run_id = format!("stillborn-{}", std::process::id());
    // A graph waiting for its controller has created its services; the
    // supervisor and its nodes are killed there at once.
    let mut sup = cosim()
        .env("COSIM_IOX2_ROOT", &root)
        .arg("run")
        .arg(configs().join("examples/planar2-ctc.toml"))
        .args(["--attach", "controller", "--name", &run_id, "--out"])
        .arg(dir.join("run"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    let dynamic = |root: &std::path::Path| -> Vec<String> {
        root_files(root).into_iter().filter(|f| f.starts_with("/dev/shm/") && f.ends_with(".dynamic")).collect()
    };
    while node_pid(&run_id, "observer").is_none() || dynamic(&root).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(120), "the graph did not start");
        std::thread::sleep(Duration::from_millis(5));
    }
    for pid in node_processes(&run_id).into_iter().chain([sup.id() as i32]) {
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(pid, libc::SIGKILL) };
    }
    let _ = sup.wait();
    while !node_processes(&run_id).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(120), "nodes still running");
        std::thread::sleep(Duration::from_millis(10));
    }
    // What a creator killed between creating a segment and sizing it
    // leaves: an empty, write-only segment (iceoryx2 0.10's open waits on
    // it for ever). Made from one of the run's real service segments.
    let victim = dynamic(&root).into_iter().next().expect("a service segment");
    let f = std::fs::OpenOptions::new().write(true).open(&victim).unwrap();
    f.set_len(0).unwrap();
    f.set_modified(std::time::SystemTime::now() - Duration::from_secs(10)).unwrap();
    drop(f);
    std::fs::set_permissions(&victim, std::os::unix::fs::PermissionsExt::from_mode(0o200)).unwrap();
    // Past the grace a node's files may lack their token while it is created.
    std::thread::sleep(graph::discovery::GRACE + Duration::from_millis(100));
    // `cosim clean` finishes (bounded here: the bug was a hang) and leaves nothing.
    let mut clean = cosim().env("COSIM_IOX2_ROOT", &root).arg("clean").stdout(std::process::Stdio::null()).spawn().unwrap();
    let t1 = std::time::Instant::now();
    let status = loop {
        if let Some(st) = clean.try_wait().unwrap() {
            break st;
        }
        if t1.elapsed() > Duration::from_secs(120) {
            let _ = clean.kill();
            panic!("cosim clean hung on the empty segment {victim}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success());
    assert!(!std::path::Path::new(&victim).exists(), "the empty segment {victim} is left");
    assert_eq!(root_files(&root), Vec::<String>::new(), "cosim clean left files of the run");
}

#[test]
fn sigterm_and_sighup_end_a_run_like_sigint_each_named_truthfully() {
    let dir = scratch("signals");
    for (sig, name) in [(libc::SIGTERM, "SIGTERM"), (libc::SIGHUP, "SIGHUP")] {
        let run_id = format!("sig-{}-{name}", std::process::id());
        let out = dir.join(name);
        let mut sup = start_long_run(&run_id, &out, &[]);
        // SAFETY: kill with a valid pid and signal.
        unsafe { libc::kill(sup.id() as i32, sig) };
        let st = sup.wait().unwrap();
        // Handled (an exit code, not death by the signal): aborted is 1.
        assert_eq!(st.code(), Some(1), "{name}: {st:?}");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{name}");
        let reason = s["reason"].as_str().unwrap();
        let others: Vec<&str> = ["SIGINT", "SIGTERM", "SIGHUP"].into_iter().filter(|n| *n != name).collect();
        assert!(reason.contains(name) && others.iter().all(|o| !reason.contains(o)), "{name}: reason {reason:?}");
        // The trace ends on a whole row and holds the steps the summary counts.
        let text = String::from_utf8(trace(&out)).unwrap();
        let cols = text.lines().next().unwrap().split(',').count();
        assert!(text.ends_with('\n') && text.lines().all(|l| l.split(',').count() == cols), "{name}: a cut row");
        assert_eq!((text.lines().count() - 1) as u64, s["steps"].as_u64().unwrap(), "{name}: rows against steps");
        wait_until("the nodes to exit", Duration::from_secs(120), || node_processes(&run_id).is_empty());
    }
}
