//! Scenario files: the TOML schema (unknown keys rejected), `--set`
//! overrides, validation with errors that name the field and its line, and
//! the fully resolved scenario written to `config.toml`.

use std::ops::Range;

use serde::{Deserialize, Serialize};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use controller::ControllerSpec;
use controller::reference::ReferenceSpec;
use observer::ObserverSpec;
use plant::PerJoint;
use plant::config::{RobotSpec, UncertaintySpec};
use plant::disturbance::DisturbanceSpec;
use plant::friction::FrictionSpec;
use plant::integrator::Method;

use crate::faults::FaultSpec;
use crate::units::Secs;

/// A complete scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, duration, seed.
    pub run: RunSpec,
    /// Control period, plant substep, integrator, timing effects.
    pub timing: TimingSpec,
    /// The robot.
    pub robot: RobotSpec,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialSpec,
    /// How the true plant differs from the nominal model.
    #[serde(default)]
    pub uncertainty: UncertaintySpec,
    /// Joint friction of the true plant.
    #[serde(default)]
    pub friction: FrictionSpec,
    /// External disturbance on the true plant.
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// The motor and current loop of each joint between the actuator
    /// boundary and the rigid body (docs/drive.md); none: an ideal drive
    /// that applies the commanded torque at once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive: Option<plant::drive::DriveSpec>,
    /// An FMU as the whole true plant (`[plant.fmu]`, docs/guide/fmi.md);
    /// none: cosim's rigid body of `[robot]`.
    #[serde(default, skip_serializing_if = "crate::fmu_plant::PlantSpec::is_default")]
    pub plant: crate::fmu_plant::PlantSpec,
    /// Reference trajectory.
    pub reference: ReferenceSpec,
    /// Velocity observer.
    #[serde(default)]
    pub observer: ObserverSpec,
    /// Control law. Every law runs on any joint count from 1 to 12, a gain
    /// given as one number applying to every joint. Laws that need the
    /// nominal model (built from the robot with `[uncertainty]`
    /// `nominal_link_scale`): `pd_gravity` (G), `pt_ntsmc` and `nn_ntsmc`
    /// (M), `ctc`, `fnn_ppcm`, `ft_smc`, `smc`, `tsmc`, `ftsmc`,
    /// `cafntsm_ftc`, `anftsmc`, `li_fixed_time` and `dintsmc` (M, C, G);
    /// model-free: `pd`, `aftsmc_wnn`, `smfat`, `omfat`, `fat` (and
    /// `external`, whose program brings its own model if any).
    pub controller: ControllerSpec,
    /// Scheduled faults.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fault: Vec<FaultSpec>,
    /// What is recorded.
    #[serde(default)]
    pub recording: RecordingSpec,
    /// Metric settings.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// Safety policy on commanded torques.
    #[serde(default)]
    pub safety: crate::safety::SafetySpec,
    /// Which host each node runs on (`cosim run --place`).
    #[serde(default, skip_serializing_if = "PlacementSpec::is_default")]
    pub placement: PlacementSpec,
}

pub use bus::placement::{Host, PlacementSpec};

impl Scenario {
    /// The command of node `role` when the scenario makes it external
    /// (`kind = "external"`), else `None`.
    pub fn external(&self, role: bus::Role) -> Option<&[String]> {
        match role {
            bus::Role::Controller => self.controller.external(),
            bus::Role::Observer => self.observer.external(),
            _ => None,
        }
    }

    /// The reconstructed fixed-time bound of CAFNTSMFTC's default surface (s).
    pub fn default_cafntsm_bound() -> f64 {
        controller::cafntsm_ftc::CafntsmFtcGains::default().settling_bound()
    }
}

/// `[run]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Scenario name (the run id is derived from it).
    pub name: String,
    /// Simulated duration.
    pub duration: Secs,
    /// Seed of every random draw.
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

/// `[timing]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TimingSpec {
    /// Control period T.
    pub period: Secs,
    /// Plant substep h (must divide T); defaults to T.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substep: Option<Secs>,
    /// Plant integrator.
    #[serde(default)]
    pub integrator: Method,
    /// Input–output latency added at the actuator boundary.
    #[serde(default)]
    pub latency: Secs,
    /// Sampling jitter: uniform in [0, jitter) (seeded).
    #[serde(default)]
    pub jitter: Secs,
    /// Per-link latency and jitter (`[timing.link.sensor]`, `.observer`, `.controller`).
    #[serde(default, skip_serializing_if = "LinkTimings::is_none")]
    pub link: LinkTimings,
}

/// `[timing.link]`: the timing of each link of the loop, named by the node
/// that sends on it. The input–output latency is `timing.latency` plus the
/// three links' latencies (and their jitter draws).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkTimings {
    /// Sensor → observer.
    #[serde(default, skip_serializing_if = "LinkTiming::is_none")]
    pub sensor: LinkTiming,
    /// Observer → controller.
    #[serde(default, skip_serializing_if = "LinkTiming::is_none")]
    pub observer: LinkTiming,
    /// Controller → actuator.
    #[serde(default, skip_serializing_if = "LinkTiming::is_none")]
    pub controller: LinkTiming,
}

impl LinkTimings {
    /// No link has latency or jitter.
    pub fn is_none(&self) -> bool {
        self.all().iter().all(|(_, l)| l.is_none())
    }

    /// The links with their key names.
    pub fn all(&self) -> [(&'static str, &LinkTiming); 3] {
        [("sensor", &self.sensor), ("observer", &self.observer), ("controller", &self.controller)]
    }
}

/// `[timing.link.<name>]`: one link's latency and jitter.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkTiming {
    /// Fixed latency of the link.
    #[serde(default)]
    pub latency: Secs,
    /// Extra delay drawn uniformly in [0, jitter) each step (seeded, per link).
    #[serde(default)]
    pub jitter: Secs,
}

impl LinkTiming {
    /// Neither latency nor jitter.
    pub fn is_none(&self) -> bool {
        self.latency.0 == 0.0 && self.jitter.0 == 0.0
    }
}

impl TimingSpec {
    /// The plant substep.
    pub fn substep(&self) -> Secs {
        self.substep.unwrap_or(self.period)
    }
}

/// `[initial]`: the initial state, absolute or relative to the reference.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// q(0) (rad), per joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<PerJoint>,
    /// q(0) = q_d(0) + q_offset (rad), per joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_offset: Option<PerJoint>,
    /// q̇(0) (rad/s), per joint; zero if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<PerJoint>,
}

/// `[recording]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RecordingSpec {
    /// Write every n-th control step to trace.csv (metrics use every step).
    pub every: u32,
    /// Where rows are formatted: "background" (a writer thread beside the
    /// stepping thread) or "inline"; the trace is the same byte for byte.
    pub writer: crate::record::TraceWriter,
}

impl Default for RecordingSpec {
    fn default() -> Self {
        RecordingSpec { every: 1, writer: crate::record::TraceWriter::Background }
    }
}

/// `[metrics]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSpec {
    /// Window start (s) for RMSE, max error, torque and chattering metrics.
    pub window_start: f64,
    /// Window end (s); the run's end if absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window_end: Option<f64>,
    /// Settling band on |e| (rad).
    pub settling_band: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        MetricsSpec { window_start: 0.0, window_end: None, settling_band: 0.01 }
    }
}

pub use plant::FieldError;

/// A scenario error: where the scenario came from and the [`FieldError`]
/// (field, line when known, reason).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Source name (file path or `<embedded default>`).
    pub source: String,
    /// The field and what is wrong with it.
    pub error: FieldError,
}

impl ScenarioError {
    /// An error of `source` without a field or line (e.g. unreadable).
    pub fn whole(source: &str, message: impl Into<String>) -> Self {
        ScenarioError { source: source.to_string(), error: FieldError::new("", message) }
    }
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(l) = self.error.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {}", self.error)
    }
}

impl std::error::Error for ScenarioError {}

/// The scenario `cosim run` runs with no file: docs/papers/000.md FNN-PPCM on elbow3.
pub const DEFAULT_SCENARIO: &str = include_str!("../../configs/000-fnn-ppcm/fnn-ppcm.toml");

/// A parsed, overridden and validated scenario with its source text.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The scenario.
    pub scenario: Scenario,
    /// Joint count.
    pub dof: usize,
    /// A URDF robot's chain: which joint is q1 … qN, what was merged, left
    /// out and locked, and the friction its `<dynamics>` gave.
    pub urdf: Option<plant::urdf::ChainReport>,
}

/// Parses `text` (named `source` in errors), applies `--set KEY=VALUE`
/// overrides, and validates.
///
/// Relative paths are resolved against the directory of `source` when
/// `source` names a file, else against the current directory, and stored
/// absolute ([`resolve_paths`]). A URDF robot's `<dynamics damping
/// friction>` fill the `[friction]` keys the scenario leaves out
/// ([`RobotSpec::apply_joint_dynamics`]). A URDF robot without
/// `safety.torque_limit` gets its `<limit effort>` values as the limits
/// (infinite for a joint without one), and likewise `safety.position_limit`
/// its `<limit lower upper>` and `safety.velocity_limit` its `<limit
/// velocity>`. Its parts are then built once and dropped
/// ([`crate::engine::dry_build`]), so that what a run would refuse is
/// found before any process starts.
pub fn load(source: &str, text: &str, sets: &[String]) -> Result<Loaded, ScenarioError> {
    load_and(source, text, sets, true)
}

/// [`load`] for a scenario already loaded: the supervisor's resolved
/// scenario in a node, which builds only its own part (an FMU plant is
/// loaded by the plant node alone).
pub fn load_checked(source: &str, text: &str) -> Result<Loaded, ScenarioError> {
    load_and(source, text, &[], false)
}

fn load_and(source: &str, text: &str, sets: &[String], dry_build: bool) -> Result<Loaded, ScenarioError> {
    let err = |line, field: Option<String>, msg: String| ScenarioError {
        source: source.to_string(),
        error: FieldError::new(field.unwrap_or_default(), msg).at_line(line),
    };
    // The text is parsed once, into toml's spanned tree: the `--set`
    // overrides edit that tree, the scenario is deserialized from it, and
    // an error's key and line are looked up in it. Spans stay those of the
    // file, so a line is the file's own line even with overrides.
    let mut tree = toml::de::DeTable::parse(text).map_err(|e| {
        let line = e.span().and_then(|s| line_in(text, s.start));
        err(line, None, first_line(e.message()))
    })?;
    for (i, set) in sets.iter().enumerate() {
        let (key, value) =
            set.split_once('=').ok_or_else(|| err(None, None, format!("--set {set}: expected KEY=VALUE, e.g. --set run.duration=5")))?;
        // A span past the text's end: no line, yet `path_at` finds the key.
        let span = text.len() + 1 + i..text.len() + 2 + i;
        apply_set(tree.get_mut(), key.trim(), value.trim(), span)
            .map_err(|m| err(None, Some(key.trim().to_string()), format!("--set {}: {m}", set.trim())))?;
    }
    let tree = tree;
    let scenario = Scenario::deserialize(toml::de::Deserializer::from(tree.clone())).map_err(|e| {
        let mut line = e.span().and_then(|s| line_in(text, s.start));
        let mut field = e.span().and_then(|s| path_at(tree.get_ref(), s.start));
        // Inside tagged tables the span is the whole table: point at the key.
        let msg = first_line(e.message());
        if let (Some(f), Some(key)) = (&field, msg.strip_prefix("unknown field `").and_then(|r| r.split('`').next()))
            && !f.ends_with(key)
        {
            let full = format!("{f}.{key}");
            if let Some(l) = find_line(text, tree.get_ref(), &full) {
                line = Some(l);
                field = Some(full);
            }
        }
        let mut msg = missing_table(field.as_deref(), &msg).unwrap_or(msg);
        if msg.starts_with("invalid type: sequence, expected f64") {
            msg.push_str(" (this key is one number, not one per joint)");
        }
        if let Some(set) = set_of(sets, field.as_deref().unwrap_or("")) {
            // Inside a tagged table the error names the table: name the key set.
            let key = set.split_once('=').map_or(set, |(k, _)| k).trim();
            let field = match &field {
                Some(f) if key.starts_with(&format!("{f}.")) => Some(key.to_string()),
                f => f.clone(),
            };
            return err(None, field, format!("--set {set}: {msg}"));
        }
        err(line, field, msg)
    })?;
    let mut scenario = scenario;
    resolve_paths(&mut scenario, source);
    let located = |e: FieldError| {
        if let Some(set) = set_of(sets, &e.path) {
            let message = format!("--set {set}: {}", e.message);
            return ScenarioError { source: source.to_string(), error: FieldError { message, ..e } };
        }
        let line = find_line(text, tree.get_ref(), &e.path);
        ScenarioError { source: source.to_string(), error: e.at_line(line) }
    };
    // The URDF file is read here, once (bounded, its hash recorded): every
    // check below and the run use that text.
    scenario.robot.read_urdf().map_err(|e| located(crate::validate::robot_err(e)))?;
    let dof = crate::validate::validate(&scenario).map_err(located)?;
    scenario.controller.fit(dof);
    let robot = |e| located(crate::validate::robot_err(e));
    if scenario.safety.torque_limit.is_empty()
        && let Some(limits) = scenario.robot.effort_limits().map_err(robot)?
    {
        scenario.safety.torque_limit = PerJoint::Each(limits);
    } else if scenario.safety.torque_limit.is_empty()
        && let Some(limit) = crate::safety::default_torque_limit(scenario.robot.model)
    {
        scenario.safety.torque_limit = PerJoint::All(limit);
    }
    if scenario.safety.position_limit.is_empty()
        && let Some(limits) = scenario.robot.position_limits().map_err(robot)?
    {
        scenario.safety.position_limit = limits;
    }
    if scenario.safety.velocity_limit.is_empty()
        && let Some(limits) = scenario.robot.velocity_limits().map_err(robot)?
    {
        scenario.safety.velocity_limit = limits;
    }
    let urdf = scenario.robot.apply_joint_dynamics(&mut scenario.friction).map_err(robot)?;
    if dry_build {
        if let Some(keys) = scenario.placement.tls.as_ref().filter(|d| !d.is_dir()) {
            let message = format!("{}: no such directory (the keys `cosim keys` made for this host)", keys.display());
            return Err(located(FieldError::new("placement.tls", message)));
        }
        crate::engine::dry_build(&scenario, dof).map_err(located)?;
    }
    Ok(Loaded { scenario, dof, urdf })
}

/// Resolves the relative paths of a scenario read from `source` against
/// the directory of that file (the current directory when `source` is not
/// a file) and makes them absolute, so that the resolved scenario runs
/// from anywhere: `robot.urdf`'s path, the FMUs', `placement.tls`, and
/// the `command` of an external controller or observer: its program when
/// it contains a `/` (a bare name is looked up on `PATH`), and each
/// argument that names an existing file or directory there
/// (`examples/python/pd.py`, not `--kp` or `200`).
pub fn resolve_paths(s: &mut Scenario, source: &str) {
    let file = std::path::Path::new(source);
    let dir = match file.parent() {
        Some(d) if file.is_file() => d.to_path_buf(),
        _ => std::env::current_dir().unwrap_or_default(),
    };
    s.robot.resolve_paths(&dir);
    if let Some(f) = &mut s.plant.fmu {
        f.path = plant::config::absolute_in(&dir, &f.path);
    }
    if let Some(f) = s.drive.as_mut().and_then(|d| d.fmu.as_mut()) {
        f.path = plant::config::absolute_in(&dir, &f.path);
    }
    if let ControllerSpec::Fmu(f) = &mut s.controller {
        f.path = plant::config::absolute_in(&dir, &f.path);
    }
    if let Some(keys) = &mut s.placement.tls {
        *keys = plant::config::absolute_in(&dir, keys);
    }
    let commands = [
        match &mut s.controller {
            ControllerSpec::External(e) => Some(&mut e.command),
            _ => None,
        },
        match &mut s.observer {
            ObserverSpec::External(e) => Some(&mut e.command),
            _ => None,
        },
    ];
    for command in commands.into_iter().flatten() {
        for (i, word) in command.iter_mut().enumerate() {
            let path = std::path::Path::new(word.as_str());
            let is_path = if i == 0 { word.contains('/') } else { !matches!(word.as_str(), "." | "..") && dir.join(path).exists() };
            if is_path && path.is_relative() {
                *word = plant::config::absolute_in(&dir, path).display().to_string();
            }
        }
    }
}

/// The `--set` an error at `field` comes from: one that sets the field, a
/// key inside it, or (for a tagged table, whose errors name the table) a key
/// of the table.
fn set_of<'a>(sets: &'a [String], field: &str) -> Option<&'a str> {
    if field.is_empty() {
        return None;
    }
    sets.iter().rev().map(String::as_str).find(|set| {
        let key = set.split_once('=').map_or(*set, |(k, _)| k).trim();
        key == field || key.starts_with(&format!("{field}.")) || field.starts_with(&format!("{key}."))
    })
}

/// "missing field `timing`" at the top level, said as the missing table
/// with the keys it needs (from the schema).
fn missing_table(field: Option<&str>, msg: &str) -> Option<String> {
    let name = msg.strip_prefix("missing field `")?.split('`').next()?;
    if field.is_some_and(|f| !f.is_empty()) {
        return Some(format!("missing key {:?}", name));
    }
    let schema = json_schema();
    let mut t = &schema["properties"][name];
    while let Some(r) = t.get("$ref").or_else(|| t.get("allOf")?.get(0)?.get("$ref")).and_then(|r| r.as_str()) {
        t = &schema["definitions"][r.trim_start_matches("#/definitions/")];
    }
    let required: Vec<&str> =
        t.get("required").and_then(|r| r.as_array()).map_or(Vec::new(), |r| r.iter().filter_map(|k| k.as_str()).collect());
    let needs = if required.is_empty() { String::new() } else { format!(" (required: {})", required.join(", ")) };
    Some(format!("missing table [{name}]{needs}; see docs/scenario.md"))
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or(s).trim().to_string()
}

/// The line of byte `at` of `text` (its end is on the last line); none
/// past its end (a `--set` value).
fn line_in(text: &str, at: usize) -> Option<usize> {
    (at <= text.len()).then(|| text[..at].bytes().filter(|b| *b == b'\n').count() + 1)
}

/// Sets `key` (dotted) to `value` (a TOML value; a bare word is a string)
/// in `root`, with `span` on what it adds. A number after an array of
/// tables picks its entry, 1-based: `fault.2.loss` is the second
/// `[[fault]]`'s `loss`.
fn apply_set<'a>(root: &mut DeTable<'a>, key: &'a str, value: &'a str, span: Range<usize>) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad key {key:?}"));
    }
    let mut v = DeValue::parse(value).map_or(DeValue::String(value.into()), Spanned::into_inner);
    respan(&mut v, &span);
    let mut table = root;
    let mut i = 0;
    while i + 1 < parts.len() {
        let p = parts[i];
        let item = table.entry(at(&span, p.into())).or_insert_with(|| at(&span, DeValue::Table(DeTable::new()))).get_mut();
        if is_path_shorthand(&parts[..=i])
            && let DeValue::String(path) = item
        {
            // `urdf = "file"` becomes `urdf = { path = "file" }` to take the key.
            let path = at(&span, DeValue::String(std::mem::take(path)));
            *item = DeValue::Table(DeTable::from_iter([(at(&span, "path".into()), path)]));
        }
        table = match item {
            DeValue::Table(t) => t,
            DeValue::Array(a) if a.iter().all(|e| e.get_ref().is_table()) => {
                let n = a.len();
                let idx = parts[i + 1];
                let k: usize = match idx.parse() {
                    Ok(k) if (1..=n).contains(&k) => k,
                    _ => {
                        return Err(format!(
                            "{p}.{idx}: {p} is a list of {n} tables, numbered 1 to {n} (e.g. {p}.1.{})",
                            parts.last().unwrap()
                        ));
                    }
                };
                i += 1;
                if i + 1 == parts.len() {
                    return Err(format!("{p}.{k} is a table: name one of its keys, e.g. {p}.{k}.start"));
                }
                let DeValue::Table(t) = a.get_mut(k - 1).expect("in range").get_mut() else {
                    unreachable!("checked: every entry is a table")
                };
                t
            }
            _ => return Err(format!("{p} is not a table")),
        };
        i += 1;
    }
    let last = parts[parts.len() - 1];
    if is_path_shorthand(&parts)
        && v.is_str()
        && let Some(DeValue::Table(t)) = table.get_mut(last).map(Spanned::get_mut)
    {
        // `--set robot.urdf=file` on a `[robot.urdf]` table sets its path.
        t.insert(at(&span, "path".into()), at(&span, v));
        return Ok(());
    }
    table.insert(at(&span, last.into()), at(&span, v));
    Ok(())
}

/// `v` at `span`.
fn at<T>(span: &Range<usize>, v: T) -> Spanned<T> {
    Spanned::new(span.clone(), v)
}

/// Gives every value inside `v` the span `span`.
fn respan(v: &mut DeValue<'_>, span: &Range<usize>) {
    let again = |e: &mut Spanned<DeValue<'_>>| {
        let mut inner = std::mem::replace(e.get_mut(), DeValue::Boolean(false));
        respan(&mut inner, span);
        *e = Spanned::new(span.clone(), inner);
    };
    match v {
        DeValue::Array(a) => a.iter_mut().for_each(again),
        DeValue::Table(t) => {
            let entries = std::mem::take(t);
            for (k, mut e) in entries {
                again(&mut e);
                t.insert(Spanned::new(span.clone(), k.into_inner()), e);
            }
        }
        _ => {}
    }
}

/// True for a key whose string value is short for a table with only
/// `path`: `robot.urdf = "file"` is `[robot.urdf] path = "file"`.
fn is_path_shorthand(key: &[&str]) -> bool {
    key == ["robot", "urdf"]
}

/// The tables an entry holds: itself, or an array of tables' entries
/// (numbered from 1).
fn tables_in<'t, 'a>(v: &'t DeValue<'a>) -> Vec<(Option<usize>, &'t Spanned<DeValue<'a>>)> {
    match v {
        DeValue::Array(a) if a.iter().all(|e| e.get_ref().is_table()) => a.iter().enumerate().map(|(i, e)| (Some(i + 1), e)).collect(),
        _ => Vec::new(),
    }
}

/// The dotted path of the deepest key whose entry contains byte `at`.
fn path_at(root: &DeTable<'_>, at: usize) -> Option<String> {
    fn walk(t: &DeTable<'_>, at: usize, path: &mut Vec<String>) -> bool {
        let hit = |s: Range<usize>| s.start <= at && at < s.end.max(s.start + 1);
        for (k, item) in t.iter() {
            let here = hit(k.span()) || hit(item.span());
            let entries = tables_in(item.get_ref());
            if !here && !item.get_ref().is_table() && entries.is_empty() {
                continue;
            }
            path.push(k.get_ref().to_string());
            let deeper = match item.get_ref() {
                DeValue::Table(t) => walk(t, at, path),
                _ => entries.iter().any(|(n, e)| {
                    let DeValue::Table(t) = e.get_ref() else { return false };
                    path.push(n.expect("an entry").to_string());
                    let ok = walk(t, at, path);
                    if !ok {
                        path.pop();
                    }
                    ok
                }),
            };
            if deeper || here {
                return true;
            }
            path.pop();
        }
        false
    }
    let mut path = Vec::new();
    walk(root, at, &mut path).then(|| path.join("."))
}

/// The line in `text` of the deepest key of `root` along a dotted path (an
/// index into an array of tables, as in `fault.2.joint`, is 1-based).
fn find_line(text: &str, root: &DeTable<'_>, path: &str) -> Option<usize> {
    let mut table = root;
    let mut best = None;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        let Some((key, item)) = table.get_key_value(part) else { break };
        best = line_in(text, key.span().start).or(best);
        match item.get_ref() {
            DeValue::Table(t) => table = t,
            DeValue::Array(_) => {
                let Some(idx) = parts.peek().and_then(|p| p.parse::<usize>().ok()) else { break };
                parts.next();
                let Some((_, e)) = tables_in(item.get_ref()).into_iter().find(|(n, _)| *n == Some(idx)) else { break };
                best = line_in(text, e.span().start).or(best);
                let DeValue::Table(t) = e.get_ref() else { break };
                table = t;
            }
            _ => break,
        }
    }
    best
}

/// The JSON Schema (draft-07) of a scenario file, generated from
/// [`Scenario`] and the specs it holds: every table and key with its type,
/// default, allowed values and the doc comment as its description.
pub fn json_schema() -> serde_json::Value {
    let generator = schemars::generate::SchemaSettings::draft07().into_generator();
    let mut schema = generator.into_root_schema_for::<Scenario>();
    schema.insert("title".into(), "cosim scenario".into());
    let mut v = schema.to_value();
    drop_null(&mut v);
    v
}

/// Removes the `null` alternative of every option: TOML has no null, an
/// absent key is the only way to leave an option out.
fn drop_null(v: &mut serde_json::Value) {
    use serde_json::Value;
    match v {
        Value::Object(m) => {
            if let Some(Value::Array(types)) = m.get_mut("type") {
                types.retain(|t| t != "null");
                if types.len() == 1 {
                    let t = types.remove(0);
                    m.insert("type".into(), t);
                }
            }
            for key in ["anyOf", "oneOf"] {
                if let Some(Value::Array(alts)) = m.get_mut(key) {
                    alts.retain(|a| a.get("type").is_none_or(|t| t != "null"));
                    if alts.len() == 1 && key == "anyOf" {
                        let one = alts.remove(0);
                        m.remove(key);
                        m.insert("allOf".into(), Value::Array(vec![one]));
                    }
                }
            }
            m.values_mut().for_each(drop_null);
        }
        Value::Array(a) => a.iter_mut().for_each(drop_null),
        _ => {}
    }
}
