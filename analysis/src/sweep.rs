//! `cosim sweep`: a grid of in-process runs of one scenario, in parallel
//! over the cores, with a results table (one row per case) and one figure
//! per metric against the first varied parameter, one line per value of the
//! others. `--shard I/N` runs a deterministic slice; `--merge` joins slices.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::svg::{Chart, Series};
use supervisor::record::JointMetrics;
use supervisor::scenario::{ScenarioError, load};

/// One `--vary KEY=VALUES`.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Scenario key.
    pub key: String,
    /// Values as given to `--set`.
    pub values: Vec<String>,
    /// Numeric values (seconds for durations), when every value is a number.
    pub numbers: Option<Vec<f64>>,
}

/// Most cases a sweep runs (its grid is listed in memory): a million, a
/// week of 0.6 s cases on one core.
pub const MAX_CASES: usize = 1_000_000;

/// The number of cases of a grid of `axes` (the product of their lengths),
/// refused above [`MAX_CASES`] before anything is allocated for them.
pub fn grid_size(axes: &[Axis]) -> Result<usize, String> {
    match axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.values.len())) {
        Some(n) if n <= MAX_CASES => Ok(n),
        _ => {
            let lens: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
            let n = axes.iter().fold(1u128, |n, a| n.saturating_mul(a.values.len() as u128));
            Err(format!("the grid has {} = {n} cases; a sweep runs at most {MAX_CASES} cases", lens.join(" × ")))
        }
    }
}

/// Parses `KEY=a,b,c` or `KEY=lo..hi:n` (ends may carry a time unit); a
/// range of more than [`MAX_CASES`] points is refused before its values
/// are made.
pub fn parse_axis(s: &str) -> Result<Axis, String> {
    let (key, vals) = s.split_once('=').ok_or_else(|| format!("--vary {s:?}: expected KEY=VALUES"))?;
    let key = key.trim().to_string();
    if let Some((range, n)) = vals.split_once(':').filter(|(r, _)| r.contains("..")) {
        let (lo, hi) = range.split_once("..").unwrap();
        let n: usize = n.trim().parse().map_err(|_| format!("--vary {key}: {n:?} is not a count"))?;
        if n < 2 {
            return Err(format!("--vary {key}: a range needs at least 2 points"));
        }
        if n > MAX_CASES {
            return Err(format!("--vary {key}: {n} points make {n} cases; a sweep runs at most {MAX_CASES} cases"));
        }
        let lo = supervisor::units::parse_secs(lo).map_err(|e| format!("--vary {key}: {e}"))?;
        let hi = supervisor::units::parse_secs(hi).map_err(|e| format!("--vary {key}: {e}"))?;
        let numbers: Vec<f64> = (0..n).map(|i| tidy(lo + (hi - lo) * i as f64 / (n - 1) as f64)).collect();
        let values = numbers.iter().map(|v| format!("{v}")).collect();
        return Ok(Axis { key, values, numbers: Some(numbers) });
    }
    let values: Vec<String> = vals.split(',').map(|v| v.trim().to_string()).filter(|v| !v.is_empty()).collect();
    if values.is_empty() {
        return Err(format!("--vary {key}: no values"));
    }
    let numbers = values.iter().map(|v| supervisor::units::parse_secs(v).ok()).collect::<Option<Vec<f64>>>();
    Ok(Axis { key, values, numbers })
}

/// `v` to 12 significant digits: a range's point as a person writes it
/// (0.0009, not the 0.0009000000000000001 of the arithmetic; the end 0.3 of
/// 0.1..0.3, not 0.30000000000000004), within 5e-13 of it relatively. The
/// case runs with the value results.csv shows.
fn tidy(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// The grid's cases in a fixed order: each case is one value index per
/// axis (a grid checked by [`grid_size`]).
pub fn cases(axes: &[Axis]) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for a in axes {
        out = out.into_iter().flat_map(|c| (0..a.values.len()).map(move |i| [c.clone(), vec![i]].concat())).collect();
    }
    out
}

/// A grid: the scenario text, the overrides every case shares and the axes.
#[derive(Clone, Copy, Debug)]
pub struct Grid<'a> {
    /// Scenario text.
    pub text: &'a str,
    /// Where it came from (for error messages).
    pub source: &'a str,
    /// `--set` overrides of every case.
    pub base: &'a [String],
    /// The varied keys.
    pub axes: &'a [Axis],
}

impl Grid<'_> {
    /// The grid's cases (value indices), in case order.
    pub fn cases(&self) -> Vec<Vec<usize>> {
        cases(self.axes)
    }

    /// The overrides of case `c`.
    pub fn sets(&self, c: &[usize]) -> Vec<String> {
        let mut s = self.base.to_vec();
        s.extend(self.axes.iter().zip(c).map(|(a, &i)| format!("{}={}", a.key, a.values[i])));
        s
    }

    /// The axis values of case `c`.
    pub fn values(&self, c: &[usize]) -> Vec<String> {
        self.axes.iter().zip(c).map(|(a, &i)| a.values[i].clone()).collect()
    }

    /// Loads every case (so a bad one is refused before any runs) and
    /// returns the largest joint count, the joint columns of the table.
    pub fn validate(&self) -> Result<usize, ScenarioError> {
        let mut dof = 0;
        for c in self.cases() {
            dof = dof.max(load(self.source, self.text, &self.sets(&c))?.dof);
        }
        Ok(dof)
    }

    /// The grid as CSV: `case` (0-based, the `--index` of the case) and one
    /// column per axis.
    pub fn list(&self) -> String {
        let mut out = std::iter::once("case").chain(self.axes.iter().map(|a| a.key.as_str())).collect::<Vec<_>>().join(",") + "\n";
        for (i, c) in self.cases().iter().enumerate() {
            out += &(std::iter::once(i.to_string()).chain(self.values(c)).collect::<Vec<_>>().join(",") + "\n");
        }
        out
    }
}

/// The cases of shard `i` of `n` (1-based `i`) of a grid of `total` cases.
pub fn shard(total: usize, (i, n): (usize, usize)) -> Vec<usize> {
    (0..total).filter(|k| k % n == i - 1).collect()
}

/// The run directory of case `index` under `dir` (`--keep-traces`, `--index`).
pub fn case_dir(dir: &Path, index: usize) -> std::path::PathBuf {
    dir.join(format!("case-{index:04}"))
}

/// One case's result.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Index in the full grid.
    pub index: usize,
    /// The axis values.
    pub values: Vec<String>,
    /// ok | aborted | diverged | unstable | error.
    pub status: String,
    /// Why the case is not ok.
    pub reason: Option<String>,
    /// Metrics per joint (empty on error).
    pub metrics: Vec<JointMetrics>,
}

/// Runs the cases `selected` (grid indices) of `grid` with `jobs` threads;
/// with `keep`, each case's run directory (config.toml, trace.csv,
/// summary.json) goes to [`case_dir`]`(keep, index)`. `done` is called as
/// each case finishes (for progress). Validate the grid first
/// ([`Grid::validate`]): a case that does not load is an `error` row.
pub fn run(grid: &Grid, selected: &[usize], jobs: usize, keep: Option<&Path>, done: &(dyn Fn(&CaseResult) + Sync)) -> Vec<CaseResult> {
    let all = grid.cases();
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..jobs.max(1) {
            sc.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&index) = selected.get(j) else { break };
                    let c = &all[index];
                    let (status, reason, metrics) = match run_case(grid, &grid.sets(c), index, keep) {
                        Ok(r) => r,
                        Err(e) => ("error".to_string(), Some(e), Vec::new()),
                    };
                    let r = CaseResult { index, values: grid.values(c), status, reason, metrics };
                    done(&r);
                    results.lock().unwrap().push(r);
                }
            });
        }
    });
    let mut r = results.into_inner().unwrap();
    r.sort_by_key(|c| c.index);
    r
}

type Outcome = (String, Option<String>, Vec<JointMetrics>);

fn run_case(grid: &Grid, sets: &[String], index: usize, keep: Option<&Path>) -> Result<Outcome, String> {
    let loaded = load(grid.source, grid.text, sets).map_err(|e| e.to_string())?;
    let run_id = format!("sweep-case-{index:04}");
    if let Some(dir) = keep {
        let dir = case_dir(dir, index);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let s = supervisor::run::run_in_process(&loaded, &run_id, &dir).map_err(|e| e.to_string())?;
        return Ok((s.status.as_str().to_string(), s.reason, s.metrics));
    }
    let run = supervisor::engine::run_in_process(&loaded, bus::names::run_hash(&run_id), std::io::sink(), false, None)
        .map_err(|e| e.to_string())?;
    Ok((run.outcome.status.as_str().to_string(), run.outcome.reason, run.metrics))
}

const METRICS: [&str; 9] = JointMetrics::NAMES;

fn metric(m: &JointMetrics, k: &str) -> f64 {
    m.get(k).unwrap_or(f64::NAN)
}

/// A results table as written and read back: its header and rows, each
/// row as long as the header.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names: `case`, the varied keys, `status`, the metric columns, `reason`.
    pub head: Vec<String>,
    /// One row per case.
    pub rows: Vec<Vec<String>>,
    /// The line of the file each row starts on (1-based; for messages).
    pub lines: Vec<usize>,
}

/// A malformed results table: where and what.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct TableError {
    /// The line of the file (1-based).
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

impl Table {
    /// The table of `rows`: `dof` joint columns per metric. A metric that
    /// is not a number, and every metric of a case that is not `ok`, is an
    /// empty cell (NaN), never 0; `reason` says why a case is not ok.
    pub fn of(axes: &[Axis], dof: usize, rows: &[CaseResult]) -> Table {
        let mut head: Vec<String> = vec!["case".into()];
        head.extend(axes.iter().map(|a| a.key.clone()));
        head.push("status".into());
        for m in METRICS {
            head.extend((1..=dof).map(|j| format!("{m}{j}")));
        }
        head.push("reason".into());
        let cells = |r: &CaseResult| {
            let mut f: Vec<String> = vec![r.index.to_string()];
            f.extend(r.values.iter().cloned());
            f.push(r.status.clone());
            let ok = r.status == "ok";
            for m in METRICS {
                f.extend((0..dof).map(|j| match r.metrics.get(j).map(|x| metric(x, m)) {
                    Some(v) if ok && !v.is_nan() => format!("{v}"),
                    _ => String::new(),
                }));
            }
            // Commas and quotes are quoted by the writer; a line break would
            // split the row for line-oriented tools.
            f.push(r.reason.as_deref().unwrap_or("").chars().map(|c| if c.is_control() { ' ' } else { c }).collect());
            f
        };
        let rows: Vec<Vec<String>> = rows.iter().map(cells).collect();
        let lines = (2..rows.len() + 2).collect();
        Table { head, rows, lines }
    }

    /// Reads a results table: every row as long as the header, `case` an
    /// index. A field with a comma, a quote or a line break is quoted
    /// (RFC 4180).
    pub fn parse(text: &str) -> Result<Table, TableError> {
        let mut reader = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
        let mut table = Table::default();
        for record in reader.records() {
            let record = record.map_err(|e| TableError { line: e.position().map_or(0, |p| p.line() as usize), message: e.to_string() })?;
            let line = record.position().map_or(0, |p| p.line() as usize);
            let cells: Vec<String> = record.iter().map(String::from).collect();
            if table.head.is_empty() {
                if cells.first().map(String::as_str) != Some("case") || !cells.iter().any(|c| c == "status") {
                    return Err(TableError {
                        line,
                        message: "expected the header of a `cosim sweep` results.csv (case, the varied keys, status, …)".into(),
                    });
                }
                table.head = cells;
                continue;
            }
            if cells.len() != table.head.len() {
                return Err(TableError { line, message: format!("{} field(s), the header has {}", cells.len(), table.head.len()) });
            }
            if cells[0].parse::<usize>().is_err() {
                return Err(TableError { line, message: format!("case {:?} is not a case index (0, 1, 2, …)", cells[0]) });
            }
            table.rows.push(cells);
            table.lines.push(line);
        }
        if table.head.is_empty() {
            return Err(TableError { line: 1, message: "empty: no header".into() });
        }
        Ok(table)
    }

    /// The table as CSV text (fields quoted only where they need it).
    pub fn to_csv(&self) -> String {
        let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
        for r in std::iter::once(&self.head).chain(&self.rows) {
            // Writing to memory cannot fail.
            w.write_record(r).expect("CSV into memory");
        }
        String::from_utf8(w.into_inner().map_err(|e| e.into_error()).expect("CSV into memory")).expect("CSV of UTF-8 fields")
    }

    /// The number of varied keys (the columns between `case` and `status`).
    pub fn n_axes(&self) -> usize {
        self.head.iter().position(|h| h == "status").map_or(0, |s| s - 1)
    }
}

/// One figure per metric: mean over joints against the first numeric axis,
/// one line per combination of the other axes.
pub fn figures(head: &[String], rows: &[Vec<String>], n_axes: usize) -> Vec<(String, String)> {
    let Some(x_axis) = (1..=n_axes).find(|&i| rows.iter().all(|r| r[i].parse::<f64>().is_ok())) else { return Vec::new() };
    let mut out = Vec::new();
    for m in METRICS {
        let cols: Vec<usize> =
            head.iter().enumerate().filter(|(_, h)| h.strip_prefix(m).is_some_and(|r| r.parse::<u32>().is_ok())).map(|(i, _)| i).collect();
        let mut series: Vec<Series> = Vec::new();
        let status = head.iter().position(|h| h == "status").unwrap_or(n_axes + 1);
        let mut omitted = 0;
        for r in rows {
            if r[status] != "ok" {
                omitted += 1;
                continue;
            }
            let label: Vec<&str> = (1..=n_axes).filter(|&i| i != x_axis).map(|i| r[i].as_str()).collect();
            let name = if label.is_empty() { m.to_string() } else { label.join(" ") };
            let vals: Vec<f64> = cols.iter().filter_map(|&c| r.get(c).and_then(|v| v.parse().ok())).collect();
            let y = if vals.is_empty() { f64::NAN } else { vals.iter().sum::<f64>() / vals.len() as f64 };
            let x: f64 = r[x_axis].parse().unwrap();
            match series.iter_mut().find(|s| s.name == name) {
                Some(s) => s.points.push((x, y)),
                None => series.push(Series { name, points: vec![(x, y)], dashed: false }),
            }
        }
        for s in &mut series {
            s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let unit = match m {
            "rmse" | "max_abs_error" => " (rad)",
            "settling_time" => " (s)",
            "chattering_cmd" | "chattering_act" => " (N·m/s)",
            _ => " (N·m)",
        };
        let key = &head[x_axis];
        let x_unit = if ["latency", "jitter", "period", "substep", "duration"].iter().any(|k| key.contains(k)) { " (s)" } else { "" };
        let note = if omitted > 0 { format!(" ({omitted} case(s) not ok omitted)") } else { String::new() };
        let chart = Chart {
            title: format!("{m}, mean over joints{note}"),
            x_label: format!("{key}{x_unit}"),
            y_label: format!("{m}{unit}"),
            series,
            log_y: matches!(m, "rmse" | "max_abs_error" | "chattering_cmd" | "chattering_act"),
            shade: Vec::new(),
        };
        out.push((format!("{m}.svg"), chart.svg(760.0, 420.0)));
    }
    out
}

/// Writes results.csv and the figures into `dir`.
pub fn write(dir: &Path, table: &Table, origin: &Origin) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_string_pretty(origin).expect("an Origin is JSON") + "\n";
    supervisor::run::write_atomic(&dir.join(ORIGIN_FILE), json.as_bytes())?;
    supervisor::run::write_atomic(&dir.join("results.csv"), table.to_csv().as_bytes())?;
    for (name, svg) in figures(&table.head, &table.rows, table.n_axes()) {
        std::fs::write(dir.join(name), svg)?;
    }
    Ok(())
}

/// The file beside each results.csv that says which sweep wrote it.
pub const ORIGIN_FILE: &str = "sweep.json";

/// Which sweep a results table belongs to (`sweep.json` beside it): what
/// `--merge` checks before it joins two tables.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// SHA-256 of the scenario file's text.
    pub scenario_sha256: String,
    /// The `--set` overrides of every case, in order.
    pub set: Vec<String>,
    /// Each varied key with its values, `KEY=V1,V2,…`.
    pub vary: Vec<String>,
    /// Cases in the whole grid.
    pub cases: usize,
    /// The cases this table holds.
    pub selected: Vec<usize>,
}

impl Origin {
    /// The origin of the `selected` cases of `grid`.
    pub fn of(grid: &Grid, selected: &[usize]) -> Origin {
        Origin {
            scenario_sha256: plant::urdf::read::sha256_hex(grid.text),
            set: grid.base.to_vec(),
            vary: grid.axes.iter().map(|a| format!("{}={}", a.key, a.values.join(","))).collect(),
            cases: grid.cases().len(),
            selected: selected.to_vec(),
        }
    }

    /// The first way `self` and `other` are not from one sweep.
    fn differs(&self, other: &Origin) -> Option<String> {
        if self.scenario_sha256 != other.scenario_sha256 {
            return Some(format!("another scenario (sha256 {} against {})", short(&self.scenario_sha256), short(&other.scenario_sha256)));
        }
        if self.set != other.set {
            return Some(format!("other --set overrides ({:?} against {:?})", self.set, other.set));
        }
        if self.vary != other.vary || self.cases != other.cases {
            return Some(format!("another grid ({:?} against {:?})", self.vary, other.vary));
        }
        None
    }
}

fn short(sha: &str) -> &str {
    &sha[..sha.len().min(12)]
}

/// One table given to [`merge`].
pub struct Part {
    /// Its file, for messages.
    pub source: String,
    /// Its CSV text.
    pub text: String,
    /// Its `sweep.json`.
    pub origin: Origin,
}

/// Tables of one sweep merged: the table in case order, its origin, and the
/// grid's cases that no part held.
#[derive(Debug)]
pub struct Merged {
    /// Every case once, in case order.
    pub table: Table,
    /// The merged table's own `sweep.json`.
    pub origin: Origin,
    /// Cases of the grid that no part holds.
    pub missing: Vec<usize>,
}

/// Merges shard or case tables of one sweep into one, in case order. It
/// refuses a part of another sweep (scenario, overrides or grid differ
/// from the first part's), a row of a case its part does not hold, and two
/// copies of a case that differ; equal copies are kept once.
pub fn merge(parts: &[Part]) -> Result<Merged, String> {
    let first = parts.first().ok_or("no tables to merge")?;
    let mut rows: std::collections::BTreeMap<usize, (Vec<String>, &str, usize)> = std::collections::BTreeMap::new();
    let mut head: Option<&Vec<String>> = None;
    let mut tables = Vec::with_capacity(parts.len());
    for part in parts {
        if let Some(why) = part.origin.differs(&first.origin) {
            return Err(format!("{}: from another sweep than {}: {why}", part.source, first.source));
        }
        tables.push(Table::parse(&part.text).map_err(|e| format!("{} {e}", part.source))?);
    }
    for (part, t) in parts.iter().zip(&tables) {
        match head {
            Some(h) if *h != t.head => {
                return Err(format!("{}: its columns differ from those of {}", part.source, first.source));
            }
            _ => head = Some(&t.head),
        }
        for (row, &line) in t.rows.iter().zip(&t.lines) {
            let case: usize = row[0].parse().expect("Table::parse checked the case index");
            if !part.origin.selected.contains(&case) {
                return Err(format!("{} line {line}: case {case} is not one of the cases its {ORIGIN_FILE} holds", part.source));
            }
            match rows.get(&case) {
                Some((seen, _, _)) if seen == row => {}
                Some((_, other, other_line)) => {
                    return Err(format!(
                        "case {case} differs between {other} line {other_line} and {} line {line}: two runs of one case disagree; merge one of them",
                        part.source
                    ));
                }
                None => {
                    rows.insert(case, (row.clone(), &part.source, line));
                }
            }
        }
    }
    let missing: Vec<usize> = (0..first.origin.cases).filter(|c| !rows.contains_key(c)).collect();
    let selected: Vec<usize> = rows.keys().copied().collect();
    let rows: Vec<Vec<String>> = rows.into_values().map(|(r, _, _)| r).collect();
    let table = Table { head: head.cloned().unwrap_or_default(), lines: (2..rows.len() + 2).collect(), rows };
    Ok(Merged { table, origin: Origin { selected, ..first.origin.clone() }, missing })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_in_scientific_notation() {
        let a = parse_axis("controller.kp=1e2..1e3:5").unwrap();
        assert_eq!(a.numbers, Some(vec![100.0, 325.0, 550.0, 775.0, 1000.0]));
        let b = parse_axis("timing.latency=1e-3s,5e-4").unwrap();
        assert_eq!(b.numbers, Some(vec![1e-3, 5e-4]));
    }

    #[test]
    fn a_ranges_points_are_written_as_a_person_would() {
        // Each point independently: i / 10⁴ s, whose shortest form is short.
        let a = parse_axis("timing.latency=0ms..1ms:11").unwrap();
        let expected: Vec<String> = (0..11).map(|i| format!("{}", i as f64 / 1e4)).collect();
        assert_eq!(a.values, expected);
        assert_eq!(a.values[9], "0.0009");
        // The arithmetic's end, 0.1 + 0.2, is 0.30000000000000004.
        assert_eq!(parse_axis("k=0.1..0.3:3").unwrap().values, ["0.1", "0.2", "0.3"]);
        // Twelve significant digits are kept.
        assert_eq!(parse_axis("k=0..1:4").unwrap().values, ["0", "0.333333333333", "0.666666666667", "1"]);
    }

    fn row(index: usize, status: &str, reason: Option<&str>) -> CaseResult {
        CaseResult { index, values: vec!["a,b".into()], status: status.into(), reason: reason.map(String::from), metrics: Vec::new() }
    }

    #[test]
    fn a_reason_with_commas_and_quotes_survives_a_round_trip() {
        let axes = [Axis { key: "controller.kind".into(), values: vec!["a,b".into()], numbers: None }];
        let why = r#"timing.period = -1: must be > 0, got "-1", see docs"#;
        let t = Table::of(&axes, 1, &[row(0, "ok", None), row(1, "error", Some(why))]);
        let text = t.to_csv();
        // Quoted as RFC 4180 has it: the field in quotes, inner quotes doubled.
        assert!(text.contains(r#","timing.period = -1: must be > 0, got ""-1"", see docs""#), "{text}");
        let back = Table::parse(&text).unwrap();
        assert_eq!(back.rows, t.rows);
        assert_eq!(back.rows[1].last().map(String::as_str), Some(why));
        assert_eq!(back.rows[1][1], "a,b");
        assert_eq!(back.lines, [2, 3]);
        // Merged, the row is the same.
        let m = merge(&[part("x/results.csv", &text, &[0, 1])]).unwrap();
        assert_eq!(m.table.to_csv(), text);
    }

    #[test]
    fn a_short_or_edited_table_is_refused_naming_the_line() {
        let good = "case,k,status,rmse1,reason\n0,1,ok,0.5,\n1,2,ok,0.25,\n";
        assert_eq!(Table::parse(good).unwrap().rows.len(), 2);
        let short = "case,k,status,rmse1,reason\n0,1,ok,0.5,\n1,2\n";
        assert_eq!(Table::parse(short).unwrap_err(), TableError { line: 3, message: "2 field(s), the header has 5".into() });
        let edited = "case,k,status,rmse1,reason\nzero,1,ok,0.5,\n";
        assert_eq!(Table::parse(edited).unwrap_err().line, 2);
        let blank = "";
        assert_eq!(Table::parse(blank).unwrap_err().line, 1);
        let e = merge(&[part("a/results.csv", good, &[0, 1]), part("b/results.csv", short, &[0, 1])]).unwrap_err();
        assert_eq!(e, "b/results.csv line 3: 2 field(s), the header has 5");
    }

    /// A part of a 4-case sweep holding `selected`.
    fn part(source: &str, text: &str, selected: &[usize]) -> Part {
        let origin = Origin {
            scenario_sha256: "ab".repeat(32),
            set: vec!["run.duration=1".into()],
            vary: vec!["k=1,2,3,4".into()],
            cases: 4,
            selected: selected.to_vec(),
        };
        Part { source: source.into(), text: text.into(), origin }
    }

    const HEAD: &str = "case,k,status,reason\n";

    #[test]
    fn merge_names_missing_cases_including_the_last_ones() {
        let a = part("a", &format!("{HEAD}0,1,ok,\n"), &[0, 2]);
        let b = part("b", &format!("{HEAD}1,2,ok,\n"), &[1, 3]);
        let m = merge(&[b, a]).unwrap();
        assert_eq!(m.table.rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(), ["0", "1"]);
        assert_eq!(m.missing, [2, 3], "case 3 is past the last case present");
        assert_eq!((m.origin.selected, m.origin.cases), (vec![0, 1], 4));
    }

    #[test]
    fn merge_refuses_another_sweep_a_conflicting_copy_and_a_foreign_row() {
        let a = part("a", &format!("{HEAD}0,1,ok,\n"), &[0]);
        for (field, b) in [
            ("another scenario", Origin { scenario_sha256: "cd".repeat(32), ..a.origin.clone() }),
            ("other --set overrides", Origin { set: vec![], ..a.origin.clone() }),
            ("another grid", Origin { vary: vec!["k=1,2".into()], cases: 2, ..a.origin.clone() }),
        ] {
            let b = Part { source: "b".into(), text: format!("{HEAD}1,2,ok,\n"), origin: Origin { selected: vec![1], ..b } };
            let e = merge(&[part("a", &a.text, &[0]), b]).unwrap_err();
            assert!(e.starts_with("b: from another sweep than a: ") && e.contains(field), "{e}");
        }
        // Two equal copies of case 0 are one; a differing one is refused.
        let same = merge(&[part("a", &a.text, &[0]), part("c", &a.text, &[0])]).unwrap();
        assert_eq!(same.table.rows.len(), 1);
        let e = merge(&[part("a", &a.text, &[0]), part("c", &format!("{HEAD}1,2,ok,\n0,1,diverged,x\n"), &[0, 1])]).unwrap_err();
        assert_eq!(e, "case 0 differs between a line 2 and c line 3: two runs of one case disagree; merge one of them");
        // A row its sweep.json does not hold (a hand edit).
        let e = merge(&[part("a", &format!("{HEAD}0,1,ok,\n2,3,ok,\n"), &[0])]).unwrap_err();
        assert_eq!(e, "a line 3: case 2 is not one of the cases its sweep.json holds");
    }
}
