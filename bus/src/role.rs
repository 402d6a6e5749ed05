//! The processes of a graph.

/// A process of the graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The clock master, interposed on sensors and actuation.
    Supervisor,
    /// The plant node.
    Plant,
    /// The observer node.
    Observer,
    /// The controller node.
    Controller,
}

impl Role {
    /// Every node role (not the supervisor).
    pub const NODES: [Role; 3] = [Role::Plant, Role::Observer, Role::Controller];

    /// The role's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Supervisor => "supervisor",
            Role::Plant => "plant",
            Role::Observer => "observer",
            Role::Controller => "controller",
        }
    }

    /// Role index for status messages.
    pub fn index(self) -> u32 {
        self as u32
    }

    /// The role with index `i`.
    pub fn from_index(i: u32) -> Option<Role> {
        [Role::Supervisor, Role::Plant, Role::Observer, Role::Controller].get(i as usize).copied()
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
