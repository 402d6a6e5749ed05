//! `cosim sweep`: a grid of in-process cases, or the join of shards.

use std::path::PathBuf;
use std::process::ExitCode;

use analysis::sweep;

use crate::input::bad;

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
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// Output directory.
    #[arg(long, default_value = "runs/sweep")]
    out: PathBuf,
    /// Join the results.csv of these shard directories into --out.
    #[arg(long, num_args = 1.., value_name = "DIR", conflicts_with_all = ["scenario", "vary", "sets", "shard"])]
    merge: Vec<PathBuf>,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let parsed = s.split_once('/').and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
    match parsed {
        Some((i, n)) if i >= 1 && i <= n => Ok((i, n)),
        _ => Err("I/N needs whole numbers with 1 ≤ I ≤ N".into()),
    }
}

fn merge(dirs: &[PathBuf], out: &std::path::Path) -> ExitCode {
    let tables: Result<Vec<String>, String> =
        dirs.iter().map(|d| std::fs::read_to_string(d.join("results.csv")).map_err(|e| format!("{}: {e}", d.display()))).collect();
    match tables.and_then(|t| sweep::merge(&t)) {
        Ok((table, n)) => match sweep::write(out, &table, n) {
            Ok(()) => {
                println!("merged {} shard(s) into {}", dirs.len(), out.join("results.csv").display());
                ExitCode::SUCCESS
            }
            Err(e) => bad(e),
        },
        Err(e) => bad(e),
    }
}

/// Runs `cosim sweep`.
pub fn run(a: Args) -> ExitCode {
    if !a.merge.is_empty() {
        return merge(&a.merge, &a.out);
    }
    let Some(path) = a.scenario else { return bad("cosim sweep needs a SCENARIO (or --merge DIR...)") };
    let axes: Result<Vec<_>, _> = a.vary.iter().map(|v| sweep::parse_axis(v)).collect();
    let axes = match axes {
        Ok(a) if !a.is_empty() => a,
        Ok(_) => return bad("give at least one --vary KEY=VALUES"),
        Err(e) => return bad(e),
    };
    let text = match crate::input::read_scenario_file(&path) {
        Ok(t) => t,
        Err(e) => return bad(format!("{}: {e}", path.display())),
    };
    let jobs = a.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), |j| j as usize);
    let t0 = std::time::Instant::now();
    match sweep::run(&text, &path.display().to_string(), &a.sets, &axes, jobs, a.shard.unwrap_or((1, 1))) {
        Ok(rows) => {
            let table = sweep::csv(&axes, &rows);
            if let Err(e) = sweep::write(&a.out, &table, axes.len()) {
                return bad(e);
            }
            let not_ok = rows.iter().filter(|r| r.status != "ok").count();
            println!(
                "{} case(s) in {:.2} s with {jobs} job(s) ({not_ok} not ok): {}",
                rows.len(),
                t0.elapsed().as_secs_f64(),
                a.out.join("results.csv").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => bad(e),
    }
}
