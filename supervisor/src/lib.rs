//! The supervisor: scenarios, the clock, the fault and timing boundary,
//! recording, metrics and the `cosim` command line.

pub mod affinity;
pub mod bench;
pub mod boundary;
pub mod distributed;
pub mod engine;
pub mod faults;
pub mod live;
pub mod nodes;
pub mod realtime;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod safety;
pub mod scenario;
pub mod sched;
pub mod svg;
pub mod sweep;
pub mod units;
pub mod validate;
