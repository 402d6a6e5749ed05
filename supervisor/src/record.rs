//! The trace writer and the online metrics: one CSV row per control step,
//! written through a buffer without heap allocation, and per-joint metrics
//! accumulated over the configured window.

use std::cell::UnsafeCell;
use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{
    AtomicBool, AtomicUsize,
    Ordering::{Acquire, Relaxed, Release},
};
use std::time::Duration;

use bus::{Actuation, Command, Estimate, Sensors, secs};
use serde::{Deserialize, Serialize};

use crate::boundary::FaultFlags;

/// Where trace rows are formatted (`[recording] writer`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum TraceWriter {
    /// On a thread of its own beside the stepping thread (the default): the
    /// step only copies the row's numbers into a queue.
    #[default]
    Background,
    /// On the stepping thread.
    Inline,
}

/// Writes `trace.csv` rows.
pub struct Trace<W: Write + Send + 'static> {
    cols: Columns,
    every: u64,
    period: bus::Time,
    out: Out<W>,
}

enum Out<W: Write + Send + 'static> {
    Inline(W),
    Background(Background<W>),
    Discard(W),
}

impl<W: Write + Send + 'static> Trace<W> {
    /// A trace of `dof` joints with the law's diagnostic columns `aux`
    /// (and the drive's, [`bus::DRIVE_COLUMNS`], when `drive`), every
    /// `every`-th step, formatted where `writer` says.
    pub fn new(mut out: W, dof: usize, aux: &[&str], drive: bool, every: u32, writer: TraceWriter) -> std::io::Result<Self> {
        let mut names = vec!["t".to_string()];
        let joints = |names: &mut Vec<String>, groups: &[&str]| {
            for name in groups {
                names.extend((1..=dof).map(|i| format!("{name}{i}")));
            }
        };
        joints(&mut names, &bus::JOINT_COLUMNS);
        names.extend(aux.iter().map(|a| a.to_string()));
        names.extend(bus::STEP_COLUMNS.map(String::from));
        if drive {
            joints(&mut names, &bus::DRIVE_COLUMNS);
        }
        writeln!(out, "{}", names.join(","))?;
        let cols = Columns { dof, aux: aux.len(), drive };
        let out = match writer {
            TraceWriter::Inline => Out::Inline(out),
            TraceWriter::Background => Out::Background(Background::start(out, cols)),
        };
        Ok(Trace { cols, every: every.max(1) as u64, period: 0, out })
    }

    /// Sets the control period (ns): the `t` column is then the step's
    /// nominal instant `kT` (without it, the sampling instant).
    pub fn with_period(mut self, period: bus::Time) -> Self {
        self.period = period;
        self
    }

    /// A trace that records nothing (sweeps keep only the metrics).
    pub fn discard(out: W) -> Self {
        Trace { cols: Columns { dof: 0, aux: 0, drive: false }, every: 1, period: 0, out: Out::Discard(out) }
    }

    /// Records the row of one step (every `every`-th step) without heap
    /// allocation: formatted into a stack buffer and written once, or
    /// queued for the writer thread.
    pub fn row(&mut self, s: &Sensors, e: &Estimate, c: &Command, a: &Actuation, flags: FaultFlags, safety: u32) -> std::io::Result<()> {
        if !s.h.step.is_multiple_of(self.every) {
            return Ok(());
        }
        let cols = self.cols;
        let t = if self.period > 0 { s.h.step as bus::Time * self.period } else { s.h.t };
        match &mut self.out {
            Out::Inline(w) => {
                let mut v = Values::BLANK;
                v.fill(t, s, e, c, a, flags, safety, cols);
                let mut row = Row::new();
                row.format(&v, cols);
                w.write_all(row.bytes())
            }
            Out::Background(b) => b.push(|v| v.fill(t, s, e, c, a, flags, safety, cols)),
            Out::Discard(_) => Ok(()),
        }
    }

    /// Writes every queued row, flushes and returns the writer, with the
    /// first error writing it met.
    pub fn finish(self) -> (W, std::io::Result<()>) {
        match self.out {
            Out::Inline(mut w) => {
                let r = w.flush();
                (w, r)
            }
            Out::Background(b) => b.finish(),
            Out::Discard(w) => (w, Ok(())),
        }
    }
}

/// Which columns a trace has.
#[derive(Clone, Copy, Debug)]
struct Columns {
    dof: usize,
    aux: usize,
    /// The drive's three groups after the others.
    drive: bool,
}

/// Groups of joint columns, the drive's included.
const GROUPS: usize = bus::JOINT_COLUMNS.len() + bus::DRIVE_COLUMNS.len();

/// Longest trace row: 13 groups of 12 joints, the diagnostics, 6 more
/// fields, each at most 24 bytes with its comma.
const ROW: usize = (GROUPS * bus::MAX_DOF + bus::AUX + 6) * 25;

/// Most numbers of a row: t, 10 groups of joints, diagnostics, latency,
/// t_sample, t_actuate, the drive's 3 groups.
const VALS: usize = GROUPS * bus::MAX_DOF + bus::AUX + 4;

/// The numbers of one row before formatting.
#[derive(Clone, Copy)]
struct Values {
    v: [f64; VALS],
    flags: FaultFlags,
    safety: u32,
    dropped: bool,
}

impl Values {
    const BLANK: Values = Values { v: [0.0; VALS], flags: 0, safety: 0, dropped: false };

    /// Writes the numbers of one step into `self`, touching only the
    /// entries the row uses.
    #[allow(clippy::too_many_arguments)]
    fn fill(&mut self, t: bus::Time, s: &Sensors, e: &Estimate, c: &Command, a: &Actuation, flags: FaultFlags, safety: u32, cols: Columns) {
        let (n, aux) = (cols.dof, cols.aux);
        let v = &mut self.v;
        v[0] = secs(t);
        let mut k = 1;
        let mut put = |g: &[f64]| {
            v[k..k + g.len()].copy_from_slice(g);
            k += g.len();
        };
        for g in [&s.q[..n], &s.qd[..n], &c.qref[..n], &c.qdref[..n]] {
            put(g);
        }
        let mut err = [0.0; bus::MAX_DOF];
        (0..n).for_each(|i| err[i] = s.q[i] - c.qref[i]);
        put(&err[..n]);
        for g in [&e.q[..n], &e.qd[..n], &c.tau[..n], &a.tau[..n], &c.s[..n], &c.aux[..aux]] {
            put(g);
        }
        // The latency applied, the sampling instant and the instant the torque
        // reaches the plant (never, for a dropped command).
        let actuate = if a.dropped != 0 { f64::NAN } else { secs(a.apply_at) };
        put(&[secs(a.apply_at - a.h.t), secs(s.h.t), actuate]);
        if cols.drive {
            for g in [&s.drive.current[..n], &s.drive.voltage[..n], &s.drive.tau[..n]] {
                put(g);
            }
        }
        self.flags = flags;
        self.safety = safety;
        self.dropped = a.dropped != 0;
    }
}

struct Row {
    buf: [u8; ROW],
    len: usize,
    f: zmij::Buffer,
}

impl Row {
    fn new() -> Self {
        Row { buf: [0; ROW], len: 0, f: zmij::Buffer::new() }
    }

    fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// t, the joint groups and diagnostics, fault, safety, dropped, latency,
    /// t_sample, t_actuate, the drive's groups.
    fn format(&mut self, v: &Values, cols: Columns) {
        self.len = 0;
        let last = 1 + bus::JOINT_COLUMNS.len() * cols.dof + cols.aux;
        self.num(v.v[0]);
        v.v[1..last].iter().for_each(|&x| self.field(x));
        self.text(b",");
        self.text(itoa::Buffer::new().format(v.flags).as_bytes());
        self.text(b",");
        self.text(itoa::Buffer::new().format(v.safety).as_bytes());
        self.text(if v.dropped { b",1" } else { b",0" });
        let drive = if cols.drive { bus::DRIVE_COLUMNS.len() * cols.dof } else { 0 };
        v.v[last..last + 3 + drive].iter().for_each(|&x| self.field(x));
        self.text(b"\n");
    }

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

/// Rows queued between the stepping thread and the writer thread.
const QUEUE: usize = 4096;

/// A single-producer single-consumer queue of rows, allocated once.
struct Queue {
    slots: Box<[UnsafeCell<Values>]>,
    /// Rows pushed (written by the producer only).
    head: AtomicUsize,
    /// Rows taken (written by the consumer only).
    tail: AtomicUsize,
    closed: AtomicBool,
    failed: AtomicBool,
}

// SAFETY: a slot is written by the producer only while `head - tail <
// QUEUE` says the consumer is not reading it, and read by the consumer only
// after the producer's Release store of `head` published it.
unsafe impl Sync for Queue {}

/// The writer thread and its queue.
struct Background<W: Write + Send + 'static> {
    queue: Arc<Queue>,
    /// The consumer's position as last read.
    tail: usize,
    thread: Option<std::thread::JoinHandle<(W, std::io::Result<()>)>>,
}

impl<W: Write + Send + 'static> Background<W> {
    fn start(out: W, cols: Columns) -> Self {
        let slots: Box<[UnsafeCell<Values>]> = (0..QUEUE).map(|_| UnsafeCell::new(Values::BLANK)).collect();
        // All-zero slots may come from untouched zero pages: touch them now,
        // not with a page fault on the stepping thread (and a resident set
        // that grows for the first 4,096 rows).
        for slot in slots.iter() {
            // SAFETY: the queue is not shared yet; the slot is valid for writes.
            unsafe { std::ptr::write_volatile(slot.get(), Values::BLANK) };
        }
        let queue = Arc::new(Queue {
            slots,
            head: AtomicUsize::new(0),
            tail: AtomicUsize::new(0),
            closed: AtomicBool::new(false),
            failed: AtomicBool::new(false),
        });
        let q = queue.clone();
        let thread = std::thread::Builder::new()
            .name("trace-writer".into())
            .spawn(move || writer_thread(&q, out, cols))
            .expect("spawning the trace writer thread");
        Background { queue, tail: 0, thread: Some(thread) }
    }

    fn push(&mut self, fill: impl FnOnce(&mut Values)) -> std::io::Result<()> {
        let q = &*self.queue;
        let head = q.head.load(Relaxed);
        let mut waits = 0u32;
        loop {
            if q.failed.load(Acquire) {
                return Err(std::io::Error::other("the trace writer failed"));
            }
            if head - self.tail < QUEUE {
                break;
            }
            // The consumer's position is read again only when the cached one
            // says the queue is full (one shared cache line less per row).
            self.tail = q.tail.load(Acquire);
            if head - self.tail < QUEUE {
                break;
            }
            // Full: the writer is behind (a slow disk); wait, never drop.
            waits += 1;
            if waits < 64 {
                std::hint::spin_loop();
            } else {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
        // SAFETY: see `Queue`: this slot is not being read.
        fill(unsafe { &mut *q.slots[head % QUEUE].get() });
        q.head.store(head + 1, Release);
        Ok(())
    }

    fn finish(mut self) -> (W, std::io::Result<()>) {
        self.queue.closed.store(true, Release);
        let (mut w, r) = self.thread.take().expect("joined once").join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        let r = r.and_then(|_| w.flush());
        (w, r)
    }
}

impl<W: Write + Send + 'static> Drop for Background<W> {
    fn drop(&mut self) {
        // An early exit still writes every queued row (nothing recorded is lost).
        self.queue.closed.store(true, Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn writer_thread<W: Write>(q: &Queue, mut out: W, cols: Columns) -> (W, std::io::Result<()>) {
    let mut row = Row::new();
    let mut tail = q.tail.load(Relaxed);
    loop {
        let closed = q.closed.load(Acquire);
        let head = q.head.load(Acquire);
        if tail == head {
            if closed {
                return (out, Ok(()));
            }
            std::thread::sleep(Duration::from_micros(500));
            continue;
        }
        while tail < head {
            // SAFETY: see `Queue`: published by the producer, not rewritten
            // before `tail` moves past it.
            row.format(unsafe { &*q.slots[tail % QUEUE].get() }, cols);
            tail += 1;
            // Hand slots back in batches (and at the end of what is there).
            if tail.is_multiple_of(64) || tail == head {
                q.tail.store(tail, Release);
            }
            if let Err(e) = out.write_all(row.bytes()) {
                q.failed.store(true, Release);
                return (out, Err(e));
            }
        }
    }
}

/// A joint's settling time, searched over every step from the run's start
/// to the window's end (the time of the last exit from the band, not
/// clipped to the window's start), each case with its own representation
/// in `summary.json`: `{"settled": t}`, `"never"`, `"not_computable"`,
/// `"empty_window"`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Settling {
    /// |e| stays within the band from the sample at `t` (s) to the
    /// window's end: `t` is the first sample after the last one outside the
    /// band (the run's first sample, 0, if none is outside).
    Settled(f64),
    /// The last sample up to the window's end is outside the band.
    Never,
    /// An error sample from the run's start to the window's end is NaN.
    NotComputable,
    /// No sample fell in the window.
    EmptyWindow,
}

impl Settling {
    /// The time, NaN unless settled.
    pub fn time(&self) -> f64 {
        match self {
            Settling::Settled(t) => *t,
            _ => f64::NAN,
        }
    }

    /// The time with three decimals, or the case's name.
    pub fn label(&self) -> String {
        match self {
            Settling::Settled(t) => format!("{t:.3}"),
            Settling::Never => "never".into(),
            Settling::NotComputable => "n/a".into(),
            Settling::EmptyWindow => "empty".into(),
        }
    }
}

/// Per-joint metrics of a run over the metrics window `[start, end]`
/// (docs/guide/run-directory.md). A metric over an empty window, or over a
/// window that holds a NaN sample of its quantity, is NaN (null in JSON);
/// [`WindowReport`] says which.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct JointMetrics {
    /// RMS of e = q − q_d over the window samples (rad).
    #[serde(deserialize_with = "f64_or_nan")]
    pub rmse: f64,
    /// max |e| over the window (rad).
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_abs_error: f64,
    /// Settling time: the last exit from the band from the run's start to
    /// the window's end ([`Settling`]).
    pub settling_time: Settling,
    /// RMS of the commanded torque `tau_cmd` over the window (N·m).
    #[serde(deserialize_with = "f64_or_nan")]
    pub rms_torque_cmd: f64,
    /// max |tau_cmd| over the window (N·m).
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_abs_torque_cmd: f64,
    /// Chattering of the command: Σ|τ_k − τ_(k−1)| over consecutive window
    /// samples divided by the window's span t_last − t_first (at least one
    /// period) (N·m/s).
    #[serde(deserialize_with = "f64_or_nan")]
    pub chattering_cmd: f64,
    /// RMS of the applied torque `tau_act` (what the plant received) (N·m).
    #[serde(deserialize_with = "f64_or_nan")]
    pub rms_torque_act: f64,
    /// max |tau_act| over the window (N·m).
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_abs_torque_act: f64,
    /// Chattering of the applied torque, defined as for the command (N·m/s).
    #[serde(deserialize_with = "f64_or_nan")]
    pub chattering_act: f64,
}

impl JointMetrics {
    /// The names of the metrics, as in `summary.json`.
    pub const NAMES: [&'static str; 9] = [
        "rmse",
        "max_abs_error",
        "settling_time",
        "rms_torque_cmd",
        "max_abs_torque_cmd",
        "chattering_cmd",
        "rms_torque_act",
        "max_abs_torque_act",
        "chattering_act",
    ];

    /// The metric called `name` (one of [`Self::NAMES`]); a settling time
    /// other than settled is NaN.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "rmse" => self.rmse,
            "max_abs_error" => self.max_abs_error,
            "settling_time" => self.settling_time.time(),
            "rms_torque_cmd" => self.rms_torque_cmd,
            "max_abs_torque_cmd" => self.max_abs_torque_cmd,
            "chattering_cmd" => self.chattering_cmd,
            "rms_torque_act" => self.rms_torque_act,
            "max_abs_torque_act" => self.max_abs_torque_act,
            "chattering_act" => self.chattering_act,
            _ => return None,
        })
    }
}

/// What the metrics window held (`summary.json`'s `metrics_window`).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct WindowReport {
    /// Control steps whose sample time fell in the window.
    pub samples: u64,
    /// Of these, the ones holding a NaN in e, tau_cmd or tau_act of any joint.
    pub nan_samples: u64,
    /// The first such step.
    pub first_nan_step: Option<u64>,
    /// Why some metrics are null, if they are.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub null_reason: Option<String>,
}

/// JSON writes a non-finite number as null; read it back as NaN.
fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

const J: usize = bus::MAX_DOF;

/// max with NaN propagating (f64::max would skip it).
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// Sums of one signal over the window.
#[derive(Clone, Copy, Debug)]
struct Acc {
    sum2: [f64; J],
    max: [f64; J],
    chatter: [f64; J],
    prev: Option<[f64; J]>,
}

impl Acc {
    const ZERO: Acc = Acc { sum2: [0.0; J], max: [0.0; J], chatter: [0.0; J], prev: None };

    fn add(&mut self, v: &[f64; J], dof: usize) {
        for i in 0..dof {
            self.sum2[i] += v[i] * v[i];
            self.max[i] = max_nan(self.max[i], v[i].abs());
            if let Some(p) = &self.prev {
                self.chatter[i] += (v[i] - p[i]).abs();
            }
        }
        self.prev = Some(*v);
    }
}

/// Online accumulators over the window (fixed size, no allocation).
#[derive(Clone, Debug)]
pub struct Metrics {
    dof: usize,
    start: f64,
    end: f64,
    band: f64,
    n: u64,
    err: Acc,
    cmd: Acc,
    act: Acc,
    /// Candidate settling time: the first sample after the last one
    /// outside the band, from the run's start (None while the last one is
    /// outside).
    settle: [Option<f64>; J],
    /// A NaN error from the run's start to the window's end.
    nan_e: [bool; J],
    nan_samples: u64,
    first_nan: Option<u64>,
    first_t: Option<f64>,
    last_t: f64,
    /// Time of the last step seen, in the window or not.
    seen: Option<f64>,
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
            err: Acc::ZERO,
            cmd: Acc::ZERO,
            act: Acc::ZERO,
            settle: [None; J],
            nan_e: [false; J],
            nan_samples: 0,
            first_nan: None,
            first_t: None,
            last_t: 0.0,
            seen: None,
        }
    }

    /// Adds one step: its sensors `s`, command `c` and actuation `a`.
    pub fn add(&mut self, s: &Sensors, c: &Command, a: &Actuation) {
        let t = secs(s.h.t);
        self.seen = Some(t);
        let eps = 1e-9;
        if t > self.end + eps {
            return;
        }
        // Settling is searched from the run's start to the window's end.
        for i in 0..self.dof {
            let e = s.q[i] - c.qref[i];
            self.nan_e[i] |= e.is_nan();
            if e.abs() <= self.band {
                self.settle[i].get_or_insert(t);
            } else {
                self.settle[i] = None;
            }
        }
        if t + eps < self.start {
            return;
        }
        self.first_t.get_or_insert(t);
        self.last_t = t;
        self.n += 1;
        let mut e = [0.0; J];
        let mut nan = false;
        for i in 0..self.dof {
            e[i] = s.q[i] - c.qref[i];
            nan |= e[i].is_nan() || c.tau[i].is_nan() || a.tau[i].is_nan();
        }
        if nan {
            self.nan_samples += 1;
            self.first_nan.get_or_insert(s.h.step);
        }
        self.err.add(&e, self.dof);
        self.cmd.add(&c.tau, self.dof);
        self.act.add(&a.tau, self.dof);
    }

    /// The metrics of every joint and what the window held; `period` is the
    /// control period (s), the least span chattering divides by.
    pub fn finish(&self, period: f64) -> (Vec<JointMetrics>, WindowReport) {
        let n = self.n as f64;
        let span = self.first_t.map_or(0.0, |f| self.last_t - f).max(period);
        let empty = self.n == 0;
        let rms = |acc: &Acc, i: usize| if empty { f64::NAN } else { (acc.sum2[i] / n).sqrt() };
        let max = |acc: &Acc, i: usize| if empty { f64::NAN } else { acc.max[i] };
        let chat = |acc: &Acc, i: usize| if empty { f64::NAN } else { acc.chatter[i] / span };
        let metrics = (0..self.dof)
            .map(|i| JointMetrics {
                rmse: rms(&self.err, i),
                max_abs_error: max(&self.err, i),
                settling_time: if empty {
                    Settling::EmptyWindow
                } else if self.nan_e[i] {
                    Settling::NotComputable
                } else {
                    self.settle[i].map_or(Settling::Never, Settling::Settled)
                },
                rms_torque_cmd: rms(&self.cmd, i),
                max_abs_torque_cmd: max(&self.cmd, i),
                chattering_cmd: chat(&self.cmd, i),
                rms_torque_act: rms(&self.act, i),
                max_abs_torque_act: max(&self.act, i),
                chattering_act: chat(&self.act, i),
            })
            .collect();
        let null_reason = if empty {
            Some(match self.seen {
                Some(t) if t < self.start => format!(
                    "empty window: the run's last step was at {} s, before the window [{}, {}] s",
                    bus::secs_shown(bus::from_secs(t)),
                    self.start,
                    self.end
                ),
                Some(_) => format!("empty window: no step fell in [{}, {}] s", self.start, self.end),
                None => "empty window: the run recorded no step".into(),
            })
        } else {
            self.first_nan.map(|k| {
                format!("the window holds {} sample(s) with NaN (the first at step {k}); metrics over them are null", self.nan_samples)
            })
        };
        (metrics, WindowReport { samples: self.n, nan_samples: self.nan_samples, first_nan_step: self.first_nan, null_reason })
    }
}
