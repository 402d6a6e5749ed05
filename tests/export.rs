//! `cosim export --format mcap` read back with the `mcap` PyPI package (no
//! cosim code): one JSON-schema channel per signal group with one message
//! per trace row, values equal to trace.csv, the faults and live commands
//! of summary.json on /events, the scenario as metadata.

mod pyenv;

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use cosim_tests::*;

/// A float the reader wrote as its shortest round-trip text.
fn num(v: &serde_json::Value) -> f64 {
    v.as_str().unwrap_or_else(|| panic!("a float as text, got {v}")).parse().unwrap()
}

/// `file` as read_mcap.py reports it, with every message of `topics`.
fn read_mcap(file: &Path, topics: &[String]) -> serde_json::Value {
    let o = Command::new(pyenv::python()).arg(pyenv::script("read_mcap.py")).arg(file).args(topics).output().unwrap();
    assert!(o.status.success(), "read_mcap.py: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A CSV file (trace.csv, results.csv): its header and rows.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines().map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
    (lines.next().unwrap(), lines.collect())
}

/// `cosim export` with `args`.
fn export(args: &[&std::ffi::OsStr]) -> Output {
    cosim().arg("export").args(args).output().unwrap()
}

#[test]
fn an_exported_run_reads_back_as_mcap_with_the_traces_values() {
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
    // The live fault acts from the step it was served at (≤ now) on.
    wait_past_step(&run_id, ps_step(&run_id).expect("the run in cosim ps") + 100);
    // SAFETY: kill with a valid pid and signal.
    unsafe { libc::kill(sup.id() as i32, libc::SIGINT) };
    let _ = sup.wait();

    let file = dir.join("run.mcap");
    let o = export(&[out.as_os_str(), "--format".as_ref(), "mcap".as_ref(), "--out".as_ref(), file.as_os_str()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let topics = ["/joints/q", "/torque/cmd", "/torque/act", "/joints/error", "/faults", "/events"];
    let m = read_mcap(&file, &topics.map(String::from));

    let (cols, rows) = table(&out.join("trace.csv"));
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

/// The run exporter's topics with one message per trace row.
const ROW_TOPICS: [&str; 12] = [
    "/joints/q",
    "/joints/qd",
    "/joints/q_ref",
    "/joints/qd_ref",
    "/joints/error",
    "/observer/qhat",
    "/observer/qdhat",
    "/torque/cmd",
    "/torque/act",
    "/controller/s",
    "/faults",
    "/safety",
];

/// The puma560 CTC example with an actuator fault at 0.2 s, in `dir`.
fn faulted_scenario(dir: &Path) -> std::path::PathBuf {
    let base = std::fs::read_to_string(configs().join("examples/puma560-ctc.toml")).unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, format!("{base}\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstart = 0.2\nloss = 0.5\n")).unwrap();
    scenario
}

#[test]
fn an_exported_sweep_reads_back_as_one_mcap_with_each_kept_case_under_its_prefix() {
    let dir = scratch("export-sweep");
    let scenario = faulted_scenario(&dir);
    let out = dir.join("sweep");
    // Case 4's directory is taken by a file: that case fails, without a trace.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("case-0004"), "").unwrap();
    let o = cosim()
        .arg("sweep")
        .arg(&scenario)
        .args(["--set", "run.duration=0.3", "--vary", "controller.kp=50,200,400", "--vary", "timing.latency=0ms,2ms"])
        .args(["--keep-traces", "--force", "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, cases) = table(&out.join("results.csv"));
    let hcol = |name: &str| head.iter().position(|h| h == name).unwrap();
    let statuses: Vec<&str> = cases.iter().map(|r| r[hcol("status")].as_str()).collect();
    assert_eq!(statuses, ["ok", "ok", "ok", "ok", "error", "ok"]);
    let kept = [0, 1, 2, 3, 5];

    let o = export(&[out.as_os_str()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(warnings[0].starts_with("warning: case 4 (controller.kp=400, timing.latency=0ms): error: "), "{stderr}");
    assert!(warnings[0].ends_with("case-0004/trace.csv), skipped"), "{stderr}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("from 5 case(s), 1 skipped"), "{}", String::from_utf8_lossy(&o.stdout));

    let file = out.join("sweep.mcap");
    let sampled = ["/joints/q", "/torque/act", "/joints/error", "/events"];
    let mut topics = vec!["/cases".to_string()];
    topics.extend(kept.iter().flat_map(|k| sampled.map(|t| format!("/case-{k:04}{t}"))));
    let m = read_mcap(&file, &topics);

    // Per case and channel: one message per row of that case's trace, its
    // summary's events; no topic of the failed case.
    let mut want = serde_json::Map::new();
    want.insert("/cases".into(), cases.len().into());
    let mut traces = Vec::new();
    for k in kept {
        let case = out.join(format!("case-{k:04}"));
        let (cols, rows) = table(&case.join("trace.csv"));
        for t in ROW_TOPICS {
            want.insert(format!("/case-{k:04}{t}"), rows.len().into());
        }
        let s = summary(&case);
        let events = s["faults"].as_array().unwrap().len() + s["live_commands"].as_array().map_or(0, Vec::len);
        assert_eq!(events, 1, "case {k}: the scheduled fault");
        want.insert(format!("/case-{k:04}/events"), events.into());
        traces.push((k, cols, rows));
    }
    assert_eq!(m["counts"], serde_json::Value::Object(want));
    assert_ne!(traces[0].2, traces[1].2, "the latencies give different traces, so a case's values identify it");
    // Every 41st row and the last of every case: the values of its own trace.
    for (k, cols, rows) in &traces {
        let col = |name: &str| cols.iter().position(|c| c == name).unwrap();
        let samples: Vec<usize> = (0..rows.len()).step_by(41).chain([rows.len() - 1]).collect();
        for (topic, field, prefix) in [("/joints/q", "q", "q"), ("/torque/act", "tau", "tau_act"), ("/joints/error", "e", "e")] {
            let msgs = m["messages"][format!("/case-{k:04}{topic}")].as_array().unwrap();
            for &i in &samples {
                let t: f64 = rows[i][col("t")].parse().unwrap();
                assert_eq!(num(&msgs[i]["t"]), t, "case {k} {topic} row {i}: t");
                assert_eq!(msgs[i]["_log_time"].as_u64(), Some((t * 1e9).round() as u64), "case {k} {topic} row {i}: log time");
                for j in 0..3 {
                    let want: f64 = rows[i][col(&format!("{prefix}{}", j + 1))].parse().unwrap();
                    assert_eq!(num(&msgs[i][field][j]), want, "case {k} {topic} row {i} joint {}", j + 1);
                }
            }
        }
        let events = m["messages"][format!("/case-{k:04}/events")].as_array().unwrap();
        assert_eq!(num(&events[0]["t"]), 0.2, "case {k}: the fault at its start");
        let config = std::fs::read_to_string(out.join(format!("case-{k:04}/config.toml"))).unwrap();
        assert_eq!(m["metadata"][format!("case-{k:04}/scenario")]["config.toml"].as_str(), Some(config.as_str()), "case {k}");
    }
    // /cases: one message per row of results.csv, in case order, at t = 0.
    let msgs = m["messages"]["/cases"].as_array().unwrap();
    assert_eq!(msgs.len(), cases.len());
    for (i, (msg, row)) in msgs.iter().zip(&cases).enumerate() {
        assert_eq!(msg["_log_time"], 0, "case {i}");
        assert_eq!(msg["case"].to_string(), row[0], "case {i}");
        assert_eq!(msg["parameters"]["controller.kp"].as_str(), Some(row[hcol("controller.kp")].as_str()), "case {i}");
        assert_eq!(msg["parameters"]["timing.latency"].as_str(), Some(row[hcol("timing.latency")].as_str()), "case {i}");
        assert_eq!(msg["status"].as_str(), Some(row[hcol("status")].as_str()), "case {i}");
        assert_eq!(msg["reason"].as_str(), Some(row[hcol("reason")].as_str()), "case {i}");
        let rmse = &msg["metrics"]["rmse1"];
        if i == 4 {
            assert!(msg["topics"].is_null() && rmse.is_null(), "the failed case: {msg}");
            assert!(!row[hcol("reason")].is_empty(), "the failed case has a reason");
        } else {
            assert_eq!(msg["topics"].as_str(), Some(format!("/case-{i:04}").as_str()));
            assert_eq!(num(rmse), row[hcol("rmse1")].parse::<f64>().unwrap(), "case {i}: rmse1");
        }
        let meta = &m["metadata"][format!("case-{i:04}/results")];
        assert_eq!(meta["status"].as_str(), Some(row[hcol("status")].as_str()), "case {i}: results metadata");
    }
    assert!(m["metadata"]["case-0004/scenario"].is_null(), "no scenario of the failed case");
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(m["metadata"]["sweep"]["results.csv"].as_str(), Some(results.as_str()));
}

#[test]
fn export_refuses_a_sweep_without_traces_and_a_directory_of_neither_kind() {
    let dir = scratch("export-refused");
    let out = dir.join("sweep");
    let o = cosim()
        .arg("sweep")
        .arg(faulted_scenario(&dir))
        .args(["--set", "run.duration=0.05", "--vary", "controller.kp=50,200", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let refused = |d: &Path, words: &[&str]| {
        let o = export(&[d.as_os_str()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", d.display());
        for w in words {
            assert!(err.contains(w), "{}: {w:?} not in {err}", d.display());
        }
        assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    };
    refused(&out, &["kept no traces", "2 case(s)", "--keep-traces"]);
    assert!(!out.join("sweep.mcap").exists(), "nothing written");
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    refused(&other, &["neither a run directory", "trace.csv", "sweep directory", "results.csv"]);
    std::fs::write(other.join("results.csv"), "a,b\n1,2\n").unwrap();
    refused(&other, &["results.csv line 1", "case, the varied keys, status"]);
    refused(&dir.join("missing"), &["no such directory"]);
}
