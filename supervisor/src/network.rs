//! Network timing of a graph whose observer or controller (or both) run on another
//! host: each step's round trip, measured on the supervisor's clock, and
//! the part of it spent on the remote host, measured on that host's clock.

use serde::{Deserialize, Serialize};

/// Percentiles of one timing (µs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    /// Median.
    pub p50_us: f64,
    /// 90th percentile.
    pub p90_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Maximum.
    pub max_us: f64,
}

impl Percentiles {
    /// The percentiles of `ns` (nanoseconds; sorted in place), nearest rank.
    pub fn of(ns: &mut [u64]) -> Self {
        ns.sort_unstable();
        let q = |p: f64| if ns.is_empty() { 0.0 } else { ns[((ns.len() - 1) as f64 * p).round() as usize] as f64 * 1e-3 };
        Percentiles { p50_us: q(0.5), p90_us: q(0.9), p99_us: q(0.99), max_us: q(1.0) }
    }
}

/// `summary.json` `network`: the steps that crossed to the remote host.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NetworkReport {
    /// The Zenoh endpoint the supervisor listened on.
    pub endpoint: String,
    /// The remote host as its nodes named it.
    pub host: String,
    /// Steps measured.
    pub steps: u64,
    /// The step's crossing out → its answer back, on host A's clock.
    pub round_trip: Percentiles,
    /// The part host B held the step, on its clock (its nodes' work): from
    /// the estimate being there for its controller to the command, or for
    /// a lone remote observer from the measurement's arrival to the estimate.
    pub remote: Percentiles,
    /// `round_trip − remote`: both network hops with Zenoh on each side.
    pub network: Percentiles,
    /// The side file with one row per step (`network.csv`).
    pub file: String,
}

/// One step's timing: round trip and remote part (ns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTiming {
    /// Step k.
    pub k: u64,
    /// Crossing out → answer received, host A's clock.
    pub round_trip: u64,
    /// Host B's part, its clock ([`NetworkReport::remote`]).
    pub remote: u64,
}

impl StepTiming {
    /// The network part: round trip minus the remote part (ns).
    pub fn network(&self) -> u64 {
        self.round_trip.saturating_sub(self.remote)
    }
}

impl NetworkReport {
    /// The report of `rows`, written to `dir/network.csv` (`k,round_trip_ns,remote_ns`).
    pub fn write(dir: &std::path::Path, endpoint: &str, host: &str, rows: &[StepTiming]) -> std::io::Result<Self> {
        use std::fmt::Write as _;
        let mut text = String::with_capacity(32 * rows.len() + 32);
        text.push_str("k,round_trip_ns,remote_ns\n");
        for r in rows {
            let _ = writeln!(text, "{},{},{}", r.k, r.round_trip, r.remote);
        }
        crate::run::write_atomic(&dir.join("network.csv"), text.as_bytes())?;
        let mut rt: Vec<u64> = rows.iter().map(|r| r.round_trip).collect();
        let mut remote: Vec<u64> = rows.iter().map(|r| r.remote).collect();
        let mut net: Vec<u64> = rows.iter().map(StepTiming::network).collect();
        Ok(NetworkReport {
            endpoint: endpoint.into(),
            host: host.into(),
            steps: rows.len() as u64,
            round_trip: Percentiles::of(&mut rt),
            remote: Percentiles::of(&mut remote),
            network: Percentiles::of(&mut net),
            file: "network.csv".into(),
        })
    }
}
