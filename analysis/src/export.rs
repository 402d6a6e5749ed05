//! `cosim export`: a run directory as an MCAP recording (zstd chunks) that
//! Foxglove opens without plugins: one channel per signal group with a
//! JSON schema (`jsonschema` encoding, JSON messages) stamped with the
//! simulated time, the faults and live commands of `summary.json` on
//! `/events`, and the scenario (`config.toml`) and the run's facts as
//! metadata.

use std::collections::BTreeMap;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

/// Why a run directory could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A file of the run directory could not be read, or the output created.
    #[error("{what} {}: {source}", path.display())]
    Io {
        /// What was done (`reading`, `creating`).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// `summary.json` is not JSON.
    #[error("parsing {}: {source}", path.display())]
    Summary {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// The trace is malformed.
    #[error("{}{}: {message}", path.display(), line.map_or(String::new(), |l| format!(" line {l}")))]
    Trace {
        /// The trace file.
        path: PathBuf,
        /// The 1-based line, if one line is at fault.
        line: Option<usize>,
        /// What is wrong, naming the column.
        message: String,
    },
    /// The MCAP writer failed.
    #[error("writing {}: {source}", path.display())]
    Mcap {
        /// The output file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
}

/// The joint groups of the trace: topic, message field, trace column
/// prefix, what it is.
pub const GROUPS: [(&str, &str, &str, &str); 10] = [
    ("/joints/q", "q", "q", "joint positions (rad)"),
    ("/joints/qd", "qd", "qd", "joint velocities (rad/s)"),
    ("/joints/q_ref", "q_ref", "qref", "reference positions (rad)"),
    ("/joints/qd_ref", "qd_ref", "qdref", "reference velocities (rad/s)"),
    ("/joints/error", "e", "e", "tracking error q - q_ref (rad)"),
    ("/observer/qhat", "qhat", "qhat", "the observer's position estimate (rad)"),
    ("/observer/qdhat", "qdhat", "qdhat", "the observer's velocity estimate (rad/s)"),
    ("/torque/cmd", "tau", "tau_cmd", "commanded torque (N m)"),
    ("/torque/act", "tau", "tau_act", "applied torque after faults and safety (N m)"),
    ("/controller/s", "s", "s", "sliding variable per joint"),
];

/// What an export wrote.
#[derive(Clone, Debug, Default)]
pub struct Exported {
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

fn number(d: &str) -> Value {
    json!({ "type": "number", "description": d })
}

fn array(d: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "description": d })
}

fn schema(title: &str, props: Value) -> Vec<u8> {
    let mut p = props;
    p["t"] = number("simulated time (s)");
    serde_json::to_vec(&json!({ "title": title, "type": "object", "properties": p })).expect("a JSON value")
}

/// A trace column, parsed.
fn cell(path: &Path, row: &[&str], i: usize, line: usize) -> Result<f64, ExportError> {
    let bad = |message: String| ExportError::Trace { path: path.to_path_buf(), line: Some(line), message };
    let v = row.get(i).ok_or_else(|| bad(format!("missing column {}", i + 1)))?;
    v.parse().map_err(|_| bad(format!("column {}: not a number: {v:?}", i + 1)))
}

/// Writes run directory `dir` as MCAP to `out`.
pub fn mcap(dir: &Path, out: &Path) -> Result<Exported, ExportError> {
    let trace_path = dir.join("trace.csv");
    let tp = trace_path.as_path();
    let trace = fs::read_to_string(&trace_path).map_err(|source| ExportError::Io { what: "reading", path: trace_path.clone(), source })?;
    let summary_path = dir.join("summary.json");
    let summary: Value = match fs::read_to_string(&summary_path) {
        Ok(s) => serde_json::from_str(&s).map_err(|source| ExportError::Summary { path: summary_path.clone(), source })?,
        Err(_) => Value::Null,
    };
    let config = fs::read_to_string(dir.join("config.toml")).unwrap_or_default();
    let mut lines = trace.lines();
    let whole = |message: &str| ExportError::Trace { path: trace_path.clone(), line: None, message: message.into() };
    let Some(header) = lines.next() else { return Err(whole("empty")) };
    let cols: Vec<&str> = header.split(',').collect();
    let col = |name: &str| cols.iter().position(|c| *c == name);
    let Some(t_col) = col("t") else { return Err(whole("no `t` column")) };
    let dof = (1..=bus::MAX_DOF).take_while(|j| col(&format!("q{j}")).is_some()).count();
    let groups: Vec<(usize, Vec<usize>)> = GROUPS
        .iter()
        .enumerate()
        .filter_map(|(g, (_, _, prefix, _))| {
            let idx: Option<Vec<usize>> = (1..=dof).map(|j| col(&format!("{prefix}{j}"))).collect();
            idx.map(|i| (g, i))
        })
        .collect();
    let (fault_col, safety_col, dropped_col, latency_col) = (col("fault"), col("safety"), col("dropped"), col("latency"));

    let file = fs::File::create(out).map_err(|source| ExportError::Io { what: "creating", path: out.to_path_buf(), source })?;
    let mc = |source: mcap::McapError| ExportError::Mcap { path: out.to_path_buf(), source };
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library(concat!("cosim ", env!("CARGO_PKG_VERSION")))
        .create(BufWriter::new(file))
        .map_err(mc)?;
    let mut exported = Exported::default();
    let no_meta = BTreeMap::new();
    let channel = |w: &mut mcap::Writer<_>, topic: &str, title: &str, props: Value| -> Result<u16, ExportError> {
        let sid = w.add_schema(title, "jsonschema", &schema(title, props)).map_err(mc)?;
        w.add_channel(sid, topic, "json", &no_meta).map_err(mc)
    };
    let mut ids = Vec::new();
    for (g, _) in &groups {
        let (topic, field, _, what) = GROUPS[*g];
        let title = format!("cosim.{}", topic.trim_start_matches('/').replace('/', "."));
        ids.push(channel(&mut w, topic, &title, json!({ field: array(what) }))?);
    }
    let faults_id = match fault_col {
        Some(_) => Some(channel(
            &mut w,
            "/faults",
            "cosim.faults",
            json!({
                "mask": { "type": "integer", "description": "bit i set while fault i is active" },
                "active": { "type": "array", "items": { "type": "integer" }, "description": "indices of the active faults" },
                "dropped": { "type": "boolean", "description": "the command was dropped on the link" },
                "latency": number("input-output latency of the step (s)"),
            }),
        )?),
        None => None,
    };
    let safety_id = match safety_col {
        Some(_) => Some(channel(
            &mut w,
            "/safety",
            "cosim.safety",
            json!({
                "flags": { "type": "integer", "description": "1 saturated, 2 torque off, 4 non-finite command" },
                "saturated": { "type": "boolean" },
                "torque_off": { "type": "boolean" },
                "non_finite": { "type": "boolean" },
            }),
        )?),
        None => None,
    };
    let events_id = channel(
        &mut w,
        "/events",
        "cosim.event",
        json!({
            "kind": { "type": "string", "description": "fault (scenario or live) or live_command" },
            "text": { "type": "string", "description": "what happened" },
            "record": { "type": "object", "description": "the entry of summary.json" },
        }),
    )?;
    let mut seq = BTreeMap::<u16, u32>::new();
    let mut put = |w: &mut mcap::Writer<_>, id: u16, topic: &str, t: f64, msg: &Value, ex: &mut Exported| -> Result<(), ExportError> {
        let s = seq.entry(id).or_insert(0);
        *s += 1;
        let time = (t.max(0.0) * 1e9).round() as u64;
        // A JSON value always serialises.
        let data = serde_json::to_vec(msg).expect("a JSON value");
        w.write_to_known_channel(&mcap::records::MessageHeader { channel_id: id, sequence: *s, log_time: time, publish_time: time }, &data)
            .map_err(mc)?;
        *ex.messages.entry(topic.to_string()).or_insert(0) += 1;
        Ok(())
    };
    for (n, line) in lines.enumerate() {
        let row: Vec<&str> = line.split(',').collect();
        let ln = n + 2;
        let t = cell(tp, &row, t_col, ln)?;
        for ((g, idx), id) in groups.iter().zip(&ids) {
            let (topic, field, _, _) = GROUPS[*g];
            let v: Vec<f64> = idx.iter().map(|&i| cell(tp, &row, i, ln)).collect::<Result<_, _>>()?;
            put(&mut w, *id, topic, t, &json!({ "t": t, field: v }), &mut exported)?;
        }
        if let (Some(id), Some(c)) = (faults_id, fault_col) {
            let mask: u64 = row.get(c).and_then(|v| v.parse().ok()).ok_or_else(|| ExportError::Trace {
                path: tp.to_path_buf(),
                line: Some(ln),
                message: "column fault: not a fault mask".into(),
            })?;
            let active: Vec<u32> = (0..64).filter(|i| mask >> i & 1 == 1).collect();
            let dropped = dropped_col.and_then(|c| row.get(c)).is_some_and(|v| *v == "1");
            let latency = match latency_col {
                Some(c) => cell(tp, &row, c, ln)?,
                None => 0.0,
            };
            put(
                &mut w,
                id,
                "/faults",
                t,
                &json!({ "t": t, "mask": mask, "active": active, "dropped": dropped, "latency": latency }),
                &mut exported,
            )?;
        }
        if let (Some(id), Some(c)) = (safety_id, safety_col) {
            let f: u32 = row.get(c).and_then(|v| v.parse().ok()).ok_or_else(|| ExportError::Trace {
                path: tp.to_path_buf(),
                line: Some(ln),
                message: "column safety: not safety flags".into(),
            })?;
            let msg = json!({ "t": t, "flags": f, "saturated": f & 1 != 0, "torque_off": f & 2 != 0, "non_finite": f & 4 != 0 });
            put(&mut w, id, "/safety", t, &msg, &mut exported)?;
        }
    }
    let mut events: Vec<(f64, Value)> = Vec::new();
    for f in summary["faults"].as_array().into_iter().flatten() {
        let t = f["start"].as_f64().unwrap_or(0.0);
        let source = f["source"].as_str().unwrap_or("scenario");
        let text = format!("fault {} ({source}): {}", f["index"], f["what"].as_str().unwrap_or(""));
        events.push((t, json!({ "t": t, "kind": "fault", "text": text, "record": f })));
    }
    for c in summary["live_commands"].as_array().into_iter().flatten() {
        let t = c["applied_t"].as_f64().unwrap_or(0.0);
        let ok = if c["accepted"].as_bool() == Some(true) { "accepted" } else { "refused" };
        let text = format!("live command {} ({ok}): {}", c["command"]["kind"].as_str().unwrap_or("?"), c["message"].as_str().unwrap_or(""));
        events.push((t, json!({ "t": t, "kind": "live_command", "text": text, "record": c })));
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (t, e) in &events {
        put(&mut w, events_id, "/events", *t, e, &mut exported)?;
    }
    w.write_metadata(&mcap::records::Metadata { name: "scenario".into(), metadata: BTreeMap::from([("config.toml".into(), config)]) })
        .map_err(mc)?;
    let mut run = BTreeMap::new();
    if let Some(obj) = summary.as_object() {
        for (k, v) in obj {
            match v {
                Value::String(s) => drop(run.insert(k.clone(), s.clone())),
                Value::Number(_) | Value::Bool(_) => drop(run.insert(k.clone(), v.to_string())),
                _ => {}
            }
        }
    }
    w.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata: run }).map_err(mc)?;
    w.finish().map_err(mc)?;
    Ok(exported)
}
