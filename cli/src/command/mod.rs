//! One module per verb of `cosim`: its `Args` and its `run`.

pub mod bench;
pub mod check;
pub mod clean;
pub mod completions;
pub mod export;
pub mod export_fmu;
pub mod fault;
pub mod init;
pub mod keys;
pub mod node;
pub mod ps;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod schema;
pub mod sweep;
pub mod watch;
