//! [`NodeError`]: why a node stopped before the end of its run.

use bus::Role;

use crate::transport::RecvError;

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
    /// The scenario sent by the supervisor is not valid (the reason, with
    /// the field and line when known).
    #[error("the scenario from the supervisor: {0}")]
    Scenario(String),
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
    /// A part (plant, observer, law, reference, nominal model) could not
    /// be built from the scenario.
    #[error("{0}")]
    Build(String),
    /// The plant could not step (its FMU failed).
    #[error("the plant {0}")]
    Plant(String),
    /// The law could not compute a command (its FMU failed).
    #[error("the controller {0}")]
    Controller(String),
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
