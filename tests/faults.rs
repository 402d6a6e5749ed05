//! Live faults into a running distributed graph, driven by `cosim fault`
//! as a separate process; the docs/papers/003.md fault scenario run distributed.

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
    // Let it run on past the steps checked below, then stop it.
    wait_past_step(&run_id, paused + 200);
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
    let after = assert_joint2_loss_from(&out, paused);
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
        (&["--joint", "1", "--bias", "inf"], "bias: must be a finite number"),
    ] {
        let (ok, text) = fault(&run_id, args);
        assert!(!ok, "{args:?} was accepted: {text}");
        assert!(text.contains("refused") && text.contains(field), "{args:?}: {text}");
    }
    // A time that is not a duration is refused by `cosim fault` itself.
    let (ok, text) = fault(&run_id, &["--joint", "1", "--loss", "0.2", "--until", "NaN"]);
    assert!(!ok && text.contains("'--end <T>'") && text.contains("is not a duration"), "{text}");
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

/// `faults.csv` as (fault number, step_on, step_off) rows; `None` steps
/// are empty fields.
fn fault_rows(dir: &std::path::Path) -> Vec<(usize, Option<u64>, Option<u64>)> {
    let text = std::fs::read_to_string(dir.join("faults.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("fault,target,joint,kind,step_on,step_off"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "{l}");
            (f[0].parse().unwrap(), f[4].parse().ok(), f[5].parse().ok())
        })
        .collect()
}

/// Whether fault `n` is active at step `k` by `faults.csv`'s rows.
fn active_in(rows: &[(usize, Option<u64>, Option<u64>)], n: usize, k: u64) -> bool {
    rows.iter().any(|&(f, on, off)| f == n && on.is_some_and(|on| on <= k) && off.is_none_or(|off| k < off))
}

/// A trace's columns `names` of every row.
fn columns(dir: &std::path::Path, names: &[&str]) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> = names.iter().map(|n| cols.iter().position(|c| c == n).unwrap()).collect();
    lines
        .map(|row| {
            let f: Vec<&str> = row.split(',').collect();
            at.iter().map(|&i| f[i].to_string()).collect()
        })
        .collect()
}

#[test]
fn seventy_two_faults_are_active_exactly_in_the_steps_of_faults_csv_in_both_engines() {
    let dir = scratch("faults72");
    // Faults 1–64 on joint 2 (filling the trace's 64-bit mask); faults
    // 65–72 on joint 1, overlapping, with biases 0.01·2^m so that the
    // applied torque's excess over the command tells which of them act.
    let mut toml = std::fs::read_to_string(configs().join("examples/planar2-ctc.toml")).unwrap();
    toml = toml.replace("duration = 10.0", "duration = 1.0");
    for i in 0..64 {
        let start = 0.0005 + 0.013 * (i % 50) as f64;
        toml += &format!("\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nbias = 0.001\nstart = {start}\nend = {}\n", start + 0.1);
    }
    for m in 0..8 {
        let start = 0.1005 + 0.09 * m as f64;
        // The last one acts until the end of the run.
        let end = if m == 7 { String::new() } else { format!("end = {}\n", start + 0.2) };
        toml += &format!("\n[[fault]]\ntarget = \"actuator\"\njoint = 1\nbias = {}\nstart = {start}\n{end}", 0.01 * (1 << m) as f64);
    }
    let scenario = dir.join("f72.toml");
    std::fs::write(&scenario, toml).unwrap();
    let (inproc, dist) = (dir.join("in-process"), dir.join("distributed"));
    let o = run(&scenario, &inproc, &["--in-process"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&scenario, &dist, &["--name", &format!("f72-{}", std::process::id())]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read(inproc.join("faults.csv")).unwrap();
    assert_eq!(csv, std::fs::read(dist.join("faults.csv")).unwrap(), "the engines' faults.csv differ");
    assert_eq!(trace(&inproc), trace(&dist), "the engines' traces differ");
    let rows = fault_rows(&inproc);
    assert_eq!(rows.iter().map(|r| r.0).max(), Some(72));
    let trace = columns(&inproc, &["tau_cmd1", "tau_act1", "fault", "safety", "t_sample", "t_actuate"]);
    assert_eq!(trace.len(), 1001);
    let mut seen = [[0u32; 2]; 8];
    for (k, r) in trace.iter().enumerate() {
        let k = k as u64;
        assert_eq!(r[3], "0", "step {k}: the safety policy changed the torque");
        assert_eq!(r[4], r[5], "step {k}: actuation at the sampling instant (no latency)");
        let excess = r[1].parse::<f64>().unwrap() - r[0].parse::<f64>().unwrap();
        let mask = (excess / 0.01).round();
        assert!((excess - 0.01 * mask).abs() < 1e-9 && (0.0..256.0).contains(&mask), "step {k}: excess {excess}");
        for m in 0..8 {
            let by_torque = (mask as u32 >> m) & 1 == 1;
            assert_eq!(by_torque, active_in(&rows, 65 + m, k), "fault {} at step {k}", 65 + m);
            seen[m][by_torque as usize] += 1;
        }
        // Faults 1–64: the trace's bitmask agrees with faults.csv.
        let bits: u64 = r[2].parse().unwrap();
        for n in 1..=64 {
            assert_eq!(bits >> (n - 1) & 1 == 1, active_in(&rows, n, k), "fault {n} at step {k}");
        }
    }
    for (m, s) in seen.iter().enumerate() {
        assert!(s[0] > 0 && s[1] > 0, "fault {} was active in {} and inactive in {} steps", 65 + m, s[1], s[0]);
    }
}

#[test]
fn a_live_fault_and_its_clear_are_the_steps_of_faults_csv() {
    let dir = scratch("live-clear");
    let run_id = format!("live-clear-{}", std::process::id());
    let out = dir.join("run");
    let mut sup = start_long_run_of("examples/puma560-ctc.toml", &run_id, &out, &[]);
    let (ok, ack) = fault(&run_id, &["--joint", "1", "--bias", "0.5"]);
    assert!(ok, "{ack}");
    let on = step_of(&ack);
    wait_past_step(&run_id, on + 20);
    let (ok, ack) = fault(&run_id, &["--clear"]);
    assert!(ok && ack.contains("cleared 1 fault"), "{ack}");
    let off = step_of(&ack);
    wait_past_step(&run_id, off + 20);
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();
    let text = std::fs::read_to_string(out.join("faults.csv")).unwrap();
    assert_eq!(text, format!("fault,target,joint,kind,step_on,step_off\n1,actuator,1,bias,{on},{off}\n"));
    // The applied torque carries the bias exactly in those steps.
    let trace = columns(&out, &["tau_cmd1", "tau_act1", "safety"]);
    assert!(trace.len() as u64 > off + 10, "the run went on after the clear");
    for (k, r) in trace.iter().enumerate() {
        let excess = r[1].parse::<f64>().unwrap() - r[0].parse::<f64>().unwrap();
        let expect = if (on..off).contains(&(k as u64)) { 0.5 } else { 0.0 };
        if r[2] == "0" {
            assert!((excess - expect).abs() < 1e-9, "step {k}: excess {excess}, expected {expect}");
        }
    }
}
