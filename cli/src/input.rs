//! What every verb shares: reading a scenario and the exit codes.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use supervisor::scenario::{DEFAULT_SCENARIO, Loaded, ScenarioError, load};

/// Exit code for bad input (scenario, arguments).
pub const BAD_INPUT: u8 = 2;

/// Loads `path` (the embedded default when `None`) with `sets` applied.
pub fn read(path: Option<&Path>, sets: &[String]) -> Result<Loaded, ScenarioError> {
    match path {
        None => load("<embedded default>", DEFAULT_SCENARIO, sets),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| ScenarioError::whole(&p.display().to_string(), format!("cannot read: {e}")))?;
            load(&p.display().to_string(), &text, sets)
        }
    }
}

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
