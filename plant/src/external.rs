//! The program of a user's node: `kind = "external"` of `[controller]` and
//! `[observer]` (docs/protocol.md, "Node protocol").

use serde::{Deserialize, Serialize};

/// `kind = "external"`: the program cosim starts as the node of a
/// distributed run (the controller or the observer, by the table it is in).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ExternalSpec {
    /// The program and its arguments. A program name without `/` is looked
    /// up on `PATH`; a relative program path, and each argument that names
    /// an existing file or directory there, are taken from the scenario
    /// file's directory.
    pub command: Vec<String>,
}
