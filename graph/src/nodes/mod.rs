//! The nodes: `cosim node plant|observer|controller --run ID`, and a
//! user's controller or observer node. Each is a short loop around its
//! library object: join the graph, say hello, take the scenario from the
//! supervisor, then receive, step, publish.
//!
//! - `shell.rs`: what every node shares: membership, control and status,
//!   its step channels;
//! - `builtin.rs`: cosim's own nodes' loops ([`run_node`], [`run_remote_node`]);
//! - `sdk.rs`: a user's node ([`ControllerNode`], [`ObserverNode`],
//!   [`run_law`], [`run_observer`]).

use std::time::Duration;

use crate::transport::RecvError;
use bus::Role;

mod builtin;
mod sdk;
mod shell;

pub use builtin::{run_node, run_remote_node};
pub use sdk::*;

/// Wait slice between liveness checks of a node.
const SLICE: Duration = Duration::from_millis(100);
/// How long a node waits for its next message before giving up.
const FOREVER: Duration = Duration::from_secs(24 * 3600);

/// Why a node stopped before the end of its run.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] RecvError),
    /// A step message did not come as expected.
    #[error("{what}({step}) from the {from}: {source}")]
    Receive {
        /// The message.
        what: &'static str,
        /// The step expected.
        step: u64,
        /// Its sender.
        from: &'static str,
        /// What happened.
        source: RecvError,
    },
    /// The scenario sent by the supervisor is not valid.
    #[error("the scenario from the supervisor: {0}")]
    Scenario(#[from] supervisor::scenario::ScenarioError),
    /// The supervisor speaks another version of the node protocol.
    #[error("the supervisor speaks node protocol version {supervisor}, this node version {node} (docs/protocol.md)")]
    Version {
        /// The supervisor's version.
        supervisor: u32,
        /// This node's version.
        node: u32,
    },
    /// The scenario sent by the supervisor is not UTF-8.
    #[error("the scenario from the supervisor is not UTF-8")]
    NotUtf8,
    /// A part could not be built.
    #[error(transparent)]
    Build(#[from] supervisor::engine::BuildError),
    /// A user's node gave up ([`ControllerNode::fail`], [`ObserverNode::fail`]).
    #[error("{0}")]
    User(String),
    /// Host A of the run is on this machine in the same iceoryx2 root.
    #[error(
        "run {run} already has its graph in this iceoryx2 root ({root}, pid {pid}): a second host on the same machine needs a root \
         of its own; start this host's nodes with COSIM_IOX2_ROOT set to another absolute directory (and give `cosim ps` here the same)"
    )]
    SameRoot {
        /// The run id.
        run: String,
        /// The pid of host A's supervisor (or node) found here.
        pid: i32,
        /// The shared root.
        root: String,
    },
    /// Only the observer and the controller run on another host.
    #[error("the {0} runs beside the supervisor: only the observer and the controller can join from another host")]
    NotRemote(Role),
}
