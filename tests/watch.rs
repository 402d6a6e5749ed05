//! `cosim watch` on a real graph: the full-screen view in a detached tmux
//! session (the screen read back with `tmux capture-pane`), a live fault
//! seen on it, `c` clearing it, `p` pausing and resuming the graph (its
//! step read with `cosim ps`), `q` leaving the graph running, the last
//! frame kept when the run ends; and the plain
//! lines it prints when stdout is not a terminal, checked against t = k·T.

use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

use cosim_tests::*;

/// Where the captured screens go (target/tmp/watch-*.txt).
fn captures() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/tmp");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The step shown on the header line `run RUN <state>  step K  t …`.
fn shown_step(screen: &str, run: &str) -> Option<u64> {
    let line = screen.lines().find(|l| l.contains(&format!("run {run} ")))?;
    let rest = &line[line.find("  step ")? + 7..];
    rest.split_whitespace().next()?.parse().ok()
}

/// The live (not zombie) `cosim watch RUN` processes of run `run`.
fn watch_pids(run: &str) -> Vec<i32> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return vec![] };
    dir.flatten()
        .filter_map(|e| e.file_name().to_str().and_then(|n| n.parse::<i32>().ok()))
        .filter(|pid| {
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let args: Vec<&[u8]> = cmd.split(|b| *b == 0).collect();
            let state = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            let zombie = state.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z'));
            args.len() >= 3 && args[1] == b"watch" && args[2] == run.as_bytes() && !zombie
        })
        .collect()
}

/// Run `run`'s row of `cosim ps --json`.
fn ps_row(run: &str) -> serde_json::Value {
    let o = cosim().args(["ps", "--json"]).output().unwrap();
    assert!(o.status.success(), "cosim ps: {}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    rows.as_array().unwrap().iter().find(|r| r["run"] == run).cloned().unwrap_or_else(|| panic!("{run} not listed: {rows}"))
}

/// The step `cosim ps --json` reports for run `run`.
fn ps_step(run: &str) -> u64 {
    let r = ps_row(run);
    r["step"].as_u64().unwrap_or_else(|| panic!("no step: {r}"))
}

#[test]
fn watch_in_tmux_shows_the_run_and_a_live_fault_and_quits_without_stopping_it() {
    ensure_tmux();
    let dir = scratch("watch-tmux");
    let run_id = format!("watchtest-{}", std::process::id());
    let out = dir.join("run");
    let mut graph = cosim()
        .arg("run")
        .arg(configs().join("examples/planar2-ctc.toml"))
        .args(["--set", "run.duration=60", "--realtime", "--name", &run_id, "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until("the graph's nodes", Duration::from_secs(10), || node_processes(&run_id).len() == 3);

    let watch = format!("{} watch {run_id}", cosim_bin().display());
    let tmux = Tmux::start("watch", &watch, &dir);

    let first = tmux.wait_screen("the run id and a step", Duration::from_secs(15), |s| shown_step(s, &run_id).is_some());
    std::fs::write(captures().join("watch-running.txt"), &first).unwrap();
    assert!(first.contains("mask 0x0"), "no fault yet:\n{first}");
    tmux.wait_screen("the empty fault list", Duration::from_secs(10), |s| s.contains("fault list: no active fault"));
    assert!(first.contains("joint 1 tracking error") && first.contains("joint 2 torque"), "a plot per joint:\n{first}");
    assert!(!first.contains("joint 3"), "planar2 has two joints:\n{first}");
    // The step advances on screen (refresh, not a frozen first frame).
    let k0 = shown_step(&first, &run_id).unwrap();
    tmux.wait_screen("the step to advance", Duration::from_secs(10), |s| shown_step(s, &run_id).is_some_and(|k| k > k0 + 200));

    let o = cosim().args(["fault", &run_id, "--joint", "1", "--bias", "5"]).output().unwrap();
    assert!(o.status.success(), "cosim fault: {}", String::from_utf8_lossy(&o.stderr));
    let faulted = tmux.wait_screen("the live fault on screen", Duration::from_secs(10), |s| {
        s.contains("mask 0x1  active #1") && s.contains("on: joint 1 ") && s.contains("fault list: active faults: 1 (")
    });
    std::fs::write(captures().join("watch-fault.txt"), &faulted).unwrap();
    assert!(!faulted.contains("joint 1, joint 2"), "the bias acts on joint 1 only:\n{faulted}");

    // `c` clears it from the view.
    tmux.run(&["send-keys", "-t", &tmux.session, "c"]);
    let cleared = tmux.wait_screen("the fault cleared by `c`", Duration::from_secs(10), |s| {
        s.contains("mask 0x0") && s.contains("cleared 1 fault(s)") && s.contains("fault list: no active fault")
    });
    std::fs::write(captures().join("watch-cleared.txt"), &cleared).unwrap();

    // `p` pauses the graph: the header says so, `cosim ps` too, and its step
    // stays put (the run is paced at 1 kHz, so 300 ms would be ~300 steps);
    // `p` again resumes it.
    tmux.run(&["send-keys", "-t", &tmux.session, "p"]);
    let paused = tmux.wait_screen("`paused` after p", Duration::from_secs(10), |s| s.contains(&format!("run {run_id}  paused  ")));
    std::fs::write(captures().join("watch-paused.txt"), &paused).unwrap();
    wait_until("cosim ps to say paused", Duration::from_secs(10), || ps_row(&run_id)["paused"] == true);
    let held = ps_step(&run_id);
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_millis(300) {
        assert_eq!(ps_step(&run_id), held, "the step advanced while paused");
        std::thread::sleep(Duration::from_millis(20));
    }
    let shown = shown_step(&tmux.screen(), &run_id).unwrap();
    assert!(shown <= held, "the screen shows step {shown}, past the held {held}");
    tmux.run(&["send-keys", "-t", &tmux.session, "p"]);
    tmux.wait_screen("`running` after p again", Duration::from_secs(10), |s| {
        s.contains(&format!("run {run_id}  running  ")) && shown_step(s, &run_id).is_some_and(|k| k > held)
    });
    wait_until("the step to advance after resuming", Duration::from_secs(10), || ps_step(&run_id) > held + 100);
    assert_eq!(ps_row(&run_id)["paused"], false);

    tmux.run(&["send-keys", "-t", &tmux.session, "q"]);
    assert_eq!(tmux.wait_exit("q"), 0, "cosim watch exits with status 0 on q");
    let after = tmux.screen();
    std::fs::write(captures().join("watch-after-q.txt"), &after).unwrap();
    assert!(!after.contains("cosim watch ─"), "the alternate screen is left on q:\n{after}");

    // The graph runs on.
    assert!(graph.try_wait().unwrap().is_none(), "cosim run ended with the watcher");
    assert_eq!(node_processes(&run_id).len(), 3, "the graph's nodes run on");

    // Ctrl-C quits too, the terminal restored.
    let ctrl_c = Tmux::start("ctrlc", &watch, &dir);
    ctrl_c.wait_screen("the second view", Duration::from_secs(15), |s| shown_step(s, &run_id).is_some());
    ctrl_c.run(&["send-keys", "-t", &ctrl_c.session, "C-c"]);
    assert_eq!(ctrl_c.wait_exit("Ctrl-C"), 0, "cosim watch exits with status 0 on Ctrl-C");
    assert!(!ctrl_c.screen().contains("cosim watch ─"), "the alternate screen is left on Ctrl-C");
    assert!(graph.try_wait().unwrap().is_none(), "cosim run ended with the second watcher");

    // A view whose terminal goes away (a killed tmux, a closed SSH session)
    // exits: the terminal library alone would spin in its read for ever.
    let gone = Tmux::start("hangup", &watch, &dir);
    gone.wait_screen("the view to hang up", Duration::from_secs(15), |s| shown_step(s, &run_id).is_some());
    let pids = watch_pids(&run_id);
    assert_eq!(pids.len(), 1, "one cosim watch of the run: {pids:?}");
    gone.run(&["kill-server"]);
    wait_until("cosim watch to exit after its terminal hung up", Duration::from_secs(5), || watch_pids(&run_id).is_empty());
    assert!(graph.try_wait().unwrap().is_none(), "cosim run ended with the hung-up watcher");

    // A view open when the graph ends says so and exits.
    let end = Tmux::start("end", &watch, &dir);
    end.wait_screen("the third view", Duration::from_secs(15), |s| shown_step(s, &run_id).is_some());
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(graph.id() as i32, libc::SIGINT) };
    let o = graph.wait_with_output().unwrap();
    assert_eq!(end.wait_exit("the end of the run"), 0, "cosim watch exits with status 0 when the run ends");
    let ended = end.screen();
    std::fs::write(captures().join("watch-ended.txt"), &ended).unwrap();
    assert!(ended.contains(&format!("run {run_id} ended")), "{ended}");
    // The last frame stays on the screen, in state `ended`, at the last
    // step the telemetry showed: within one sample of the run's last step.
    assert!(ended.contains("cosim watch ─") && ended.contains(&format!("run {run_id}  ended  step ")), "{ended}");
    assert!(ended.contains("joint 1 tracking error") && ended.contains("joint 2 torque"), "the plots stay too:\n{ended}");
    let last = shown_step(&ended, &run_id).unwrap();
    let every: u64 = ended.split("(a sample every ").nth(1).and_then(|r| r.split_whitespace().next()).and_then(|n| n.parse().ok()).unwrap();
    let s = summary(&out);
    let steps = s["steps"].as_u64().unwrap();
    assert!(last > k0 && last <= steps && steps - last <= every, "shown step {last}, run of {steps} steps, a sample every {every}");
    assert!(s["status"] == "aborted" || s["status"] == "ok", "status {}", s["status"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains(&run_id) && text.contains("metrics over"), "the run prints its summary:\n{text}");
    let faults = s["faults"].as_array().unwrap();
    assert_eq!(faults.len(), 1, "the live fault is recorded: {faults:?}");
}

#[test]
fn watch_prints_plain_lines_when_stdout_is_not_a_terminal() {
    let dir = scratch("watch-plain");
    let run_id = format!("watchplain-{}", std::process::id());
    let out = dir.join("run");
    let graph = cosim()
        .arg("run")
        .arg(configs().join("examples/planar2-ctc.toml"))
        .args(["--set", "run.duration=4", "--realtime", "--name", &run_id, "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Waits for the telemetry itself; the output is a pipe.
    let w = cosim().args(["watch", &run_id]).output().unwrap();
    let mut graph = graph;
    assert!(graph.wait().unwrap().success());
    assert!(w.status.success(), "{}", String::from_utf8_lossy(&w.stderr));
    let text = String::from_utf8_lossy(&w.stdout).into_owned();
    std::fs::write(captures().join("watch-plain.txt"), &text).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.last().copied(), Some(format!("run {run_id} ended").as_str()), "{text}");
    let rows: Vec<Vec<&str>> = lines[..lines.len() - 1].iter().map(|l| l.split_whitespace().collect()).collect();
    assert!(rows.len() >= 2, "at least two lines in a 4 s run:\n{text}");
    let mut prev = 0;
    for r in &rows {
        assert_eq!(r[0], run_id);
        let field = |name: &str| r[r.iter().position(|w| *w == name).unwrap_or_else(|| panic!("no {name}: {r:?}")) + 1];
        let k: u64 = field("step").parse().unwrap();
        let t: f64 = field("t").parse().unwrap();
        // t = k·T at T = 1 ms, independent of the view.
        assert!((t - k as f64 * 1e-3).abs() < 1e-3, "t {t} at step {k}");
        assert!(k > prev, "steps increase: {rows:?}");
        prev = k;
        assert_eq!(field("faults"), "0x0");
        let e: f64 = field("max|e|").parse().unwrap();
        assert!(e.is_finite() && e > 0.0 && e < 1.0, "max|e| {e}");
    }
    // About one line a second of a 4 s run paced in real time.
    assert!(rows.len() <= 6, "one line per second:\n{text}");
}
