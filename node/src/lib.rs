//! What a cosim node needs, and nothing of the supervisor: the iceoryx2
//! transport ([`transport`], over the futex wake event of [`futex_event`]
//! and [`service`]), the run's root directory ([`root`]) and registry
//! ([`discovery`]), the [`shell`] every node shares, and a user's node
//! ([`ControllerNode`], [`ObserverNode`], [`run_law`], [`run_observer`],
//! with the [`Law`] and [`Observer`] traits the built-in laws and observers
//! implement). The two-host transport over Zenoh ([`remote`]) is the
//! `remote` feature.
//!
//! A node takes what it needs of the run from the supervisor's CONFIG
//! ([`view::RunView`]): the joint count, the period and step count, where
//! each node runs, the reference and the nominal model. The whole scenario
//! (its faults, safety, recording, …) is the supervisor's (cosim-supervisor).

pub mod discovery;
pub mod error;
pub mod futex_event;
#[cfg(feature = "remote")]
pub mod remote;
pub mod root;
mod sdk;
pub mod service;
pub mod shell;
pub mod transport;
pub mod view;

pub use error::NodeError;
pub use sdk::*;

use std::time::Duration;

/// Wait slice between liveness checks of a node.
pub const SLICE: Duration = Duration::from_millis(100);
/// How long a node waits for its next message before giving up.
pub const FOREVER: Duration = Duration::from_secs(24 * 3600);
/// The environment variable in which a supervisor gives the nodes it
/// starts its pid: a node started by it watches that process.
pub const SUPERVISOR_PID: &str = "COSIM_SUPERVISOR_PID";
