//! `cosim report`: report.html of a run, or a comparison of several.

use std::path::PathBuf;
use std::process::ExitCode;

use analysis::report::{RunData, comparison, single};

use crate::input::{bad, failed};

/// `cosim report` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Run directories.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output file for a comparison [default: comparison.html].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `cosim report`.
pub fn run(a: Args) -> ExitCode {
    let runs: Result<Vec<_>, _> = a.dirs.iter().map(|d| RunData::read(d).map_err(|e| format!("{}: {e}", d.display()))).collect();
    let runs = match runs {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    let (path, html) = if let [run] = runs.as_slice() {
        (a.dirs[0].join("report.html"), single(run))
    } else {
        let refs: Vec<&RunData> = runs.iter().collect();
        (a.out.unwrap_or_else(|| PathBuf::from("comparison.html")), comparison("cosim comparison", &refs, ""))
    };
    match supervisor::run::write_atomic(&path, html.as_bytes()) {
        Ok(()) => {
            println!("{}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => failed(format!("{}: {e}", path.display())),
    }
}
