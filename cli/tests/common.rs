//! What every file of cli/tests uses: the binary under test, a scratch
//! directory and a process's whole output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "../../tests/cargo_env.rs"]
mod cargo_env;
pub use cargo_env::outside_cargo_test;

/// The `cosim` binary this package builds.
pub fn cosim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
}

/// An empty scratch directory `<file>-<name>` under the target's tmp
/// directory, where `<file>` is the calling test file's name (so that two
/// files' tests of the same name do not share one).
#[track_caller]
pub fn tmp(name: &str) -> PathBuf {
    let file = Path::new(std::panic::Location::caller().file()).file_stem().unwrap().to_string_lossy().into_owned();
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{file}-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A process's standard output, then its standard error.
pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}
