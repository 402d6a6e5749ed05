//! Live faults into a running distributed graph, driven by `cosim fault`
//! as a separate process; the docs/papers/003.md fault scenario run distributed.

use std::time::Duration;

use cosim_tests::*;

fn fault(run: &str, args: &[&str]) -> (bool, String) {
    let o = cosim().arg("fault").arg(run).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (o.status.success(), text)
}

fn step_of(ack: &str) -> u64 {
    let i = ack.find("step ").expect("a step in the acknowledgement") + 5;
    ack[i..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
}

#[test]
fn a_live_fault_at_a_paused_step_takes_effect_at_that_step() {
    let dir = scratch("live");
    let run_id = format!("live-{}", std::process::id());
    let out = dir.join("run");
    let mut sup = start_long_run_of("examples/puma560-ctc.toml", &run_id, &out, &[]);
    let (ok, ack) = fault(&run_id, &["--pause"]);
    assert!(ok, "{ack}");
    let paused = step_of(&ack);
    // Refused commands change nothing.
    for bad in [
        &["--joint", "9", "--loss", "0.4"][..],
        &["--joint", "1", "--loss", "1.5"],
        &["--joint", "1", "--bias", "NaN"],
        &["--at", "0.01", "--joint", "1", "--loss", "0.2"],
    ] {
        let (ok, text) = fault(&run_id, bad);
        assert!(!ok, "{bad:?} was accepted: {text}");
        assert!(text.contains("refused"), "{bad:?}: {text}");
    }
    let (ok, text) = fault("no-such-run", &["--pause"]);
    assert!(!ok && text.contains("no running graph"), "{text}");
    let (ok, ack) = fault(&run_id, &["--joint", "2", "--loss", "0.4"]);
    assert!(ok, "{ack}");
    assert_eq!(step_of(&ack), paused, "the fault must take effect at the paused step: {ack}");
    let (ok, ack) = fault(&run_id, &["--resume"]);
    assert!(ok, "{ack}");
    // Let it run on, then stop it.
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();
    let s = summary(&out);
    let faults = s["faults"].as_array().unwrap();
    assert_eq!(faults.len(), 1, "only the accepted fault is recorded: {faults:?}");
    assert_eq!(faults[0]["source"], "live");
    let live = s["live_commands"].as_array().unwrap();
    assert_eq!(live.iter().filter(|c| c["accepted"] == false).count(), 4);
    // The trace: joint 2's applied torque is 0.6 × commanded from the paused step on.
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| cols.iter().position(|c| *c == n).unwrap();
    let (cmd, act, flag) = (at("tau_cmd2"), at("tau_act2"), at("fault"));
    let mut after = 0;
    for (k, row) in lines.enumerate() {
        let f: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        if (k as u64) < paused {
            assert_eq!(f[act], f[cmd], "step {k}: changed before the fault");
            assert_eq!(f[flag], 0.0);
        } else {
            assert!((f[act] - 0.6 * f[cmd]).abs() <= 1e-12 * f[cmd].abs().max(1.0), "step {k}: {} vs 0.6 × {}", f[act], f[cmd]);
            assert_eq!(f[flag], 1.0);
            after += 1;
        }
    }
    assert!(after > 100, "the run went on after the fault ({after} steps)");
}

#[test]
fn spec003_s2_distributed_cafntsmftc_keeps_tracking_while_ctc_degrades() {
    let dir = scratch("s2");
    let mut post = Vec::new();
    for law in ["cafntsm-ftc", "ctc"] {
        let out = dir.join(law);
        let o = run(&configs().join(format!("003-cafntsm-ftc/s2-{law}.toml")), &out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = summary(&out);
        assert_eq!(s["engine"], "distributed");
        assert_eq!(s["faults"].as_array().unwrap().len(), 3);
        let rmse: Vec<f64> = s["metrics"].as_array().unwrap().iter().map(|m| m["rmse"].as_f64().unwrap()).collect();
        post.push(rmse);
    }
    // Over the post-fault window [10, 20] s of each summary.
    for j in 0..3 {
        assert!(post[0][j] < 2e-3, "CAFNTSMFTC joint {}: RMSE {} after the faults", j + 1, post[0][j]);
        assert!(post[1][j] > 5.0 * post[0][j], "joint {}: CTC {} vs CAFNTSMFTC {}", j + 1, post[1][j], post[0][j]);
    }
}

#[test]
fn live_fault_times_and_latencies_are_bounded_and_non_finite_values_named() {
    let dir = scratch("bounds");
    let run_id = format!("bounds-{}", std::process::id());
    let out = dir.join("run");
    // 600 s of simulated time: a fault may start at most then.
    let mut sup = start_long_run_of("examples/puma560-ctc.toml", &run_id, &out, &[]);
    for (args, field) in [
        (&["--at", "1e300", "--joint", "1", "--loss", "0.2"][..], "after the run's end (600 s)"),
        (&["--at", "600.5", "--joint", "1", "--loss", "0.2"], "after the run's end (600 s)"),
        (&["--target", "link", "--latency", "1000000"], "latency: must be in [0, 10] s"),
        (&["--target", "link", "--jitter", "11"], "jitter: must be in [0, 10] s"),
        (&["--joint", "1", "--loss", "0.2", "--until", "NaN"], "end: must be a finite number"),
        (&["--joint", "1", "--bias", "inf"], "bias: must be a finite number"),
    ] {
        let (ok, text) = fault(&run_id, args);
        assert!(!ok, "{args:?} was accepted: {text}");
        assert!(text.contains("refused") && text.contains(field), "{args:?}: {text}");
    }
    // Within the bounds (and the plant's 62-period actuation queue), accepted.
    let (ok, text) = fault(&run_id, &["--target", "link", "--latency", "0.01"]);
    assert!(ok, "{text}");
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();
    // Only the one accepted command is in the record.
    let s = summary(&out);
    assert_eq!(s["live_commands"].as_array().unwrap().iter().filter(|c| c["accepted"] == true).count(), 1);
}
