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

/// Sub-buckets per power of two of a [`Histogram`]: 2^10, so a bucket is
/// at most 1/1024 of its values wide.
const SUB_BITS: u32 = 10;
/// Values from 2^40 ns (18 min) on share the last bucket.
const TOP_BITS: u32 = 40;
const BUCKETS: usize = ((TOP_BITS - SUB_BITS + 1) << SUB_BITS) as usize;

/// Counts of nanosecond values in constant memory: exact below 1024 ns,
/// then 1024 buckets per power of two, so a percentile read from it is
/// within 0.05 % of the value of that rank (the bucket's middle); the
/// maximum is kept exactly.
#[derive(Clone, Debug)]
pub struct Histogram {
    counts: Vec<u32>,
    n: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram { counts: vec![0; BUCKETS], n: 0, max: 0 }
    }
}

impl Histogram {
    fn bucket(v: u64) -> usize {
        let v = v.min((1 << TOP_BITS) - 1);
        if v < 1 << SUB_BITS {
            return v as usize;
        }
        let e = 63 - v.leading_zeros() - SUB_BITS;
        ((e as usize) << SUB_BITS) + (v >> e) as usize
    }

    /// The middle of bucket `i` (its value, below 1024 ns).
    fn middle(i: usize) -> f64 {
        if i < 1 << SUB_BITS {
            return i as f64;
        }
        let e = (i >> SUB_BITS) - 1;
        let low = ((i - (e << SUB_BITS)) as u64) << e;
        low as f64 + ((1u64 << e) - 1) as f64 / 2.0
    }

    /// Counts `v` (ns).
    pub fn add(&mut self, v: u64) {
        let b = &mut self.counts[Self::bucket(v)];
        *b = b.saturating_add(1);
        self.n += 1;
        self.max = self.max.max(v);
    }

    /// The nearest-rank percentiles, as [`Percentiles::of`] gives them of
    /// the values themselves (to 0.05 %; the maximum exact).
    pub fn percentiles(&self) -> Percentiles {
        let q = |p: f64| {
            if self.n == 0 {
                return 0.0;
            }
            let rank = ((self.n - 1) as f64 * p).round() as u64;
            let mut below = 0u64;
            for (i, &c) in self.counts.iter().enumerate() {
                below += u64::from(c);
                if below > rank {
                    return (Self::middle(i) * 1e-3).min(self.max as f64 * 1e-3);
                }
            }
            self.max as f64 * 1e-3
        };
        Percentiles { p50_us: q(0.5), p90_us: q(0.9), p99_us: q(0.99), max_us: self.max as f64 * 1e-3 }
    }
}

/// `network.csv` written as the run goes (one row per step, flushed as the
/// trace is), with the percentiles' histograms: constant memory, and a
/// killed supervisor leaves the rows written so far.
pub struct NetworkLog {
    file: std::io::BufWriter<std::fs::File>,
    /// The first write error, reported by [`NetworkLog::finish`].
    failed: Option<std::io::Error>,
    round_trip: Histogram,
    remote: Histogram,
    network: Histogram,
}

impl NetworkLog {
    /// Creates `dir/network.csv` with its header.
    pub fn create(dir: &std::path::Path) -> std::io::Result<Self> {
        use std::io::Write as _;
        let mut file = std::io::BufWriter::new(std::fs::File::create(dir.join("network.csv"))?);
        file.write_all(b"k,round_trip_ns,remote_ns\n")?;
        Ok(NetworkLog { file, failed: None, round_trip: Histogram::default(), remote: Histogram::default(), network: Histogram::default() })
    }

    /// Writes step `t`'s row and counts it (no allocation).
    pub fn record(&mut self, t: StepTiming) {
        use std::io::Write as _;
        if self.failed.is_none()
            && let Err(e) = writeln!(self.file, "{},{},{}", t.k, t.round_trip, t.remote)
        {
            self.failed = Some(e);
        }
        self.round_trip.add(t.round_trip);
        self.remote.add(t.remote);
        self.network.add(t.network());
    }

    /// Flushes the file; the report of every step recorded, with the sends
    /// that peers held up.
    pub fn finish(mut self, endpoint: &str, transport: &str, host: &str, stalls: Vec<Stall>) -> std::io::Result<NetworkReport> {
        use std::io::Write as _;
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        self.file.flush()?;
        Ok(NetworkReport {
            endpoint: endpoint.into(),
            transport: transport.into(),
            host: host.into(),
            steps: self.round_trip.n,
            round_trip: self.round_trip.percentiles(),
            remote: self.remote.percentiles(),
            network: self.network.percentiles(),
            file: "network.csv".into(),
            stalls,
        })
    }
}

/// `summary.json` `network`: the steps that crossed to the remote host.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NetworkReport {
    /// The Zenoh endpoint the supervisor listened on.
    pub endpoint: String,
    /// How the link was secured: `"tls"` (mutual TLS over QUIC) or
    /// `"insecure"` (plain TCP, `--insecure`).
    #[serde(default)]
    pub transport: String,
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
    /// Steps whose input a peer held up (it stopped reading), none in a
    /// healthy run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stalls: Vec<Stall>,
}

/// `summary.json` `network.stalls`: a step whose input to host B was held
/// up, and who held it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stall {
    /// The step.
    pub step: u64,
    /// How long sending its input took (ms).
    pub held_ms: f64,
    /// The peers whose link host A closed meanwhile: the name in each one's
    /// certificate, its address and Zenoh id.
    pub peers: Vec<String>,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The histogram's percentiles against the exact ones of the same
    /// values: log-normal-ish round trips from 200 ns to 20 ms, and 0.
    #[test]
    fn histogram_percentiles_are_the_exact_ones_to_half_a_permille() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut values = vec![0u64, 1, 1023, 1024, 1025];
        for _ in 0..100_000 {
            // xorshift64*: a fixed, independent stream of draws.
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            let u = (x.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
            values.push((200.0 * 1e5f64.powf(u * u)) as u64);
        }
        let mut h = Histogram::default();
        for &v in &values {
            h.add(v);
        }
        let exact = Percentiles::of(&mut values.clone());
        let got = h.percentiles();
        for (name, e, g) in [("p50", exact.p50_us, got.p50_us), ("p90", exact.p90_us, got.p90_us), ("p99", exact.p99_us, got.p99_us)] {
            assert!((g - e).abs() <= 5e-4 * e, "{name}: {g} µs from the histogram, {e} µs exact");
        }
        assert_eq!(got.max_us, exact.max_us);
        // Below 1024 ns a bucket is one value: exact.
        let mut small = Histogram::default();
        for v in [3u64, 5, 7, 1000] {
            small.add(v);
        }
        assert_eq!(small.percentiles(), Percentiles::of(&mut [3, 5, 7, 1000]));
    }
}
