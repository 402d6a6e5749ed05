//! Real-time pacing of the lockstep graph: step k is released at the
//! absolute monotonic deadline t0 + kT (`clock_nanosleep`, no timer
//! slack); per-hop and end-to-end latencies come from the messages' send
//! stamps. Storage is preallocated before the loop; statistics
//! ([`RealtimeReport`], the supervisor's record of the run) are computed
//! after it.

use supervisor::realtime::{HOPS, HopStats, Overrun, RealtimeReport};

/// The pacer and its recordings.
pub struct Pacer {
    period_ns: u64,
    t0: u64,
    next: u64,
    policy: Overrun,
    samples: [Vec<u32>; 5],
    cap: usize,
    /// Steps whose actuation left after the end of their period.
    pub misses: u64,
    /// Of those, the steps whose network part alone exceeded the period.
    pub misses_network: u64,
    skipped: u64,
    paused_ns: u64,
    pauses: u64,
}

/// Sleeps until the absolute monotonic instant `ns`.
fn sleep_until(ns: u64) {
    let ts = libc::timespec { tv_sec: (ns / 1_000_000_000) as libc::time_t, tv_nsec: (ns % 1_000_000_000) as libc::c_long };
    // SAFETY: clock_nanosleep with a valid timespec; EINTR just returns early.
    unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
}

impl Pacer {
    /// A pacer at control period `period_ns` for up to `steps` steps.
    pub fn new(period_ns: u64, steps: u64, policy: Overrun) -> Self {
        // Absolute deadlines should wake on time: no timer slack (default 50 µs).
        // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument.
        unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
        let cap = (steps as usize + 1).min(4_000_000);
        let t0 = bus::monotonic_ns() + 2_000_000;
        Pacer {
            period_ns,
            t0,
            next: t0,
            policy,
            samples: std::array::from_fn(|_| Vec::with_capacity(cap)),
            cap,
            misses: 0,
            misses_network: 0,
            skipped: 0,
            paused_ns: 0,
            pauses: 0,
        }
    }

    /// Waits for the release of the next step; returns the release instant.
    pub fn release(&mut self) -> u64 {
        let now = bus::monotonic_ns();
        if now < self.next {
            sleep_until(self.next);
        } else if self.policy == Overrun::Skip && now > self.next + self.period_ns {
            let behind = (now - self.next) / self.period_ns;
            self.skipped += behind;
            self.next += behind * self.period_ns;
        }
        let r = self.next;
        self.next += self.period_ns;
        r
    }

    /// Shifts the real-time base by a pause of `ns` (a live `--pause` held
    /// between two steps): the next release comes `ns` later, so the steps
    /// after a resume are not late and the pause is neither latency nor a
    /// deadline miss. Reported apart as `paused_s`.
    pub fn shift(&mut self, ns: u64) {
        self.next += ns;
        self.paused_ns += ns;
        self.pauses += 1;
    }

    /// Records one step: the stamps (ns) of Sensors (sent), its receipt,
    /// Measurement (sent), Estimate (sent), Command (sent), its receipt and
    /// Actuation (sent); `release` from [`Pacer::release`]; `network`: the
    /// time the step spent crossing to another host and back (0 on one host).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        release: u64,
        sensors: u64,
        got_sensors: u64,
        meas: u64,
        est: u64,
        cmd: u64,
        got_cmd: u64,
        act: u64,
        network: u64,
    ) {
        if act > release + self.period_ns {
            self.misses += 1;
            // The network alone took the whole budget: the step could not make it.
            if network > self.period_ns {
                self.misses_network += 1;
            }
        }
        if self.samples[0].len() >= self.cap {
            return;
        }
        let us = |a: u64, b: u64| (b.saturating_sub(a) / 1000).min(u32::MAX as u64) as u32;
        let v = [us(sensors, got_sensors), us(meas, est), us(est, cmd), us(cmd, got_cmd), us(release, act)];
        for (s, x) in self.samples.iter_mut().zip(v) {
            s.push(x);
        }
    }

    /// The statistics.
    pub fn finish(mut self) -> RealtimeReport {
        let wall = bus::monotonic_ns().saturating_sub(self.t0) as f64 * 1e-9;
        let paused_s = self.paused_ns as f64 * 1e-9;
        let stats: Vec<HopStats> = self
            .samples
            .iter_mut()
            .zip(HOPS)
            .map(|(s, name)| {
                s.sort_unstable();
                let q = |p: f64| if s.is_empty() { 0 } else { s[((s.len() - 1) as f64 * p).round() as usize] };
                HopStats {
                    hop: name.into(),
                    p50_us: q(0.5),
                    p90_us: q(0.9),
                    p99_us: q(0.99),
                    p999_us: q(0.999),
                    max_us: s.last().copied().unwrap_or(0),
                }
            })
            .collect();
        let e2e = &self.samples[4];
        let mut hist = Vec::new();
        let mut upper = 1u32;
        let mut i = 0;
        while i < e2e.len() {
            let n = e2e[i..].iter().take_while(|v| **v < upper).count();
            hist.push((upper, n as u64));
            i += n;
            upper = upper.saturating_mul(2);
        }
        RealtimeReport {
            period_s: self.period_ns as f64 * 1e-9,
            steps: e2e.len() as u64,
            wall_s: wall,
            paused_s,
            pauses: self.pauses,
            deadline_misses: self.misses,
            misses_network: self.misses_network,
            misses_other: self.misses - self.misses_network,
            skipped_releases: self.skipped,
            overrun: self.policy,
            latency: stats,
            end_to_end_histogram_us: hist,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_miss_is_the_networks_only_when_the_network_alone_took_more_than_the_period() {
        let mut p = Pacer::new(1_000_000, 8, Overrun::CatchUp);
        let r = 10_000_000;
        // (actuation after release, network part) in ns.
        let steps = [(900_000, 600_000), (1_200_000, 1_100_000), (1_200_000, 300_000), (2_500_000, 1_000_000), (1_000_000, 0)];
        for (act, net) in steps {
            p.record(r, r, r, r, r, r, r, r + act, net);
        }
        // Misses: 1.2 ms (network 1.1 ms), 1.2 ms (0.3 ms), 2.5 ms (exactly the period: not over it).
        assert_eq!((p.misses, p.misses_network), (3, 1));
        let rep = p.finish();
        assert_eq!((rep.deadline_misses, rep.misses_network, rep.misses_other), (3, 1, 2));
    }
}
