//! `cosim export --format mcap` read back with the `mcap` PyPI package (no
//! cosim code): one JSON-schema channel per signal group with one message
//! per trace row, values equal to trace.csv, the faults and live commands
//! of summary.json on /events, the scenario as metadata.

mod pyenv;

use std::time::Duration;

use cosim_tests::*;

/// A float the reader wrote as its shortest round-trip text.
fn num(v: &serde_json::Value) -> f64 {
    v.as_str().unwrap_or_else(|| panic!("a float as text, got {v}")).parse().unwrap()
}

#[test]
fn an_exported_run_reads_back_as_mcap_with_the_traces_values() {
    let py = pyenv::python();
    let dir = scratch("export");
    // puma560 CTC with a scheduled actuator fault, plus a live one.
    let base = std::fs::read_to_string(configs().join("examples/puma560-ctc.toml")).unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, format!("{base}\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstart = 0.2\nloss = 0.5\n")).unwrap();
    let run_id = format!("export-{}", std::process::id());
    let out = dir.join("run");
    let mut sup = cosim()
        .arg("run")
        .arg(&scenario)
        .args(["--set", "run.duration=600", "--name", &run_id, "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_until("the graph to step", Duration::from_secs(10), || out.join("trace.csv").metadata().is_ok_and(|m| m.len() > 200_000));
    let o = cosim().args(["fault", &run_id, "--joint", "1", "--bias", "5"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::thread::sleep(Duration::from_millis(200));
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();

    let file = dir.join("run.mcap");
    let o = cosim().arg("export").arg(&out).args(["--format", "mcap", "--out"]).arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = std::process::Command::new(&py)
        .arg(pyenv::script("read_mcap.py"))
        .arg(&file)
        .args(["/joints/q", "/torque/cmd", "/torque/act", "/joints/error", "/faults", "/events"])
        .output()
        .unwrap();
    assert!(o.status.success(), "read_mcap.py: {}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();

    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let n = rows.len() as u64;
    assert!(n > 1000, "a run of {n} rows");
    for topic in
        ["/joints/q", "/joints/qd", "/joints/q_ref", "/joints/error", "/observer/qdhat", "/torque/cmd", "/torque/act", "/faults", "/safety"]
    {
        assert_eq!(m["counts"][topic].as_u64(), Some(n), "{topic}: one message per trace row");
        let ch = &m["channels"][topic];
        assert_eq!(ch["schema_encoding"], "jsonschema", "{topic}");
        assert_eq!(ch["message_encoding"], "json", "{topic}");
        assert!(ch["schema_json"]["properties"]["t"].is_object(), "{topic}: schema has t");
    }
    assert_eq!(m["compression"], serde_json::json!(["zstd"]));
    // Every 97th row, and the last: the values are the trace's, bit for bit.
    let samples: Vec<usize> = (0..rows.len()).step_by(97).chain([rows.len() - 1]).collect();
    for (topic, field, prefix) in
        [("/joints/q", "q", "q"), ("/torque/cmd", "tau", "tau_cmd"), ("/torque/act", "tau", "tau_act"), ("/joints/error", "e", "e")]
    {
        let msgs = m["messages"][topic].as_array().unwrap();
        for &i in &samples {
            let msg = &msgs[i];
            let t: f64 = rows[i][col("t")].parse().unwrap();
            assert_eq!(num(&msg["t"]), t, "{topic} row {i}: t");
            assert_eq!(msg["_log_time"].as_u64(), Some((t * 1e9).round() as u64), "{topic} row {i}: log time");
            for j in 0..3 {
                let want: f64 = rows[i][col(&format!("{prefix}{}", j + 1))].parse().unwrap();
                assert_eq!(num(&msg[field][j]), want, "{topic} row {i} joint {}", j + 1);
            }
        }
    }
    // The fault mask follows the trace's column; both faults show up in it.
    let faults = m["messages"]["/faults"].as_array().unwrap();
    for &i in &samples {
        assert_eq!(faults[i]["mask"].to_string(), rows[i][col("fault")], "/faults row {i}");
    }
    assert_eq!(faults.last().unwrap()["mask"], 3, "scenario fault (bit 0) and live fault (bit 1) active at the end");
    // Events: the two faults and the live command, from summary.json.
    let s = summary(&out);
    let events = m["messages"]["/events"].as_array().unwrap();
    let n_live = s["live_commands"].as_array().unwrap().len();
    assert_eq!(events.len(), 2 + n_live);
    assert_eq!(events.iter().filter(|e| e["kind"] == "fault").count(), 2);
    assert!(events.iter().any(|e| e["kind"] == "live_command" && e["text"].as_str().unwrap().contains("accepted")), "{events:?}");
    let first = events.iter().find(|e| e["kind"] == "fault").unwrap();
    assert_eq!(num(&first["t"]), 0.2, "the scheduled fault at its start");
    // The scenario as metadata, byte for byte.
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert_eq!(m["metadata"]["scenario"]["config.toml"].as_str(), Some(config.as_str()));
    assert_eq!(m["metadata"]["run"]["run_id"].as_str(), Some(run_id.as_str()));
}
