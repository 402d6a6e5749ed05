//! `cosim check`: validate a scenario without running it.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::input::{bad, read};

/// `cosim check` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Override a scenario key, as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// Runs `cosim check`.
pub fn run(a: Args) -> ExitCode {
    match read(Some(&a.scenario), &a.sets) {
        Ok(l) => {
            println!(
                "{}: ok ({} joints, {} with {}, {} steps)",
                a.scenario.display(),
                l.dof,
                l.scenario.controller.kind(),
                l.scenario.observer.kind(),
                supervisor::engine::step_count(&l.scenario) + 1
            );
            for line in l.urdf.iter().flat_map(|u| u.lines()) {
                println!("  {line}");
            }
            for note in supervisor::timing::notes(&l.scenario, false) {
                println!("  timing not exact: {note}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => bad(e),
    }
}
