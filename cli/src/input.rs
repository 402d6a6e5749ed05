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

/// How to call this `cosim` again from the current directory, for the
/// commands a message suggests: `cosim` when that is what `PATH` finds,
/// else this executable's path (relative to the current directory when it
/// is under it, as `target/release/cosim` after the README's first command).
pub fn invocation() -> String {
    let canonical = |p: &std::path::Path| p.canonicalize().ok();
    let me = std::env::current_exe().ok();
    let on_path = std::env::var_os("PATH")
        .and_then(|paths| std::env::split_paths(&paths).map(|d| d.join("cosim")).find(|p| p.is_file()))
        .and_then(|p| canonical(&p));
    match me {
        Some(me) if on_path.is_none() || on_path != canonical(&me) => {
            let cwd = std::env::current_dir().ok().and_then(|d| canonical(&d));
            cwd.and_then(|d| me.strip_prefix(d).ok().map(|r| r.display().to_string())).unwrap_or_else(|| me.display().to_string())
        }
        _ => "cosim".into(),
    }
}
