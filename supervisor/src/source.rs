//! Reading a scenario file, bounded: what `cosim run`, `cosim check` and
//! Python's `cosim.run` share, so that `/dev/zero`, a FIFO or a huge file
//! is refused at once instead of read.

use std::path::Path;

use crate::scenario::{DEFAULT_SCENARIO, Loaded, ScenarioError, load};

/// Largest scenario file read.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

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

/// The text of a scenario file: a regular file of at most
/// [`MAX_SCENARIO_BYTES`] (so `/dev/zero` or a FIFO is refused, not read),
/// read by the same code as a URDF file ([`plant::bounded::read_regular`]).
pub fn read_scenario_file(p: &Path) -> Result<String, String> {
    plant::bounded::read_regular(p, MAX_SCENARIO_BYTES, "a scenario")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A character device and a directory are refused without reading them.
    #[test]
    fn what_is_not_a_regular_file_is_refused_at_once() {
        for p in ["/dev/zero", "/"] {
            let e = read(Some(Path::new(p)), &[]).err().unwrap_or_else(|| panic!("{p} accepted")).to_string();
            assert!(e.contains(p) && e.contains("not a regular file"), "{e}");
        }
    }
}
