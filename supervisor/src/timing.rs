//! The timing model's guards: what a scenario's timing costs in exactness.
//!
//! The plant integrates exactly to every sampling and actuation instant,
//! actuator fault onset and end and disturbance step instant
//! (docs/ARCHITECTURE.md, the time model). Some options cannot honour those
//! instants exactly; [`notes`] names each, for `cosim check` and
//! `summary.json`, so that nothing degrades silently.

use serde::{Deserialize, Serialize};

use crate::boundary::{Link, Links};
use crate::faults::Target;
use crate::scenario::{Scenario, TimingSpec};

/// The plant's queue of pending actuations ([`plant::plant::QUEUE`]).
pub const QUEUE: usize = plant::plant::QUEUE;

/// `summary.json`'s `timing`: whether every instant was honoured exactly.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimingReport {
    /// No note below: every sampling and actuation instant is exact.
    pub exact: bool,
    /// What is not exact, and why.
    pub notes: Vec<String>,
}

impl TimingReport {
    /// The report of `s`, run paced in real time or not.
    pub fn of(s: &Scenario, realtime: bool) -> Self {
        let notes = notes(s, realtime);
        TimingReport { exact: notes.is_empty(), notes }
    }
}

/// The links of `s`'s `[timing.link.*]`, seeded by `run.seed`.
pub fn links(t: &TimingSpec, seed: u64) -> Links {
    let l = &t.link;
    Links {
        sensor: Link::new(l.sensor.latency.ns(), l.sensor.jitter.ns(), seed, 1),
        observer: Link::new(l.observer.latency.ns(), l.observer.jitter.ns(), seed, 2),
        controller: Link::new(l.controller.latency.ns(), l.controller.jitter.ns(), seed, 3),
    }
}

/// The longest delay (ns) from a sampling instant to its actuation:
/// `timing.latency`, every link's latency and jitter and the scheduled link
/// faults' latency and jitter.
pub fn max_delay(s: &Scenario) -> i64 {
    let t = &s.timing;
    let links: i64 = t.link.all().iter().map(|(_, l)| l.latency.ns() + l.jitter.ns()).sum();
    let faults: i64 =
        s.fault.iter().filter(|f| f.target == Target::Link).map(|f| f.latency.map_or(0, |l| l.ns()) + f.jitter.map_or(0, |j| j.ns())).sum();
    t.latency.ns() + links + faults
}

/// What of `s`'s timing is not honoured exactly (empty: all of it is).
pub fn notes(s: &Scenario, realtime: bool) -> Vec<String> {
    let t = &s.timing;
    let mut out = Vec::new();
    if t.jitter.0 > 0.0 {
        match s.observer.kind() {
            "pass_through" => {}
            kind => out.push(format!(
                "observer {kind} steps at its own fixed rate (the control period {} s), not at the jittered sampling intervals \
                 (timing.jitter = {} s)",
                t.period.0, t.jitter.0
            )),
        }
        out.push(format!(
            "the controller discretises with the fixed control period {} s, not the jittered sampling intervals (timing.jitter = {} s)",
            t.period.0, t.jitter.0
        ));
    }
    // An actuation carries at most bus::SWITCHES fault instants after its
    // t_actuate; more within one actuation interval are not all honoured.
    let mut edges: Vec<i64> = s
        .fault
        .iter()
        .filter(|f| f.target == Target::Actuator)
        .flat_map(|f| [Some(f.onset()), f.end].into_iter().flatten())
        .map(bus::from_secs)
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let window = t.period.ns() + t.jitter.ns() + max_delay(s);
    if let Some(w) = edges.windows(bus::SWITCHES + 1).find(|w| w[bus::SWITCHES] - w[0] <= window) {
        out.push(format!(
            "more than {} actuator fault onsets and ends within {} s (from {} s): an actuation switches its torque at the first {} \
             only, the rest take effect at the next actuation",
            bus::SWITCHES,
            bus::secs_shown(window),
            bus::secs_shown(w[0]),
            bus::SWITCHES
        ));
    }
    if realtime && (t.jitter.0 > 0.0 || max_delay(s) > 0) {
        out.push(
            "--realtime releases step k at k·period of wall time: the sampling jitter and latencies are virtual instants of the \
             simulation, not wall-clock instants"
                .to_string(),
        );
    }
    out
}
