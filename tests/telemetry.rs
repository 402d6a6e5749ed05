//! Live telemetry read by a Python subscriber that uses only the iceoryx2
//! PyPI package (no cosim code), checked against the trace written
//! afterwards: the same t, q, q_ref, e, q̂̇, τ_cmd and τ_act at every
//! published step.

mod pyenv;

use std::process::Stdio;

use cosim_tests::*;

/// The trace as rows of numbers by column name.
fn trace_rows(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let cols: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    (cols, rows)
}

/// A float the subscriber wrote as its shortest round-trip text.
fn num(v: &serde_json::Value) -> f64 {
    v.as_str().expect("a float as text").parse().unwrap()
}

#[test]
fn a_python_subscriber_reads_the_telemetry_of_a_running_graph() {
    let py = pyenv::python();
    let dir = scratch("telemetry");
    let run_id = format!("tel-{}", std::process::id());
    let samples = dir.join("samples.jsonl");
    // The subscriber waits for the service; the graph starts after it.
    let sub = std::process::Command::new(&py)
        .arg(pyenv::script("telemetry_subscriber.py"))
        .arg(&run_id)
        .arg(&samples)
        .arg("60")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = dir.join("run");
    // 3 s paced at the control period (1 kHz): 301 samples at 100 Hz.
    let o = cosim()
        .arg("run")
        .arg(configs().join("examples/puma560-ctc.toml"))
        .args(["--set", "run.duration=3", "--realtime", "--name", &run_id, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let so = sub.wait_with_output().unwrap();
    assert!(so.status.success(), "subscriber: {}{}", String::from_utf8_lossy(&so.stdout), String::from_utf8_lossy(&so.stderr));

    let (cols, rows) = trace_rows(&std::fs::read_to_string(out.join("trace.csv")).unwrap());
    let col = |name: &str| cols.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let got: Vec<serde_json::Value> =
        std::fs::read_to_string(&samples).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    // Telemetry is lossy by design (docs/protocol.md, "Delivery"): the
    // samples published before the subscriber connected are gone (history
    // 0), how many depends on how busy the machine is, and are only
    // counted. From its first sample on, it gets every one in order: the
    // run's 301 samples fit its 512-sample buffer, so none can overflow.
    assert!(!got.is_empty(), "no sample arrived");
    let first = got[0]["step"].as_u64().unwrap();
    eprintln!("{} of 301 samples received: the first {} were published before the subscriber connected", got.len(), first / 10);
    assert_eq!(got.last().unwrap()["step"], 3000, "the last step is published");
    assert_eq!(got.len() as u64, (3000 - first) / 10 + 1, "samples lost after the first one, at step {first}");
    let mut prev: Option<u64> = None;
    for m in &got {
        let k = m["step"].as_u64().unwrap();
        assert_eq!(m["every"], 10, "100 Hz at a 1 ms period");
        assert_eq!(k % 10, 0, "only decimated steps are published: {k}");
        if let Some(p) = prev {
            assert_eq!(k, p + 10, "a sample was lost or repeated after step {p}");
        }
        prev = Some(k);
        let row = &rows[k as usize];
        assert_eq!(num(&m["t"]), row[col("t")], "t at step {k}");
        assert_eq!(m["dof"], 3);
        for (field, prefix) in
            [("q", "q"), ("qref", "qref"), ("e", "e"), ("qdhat", "qdhat"), ("tau_cmd", "tau_cmd"), ("tau_act", "tau_act")]
        {
            for j in 0..3 {
                let v = num(&m[field][j]);
                let name = format!("{prefix}{}", j + 1);
                assert_eq!(v, row[col(&name)], "{name} at step {k}");
            }
        }
        assert_eq!(m["faults"].as_f64().unwrap(), row[col("fault")], "fault mask at step {k}");
        assert_eq!(m["safety"].as_f64().unwrap(), row[col("safety")], "safety flags at step {k}");
    }
}
