//! The supervisor's two boundaries: Sensors → Measurement (sensor faults)
//! and Command → Actuation (actuator faults, latency, drops). Every random
//! draw comes from the boundary's own seeded generator, in step order, so
//! both engines draw the same sequence.

use bus::{Actuation, Command, Header, Measurement, Sensors, Time, secs};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::faults::{FaultSpec, Target};

/// Bits of the trace's `fault` column: bit `i` is fault `i` active.
pub type FaultFlags = u64;

/// Sampling instants `s_k = kT + j_k`, `j_k` uniform in `[0, jitter)` to the
/// nanosecond (the time base), `s_0 = 0`, from their own seeded stream.
pub struct Sampler {
    period: Time,
    jitter: Time,
    rng: ChaCha8Rng,
}

impl Sampler {
    /// The sampler of a scenario.
    pub fn new(period: Time, jitter: Time, seed: u64) -> Self {
        Sampler { period, jitter, rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6a69_7474_6572_0001) }
    }

    /// The instant of step `k` (call with k = 1, 2, … in order).
    pub fn instant(&mut self, k: u64) -> Time {
        let base = k as Time * self.period;
        if self.jitter == 0 || k == 0 {
            return base;
        }
        let u: f64 = self.rng.random();
        base + (u * self.jitter as f64) as Time
    }
}

/// The timing of one link of the loop: a fixed latency plus a delay drawn
/// uniformly in `[0, jitter)` each step from the link's own seeded stream.
/// A link is in order (FIFO): a message never overtakes the one before it.
pub struct Link {
    latency: Time,
    jitter: Time,
    rng: ChaCha8Rng,
    last: Time,
}

impl Link {
    /// A link with `latency` and `jitter` (ns); `stream` tells the links' streams apart.
    pub fn new(latency: Time, jitter: Time, seed: u64, stream: u64) -> Self {
        Link { latency, jitter, rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6c69_6e6b_0000_0000 ^ stream), last: Time::MIN }
    }

    /// When a message sent at `sent` arrives (call once per step, in order).
    pub fn arrival(&mut self, sent: Time) -> Time {
        let mut at = sent + self.latency;
        if self.jitter > 0 {
            let u: f64 = self.rng.random();
            at += (u * self.jitter as f64) as Time;
        }
        self.last = at.max(self.last);
        self.last
    }
}

/// The three links of the loop (`[timing.link.*]`): sensor → observer,
/// observer → controller, controller → actuator.
pub struct Links {
    /// Sensor → observer.
    pub sensor: Link,
    /// Observer → controller.
    pub observer: Link,
    /// Controller → actuator (before `timing.latency` and link faults).
    pub controller: Link,
}

impl Links {
    /// Links without latency or jitter.
    pub fn none() -> Self {
        Links { sensor: Link::new(0, 0, 0, 1), observer: Link::new(0, 0, 0, 2), controller: Link::new(0, 0, 0, 3) }
    }

    /// When step `k`'s command, sampled at `sampled`, leaves the controller
    /// → actuator link (before the boundary's own latency).
    fn delivered(&mut self, sampled: Time) -> Time {
        let at = self.sensor.arrival(sampled);
        let at = self.observer.arrival(at);
        self.controller.arrival(at)
    }
}

/// The boundary state of one run.
pub struct Boundary {
    faults: Vec<FaultSpec>,
    latency: Time,
    sampler: Sampler,
    links: Links,
    rng: ChaCha8Rng,
    held: Option<Measurement>,
    last_apply: Time,
    last_tau: bus::Joints,
    dof: usize,
    run: u64,
}

impl Boundary {
    /// A boundary with scheduled `faults`, a base input–output `latency`
    /// and the sampling instants of `sampler`.
    pub fn new(faults: Vec<FaultSpec>, latency: Time, sampler: Sampler, seed: u64, dof: usize, run: u64) -> Self {
        Boundary {
            faults,
            latency,
            sampler,
            links: Links::none(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x626f_756e_6461_7279),
            held: None,
            last_apply: Time::MIN,
            last_tau: [0.0; bus::MAX_DOF],
            dof,
            run,
        }
    }

    /// Sets the per-link timing (`[timing.link.*]`).
    pub fn with_links(mut self, links: Links) -> Self {
        self.links = links;
        self
    }

    /// Adds a fault (a live one) from now on.
    pub fn add(&mut self, f: FaultSpec) -> usize {
        self.faults.push(f);
        self.faults.len() - 1
    }

    /// Ends every fault that matches `target` and `joint` (all with `None`) at `t`.
    pub fn clear(&mut self, target: Option<Target>, joint: Option<usize>, t: f64) -> usize {
        let mut n = 0;
        for f in &mut self.faults {
            if target.is_none_or(|x| x == f.target) && joint.is_none_or(|j| f.joint == Some(j)) && f.end.is_none_or(|e| e > t) {
                f.end = Some(t.max(f.start));
                n += 1;
            }
        }
        n
    }

    /// The faults so far.
    pub fn faults(&self) -> &[FaultSpec] {
        &self.faults
    }

    /// Which faults are active at `t`.
    pub fn flags(&self, t: f64) -> FaultFlags {
        let mut bits = 0;
        for (i, f) in self.faults.iter().enumerate().take(64) {
            if f.active(t) {
                bits |= 1 << i;
            }
        }
        bits
    }

    /// The sensor boundary.
    pub fn sensor(&mut self, s: &Sensors) -> Measurement {
        let t = secs(s.h.t);
        let mut m = Measurement { h: Header::new(self.run, s.h.step, s.h.t), dof: s.dof, held: 0, q: s.q, qd: s.qd, tau: self.last_tau };
        for f in self.faults.iter().filter(|f| f.target == Target::Sensor) {
            let b = f.profile(t);
            for j in (0..self.dof).filter(|&j| f.on_joint(j)) {
                // Draw even when inactive, so the sequence does not depend on timing.
                let noise: f64 = StandardNormal.sample(&mut self.rng);
                let drop: f64 = self.rng.random();
                if b == 0.0 {
                    continue;
                }
                m.q[j] += b * (f.bias.unwrap_or(0.0) + f.noise_std.unwrap_or(0.0) * noise);
                if let Some(r) = f.quantization {
                    m.q[j] = (m.q[j] / r).round() * r;
                }
                if f.dropout.is_some_and(|p| drop < p)
                    && let Some(h) = &self.held
                {
                    m.q[j] = h.q[j];
                    m.qd[j] = h.qd[j];
                    m.held |= 1 << j;
                }
            }
        }
        self.held = Some(m);
        m
    }

    /// The actuator boundary: faults, then latency and drops on the link.
    pub fn actuator(&mut self, c: &Command) -> Actuation {
        let t = secs(c.h.t);
        let mut tau = c.tau;
        let mut latency = self.latency;
        let mut dropped = 0;
        for f in &self.faults {
            match f.target {
                Target::Actuator => {
                    for (j, v) in tau.iter_mut().enumerate().take(self.dof) {
                        if f.on_joint(j) {
                            *v = f.actuate(t, *v);
                        }
                    }
                }
                Target::Link => {
                    let draw: f64 = self.rng.random();
                    let jit: f64 = self.rng.random();
                    if f.active(t) {
                        latency += f.latency.map_or(0, |l| l.ns());
                        latency += f.jitter.map_or(0, |j| (jit * j.ns() as f64) as Time);
                        if f.drop.is_some_and(|p| draw < p) {
                            dropped = 1;
                        }
                    }
                }
                Target::Sensor => {}
            }
        }
        // Through the three links, then the boundary's latency; in order: a
        // command never overtakes the one before it.
        let apply_at = (self.links.delivered(c.h.t) + latency).max(self.last_apply);
        if dropped == 0 {
            self.last_apply = apply_at;
            self.last_tau = tau;
        }
        let next_sample = self.sampler.instant(c.h.step + 1);
        Actuation { h: Header::new(self.run, c.h.step, c.h.t), dof: c.dof, dropped, tau, apply_at, next_sample }
    }
}
