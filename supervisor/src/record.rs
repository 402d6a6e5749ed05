//! The trace writer and the online metrics: one CSV row per control step,
//! written through a buffer without heap allocation, and per-joint metrics
//! accumulated over the configured window.

use std::io::Write;

use bus::{Actuation, Command, Estimate, Sensors, secs};
use serde::Serialize;

use crate::boundary::FaultFlags;

/// Writes `trace.csv` rows.
pub struct Trace<W: Write> {
    out: W,
    dof: usize,
    aux: usize,
    every: u64,
}

impl<W: Write> Trace<W> {
    /// A trace of `dof` joints with the law's diagnostic columns `aux`.
    pub fn new(mut out: W, dof: usize, aux: &[&str], every: u32) -> std::io::Result<Self> {
        let mut cols = vec!["t".to_string()];
        for name in ["q", "qd", "qref", "qdref", "e", "qhat", "qdhat", "tau_cmd", "tau_act", "s"] {
            cols.extend((1..=dof).map(|i| format!("{name}{i}")));
        }
        cols.extend(aux.iter().map(|a| a.to_string()));
        cols.extend(["fault", "safety", "dropped", "latency"].map(String::from));
        writeln!(out, "{}", cols.join(","))?;
        Ok(Trace { out, dof, aux: aux.len(), every: every.max(1) as u64 })
    }

    /// Writes the row of one step (every `every`-th step). The row is
    /// formatted into a stack buffer and written once.
    pub fn row(&mut self, s: &Sensors, e: &Estimate, c: &Command, a: &Actuation, flags: FaultFlags, safety: u32) -> std::io::Result<()> {
        if s.h.step % self.every != 0 {
            return Ok(());
        }
        let n = self.dof;
        let mut row = Row { buf: [0; ROW], len: 0, f: ryu::Buffer::new() };
        row.num(secs(s.h.t));
        for g in [&s.q[..n], &s.qd[..n], &c.qref[..n], &c.qdref[..n]] {
            g.iter().for_each(|&v| row.field(v));
        }
        (0..n).for_each(|i| row.field(s.q[i] - c.qref[i]));
        for g in [&e.q[..n], &e.qd[..n], &c.tau[..n], &a.tau[..n], &c.s[..n], &c.aux[..self.aux]] {
            g.iter().for_each(|&v| row.field(v));
        }
        row.text(b",");
        row.text(itoa::Buffer::new().format(flags).as_bytes());
        row.text(b",");
        row.text(itoa::Buffer::new().format(safety).as_bytes());
        row.text(if a.dropped != 0 { b",1" } else { b",0" });
        row.field(secs(a.apply_at - a.h.t));
        row.text(b"\n");
        self.out.write_all(&row.buf[..row.len])
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Longest trace row: 10 groups of 7 joints, 8 diagnostics, 4 more fields,
/// each at most 24 bytes with its comma.
const ROW: usize = (10 * bus::MAX_DOF + bus::AUX + 4) * 25;

struct Row {
    buf: [u8; ROW],
    len: usize,
    f: ryu::Buffer,
}

impl Row {
    #[inline]
    fn text(&mut self, b: &[u8]) {
        self.buf[self.len..self.len + b.len()].copy_from_slice(b);
        self.len += b.len();
    }
    #[inline]
    fn num(&mut self, v: f64) {
        let s = self.f.format(v);
        let b = s.as_bytes();
        self.buf[self.len..self.len + b.len()].copy_from_slice(b);
        self.len += b.len();
    }
    #[inline]
    fn field(&mut self, v: f64) {
        self.text(b",");
        self.num(v);
    }
}

/// Per-joint metrics of a run (DESIGN.md run directory).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct JointMetrics {
    /// RMS of e = q − q_d over the window (rad).
    pub rmse: f64,
    /// max |e| over the window (rad).
    pub max_abs_error: f64,
    /// Time after which |e| stays within the settling band (s); null if never.
    pub settling_time: Option<f64>,
    /// RMS commanded torque over the window (N·m).
    pub rms_torque: f64,
    /// max |commanded torque| over the window (N·m).
    pub max_abs_torque: f64,
    /// Σ|τ_k − τ_(k−1)| over the window divided by its length (N·m/s).
    pub chattering: f64,
}

const J: usize = bus::MAX_DOF;

/// Online accumulators (fixed size).
#[derive(Clone, Debug)]
pub struct Metrics {
    dof: usize,
    start: f64,
    end: f64,
    band: f64,
    n: u64,
    sum_e2: [f64; J],
    max_e: [f64; J],
    sum_t2: [f64; J],
    max_t: [f64; J],
    chatter: [f64; J],
    prev_tau: Option<[f64; J]>,
    outside: [Option<f64>; J],
    first_t: Option<f64>,
    last_t: f64,
}

impl Metrics {
    /// Accumulators for the window `[start, end]` and settling band `band`.
    pub fn new(dof: usize, start: f64, end: f64, band: f64) -> Self {
        Metrics {
            dof,
            start,
            end,
            band,
            n: 0,
            sum_e2: [0.0; J],
            max_e: [0.0; J],
            sum_t2: [0.0; J],
            max_t: [0.0; J],
            chatter: [0.0; J],
            prev_tau: None,
            outside: [None; J],
            first_t: None,
            last_t: 0.0,
        }
    }

    /// Adds one step.
    pub fn add(&mut self, s: &Sensors, c: &Command) {
        let t = secs(s.h.t);
        let eps = 1e-9;
        for i in 0..self.dof {
            let e = s.q[i] - c.qref[i];
            if !(e.abs() <= self.band) {
                self.outside[i] = Some(t);
            }
        }
        if t + eps < self.start || t > self.end + eps {
            return;
        }
        self.first_t.get_or_insert(t);
        self.last_t = t;
        self.n += 1;
        for i in 0..self.dof {
            let e = s.q[i] - c.qref[i];
            self.sum_e2[i] += e * e;
            self.max_e[i] = self.max_e[i].max(e.abs());
            let tau = c.tau[i];
            self.sum_t2[i] += tau * tau;
            self.max_t[i] = self.max_t[i].max(tau.abs());
            if let Some(p) = &self.prev_tau {
                self.chatter[i] += (tau - p[i]).abs();
            }
        }
        self.prev_tau = Some(c.tau);
    }

    /// The metrics of every joint; `period` is the control period (s).
    pub fn finish(&self, period: f64) -> Vec<JointMetrics> {
        let n = self.n.max(1) as f64;
        let span = self.first_t.map_or(0.0, |f| self.last_t - f).max(period);
        (0..self.dof)
            .map(|i| JointMetrics {
                rmse: (self.sum_e2[i] / n).sqrt(),
                max_abs_error: self.max_e[i],
                settling_time: match self.outside[i] {
                    None => Some(0.0),
                    Some(t) if t + period <= self.last_t + 1e-9 => Some(t + period),
                    Some(_) => None,
                },
                rms_torque: (self.sum_t2[i] / n).sqrt(),
                max_abs_torque: self.max_t[i],
                chattering: self.chatter[i] / span,
            })
            .collect()
    }
}
