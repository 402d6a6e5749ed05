//! What a paced run records: the overrun policy, the hops measured and
//! the real-time section of summary.json. The pacer that releases the
//! steps and takes the stamps (an OS clock and sleep) is the graph's
//! (`graph::pacing`).

use serde::Serialize;

/// What to do when a step ends after its period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Overrun {
    /// Run the late steps back to back until the schedule is met again.
    CatchUp,
    /// Drop the missed release instants: the next step starts at the next
    /// period boundary after now.
    Skip,
}

/// Hops measured each step.
/// The first is the supervisor's wake-up lateness after the release (the
/// sensor sample is already waiting); the last is the input–output latency.
pub const HOPS: [&str; 5] =
    ["release_to_sensor_read", "measurement_to_estimate", "estimate_to_command", "command_to_supervisor", "release_to_actuation"];

/// One hop's latency percentiles (µs).
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct HopStats {
    /// Which hop.
    pub hop: String,
    /// Median.
    pub p50_us: u32,
    /// 90th percentile.
    pub p90_us: u32,
    /// 99th percentile.
    pub p99_us: u32,
    /// 99.9th percentile.
    pub p999_us: u32,
    /// Maximum.
    pub max_us: u32,
}

/// The real-time section of summary.json.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct RealtimeReport {
    /// Control period (s).
    pub period_s: f64,
    /// Steps measured.
    pub steps: u64,
    /// Wall time of the paced loop (s), pauses included.
    pub wall_s: f64,
    /// Wall time spent paused by live `--pause` commands (s): the real-time
    /// base moved on by it, and it is in no latency, miss or histogram.
    #[serde(default)]
    pub paused_s: f64,
    /// Pauses held.
    #[serde(default)]
    pub pauses: u64,
    /// Steps whose actuation left after the end of their period.
    pub deadline_misses: u64,
    /// Of those, the steps whose network time (round trip to the remote
    /// observer and controller minus their own part) exceeded the period:
    /// misses caused by the network (0 on one host).
    #[serde(default)]
    pub misses_network: u64,
    /// The other misses (`deadline_misses − misses_network`).
    #[serde(default)]
    pub misses_other: u64,
    /// Release instants dropped by the `skip` policy.
    pub skipped_releases: u64,
    /// Overrun policy.
    pub overrun: Overrun,
    /// Per-hop and end-to-end (release → actuation) latencies.
    pub latency: Vec<HopStats>,
    /// End-to-end latency histogram: (bucket upper bound µs, count), log2 buckets.
    pub end_to_end_histogram_us: Vec<(u32, u64)>,
}
