//! Progress of a long in-process `cosim run` on a terminal (a detached
//! tmux session, the screen read back with `tmux capture-pane`): steps out
//! of the scenario's step count, a rate and an ETA, gone when the run ends;
//! and nothing of it when stderr is a pipe.

use std::time::Duration;

use cosim_tests::*;

/// puma560-ctc for 4000 s simulated at 1 ms (4,000,001 steps, a few seconds
/// of wall time), a trace row every 1000 steps.
const LONG: [&str; 4] = ["--set", "run.duration=4000", "--set", "recording.every=1000"];
/// Its step count: duration / period + the step at t = 0.
const STEPS: u64 = 4_000_001;

/// The `run` bar's `pos/len steps … ETA …` as (pos, len), if on `screen`.
fn bar(screen: &str) -> Option<(u64, u64)> {
    let line = screen.lines().find(|l| l.starts_with("run ") && l.contains(" steps ") && l.contains(" ETA "))?;
    let counts = line.split_whitespace().find(|w| w.contains('/') && !w.ends_with("/s"))?;
    let (pos, len) = counts.split_once('/')?;
    Some((pos.parse().ok()?, len.parse().ok()?))
}

#[test]
fn a_long_in_process_run_on_a_terminal_shows_steps_rate_and_eta() {
    ensure_tmux();
    let dir = scratch("progress-tmux");
    let scenario = configs().join("examples/puma560-ctc.toml");
    let command =
        format!("{} run --in-process {} --out {} {}", cosim_bin().display(), scenario.display(), dir.join("run").display(), LONG.join(" "));
    let tmux = Tmux::start("progress", &command, &dir);
    let first = tmux.wait_screen("the progress bar", Duration::from_secs(120), |s| bar(s).is_some_and(|(p, _)| p > 0));
    let (p1, len) = bar(&first).unwrap();
    assert_eq!(len, STEPS, "{first}");
    assert!(p1 < STEPS, "{first}");
    let line = first.lines().find(|l| l.starts_with("run ")).unwrap();
    let rate = line.split_whitespace().find(|w| w.ends_with("/s")).unwrap_or_else(|| panic!("no rate: {line}"));
    assert!(rate.trim_end_matches("/s").parse::<f64>().is_ok_and(|r| r > 0.0), "{line}");
    let eta = line.split(" ETA ").nth(1).and_then(|r| r.split_whitespace().next()).unwrap_or_default();
    assert!(eta.ends_with('s') || eta.ends_with('m') || eta.ends_with('h'), "ETA {eta:?}: {line}");
    // It advances, then clears when the run ends, leaving the summary.
    tmux.wait_screen("the bar to advance", Duration::from_secs(120), |s| bar(s).is_some_and(|(p, _)| p > p1) || s.contains("ok:"));
    assert_eq!(tmux.wait_exit("the end of the run"), 0);
    let last = tmux.screen();
    assert!(last.contains(&format!("ok: {STEPS} steps")), "{last}");
    assert!(bar(&last).is_none() && !last.contains('█'), "the bar is left on screen:\n{last}");
}

#[test]
fn a_piped_run_prints_no_progress() {
    let dir = scratch("progress-pipe");
    let mut args = vec!["--in-process"];
    args.extend(["--set", "run.duration=1000", "--set", "recording.every=1000"]);
    let o = run(&configs().join("examples/puma560-ctc.toml"), &dir, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    for mark in ["█", "░", "ETA", "steps", "\r", "\x1b"] {
        assert!(!stderr.contains(mark), "{mark:?} on a piped stderr: {stderr:?}");
    }
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok: 1000001 steps"));
}
