//! Tools that read or produce many runs: `report.html` and its SVG
//! figures, the MCAP export, parameter sweeps, the reproduction of the five papers and the
//! lockstep bench.

pub mod bench;
pub mod export;
pub mod report;
pub mod reproduce;
pub mod svg;
pub mod sweep;
