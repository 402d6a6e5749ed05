//! The supervisor's deterministic engine: scenarios and their validation,
//! the sensor and actuator boundary with its faults, the safety policy, the
//! per-step [`engine::Core`] shared by both engines, the in-process engine,
//! recording, metrics and the run directory.
//!
//! Nothing here opens a transport: the `graph` crate runs the same `Core`
//! as the clock master of a process graph over iceoryx2.

pub mod blowup;
pub mod boundary;
pub mod engine;
pub mod fault_log;
pub mod faults;
pub mod fmu;
pub mod fmu_controller;
pub mod fmu_drive;
pub mod fmu_exchange;
pub mod fmu_plant;
pub mod fmu_vars;
pub mod live;
pub mod network;
pub mod output;
pub mod realtime;
pub mod record;
pub mod run;
pub mod safety;
pub mod scenario;
pub mod source;
pub mod suitability;
pub mod timing;
pub mod units;
pub mod validate;

pub use bus::with_dof;
