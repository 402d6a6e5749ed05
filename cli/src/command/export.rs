//! `cosim export`: a run or sweep directory in a format robotics tools open.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;

use crate::input::{bad, failed};

/// Export formats.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    /// MCAP (zstd), JSON-schema channels: opens in Foxglove without plugins.
    Mcap,
}

/// `cosim export` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Run directory (trace.csv, summary.json, config.toml), or sweep
    /// directory (results.csv and the case-NNNN/ run directories that
    /// `cosim sweep --keep-traces` keeps): one file with each case's topics
    /// under /case-NNNN/, the cases' parameters, status and metrics on
    /// /cases and as metadata; a case without a trace is skipped with a
    /// warning.
    dir: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Mcap)]
    format: Format,
    /// Output file [default: DIR/run.mcap, or DIR/sweep.mcap for a sweep];
    /// written to a temporary file beside it and renamed once complete, so
    /// a failed export leaves nothing under this name. One of the files
    /// the export reads is refused.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
}

/// Runs `cosim export`.
pub fn run(a: Args) -> ExitCode {
    let d = a.dir.display();
    if !a.dir.is_dir() {
        return bad(format!("{d}: no such directory (expected a run or sweep directory)"));
    }
    let sweep = !a.dir.join("trace.csv").is_file();
    if sweep && !a.dir.join("results.csv").is_file() {
        return bad(format!(
            "{d}: neither a run directory (no trace.csv, as `cosim run` writes) nor a sweep directory (no results.csv, as `cosim sweep` writes)"
        ));
    }
    let Format::Mcap = a.format;
    let out = a.out.unwrap_or_else(|| a.dir.join(if sweep { "sweep.mcap" } else { "run.mcap" }));
    // symlink_metadata: a link there (even a dangling one) is an existing output.
    if let Ok(m) = std::fs::symlink_metadata(&out) {
        if std::fs::metadata(&out).is_ok_and(|m| m.is_dir()) {
            return bad(format!("--out {}: a directory; name the output file", out.display()));
        }
        if !a.force && !m.is_dir() {
            return bad(format!("--out {}: the file exists; give --force to replace it", out.display()));
        }
    }
    let done = if sweep { analysis::export::sweep_mcap(&a.dir, &out) } else { analysis::export::mcap(&a.dir, &out) };
    match done {
        Ok(ex) => {
            for s in &ex.skipped {
                eprintln!("warning: {s}");
            }
            let total: u64 = ex.messages.values().sum();
            let cases = if sweep {
                format!(
                    " from {} case(s){}",
                    ex.cases,
                    if ex.skipped.is_empty() { String::new() } else { format!(", {} skipped", ex.skipped.len()) }
                )
            } else {
                String::new()
            };
            println!("{}: {total} messages on {} channels{cases}", out.display(), ex.messages.len());
            ExitCode::SUCCESS
        }
        Err(e) if e.is_bad_input() => bad(e),
        Err(e) => failed(e),
    }
}
