//! The process graph of cosim: the distributed supervisor loop
//! ([`distributed`]), starting a graph ([`launch`]), cosim's own nodes
//! ([`nodes`]), the live-command service, telemetry, scheduling and the
//! bench rings. The transport, the node shell and a user's node API are
//! cosim-node's ([`node`]), re-exported here under their old paths
//! ([`transport`], [`futex_event`], [`service`], [`root`], [`discovery`],
//! [`remote`]).

pub mod affinity;
pub mod distributed;
pub mod launch;
pub mod live;
pub mod nodes;
pub mod pacing;
pub mod ring;
pub mod sched;
pub mod telemetry;

pub use node::{discovery, futex_event, remote, root, service, transport};
