//! `cosim sweep`: a grid of in-process cases, one case of it (for a job
//! array), or the join of case and shard directories.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use analysis::sweep::{self, CaseResult, Grid};

use crate::input::{bad, failed};
use crate::progress::Progress;

/// `cosim sweep` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (not with --merge).
    scenario: Option<PathBuf>,
    /// KEY=a,b,c or KEY=lo..hi:n (repeatable).
    #[arg(long, value_name = "KEY=VALUES")]
    vary: Vec<String>,
    /// Fixed overrides for every case.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Worker threads [default: the CPUs].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: Option<u64>,
    /// Run only the slice I of N of the grid (1-based), e.g. 2/8.
    #[arg(long, value_name = "I/N", value_parser = parse_shard, conflicts_with_all = ["index", "index_env"])]
    shard: Option<(usize, usize)>,
    /// Print the grid (case index and parameters, CSV) and run nothing.
    #[arg(long)]
    list: bool,
    /// Run exactly case N (0-based, as `--list` numbers them) into
    /// OUT/case-NNNN/ (results.csv of one row and the case's run directory).
    #[arg(long, value_name = "N", conflicts_with = "index_env")]
    index: Option<usize>,
    /// As --index, with N read from the environment variable VAR, e.g.
    /// SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "VAR")]
    index_env: Option<String>,
    /// Keep each case's run directory (config.toml, trace.csv,
    /// summary.json) as OUT/case-NNNN/.
    #[arg(long)]
    keep_traces: bool,
    /// Output directory.
    #[arg(long, default_value = "runs/sweep")]
    out: PathBuf,
    /// Write into a non-empty output directory.
    #[arg(long)]
    force: bool,
    /// Join the results.csv of these case or shard directories into --out
    /// (results.csv and figures as one sweep of the whole grid writes).
    #[arg(long, num_args = 1.., value_name = "DIR", conflicts_with_all = ["scenario", "vary", "sets", "shard", "index", "index_env", "list"])]
    merge: Vec<PathBuf>,
    /// With --merge: write the cases found even when some of the grid's
    /// are missing (named in a warning); without it that is refused.
    #[arg(long, requires = "merge")]
    partial: bool,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let parsed = s.split_once('/').and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
    match parsed {
        Some((i, n)) if i >= 1 && i <= n => Ok((i, n)),
        _ => Err("I/N needs whole numbers with 1 ≤ I ≤ N".into()),
    }
}

/// Refuses a non-empty `dir` unless `force`; entries in `allowed` (the
/// directories being merged) do not count.
fn check_out(dir: &Path, force: bool, allowed: &[PathBuf]) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    let allowed: Vec<PathBuf> = allowed.iter().filter_map(|p| std::fs::canonicalize(p).ok()).collect();
    let other = entries.filter_map(Result::ok).find(|e| std::fs::canonicalize(e.path()).map_or(true, |p| !allowed.contains(&p)));
    match other {
        Some(e) if !force => Err(format!(
            "{} is not empty (it holds {}); choose another --out or pass --force to write into it",
            dir.display(),
            e.file_name().to_string_lossy()
        )),
        _ => Ok(()),
    }
}

/// The results.csv files of a `--merge DIR`: its own (a sweep or a
/// `--shard`), else that of each `case-NNNN/` under it (the `--index` cases
/// of an array job, all into one `--out`). A case directory without one is
/// reported in `unfinished`.
fn tables_of(dir: &Path, unfinished: &mut Vec<String>) -> Result<Vec<PathBuf>, String> {
    let own = dir.join("results.csv");
    if own.is_file() {
        return Ok(vec![own]);
    }
    let entries = std::fs::read_dir(dir).map_err(|e| format!("--merge {}: {e}", dir.display()))?;
    let mut cases: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && p.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_prefix("case-")).is_some_and(|i| i.parse::<usize>().is_ok())
        })
        .collect();
    if cases.is_empty() {
        return Err(format!(
            "--merge {}: holds neither results.csv (of a sweep or a --shard) nor case-NNNN/ directories (of --index)",
            dir.display()
        ));
    }
    cases.sort();
    let (found, lacking): (Vec<PathBuf>, Vec<PathBuf>) = cases.into_iter().map(|c| c.join("results.csv")).partition(|f| f.is_file());
    unfinished.extend(lacking.iter().map(|f| f.display().to_string()));
    Ok(found)
}

/// One results.csv with the `sweep.json` beside it.
fn part_of(file: &Path) -> Result<sweep::Part, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let origin_file = file.with_file_name(sweep::ORIGIN_FILE);
    let origin = std::fs::read_to_string(&origin_file).map_err(|e| {
        format!(
            "{}: {e}: cosim sweep writes it beside results.csv, naming the scenario and grid that --merge checks",
            origin_file.display()
        )
    })?;
    let origin = serde_json::from_str(&origin).map_err(|e| format!("{}: {e}", origin_file.display()))?;
    Ok(sweep::Part { source: file.display().to_string(), text, origin })
}

fn merge(dirs: &[PathBuf], out: &Path, force: bool, partial: bool) -> ExitCode {
    let mut unfinished = Vec::new();
    let files: Result<Vec<Vec<PathBuf>>, String> = dirs.iter().map(|d| tables_of(d, &mut unfinished)).collect();
    let files: Vec<PathBuf> = match files {
        Ok(f) => f.into_iter().flatten().collect(),
        Err(e) => return bad(e),
    };
    // Merging into a directory being merged is fine: what it holds is read first.
    let merged: Vec<PathBuf> = dirs.iter().cloned().chain(files.iter().filter_map(|f| f.parent().map(Path::to_path_buf))).collect();
    if let Err(e) = check_out(out, force, &merged) {
        return bad(e);
    }
    let parts: Result<Vec<sweep::Part>, String> = files.iter().map(|f| part_of(f)).collect();
    let m = match parts.and_then(|p| sweep::merge(&p)) {
        Ok(m) => m,
        Err(e) => return bad(e),
    };
    if !m.missing.is_empty() {
        let list: Vec<String> = m.missing.iter().map(usize::to_string).collect();
        let mut why = format!("case(s) {} of the grid's {} are in no merged table", list.join(", "), m.origin.cases);
        if !unfinished.is_empty() {
            why += &format!(" (no results.csv in {}: did they finish?)", unfinished.join(", "));
        }
        if !partial {
            return bad(format!("missing: {why}; pass --partial to merge the others"));
        }
        eprintln!("warning: missing: {why}");
    }
    match sweep::write(out, &m.table, &m.origin) {
        Ok(()) => {
            let note = if m.missing.is_empty() { String::new() } else { format!(" ({} missing, see the warning)", m.missing.len()) };
            println!("merged {} case(s) from {} file(s) into {}{note}", m.table.rows.len(), files.len(), out.join("results.csv").display());
            ExitCode::SUCCESS
        }
        Err(e) => failed(format!("{}: {e}", out.display())),
    }
}

/// The index of `--index` or `--index-env`, checked against the grid size.
fn index_of(a: &Args, total: usize) -> Result<Option<usize>, String> {
    let i = match (&a.index, &a.index_env) {
        (Some(i), _) => *i,
        (None, Some(var)) => {
            let v = std::env::var(var).map_err(|_| format!("--index-env {var}: the variable is not set"))?;
            v.trim().parse().map_err(|_| format!("--index-env {var}: {v:?} is not a case index (0, 1, 2, …)"))?
        }
        (None, None) => return Ok(None),
    };
    if i >= total {
        return Err(format!("case {i} does not exist: the grid has cases 0..={} (cosim sweep … --list)", total - 1));
    }
    Ok(Some(i))
}

/// Runs `cosim sweep`.
pub fn run(a: Args) -> ExitCode {
    if !a.merge.is_empty() {
        return merge(&a.merge, &a.out, a.force, a.partial);
    }
    let Some(path) = &a.scenario else { return bad("cosim sweep needs a SCENARIO (or --merge DIR...)") };
    let axes: Result<Vec<_>, _> = a.vary.iter().map(|v| sweep::parse_axis(v)).collect();
    let axes = match axes {
        Ok(a) if !a.is_empty() => a,
        Ok(_) => return bad("give at least one --vary KEY=VALUES"),
        Err(e) => return bad(e),
    };
    if let Err(e) = sweep::grid_size(&axes) {
        return bad(e);
    }
    let text = match crate::input::read_scenario_file(path) {
        Ok(t) => t,
        Err(e) => return bad(format!("{}: {e}", path.display())),
    };
    let source = path.display().to_string();
    let grid = Grid { text: &text, source: &source, base: &a.sets, axes: &axes };
    let dof = match grid.validate() {
        Ok(d) => d,
        Err(e) => return bad(e),
    };
    if a.list {
        print!("{}", grid.list());
        return ExitCode::SUCCESS;
    }
    let total = grid.cases().len();
    let (selected, out) = match index_of(&a, total) {
        Err(e) => return bad(e),
        Ok(Some(i)) => (vec![i], sweep::case_dir(&a.out, i)),
        Ok(None) => (sweep::shard(total, a.shard.unwrap_or((1, 1))), a.out.clone()),
    };
    let single = selected.len() == 1 && (a.index.is_some() || a.index_env.is_some());
    if let Err(e) = check_out(&out, a.force, &[]) {
        return bad(e);
    }
    if let Err(e) = std::fs::create_dir_all(&out) {
        return failed(format!("{}: {e}", out.display()));
    }
    // An --index case keeps its run directory as OUT/case-N itself.
    let keep = if single { a.out.clone() } else { out.clone() };
    let keep = (a.keep_traces || single).then_some(keep.as_path());
    let jobs = a.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), |j| j as usize);
    let t0 = std::time::Instant::now();
    let progress = Progress::new("sweep", selected.len() as u64, "cases");
    let rows = sweep::run(&grid, &selected, jobs, keep, &|r: &CaseResult| {
        if r.status != "ok" {
            progress.println(&not_ok_line(&grid, r));
        }
        progress.inc(1);
    });
    progress.finish();
    let table = sweep::Table::of(&axes, dof, &rows);
    if let Err(e) = sweep::write(&out, &table, &sweep::Origin::of(&grid, &selected)) {
        return failed(format!("{}: {e}", out.display()));
    }
    let not_ok: Vec<String> = rows.iter().filter(|r| r.status != "ok").map(|r| r.index.to_string()).collect();
    println!(
        "{} case(s) in {:.2} s with {jobs} job(s), {} not ok{}: {}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        not_ok.len(),
        if not_ok.is_empty() { String::new() } else { format!(" (case {})", not_ok.join(", ")) },
        out.join("results.csv").display()
    );
    ExitCode::SUCCESS
}

/// `case 3 (timing.latency=0.002, controller.kind=smc): diverged: …`.
fn not_ok_line(grid: &Grid, r: &CaseResult) -> String {
    let params: Vec<String> = grid.axes.iter().zip(&r.values).map(|(a, v)| format!("{}={v}", a.key)).collect();
    let why = r.reason.as_deref().map_or(String::new(), |w| format!(": {w}"));
    format!("case {} ({}): {}{why}", r.index, params.join(", "), r.status)
}
