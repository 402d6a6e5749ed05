//! What every verb shares: reading a scenario and the exit codes.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use supervisor::scenario::{DEFAULT_SCENARIO, Loaded, ScenarioError, load};

/// Exit code for bad input (scenario, arguments).
pub const BAD_INPUT: u8 = 2;

/// Exit code of a run whose output could not be completely written (a
/// full disk): its trace ends early or its summary went elsewhere.
pub const OUTPUT_FAILED: u8 = 3;

/// Loads `path` (the embedded default when `None`) with `sets` applied.
pub fn read(path: Option<&Path>, sets: &[String]) -> Result<Loaded, ScenarioError> {
    match path {
        None => load("<embedded default>", DEFAULT_SCENARIO, sets),
        Some(p) => {
            let text = read_scenario_file(p).map_err(|e| ScenarioError::whole(&p.display().to_string(), e))?;
            load(&p.display().to_string(), &text, sets)
        }
    }
}

/// Largest scenario file read.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// The text of a scenario file: a regular file of at most
/// [`MAX_SCENARIO_BYTES`] (so `/dev/zero` or a FIFO is refused, not read),
/// read by the same code as a URDF file ([`plant::bounded::read_regular`]).
pub fn read_scenario_file(p: &Path) -> Result<String, String> {
    plant::bounded::read_regular(p, MAX_SCENARIO_BYTES, "a scenario")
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
