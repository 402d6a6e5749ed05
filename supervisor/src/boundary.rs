//! The supervisor's two boundaries: Sensors → Measurement (sensor faults)
//! and Command → Actuation: the command's non-finite check, the actuator
//! faults composed on each joint ([`Boundary::drive`], crate::faults::Composition),
//! the drive limit (crate::safety), then latency and drops on the link. Every random
//! draw comes from the boundary's own seeded generator, in step order, so
//! both engines draw the same sequence.

use bus::{Actuation, Command, Header, Measurement, Sensors, Time, secs};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::faults::{Composition, FaultSpec, Target};

/// Bits of the trace's `fault` column: bit `i` is fault `i + 1` active,
/// for faults 1–64 only (every fault's activity is in `faults.csv`,
/// [`crate::fault_log`]).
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

    /// The longest delay the link adds (ns): latency plus jitter.
    pub fn max_delay(&self) -> Time {
        self.latency + self.jitter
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

/// The random draws of fault `i` at step `step`: a stream of its own per
/// fault and step, so a fault draws the same numbers whether it was in the
/// scenario from the start or injected live, and whatever other faults
/// there are.
fn draws(seed: u64, i: usize, step: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (i as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    rng.set_stream(step);
    rng
}

/// The boundary state of one run.
pub struct Boundary {
    faults: Vec<FaultSpec>,
    /// Per fault and joint: the time from which a live clear stopped it
    /// acting on that joint (+∞: never).
    cleared: Vec<[f64; bus::MAX_DOF]>,
    /// Per fault: removed by a live clear before it started (never acts).
    removed: Vec<bool>,
    latency: Time,
    sampler: Sampler,
    links: Links,
    /// The key of the faults' random draws ([`Boundary::draws`]).
    seed: u64,
    held: Option<Measurement>,
    last_apply: Time,
    last_tau: bus::Joints,
    /// The drive encoders' resolution at each joint (rad; 0: ideal).
    encoder: bus::Joints,
    dof: usize,
    run: u64,
}

impl Boundary {
    /// A boundary with scheduled `faults`, a base input–output `latency`
    /// and the sampling instants of `sampler`.
    pub fn new(faults: Vec<FaultSpec>, latency: Time, sampler: Sampler, seed: u64, dof: usize, run: u64) -> Self {
        Boundary {
            cleared: vec![[f64::INFINITY; bus::MAX_DOF]; faults.len()],
            removed: vec![false; faults.len()],
            faults,
            latency,
            sampler,
            links: Links::none(),
            seed: seed ^ 0x626f_756e_6461_7279,
            held: None,
            last_apply: Time::MIN,
            last_tau: [0.0; bus::MAX_DOF],
            encoder: [0.0; bus::MAX_DOF],
            dof,
            run,
        }
    }

    /// Sets the drive encoders' resolution at each joint (rad; 0: ideal):
    /// the measured position is a whole number of counts.
    pub fn with_encoder(mut self, resolution: bus::Joints) -> Self {
        self.encoder = resolution;
        self
    }

    /// Sets the per-link timing (`[timing.link.*]`).
    pub fn with_links(mut self, links: Links) -> Self {
        self.links = links;
        self
    }

    /// Adds a fault (a live one) from now on.
    pub fn add(&mut self, f: FaultSpec) -> usize {
        self.faults.push(f);
        self.cleared.push([f64::INFINITY; bus::MAX_DOF]);
        self.removed.push(false);
        self.faults.len() - 1
    }

    /// Ends, at `t`, every fault on `target` (every target with `None`)
    /// that acts on `joint` (1-based; every joint with `None`; link faults
    /// act on no joint). A fault that has not started yet (start ≥ t) is
    /// removed; an all-joints fault cleared on one joint stops acting on it
    /// and goes on acting on the others. Returns what was done, one entry a fault.
    pub fn clear(&mut self, target: Option<Target>, joint: Option<usize>, t: f64) -> Vec<String> {
        let mut done = Vec::new();
        for (i, f) in self.faults.iter_mut().enumerate() {
            if self.removed[i] || !target.is_none_or(|x| x == f.target) || f.end.is_some_and(|e| e <= t) {
                continue;
            }
            let whole = match joint {
                None => true,
                Some(j) if f.target == Target::Link || !f.on_joint(j - 1) || self.cleared[i][j - 1] <= t => continue,
                Some(j) if f.joint == Some(j) => true,
                Some(j) => {
                    self.cleared[i][j - 1] = t;
                    let left = (0..self.dof).any(|k| self.cleared[i][k] > t);
                    if left {
                        done.push(format!("fault {} no longer acts on joint {j}", i + 1));
                    }
                    !left
                }
            };
            if whole {
                if f.onset() >= t {
                    self.removed[i] = true;
                    done.push(format!("fault {} removed before it started", i + 1));
                } else {
                    f.end = Some(t);
                    done.push(format!("fault {} ended", i + 1));
                }
            }
        }
        done
    }

    /// The longest delay (ns) from a sampling instant to its actuation with
    /// the faults so far: the sampling jitter, `timing.latency`, every
    /// link's latency and jitter and the link faults' latency and jitter
    /// (as crate::timing::max_delay plus the jitter, with live faults).
    pub fn max_delay(&self) -> Time {
        let links = self.links.sensor.max_delay() + self.links.observer.max_delay() + self.links.controller.max_delay();
        let faults: Time = self
            .faults
            .iter()
            .enumerate()
            .filter(|(i, f)| f.target == Target::Link && !self.removed[*i])
            .map(|(_, f)| f.latency.map_or(0, |l| l.ns()) + f.jitter.map_or(0, |j| j.ns()))
            .sum();
        self.sampler.jitter + self.latency + links + faults
    }

    /// The faults so far.
    pub fn faults(&self) -> &[FaultSpec] {
        &self.faults
    }

    /// Whether fault `i` was removed before it started.
    pub fn removed(&self, i: usize) -> bool {
        self.removed[i]
    }

    /// The joints (1-based) on which fault `i` was cleared while it went on
    /// acting on others, with the time of each clear.
    pub fn cleared_joints(&self, i: usize) -> Vec<(usize, f64)> {
        let end = self.faults[i].end.unwrap_or(f64::INFINITY);
        (0..self.dof).filter(|&j| self.cleared[i][j] < end).map(|j| (j + 1, self.cleared[i][j])).collect()
    }

    /// Whether fault `i` acts at `t` (on `joint`, 0-based, if given).
    fn acts(&self, i: usize, joint: Option<usize>, t: f64) -> bool {
        let f = &self.faults[i];
        if self.removed[i] || !f.active(t) {
            return false;
        }
        match joint {
            Some(j) => f.on_joint(j) && t < self.cleared[i][j],
            None => f.target == Target::Link || (0..self.dof).any(|j| f.on_joint(j) && t < self.cleared[i][j]),
        }
    }

    /// Whether fault `i` (0-based) acts at `t` on some joint (a link
    /// fault: on the link): what the trace's `fault` column and
    /// `faults.csv` record.
    pub fn active(&self, i: usize, t: f64) -> bool {
        self.acts(i, None, t)
    }

    /// Which of faults 1–64 are active at `t`.
    pub fn flags(&self, t: f64) -> FaultFlags {
        let mut bits = 0;
        for i in 0..self.faults.len().min(64) {
            if self.acts(i, None, t) {
                bits |= 1 << i;
            }
        }
        bits
    }

    /// The actuator faults on `tau` at the drive at instant `t` (ns): on
    /// each joint, every fault active at `t` (its start and end to the
    /// nearest nanosecond, [`crate::faults::FaultSpec::active_at`]) composed
    /// in the order of [`Composition`] (not the scenario's).
    pub fn drive(&self, t: Time, tau: &mut bus::Joints) {
        for (j, v) in tau.iter_mut().enumerate().take(self.dof) {
            let mut c = Composition::default();
            for (i, f) in self.faults.iter().enumerate() {
                if f.target == Target::Actuator
                    && !self.removed[i]
                    && f.on_joint(j)
                    && f.active_at(t)
                    && t < bus::from_secs(self.cleared[i][j])
                {
                    c.add_at(f, t);
                }
            }
            *v = c.apply(*v);
        }
    }

    /// The sensor boundary.
    pub fn sensor(&mut self, s: &Sensors) -> Measurement {
        let t = secs(s.h.t);
        let mut m = Measurement { h: Header::new(self.run, s.h.step, s.h.t), dof: s.dof, held: 0, q: s.q, qd: s.qd, tau: self.last_tau };
        // The drive's encoder first (counts, and counts lost), then the sensor faults.
        for j in (0..self.dof).filter(|&j| self.encoder[j] > 0.0) {
            let r = self.encoder[j];
            let lost: f64 = (0..self.faults.len())
                .filter(|&i| self.faults[i].target == Target::Drive && self.acts(i, Some(j), t))
                .map(|i| self.faults[i].encoder_loss.unwrap_or(0.0))
                .sum();
            m.q[j] = ((m.q[j] / r).round() - lost) * r;
        }
        for (i, f) in self.faults.iter().enumerate().filter(|(_, f)| f.target == Target::Sensor) {
            // β scales the bias and the noise; quantisation and dropout act
            // in full while the fault is active (β = 0 at a ramp's start).
            let b = f.profile(t);
            let mut rng = draws(self.seed, i, s.h.step);
            for j in (0..self.dof).filter(|&j| f.on_joint(j)) {
                let noise: f64 = StandardNormal.sample(&mut rng);
                let drop: f64 = rng.random();
                if self.removed[i] || !f.active(t) || t >= self.cleared[i][j] {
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

    /// The link of command `c` (before the drive): its latency and drops.
    /// Returns the instant its torque applies at the drive, `t_actuate`,
    /// and whether it was dropped. Every draw is made here, once a step.
    pub fn link(&mut self, c: &Command) -> (Time, u32) {
        let t = secs(c.h.t);
        let mut latency = self.latency;
        let mut dropped = 0;
        for (i, f) in self.faults.iter().enumerate() {
            match f.target {
                Target::Actuator => {}
                Target::Link => {
                    let mut rng = draws(self.seed, i, c.h.step);
                    let draw: f64 = rng.random();
                    let jit: f64 = rng.random();
                    if !self.removed[i] && f.active(t) {
                        latency += f.latency.map_or(0, |l| l.ns());
                        latency += f.jitter.map_or(0, |j| (jit * j.ns() as f64) as Time);
                        if f.drop.is_some_and(|p| draw < p) {
                            dropped = 1;
                        }
                    }
                }
                Target::Sensor | Target::Drive => {}
            }
        }
        // Through the three links, then the boundary's latency; in order: a
        // command never overtakes the one before it.
        let apply_at = (self.links.delivered(c.h.t) + latency).max(self.last_apply);
        (apply_at, dropped)
    }

    /// The actuation of `c` with torque `tau`, the one the drive applies
    /// from `apply_at` (`c`'s after [`Boundary::drive`] at `apply_at` and
    /// the drive limit), as [`Boundary::link`] timed it. A dropped command
    /// leaves the plant on the last torque it received, and the actuation
    /// says so: its torque is that one.
    pub fn actuator(&mut self, c: &Command, tau: &bus::Joints, apply_at: Time, dropped: u32) -> Actuation {
        let mut tau = *tau;
        if dropped == 0 {
            self.last_apply = apply_at;
            self.last_tau = tau;
        } else {
            tau = self.last_tau;
        }
        let next_sample = self.sampler.instant(c.h.step + 1);
        Actuation { h: Header::new(self.run, c.h.step, c.h.t), dof: c.dof, dropped, tau, apply_at, next_sample, ..Default::default() }
    }

    /// The first [`bus::SWITCHES`] instants strictly after `after` at which
    /// an actuator fault starts or ends, to the nearest nanosecond
    /// ([`bus::from_secs`]), including the ends set by live clears, in
    /// increasing order; returns how many there are.
    pub fn edges(&self, after: Time, out: &mut [Time; bus::SWITCHES]) -> usize {
        let mut n = 0;
        let mut add = |e: Time| {
            if e <= after || e == Time::MAX || out[..n].contains(&e) {
                return;
            }
            let at = out[..n].partition_point(|&x| x < e);
            if at == bus::SWITCHES {
                return;
            }
            let last = n.min(bus::SWITCHES - 1);
            out.copy_within(at..last, at + 1);
            out[at] = e;
            n = (n + 1).min(bus::SWITCHES);
        };
        for (i, f) in self.faults.iter().enumerate() {
            if f.target != Target::Actuator || self.removed[i] {
                continue;
            }
            add(bus::from_secs(f.onset()));
            if let Some(e) = f.end {
                add(bus::from_secs(e));
            }
            for j in (0..self.dof).filter(|&j| f.on_joint(j)) {
                if self.cleared[i][j].is_finite() {
                    add(bus::from_secs(self.cleared[i][j]));
                }
            }
        }
        n
    }
}
