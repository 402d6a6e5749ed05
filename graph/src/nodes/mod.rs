//! The nodes: `cosim node plant|observer|controller --run ID`, and a
//! user's controller or observer node. Each is a short loop around its
//! library object: join the graph, say hello, take the scenario from the
//! supervisor, then receive, step, publish.
//!
//! - `builtin.rs`: cosim's own nodes' loops ([`run_node`], [`run_remote_node`]),
//!   in the node shell of cosim-node ([`node::shell`]);
//! - a user's node ([`ControllerNode`], [`ObserverNode`], [`run_law`],
//!   [`run_observer`]) is cosim-node's, re-exported here.

mod builtin;

pub use builtin::{run_node, run_remote_node};
pub use node::{
    ControllerError, ControllerNode, JoinedRun, Law, LawBuilder, ModelTerms, NodeError, Observer, ObserverBuilder, ObserverError,
    ObserverNode, ObserverStep, Output, RefPoint, Step, UserNodeError, Vector, run_law, run_observer,
};
