//! `[placement]` of a scenario: which host each node runs on. The
//! supervisor reads it to start or await each node; a node reads it to
//! open the step channels of its host.

use serde::{Deserialize, Serialize};

use crate::Role;

/// `[placement]`: where the observer and the controller run. The plant
/// always runs beside the supervisor (host A, the drive electronics); a
/// remote node joins from another host with `cosim node ROLE --connect`
/// (docs/ARCHITECTURE.md, "Two hosts").
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    /// Host of the velocity observer.
    #[serde(default)]
    pub observer: Host,
    /// Host of the controller.
    #[serde(default)]
    pub controller: Host,
    /// Host A's keys for the link to the other host: a directory that
    /// `cosim keys` made, relative to the scenario file (what `cosim run
    /// --tls-dir` gives; the flag wins, and `--insecure` sets it aside).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tls: Option<std::path::PathBuf>,
}

/// Which host a node runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Host {
    /// Beside the supervisor, in its shared memory (spawned by `cosim run`).
    #[default]
    Local,
    /// On another host, joined over Zenoh (`cosim run --listen`).
    Remote,
}

impl PlacementSpec {
    /// True when every node runs beside the supervisor.
    pub fn all_local(&self) -> bool {
        self.observer == Host::Local && self.controller == Host::Local
    }

    /// True when nothing is set: the table is left out of a written scenario.
    pub fn is_default(&self) -> bool {
        *self == PlacementSpec::default()
    }

    /// True when `role` is placed on another host.
    pub fn remote(&self, role: Role) -> bool {
        match role {
            Role::Observer => self.observer == Host::Remote,
            Role::Controller => self.controller == Host::Remote,
            Role::Plant | Role::Supervisor => false,
        }
    }
}
