//! `cosim sweep`: a grid of in-process runs of one scenario, in parallel
//! over the cores, with a results table (one row per case) and one figure
//! per metric against the first varied parameter, one line per value of the
//! others. `--shard I/N` runs a deterministic slice; `--merge` joins slices.

use std::io::IsTerminal;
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

/// Parses `KEY=a,b,c` or `KEY=lo..hi:n` (ends may carry a time unit).
pub fn parse_axis(s: &str) -> Result<Axis, String> {
    let (key, vals) = s.split_once('=').ok_or_else(|| format!("--vary {s:?}: expected KEY=VALUES"))?;
    let key = key.trim().to_string();
    if let Some((range, n)) = vals.split_once(':').filter(|(r, _)| r.contains("..")) {
        let (lo, hi) = range.split_once("..").unwrap();
        let n: usize = n.trim().parse().map_err(|_| format!("--vary {key}: {n:?} is not a count"))?;
        if n < 2 {
            return Err(format!("--vary {key}: a range needs at least 2 points"));
        }
        let lo = supervisor::units::parse_secs(lo).map_err(|e| format!("--vary {key}: {e}"))?;
        let hi = supervisor::units::parse_secs(hi).map_err(|e| format!("--vary {key}: {e}"))?;
        let numbers: Vec<f64> = (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect();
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

/// The grid's cases in a fixed order: each case is one value index per axis.
pub fn cases(axes: &[Axis]) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for a in axes {
        out = out.into_iter().flat_map(|c| (0..a.values.len()).map(move |i| [c.clone(), vec![i]].concat())).collect();
    }
    out
}

/// One case's result.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Index in the full grid.
    pub index: usize,
    /// The axis values.
    pub values: Vec<String>,
    /// ok | aborted | diverged | error.
    pub status: String,
    /// Metrics per joint (empty on error).
    pub metrics: Vec<JointMetrics>,
}

/// Runs the cases of the grid that fall in shard `shard` = (i, n) (1-based
/// i) with `jobs` threads.
pub fn run(
    text: &str,
    source: &str,
    base: &[String],
    axes: &[Axis],
    jobs: usize,
    shard: (usize, usize),
) -> Result<Vec<CaseResult>, ScenarioError> {
    let all = cases(axes);
    let mine: Vec<(usize, Vec<usize>)> = all.into_iter().enumerate().filter(|(i, _)| i % shard.1 == shard.0 - 1).collect();
    let sets_of = |c: &[usize]| -> Vec<String> {
        let mut s = base.to_vec();
        s.extend(axes.iter().zip(c).map(|(a, &i)| format!("{}={}", a.key, a.values[i])));
        s
    };
    // Validate every case before running any.
    for (_, c) in &mine {
        load(source, text, &sets_of(c))?;
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let tty = std::io::stderr().is_terminal();
    std::thread::scope(|sc| {
        for _ in 0..jobs.max(1) {
            sc.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::SeqCst);
                    let Some((index, c)) = mine.get(j) else { break };
                    let r = run_case(text, source, &sets_of(c));
                    let values = axes.iter().zip(c).map(|(a, &i)| a.values[i].clone()).collect();
                    let (status, metrics) = match r {
                        Ok((s, m)) => (s, m),
                        Err(e) => (format!("error: {e}"), Vec::new()),
                    };
                    results.lock().unwrap().push(CaseResult { index: *index, values, status, metrics });
                    let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if tty {
                        eprint!("\rsweep: {d}/{} cases", mine.len());
                    }
                }
            });
        }
    });
    if tty {
        eprintln!();
    }
    let mut r = results.into_inner().unwrap();
    r.sort_by_key(|c| c.index);
    Ok(r)
}

fn run_case(text: &str, source: &str, sets: &[String]) -> Result<(String, Vec<JointMetrics>), String> {
    let loaded = load(source, text, sets).map_err(|e| e.to_string())?;
    let run = supervisor::engine::run_in_process(&loaded, 1, std::io::sink(), false).map_err(|e| e.to_string())?;
    Ok((run.outcome.status.as_str().to_string(), run.metrics))
}

const METRICS: [&str; 9] = JointMetrics::NAMES;

fn metric(m: &JointMetrics, k: &str) -> f64 {
    m.get(k).unwrap_or(f64::NAN)
}

/// The results table.
pub fn csv(axes: &[Axis], rows: &[CaseResult]) -> String {
    let dof = rows.iter().map(|r| r.metrics.len()).max().unwrap_or(0);
    let mut head: Vec<String> = vec!["case".into()];
    head.extend(axes.iter().map(|a| a.key.clone()));
    head.push("status".into());
    for m in METRICS {
        head.extend((1..=dof).map(|j| format!("{m}{j}")));
    }
    let mut out = head.join(",") + "\n";
    for r in rows {
        let mut f: Vec<String> = vec![r.index.to_string()];
        f.extend(r.values.iter().cloned());
        f.push(r.status.replace(',', ";"));
        for m in METRICS {
            f.extend((0..dof).map(|j| r.metrics.get(j).map_or(String::new(), |x| format!("{}", metric(x, m)))));
        }
        out += &(f.join(",") + "\n");
    }
    out
}

/// Parses a results table back (for `--merge`).
pub fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut l = text.lines();
    let head = l.next().unwrap_or("").split(',').map(String::from).collect();
    (head, l.map(|r| r.split(',').map(String::from).collect()).collect())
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
pub fn write(dir: &Path, table: &str, n_axes: usize) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    supervisor::run::write_atomic(&dir.join("results.csv"), table.as_bytes())?;
    let (head, rows) = parse_csv(table);
    for (name, svg) in figures(&head, &rows, n_axes) {
        std::fs::write(dir.join(name), svg)?;
    }
    Ok(())
}

/// Merges shard tables (same header) into one, in case order.
pub fn merge(tables: &[String]) -> Result<(String, usize), String> {
    let mut head = None;
    let mut rows: Vec<Vec<String>> = Vec::new();
    for t in tables {
        let (h, r) = parse_csv(t);
        match &head {
            None => head = Some(h),
            Some(x) if *x != h => return Err("shard tables have different columns".into()),
            _ => {}
        }
        rows.extend(r);
    }
    let head = head.ok_or("no shard tables")?;
    rows.sort_by_key(|r| r[0].parse::<usize>().unwrap_or(usize::MAX));
    rows.dedup_by(|a, b| a[0] == b[0]);
    let n_axes = head.iter().position(|h| h == "status").unwrap_or(1) - 1;
    let mut out = head.join(",") + "\n";
    for r in rows {
        out += &(r.join(",") + "\n");
    }
    Ok((out, n_axes))
}
