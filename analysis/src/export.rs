//! `cosim export`: a run directory as an MCAP recording (zstd chunks) that
//! Foxglove opens without plugins: one channel per signal group with a
//! JSON schema (`jsonschema` encoding, JSON messages) stamped with the
//! simulated time, the faults and live commands of `summary.json` on
//! `/events`, and the scenario (`config.toml`) and the run's facts as
//! metadata.
//!
//! A sweep directory ([`sweep_mcap`]) becomes one file: each kept case's
//! run written as above with its topics under `/case-NNNN` (the case's
//! directory name, e.g. `/case-0003/joints/error`) and its metadata as
//! `case-NNNN/scenario`, `case-NNNN/run`; one `/cases` message per row of
//! results.csv (at t = 0: case, parameters, status, reason, metrics) and
//! the row as metadata `case-NNNN/results`; results.csv itself as metadata
//! `sweep`. One file rather than one per case because a sweep is read by
//! comparing cases: every case starts at t = 0, so in Foxglove
//! `/case-0000/joints/error.e[0]` and `/case-0003/joints/error.e[0]` overlay
//! in one plot of one opened file, and the parameters that distinguish
//! them travel with the data.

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
    /// A sweep's `results.csv` is not one `cosim sweep` writes.
    #[error("{}{}: {message}", path.display(), line.map_or(String::new(), |l| format!(" line {l}")))]
    Results {
        /// The table.
        path: PathBuf,
        /// The 1-based line, if one line is at fault.
        line: Option<usize>,
        /// What is wrong, naming the column.
        message: String,
    },
    /// A sweep directory none of whose cases kept its run directory.
    #[error(
        "{}: the sweep kept no traces (none of its {cases} case(s) has case-NNNN/trace.csv); run `cosim sweep` again with --keep-traces",
        dir.display()
    )]
    NoTraces {
        /// The sweep directory.
        dir: PathBuf,
        /// Its cases (rows of results.csv).
        cases: usize,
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

impl ExportError {
    /// The input is not what `cosim export` reads (exit code 2), as opposed
    /// to a file that could not be read or written.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, ExportError::Results { .. } | ExportError::NoTraces { .. })
    }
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
    /// The cases of a sweep written (0 for a run).
    pub cases: usize,
    /// The cases of a sweep left out, each with why.
    pub skipped: Vec<Skipped>,
}

/// A case of a sweep left out of its export: it has no trace.
#[derive(Clone, Debug)]
pub struct Skipped {
    /// The case index (`case` of results.csv).
    pub case: usize,
    /// The varied keys and their values.
    pub parameters: Vec<(String, String)>,
    /// Its status and reason in results.csv.
    pub status: String,
    /// Why it is not ok (empty when it is).
    pub reason: String,
    /// The trace that is missing.
    pub trace: PathBuf,
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let params: Vec<String> = self.parameters.iter().map(|(k, v)| format!("{k}={v}")).collect();
        write!(f, "case {} ({}): {}", self.case, params.join(", "), self.status)?;
        if !self.reason.is_empty() {
            write!(f, ": {}", self.reason)?;
        }
        write!(f, "; no trace ({}), skipped", self.trace.display())
    }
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

/// An MCAP file being written: the writer, its path (for errors), each
/// channel's topic and message sequence, and what was written.
struct Recording<'a> {
    w: mcap::Writer<BufWriter<fs::File>>,
    path: &'a Path,
    topics: BTreeMap<u16, (String, u32)>,
    exported: Exported,
}

impl<'a> Recording<'a> {
    fn create(path: &'a Path) -> Result<Self, ExportError> {
        let file = fs::File::create(path).map_err(|source| ExportError::Io { what: "creating", path: path.to_path_buf(), source })?;
        let w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("cosim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|source| ExportError::Mcap { path: path.to_path_buf(), source })?;
        Ok(Recording { w, path, topics: BTreeMap::new(), exported: Exported::default() })
    }

    fn mc(&self, source: mcap::McapError) -> ExportError {
        ExportError::Mcap { path: self.path.to_path_buf(), source }
    }

    /// A JSON channel on `topic` whose schema `title` has `props` and `t`.
    fn channel(&mut self, topic: &str, title: &str, props: Value) -> Result<u16, ExportError> {
        let sid = self.w.add_schema(title, "jsonschema", &schema(title, props)).map_err(|e| self.mc(e))?;
        let id = self.w.add_channel(sid, topic, "json", &BTreeMap::new()).map_err(|e| self.mc(e))?;
        self.topics.insert(id, (topic.to_string(), 0));
        Ok(id)
    }

    /// Message `msg` on channel `id`, stamped with simulated time `t`.
    fn put(&mut self, id: u16, t: f64, msg: &Value) -> Result<(), ExportError> {
        let (topic, seq) = self.topics.get_mut(&id).expect("a channel of this recording");
        *seq += 1;
        *self.exported.messages.entry(topic.clone()).or_insert(0) += 1;
        let header = mcap::records::MessageHeader { channel_id: id, sequence: *seq, log_time: nanos(t), publish_time: nanos(t) };
        // A JSON value always serialises.
        let data = serde_json::to_vec(msg).expect("a JSON value");
        self.w.write_to_known_channel(&header, &data).map_err(|e| self.mc(e))
    }

    fn metadata(&mut self, name: String, metadata: BTreeMap<String, String>) -> Result<(), ExportError> {
        self.w.write_metadata(&mcap::records::Metadata { name, metadata }).map_err(|e| self.mc(e))
    }

    fn finish(mut self) -> Result<Exported, ExportError> {
        self.w.finish().map_err(|e| self.mc(e))?;
        Ok(self.exported)
    }
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Writes run directory `dir` as MCAP to `out`.
pub fn mcap(dir: &Path, out: &Path) -> Result<Exported, ExportError> {
    let mut rec = Recording::create(out)?;
    write_run(&mut rec, dir, "")?;
    rec.finish()
}

/// Writes run directory `dir` into `rec`: its topics under `prefix` (`""`
/// or `/case-0003`), its metadata records named `scenario` and `run` (under
/// `case-0003/` with a prefix).
fn write_run(rec: &mut Recording, dir: &Path, prefix: &str) -> Result<(), ExportError> {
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

    let mut ids = Vec::new();
    for (g, _) in &groups {
        let (topic, field, _, what) = GROUPS[*g];
        let title = format!("cosim.{}", topic.trim_start_matches('/').replace('/', "."));
        ids.push(rec.channel(&format!("{prefix}{topic}"), &title, json!({ field: array(what) }))?);
    }
    let faults_id = match fault_col {
        Some(_) => Some(rec.channel(
            &format!("{prefix}/faults"),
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
        Some(_) => Some(rec.channel(
            &format!("{prefix}/safety"),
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
    let events_id = rec.channel(
        &format!("{prefix}/events"),
        "cosim.event",
        json!({
            "kind": { "type": "string", "description": "fault (scenario or live) or live_command" },
            "text": { "type": "string", "description": "what happened" },
            "record": { "type": "object", "description": "the entry of summary.json" },
        }),
    )?;
    for (n, line) in lines.enumerate() {
        let row: Vec<&str> = line.split(',').collect();
        let ln = n + 2;
        let t = cell(tp, &row, t_col, ln)?;
        for ((g, idx), id) in groups.iter().zip(&ids) {
            let (_, field, _, _) = GROUPS[*g];
            let v: Vec<f64> = idx.iter().map(|&i| cell(tp, &row, i, ln)).collect::<Result<_, _>>()?;
            rec.put(*id, t, &json!({ "t": t, field: v }))?;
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
            rec.put(id, t, &json!({ "t": t, "mask": mask, "active": active, "dropped": dropped, "latency": latency }))?;
        }
        if let (Some(id), Some(c)) = (safety_id, safety_col) {
            let f: u32 = row.get(c).and_then(|v| v.parse().ok()).ok_or_else(|| ExportError::Trace {
                path: tp.to_path_buf(),
                line: Some(ln),
                message: "column safety: not safety flags".into(),
            })?;
            let msg = json!({ "t": t, "flags": f, "saturated": f & 1 != 0, "torque_off": f & 2 != 0, "non_finite": f & 4 != 0 });
            rec.put(id, t, &msg)?;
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
        rec.put(events_id, *t, e)?;
    }
    let meta = |name: &str| if prefix.is_empty() { name.to_string() } else { format!("{}/{name}", prefix.trim_start_matches('/')) };
    rec.metadata(meta("scenario"), BTreeMap::from([("config.toml".into(), config)]))?;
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
    rec.metadata(meta("run"), run)
}

/// Writes sweep directory `dir` (results.csv and the `case-NNNN/` run
/// directories of `--keep-traces`) as one MCAP file `out`; see the module
/// documentation. A case without a trace is left out and listed in
/// [`Exported::skipped`]; a sweep with no trace at all is an error, before
/// `out` is created.
pub fn sweep_mcap(dir: &Path, out: &Path) -> Result<Exported, ExportError> {
    let path = dir.join("results.csv");
    let table = fs::read_to_string(&path).map_err(|source| ExportError::Io { what: "reading", path: path.clone(), source })?;
    let bad = |line: usize, message: String| ExportError::Results { path: path.clone(), line: Some(line), message };
    let crate::sweep::Table { head, rows, .. } = crate::sweep::Table::parse(&table).map_err(|e| bad(e.line, e.message))?;
    let status_col = head.iter().position(|h| h == "status").filter(|_| head[0] == "case");
    let Some(status_col) = status_col else {
        return Err(bad(1, "expected the header of a `cosim sweep` results.csv (case, the varied keys, status, …)".into()));
    };
    let reason_col = head.iter().position(|h| h == "reason");
    let mut cases = Vec::new();
    for (n, row) in rows.iter().enumerate() {
        let index: usize = row[0].parse().map_err(|_| bad(n + 2, format!("column case: {:?} is not a case index", row[0])))?;
        let case = crate::sweep::case_dir(dir, index);
        let kept = case.join("trace.csv").is_file();
        cases.push((index, row, case, kept));
    }
    if !cases.iter().any(|c| c.3) {
        return Err(ExportError::NoTraces { dir: dir.to_path_buf(), cases: cases.len() });
    }
    let mut rec = Recording::create(out)?;
    let cases_id = rec.channel(
        "/cases",
        "cosim.case",
        json!({
            "case": { "type": "integer", "description": "the case index (`case` of results.csv)" },
            "topics": { "type": ["string", "null"], "description": "the prefix of the case's topics, null when skipped" },
            "parameters": { "type": "object", "description": "the varied keys and their values" },
            "status": { "type": "string", "description": "ok, aborted, diverged or error" },
            "reason": { "type": "string", "description": "why the case is not ok" },
            "metrics": { "type": "object", "description": "the case's metric columns of results.csv (null: not a number)" },
        }),
    )?;
    let cell = |row: &[String], i: usize| row.get(i).cloned().unwrap_or_default();
    for (index, row, case, kept) in &cases {
        let name = case.file_name().unwrap_or_default().to_string_lossy();
        let parameters: Vec<(String, String)> = (1..status_col).map(|i| (head[i].clone(), cell(row, i))).collect();
        let (status, reason) = (cell(row, status_col), reason_col.map_or_else(String::new, |i| cell(row, i)));
        let metrics: serde_json::Map<String, Value> = (status_col + 1..reason_col.unwrap_or(head.len()))
            .map(|i| (head[i].clone(), cell(row, i).parse::<f64>().map_or(Value::Null, |v| json!(v))))
            .collect();
        let params: serde_json::Map<String, Value> = parameters.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
        let topics = kept.then(|| format!("/{name}"));
        let msg = json!({ "t": 0.0, "case": index, "topics": topics, "parameters": params, "status": status, "reason": reason, "metrics": metrics });
        rec.put(cases_id, 0.0, &msg)?;
        let columns = head.iter().enumerate().map(|(i, h)| (h.clone(), cell(row, i))).collect();
        rec.metadata(format!("{name}/results"), columns)?;
        if !kept {
            rec.exported.skipped.push(Skipped { case: *index, parameters, status, reason, trace: case.join("trace.csv") });
        }
    }
    rec.metadata("sweep".into(), BTreeMap::from([("results.csv".into(), table)]))?;
    for (_, _, case, _) in cases.iter().filter(|c| c.3) {
        write_run(&mut rec, case, &format!("/{}", case.file_name().unwrap_or_default().to_string_lossy()))?;
        rec.exported.cases += 1;
    }
    rec.finish()
}
