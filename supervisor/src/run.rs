//! A run: its id, its directory (config.toml, trace.csv, summary.json) and
//! the summary. Files are complete or absent: summary.json is written to a
//! temporary name and renamed; config.toml likewise.

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::engine::{Core, InProcess, Outcome, Status, step_count};
use crate::record::JointMetrics;
use crate::scenario::{Loaded, Scenario};

/// Which engine ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// One process.
    InProcess,
    /// Four processes over iceoryx2.
    Distributed,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Run id.
    pub run_id: String,
    /// Scenario name.
    pub scenario: String,
    /// Engine.
    pub engine: Engine,
    /// Status.
    pub status: Status,
    /// Why the run is not ok.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Control steps recorded.
    pub steps: u64,
    /// Simulated time reached (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// Control law.
    pub controller: String,
    /// Observer.
    pub observer: String,
    /// Joint count.
    pub dof: usize,
    /// Metrics window [start, end] (s).
    pub window: [f64; 2],
    /// Per-joint metrics.
    pub metrics: Vec<JointMetrics>,
    /// Fault events.
    pub faults: Vec<FaultEvent>,
    /// Wall time of the stepping loop alone (s), without start-up and shut-down.
    pub loop_wall_s: f64,
    /// The safety policy's interventions.
    pub safety: SafetyReport,
    /// Monotonic clock (ns) when the failure was detected, for aborted runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detected_monotonic_ns: Option<u64>,
    /// Live commands received (distributed runs).
    pub live_commands: Vec<crate::live::LiveEvent>,
    /// Latency statistics and deadline misses of a real-time run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realtime: Option<crate::realtime::RealtimeReport>,
}

/// What the safety policy did.
#[derive(Clone, Debug, Serialize)]
pub struct SafetyReport {
    /// Policy.
    pub policy: crate::safety::Policy,
    /// Steps at which it acted.
    pub events: u64,
    /// First such step.
    pub first_step: Option<u64>,
}

/// A fault in the summary.
#[derive(Clone, Debug, Serialize)]
pub struct FaultEvent {
    /// Index (bit of the trace's fault column).
    pub index: usize,
    /// What it does.
    pub what: String,
    /// Scheduled in the scenario or sent live.
    pub source: &'static str,
    /// Start (s).
    pub start: f64,
    /// End (s), if any.
    pub end: Option<f64>,
}

/// A run id: the scenario name plus a short unique suffix.
pub fn new_run_id(name: &str) -> String {
    let base: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '-' }).take(40).collect();
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let mix = bus::names::run_hash(&format!("{nanos}-{}", std::process::id()));
    format!("{base}-{:06x}", mix & 0xff_ffff)
}

/// Creates the run directory; refuses an existing non-empty one unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> anyhow::Result<()> {
    if dir.exists() {
        let non_empty = fs::read_dir(dir)?.next().is_some();
        if non_empty && !force {
            anyhow::bail!("{} already exists; choose another --out or pass --force to overwrite", dir.display());
        }
    }
    fs::create_dir_all(dir)?;
    Ok(())
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("")));
    fs::write(&tmp, bytes)?;
    fs::rename(&tmp, path)
}

/// The resolved scenario as TOML.
pub fn resolved_toml(s: &Scenario) -> String {
    toml::to_string(s).unwrap_or_else(|e| format!("# could not serialise the scenario: {e}\n"))
}

/// The summary of an outcome.
pub fn summarize(
    run_id: &str,
    s: &Scenario,
    dof: usize,
    engine: Engine,
    outcome: &Outcome,
    metrics: Vec<JointMetrics>,
    boundary: &crate::boundary::Boundary,
    safety: &crate::safety::Safety,
    scheduled: usize,
    wall: f64,
    loop_wall: f64,
) -> Summary {
    let period = s.timing.period.0;
    Summary {
        run_id: run_id.to_string(),
        scenario: s.run.name.clone(),
        engine,
        status: outcome.status.clone(),
        reason: outcome.reason.clone(),
        steps: outcome.steps,
        sim_time_s: outcome.steps.saturating_sub(1) as f64 * period,
        wall_time_s: wall,
        controller: s.controller.kind().to_string(),
        observer: s.observer.kind().to_string(),
        dof,
        window: [s.metrics.window_start, s.metrics.window_end.unwrap_or(s.run.duration.0)],
        metrics,
        faults: boundary
            .faults()
            .iter()
            .enumerate()
            .map(|(i, f)| FaultEvent {
                index: i,
                what: f.describe(),
                source: if i < scheduled { "scenario" } else { "live" },
                start: f.start,
                end: f.end,
            })
            .collect(),
        loop_wall_s: loop_wall,
        safety: SafetyReport { policy: s.safety.policy, events: safety.events, first_step: safety.first },
        detected_monotonic_ns: outcome.detected_at,
        live_commands: Vec::new(),
        realtime: None,
    }
}

/// Runs a loaded scenario in-process into `dir`.
pub fn run_in_process(loaded: &Loaded, run_id: &str, dir: &Path) -> anyhow::Result<Summary> {
    let s = &loaded.scenario;
    let run = bus::names::run_hash(run_id);
    write_atomic(&dir.join("config.toml"), resolved_toml(s).as_bytes())?;
    let file = BufWriter::with_capacity(1 << 16, fs::File::create(dir.join("trace.csv"))?);
    let steps = step_count(s);
    let started = Instant::now();
    let (outcome, metrics, boundary, safety) = crate::with_dof!(loaded.dof, N => {
        let mut engine = InProcess::<N>::new(s, run)?;
        let mut core = Core::new(s, N, engine.controller.aux_names(), run, file)?;
        let outcome = engine.run(&mut core, steps)?;
        let (_, metrics, boundary, safety) = core.finish()?;
        (outcome, metrics, boundary, safety)
    });
    let wall = started.elapsed().as_secs_f64();
    let loop_wall = wall;
    let summary = summarize(
        run_id,
        s,
        loaded.dof,
        Engine::InProcess,
        &outcome,
        metrics.finish(s.timing.period.0),
        &boundary,
        &safety,
        s.fault.len(),
        wall,
        loop_wall,
    );
    write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&summary)?.as_bytes())?;
    Ok(summary)
}

/// Default run directory: `runs/<run id>`.
pub fn default_dir(run_id: &str) -> PathBuf {
    PathBuf::from("runs").join(run_id)
}

/// Runs a loaded scenario in-process with the trace in memory (for tests,
/// sweeps and reproduction): the outcome, the metrics and the trace bytes.
pub fn run_to_memory(loaded: &Loaded, run_id: &str) -> anyhow::Result<(Outcome, Vec<JointMetrics>, Vec<u8>)> {
    let s = &loaded.scenario;
    let run = bus::names::run_hash(run_id);
    let steps = step_count(s);
    crate::with_dof!(loaded.dof, N => {
        let mut engine = InProcess::<N>::new(s, run)?;
        let mut core = Core::new(s, N, engine.controller.aux_names(), run, Vec::with_capacity(1 << 20))?;
        let outcome = engine.run(&mut core, steps)?;
        let (trace, metrics, _, _) = core.finish()?;
        Ok((outcome, metrics.finish(s.timing.period.0), trace))
    })
}
