//! `faults.csv`: the steps at which every fault became active and inactive
//! at the boundary, for any number of faults (the trace's `fault` column is
//! a 64-bit mask and shows faults 1–64 only).
//!
//! A fault is active at step `k` when it acts at the step's sampling
//! instant (the rule of the trace's `fault` column:
//! [`crate::boundary::Boundary::active`]), live faults and `--clear`
//! included. Each interval of activity is one row
//! `fault,target,joint,kind,step_on,step_off`: active in steps
//! `step_on..step_off` (`step_off` empty: until the run's last step). A
//! fault that never acted has one row with both steps empty.

use std::fmt::Write as _;

use crate::boundary::{Boundary, FaultFlags};

/// One interval of activity of a fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    /// Fault index (0-based, in the boundary's order).
    pub fault: usize,
    /// First active step.
    pub on: u64,
    /// First step after it no longer acts (None: active to the end).
    pub off: Option<u64>,
}

/// The intervals of activity of every fault, built step by step.
#[derive(Clone, Debug, Default)]
pub struct FaultLog {
    /// Per fault: the step it became active, while it is.
    since: Vec<Option<u64>>,
    spans: Vec<Span>,
}

impl FaultLog {
    /// A log for `faults` scheduled faults (live ones are added as they come).
    pub fn new(faults: usize) -> Self {
        FaultLog { since: vec![None; faults], spans: Vec::with_capacity(2 * faults) }
    }

    /// Records which faults of `b` act at step `step` (sampling instant
    /// `t`, s) and returns the trace's `fault` mask (faults 1–64).
    pub fn observe(&mut self, b: &Boundary, step: u64, t: f64) -> FaultFlags {
        let n = b.faults().len();
        if self.since.len() < n {
            // A live fault was added (not on the scheduled step path).
            self.since.resize(n, None);
        }
        let mut bits = 0;
        for i in 0..n {
            let on = b.active(i, t);
            if on && i < 64 {
                bits |= 1 << i;
            }
            match (on, self.since[i]) {
                (true, None) => self.since[i] = Some(step),
                (false, Some(from)) => {
                    self.spans.push(Span { fault: i, on: from, off: Some(step) });
                    self.since[i] = None;
                }
                _ => {}
            }
        }
        bits
    }

    /// Every interval, by fault then onset, the open ones ending with the run.
    pub fn spans(&self) -> Vec<Span> {
        let mut v = self.spans.clone();
        v.extend(self.since.iter().enumerate().filter_map(|(i, s)| s.map(|on| Span { fault: i, on, off: None })));
        v.sort_by_key(|s| (s.fault, s.on));
        v
    }

    /// The text of `faults.csv` for the faults of `b`.
    pub fn csv(&self, b: &Boundary) -> String {
        let mut out = String::from("fault,target,joint,kind,step_on,step_off\n");
        let spans = self.spans();
        for (i, f) in b.faults().iter().enumerate() {
            let target = format!("{:?}", f.target).to_lowercase();
            let joint = match (f.target, f.joint) {
                (crate::faults::Target::Link, _) => String::new(),
                (_, Some(j)) => j.to_string(),
                (_, None) => "all".into(),
            };
            let head = format!("{},{target},{joint},{}", i + 1, f.kind());
            let mut any = false;
            for s in spans.iter().filter(|s| s.fault == i) {
                let off = s.off.map_or(String::new(), |k| k.to_string());
                let _ = writeln!(out, "{head},{},{off}", s.on);
                any = true;
            }
            if !any {
                let _ = writeln!(out, "{head},,");
            }
        }
        out
    }
}
