//! `cosim bench`: the lockstep step against the in-process step and rings.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::input::{bad, failed, read_opt};

/// `cosim bench` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario [default: the embedded default].
    scenario: Option<PathBuf>,
    /// Steps (ring cycles) per repetition.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// Interleaved repetitions.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
    reps: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `cosim bench`.
pub fn run(a: Args) -> ExitCode {
    let loaded = match read_opt(a.scenario.as_ref(), &[]) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    let bar = crate::progress::Progress::new("bench", 0, "runs");
    let result = analysis::bench::bench(&loaded, a.steps, a.reps as usize, &|at| {
        bar.set(at.done as u64, at.total as u64);
        bar.message(&format!("rep {}/{}: {}", at.rep, a.reps, at.row));
    });
    bar.finish();
    match result {
        Ok(r) => {
            if a.json {
                println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
            } else {
                analysis::bench::print(&r);
            }
            ExitCode::SUCCESS
        }
        Err(e) => failed(format!("{e:#}")),
    }
}
