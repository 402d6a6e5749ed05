//! `cosim export`: a run directory in a format robotics tools open.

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
    /// Run directory (trace.csv, summary.json, config.toml).
    dir: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Mcap)]
    format: Format,
    /// Output file [default: RUN_DIR/run.mcap].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `cosim export`.
pub fn run(a: Args) -> ExitCode {
    if !a.dir.join("trace.csv").is_file() {
        return bad(format!("{}: not a run directory (no trace.csv)", a.dir.display()));
    }
    let Format::Mcap = a.format;
    let out = a.out.unwrap_or_else(|| a.dir.join("run.mcap"));
    match analysis::export::mcap(&a.dir, &out) {
        Ok(ex) => {
            let total: u64 = ex.messages.values().sum();
            println!("{}: {total} messages on {} channels", out.display(), ex.messages.len());
            ExitCode::SUCCESS
        }
        Err(e) => failed(e),
    }
}
