//! What every verb shares: reading a scenario and the exit codes.

use std::path::PathBuf;
use std::process::ExitCode;

use supervisor::scenario::{Loaded, ScenarioError};

/// Exit code for bad input (scenario, arguments).
pub const BAD_INPUT: u8 = 2;

/// Exit code of a run whose output could not be completely written (a
/// full disk): its trace ends early or its summary went elsewhere.
pub const OUTPUT_FAILED: u8 = 3;

/// The bounded scenario reader, shared with Python's `cosim.run`.
pub use supervisor::source::{read, read_scenario_file};

/// Loads an optional path given on the command line.
pub fn read_opt(path: Option<&PathBuf>, sets: &[String]) -> Result<Loaded, ScenarioError> {
    read(path.map(PathBuf::as_path), sets)
}

/// Prints `e` and returns the bad-input exit code.
pub fn bad(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(BAD_INPUT)
}

/// Prints `e` (with its causes) and returns the failure exit code.
pub fn failed(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}
