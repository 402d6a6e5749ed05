//! A run: its id, its directory (config.toml, trace.csv, summary.json) and
//! the summary. Files are complete or absent: summary.json is written to a
//! temporary name and renamed; config.toml likewise; the trace ends on a
//! complete row ([`crate::output`]).

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::engine::{BuildError, Finished, Status};
use crate::record::{JointMetrics, WindowReport};
use crate::scenario::{Loaded, Scenario};

/// Which engine ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// One process.
    InProcess,
    /// Four processes over iceoryx2.
    Distributed,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Run id.
    pub run_id: String,
    /// Scenario name.
    pub scenario: String,
    /// Engine.
    pub engine: Engine,
    /// Status.
    pub status: Status,
    /// Why the run is not ok (for `unstable`: the first joint whose
    /// command or error blew up, and when).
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
    /// A URDF robot's chain: which URDF joint is q1 … qN, the links merged
    /// into each body, the moving joints left out, the locked ones, and
    /// the friction taken from `<dynamics>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<plant::urdf::ChainReport>,
    /// Metrics window [start, end] (s) actually simulated: the configured
    /// window, ended at the last step of a run that stopped early.
    pub window: [f64; 2],
    /// Per-joint metrics.
    pub metrics: Vec<JointMetrics>,
    /// What the metrics window held: samples, NaN samples and the first
    /// step with one, why metrics are null.
    #[serde(default)]
    pub metrics_window: WindowReport,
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
    /// Network timing when the observer and controller ran on another host.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<crate::network::NetworkReport>,
    /// Whether every sampling and actuation instant was honoured exactly,
    /// and what was not ([`crate::timing::notes`]).
    #[serde(default)]
    pub timing: crate::timing::TimingReport,
    /// What looks wrong in a run that ran to its end ([`warnings`]): every
    /// blow-up of an `unstable` run, a scenario's unsuitable parts; empty
    /// otherwise.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// What of the run's output could not be written (a full disk) and
    /// what was kept; absent when every file was written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<crate::output::OutputReport>,
}

/// The warnings of a run of `s` over `dof` joints that ended `status`
/// with blow-up record `b`: each joint whose error or command went past
/// [`crate::blowup::WARN_FACTOR`] × its scale ([`crate::blowup`]), then
/// those of the scenario itself ([`crate::suitability`]: a reference
/// through a kinematic singularity, an observer unsuited to the reference
/// or the period). None unless the run ran to its end (`ok` or `unstable`).
pub fn warnings(s: &Scenario, dof: usize, status: &Status, b: &crate::blowup::Blowup) -> Vec<String> {
    if !matches!(status, Status::Ok | Status::Unstable) {
        return Vec::new();
    }
    let mut out = b.warnings();
    out.extend(crate::suitability::warnings(s, dof));
    out
}

/// What the safety policy did.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SafetyReport {
    /// Policy.
    pub policy: crate::safety::Policy,
    /// Steps at which it acted.
    pub events: u64,
    /// First such step.
    pub first_step: Option<u64>,
    /// Steps with a joint position outside its `safety.position_limit`.
    #[serde(default)]
    pub position_limit_steps: u64,
    /// Steps with a joint speed beyond its `safety.velocity_limit`.
    #[serde(default)]
    pub velocity_limit_steps: u64,
}

/// A fault in the summary.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FaultEvent {
    /// Fault number, 1-based as everywhere (`--set fault.N.…`, errors,
    /// `cosim fault` replies): the trace's `fault` column has bit N − 1
    /// (value 2^(N−1)) set while it is active.
    pub index: usize,
    /// What it does.
    pub what: String,
    /// Scheduled in the scenario or sent live.
    pub source: FaultSource,
    /// Start (s).
    pub start: f64,
    /// End (s), if any.
    pub end: Option<f64>,
    /// Removed by a live clear before it started: it never acted.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub removed: bool,
    /// Joints (1-based) on which a live clear ended it at the given time (s)
    /// while it went on acting on the others.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cleared_on: Vec<(usize, f64)>,
}

/// Where a fault came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultSource {
    /// The scenario's `[[fault]]` tables.
    Scenario,
    /// `cosim fault` during the run.
    Live,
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
    let cannot = |what: &str, p: &Path, e: std::io::Error| anyhow::anyhow!("cannot {what} {}: {}", p.display(), os_text(&e));
    if dir.exists() {
        let non_empty = fs::read_dir(dir).map_err(|e| cannot("create", dir, e))?.next().is_some();
        if non_empty && !force {
            anyhow::bail!("{} already exists; choose another --out or pass --force to overwrite", dir.display());
        }
        // The run's own files go (links themselves, never what they point
        // to), so that nothing stale (a report.html) outlives the new run.
        for name in RUN_FILES.iter().flat_map(|f| [f.to_string(), format!("{f}.tmp")]) {
            let p = dir.join(name);
            match fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(cannot("remove", &p, e)),
                _ => {}
            }
        }
    }
    fs::create_dir_all(dir).map_err(|e| cannot("create", dir, e))?;
    Ok(())
}

/// The files a run writes into its directory (`--force` removes them first,
/// so that none is left from an earlier run: `network.csv` of a two-host run
/// before an in-process one, for one).
pub const RUN_FILES: [&str; 6] = ["config.toml", "trace.csv", "faults.csv", "summary.json", "report.html", "network.csv"];

/// An I/O error's text without the "(os error N)" suffix.
pub(crate) fn os_text(e: &std::io::Error) -> String {
    let t = e.to_string();
    t.split(" (os error").next().unwrap_or(&t).to_string()
}

/// Creates `path` as a new file: an existing file or link there is an
/// error, so nothing is written through a link.
pub fn create_new(path: &Path) -> std::io::Result<fs::File> {
    fs::OpenOptions::new().write(true).create_new(true).open(path)
}

/// Replaces `path` by a new, empty file: a file or link there is removed
/// first (a link's target is left as it is).
pub fn replace_file(path: &Path) -> std::io::Result<fs::File> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    create_new(path)
}

/// Writes `bytes` to `path` atomically (temporary file, then rename); a
/// failed write (a full disk) removes the temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("")));
    // A leftover temporary file (or a link planted there) is replaced, never written through.
    let written = replace_file(&tmp).and_then(|mut f| std::io::Write::write_all(&mut f, bytes)).and_then(|_| fs::rename(&tmp, path));
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// The resolved scenario as TOML.
pub fn resolved_toml(s: &Scenario) -> String {
    toml::to_string(s).unwrap_or_else(|e| format!("# could not serialise the scenario: {e}\n"))
}

/// Refuses a scenario whose resolved TOML does not fit the distributed
/// engine's configuration message ([`bus::CONFIG_MAX`], 64 KiB), in which
/// the supervisor sends it to the nodes: a run of it would fail after its
/// nodes started. About 600 `[[fault]]` entries fill it.
pub fn check_config_size(s: &Scenario) -> Result<(), String> {
    let bytes = resolved_toml(s).len();
    if bytes <= bus::CONFIG_MAX {
        return Ok(());
    }
    let faults = if s.fault.is_empty() { String::new() } else { format!(", {} of them [[fault]] entries", s.fault.len()) };
    Err(format!(
        "the resolved scenario is {bytes} bytes{faults}, more than the {} KiB ({} bytes) of the configuration message that sends it \
         to the nodes of a distributed run: give fewer entries, or run it --in-process",
        bus::CONFIG_MAX >> 10,
        bus::CONFIG_MAX
    ))
}

impl Summary {
    /// The summary of `finished`, a run of `loaded` with id `run_id` on
    /// `engine` that took `wall` seconds from start-up to shut-down.
    pub fn of<W>(run_id: &str, loaded: &Loaded, engine: Engine, finished: &Finished<W>, wall: f64) -> Summary {
        let s = &loaded.scenario;
        let outcome = &finished.outcome;
        let scheduled = s.fault.len();
        let sim_time_s = bus::secs_shown(outcome.steps.saturating_sub(1) as i64 * s.timing.period.ns());
        let start = s.metrics.window_start;
        // An interrupted run's window ends at its last step.
        let end = s.metrics.window_end.unwrap_or(s.run.duration.0).min(sim_time_s).max(start);
        Summary {
            run_id: run_id.to_string(),
            scenario: s.run.name.clone(),
            engine,
            status: outcome.status.clone(),
            reason: outcome.reason.clone(),
            steps: outcome.steps,
            sim_time_s,
            wall_time_s: wall,
            controller: s.controller.kind().to_string(),
            observer: s.observer.kind().to_string(),
            dof: loaded.dof,
            urdf: loaded.urdf.clone(),
            window: [start, end],
            metrics: finished.metrics.clone(),
            metrics_window: finished.window.clone(),
            faults: finished
                .boundary
                .faults()
                .iter()
                .enumerate()
                .map(|(i, f)| FaultEvent {
                    index: i + 1,
                    what: f.describe(),
                    source: if i < scheduled { FaultSource::Scenario } else { FaultSource::Live },
                    start: f.onset(),
                    end: f.end,
                    removed: finished.boundary.removed(i),
                    cleared_on: finished.boundary.cleared_joints(i),
                })
                .collect(),
            loop_wall_s: finished.loop_wall_s,
            safety: SafetyReport {
                policy: s.safety.policy,
                events: finished.safety.events,
                first_step: finished.safety.first,
                position_limit_steps: finished.safety.position_steps,
                velocity_limit_steps: finished.safety.velocity_steps,
            },
            detected_monotonic_ns: outcome.detected_at,
            live_commands: Vec::new(),
            realtime: finished.realtime.clone(),
            network: None,
            timing: crate::timing::TimingReport::of(s, finished.realtime.is_some()),
            warnings: warnings(s, loaded.dof, &outcome.status, &finished.blowup),
            output: None,
        }
    }

    /// Reads `summary.json` from `dir`.
    pub fn read(dir: &Path) -> Result<Summary, String> {
        let path = dir.join("summary.json");
        let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Why a run could not be carried out (as opposed to a run that ended
/// aborted or diverged, which has a [`Summary`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A part could not be built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// A file of the run directory.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl RunError {
    /// A failed file operation on `path`.
    pub fn file(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
        move |source| RunError::File { path: path.to_path_buf(), source }
    }
}

/// Runs a loaded scenario in-process into `dir`.
pub fn run_in_process(loaded: &Loaded, run_id: &str, dir: &Path) -> Result<Summary, RunError> {
    run_in_process_counted(loaded, run_id, dir, None)
}

/// [`run_in_process`], storing the step reached in `progress` as it goes
/// ([`crate::engine::PROGRESS_STRIDE`]).
pub fn run_in_process_counted(
    loaded: &Loaded,
    run_id: &str,
    dir: &Path,
    progress: Option<&std::sync::atomic::AtomicU64>,
) -> Result<Summary, RunError> {
    let config = dir.join("config.toml");
    write_atomic(&config, resolved_toml(&loaded.scenario).as_bytes()).map_err(RunError::file(&config))?;
    let slot = crate::output::SummarySlot::reserve(dir);
    let trace = dir.join("trace.csv");
    let (file, kept) = crate::output::TraceFile::create(&trace).map_err(RunError::file(&trace))?;
    let started = Instant::now();
    let finished = crate::engine::run_in_process(loaded, bus::names::run_hash(run_id), file, true, progress)?;
    let mut summary = Summary::of(run_id, loaded, Engine::InProcess, &finished, started.elapsed().as_secs_f64());
    write_faults_or_warn(dir, &finished, &mut summary);
    let s = &loaded.scenario;
    let last = crate::engine::step_count(s);
    crate::output::write_summary(slot, &mut summary, &kept, s.recording.every, s.timing.period.ns(), last)?;
    Ok(summary)
}

/// Writes `faults.csv` (crate::fault_log) of `finished` into `dir`
/// (atomically).
pub fn write_faults<W>(dir: &Path, finished: &Finished<W>) -> Result<(), RunError> {
    let path = dir.join("faults.csv");
    write_atomic(&path, finished.fault_log.csv(&finished.boundary).as_bytes()).map_err(RunError::file(&path))
}

/// [`write_faults`]; a failure (a full disk) becomes a warning of `summary`
/// and an error on the log, so that the summary is still written.
pub fn write_faults_or_warn<W>(dir: &Path, finished: &Finished<W>, summary: &mut Summary) {
    if let Err(e) = write_faults(dir, finished) {
        tracing::error!("{e:#}");
        summary.warnings.push(format!("faults.csv not written: {e:#}"));
    }
}

/// Default run directory: `runs/<run id>`.
pub fn default_dir(run_id: &str) -> PathBuf {
    PathBuf::from("runs").join(run_id)
}

/// Runs a loaded scenario in-process with the trace in memory (for tests,
/// sweeps and reproduction).
pub fn run_to_memory(loaded: &Loaded, run_id: &str) -> Result<Finished<Vec<u8>>, BuildError> {
    crate::engine::run_in_process(loaded, bus::names::run_hash(run_id), Vec::with_capacity(1 << 20), true, None)
}
