//! Blow-up detection: a run whose command or tracking error goes far past
//! its scale while every number stays finite (a clipped drive keeps the
//! plant finite) ends `unstable`, not `ok`.

use bus::{Command, Sensors};

use crate::scenario::Scenario;

/// How far above its scale a joint's error or command must go for the run
/// to be unstable.
pub const WARN_FACTOR: f64 = 100.0;

const J: usize = bus::MAX_DOF;

/// The first step at which a joint's quantity went past [`WARN_FACTOR`] ×
/// its scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The step.
    pub step: u64,
    /// Its sampling instant (s).
    pub t: f64,
    /// The scale at that step (the torque limit, or the reference's range
    /// so far, at least 1 rad).
    pub scale: f64,
}

/// Extremes and first crossings of every joint over the whole run (fixed
/// size, no allocation per step).
#[derive(Clone, Copy, Debug)]
pub struct Blowup {
    dof: usize,
    /// Each joint's torque limit (infinite: none).
    torque_scale: [f64; J],
    ref_min: [f64; J],
    ref_max: [f64; J],
    max_abs_error: [f64; J],
    max_abs_torque_cmd: [f64; J],
    error: [Option<Crossing>; J],
    command: [Option<Crossing>; J],
}

impl Blowup {
    /// A watch over the `dof` joints of `s`: the torque scale is each
    /// joint's `safety.torque_limit`, else the model's default
    /// ([`crate::safety::default_torque_limit`]), else none.
    pub fn new(s: &Scenario, dof: usize) -> Self {
        let mut torque_scale = [f64::INFINITY; J];
        for (j, scale) in torque_scale.iter_mut().enumerate().take(dof) {
            let limit = s.safety.torque_limit.get(j).filter(|l| l.is_finite());
            *scale = limit.or_else(|| crate::safety::default_torque_limit(s.robot.model)).unwrap_or(f64::INFINITY);
        }
        Blowup {
            dof,
            torque_scale,
            ref_min: [f64::INFINITY; J],
            ref_max: [f64::NEG_INFINITY; J],
            max_abs_error: [0.0; J],
            max_abs_torque_cmd: [0.0; J],
            error: [None; J],
            command: [None; J],
        }
    }

    /// Adds one step: its sensors `s` and command `c`.
    pub fn add(&mut self, s: &Sensors, c: &Command) {
        let t = bus::secs_shown(s.h.t);
        for j in 0..self.dof {
            let e = (s.q[j] - c.qref[j]).abs();
            let tau = c.tau[j].abs();
            self.ref_min[j] = self.ref_min[j].min(c.qref[j]);
            self.ref_max[j] = self.ref_max[j].max(c.qref[j]);
            self.max_abs_error[j] = self.max_abs_error[j].max(e);
            self.max_abs_torque_cmd[j] = self.max_abs_torque_cmd[j].max(tau);
            let range = (self.ref_max[j] - self.ref_min[j]).max(1.0);
            if self.error[j].is_none() && e > WARN_FACTOR * range {
                self.error[j] = Some(Crossing { step: s.h.step, t, scale: range });
            }
            if self.command[j].is_none() && tau > WARN_FACTOR * self.torque_scale[j] {
                self.command[j] = Some(Crossing { step: s.h.step, t, scale: self.torque_scale[j] });
            }
        }
    }

    /// Every crossing: (joint from 0, whether of the command, crossing).
    fn crossings(&self) -> impl Iterator<Item = (usize, bool, Crossing)> + '_ {
        (0..self.dof).flat_map(move |j| {
            [(false, self.error[j]), (true, self.command[j])].into_iter().filter_map(move |(cmd, c)| c.map(|c| (j, cmd, c)))
        })
    }

    /// The sentence of one crossing (no commas: it goes into a CSV cell).
    fn describe(&self, j: usize, command: bool, c: &Crossing) -> String {
        if command {
            format!(
                "joint {}: max |tau_cmd| = {:.3e} N·m; over {WARN_FACTOR} × its torque limit ({} N·m) from t = {} s (step {}): the command blew up",
                j + 1,
                self.max_abs_torque_cmd[j],
                c.scale,
                c.t,
                c.step
            )
        } else {
            format!(
                "joint {}: max |e| = {:.3e} rad; over {WARN_FACTOR} × the reference's scale ({:.3} rad: its range so far or 1) from t = {} s (step {}): it does not track",
                j + 1,
                self.max_abs_error[j],
                c.scale,
                c.t,
                c.step
            )
        }
    }

    /// One line per joint and quantity that crossed, by joint, the error first.
    pub fn warnings(&self) -> Vec<String> {
        self.crossings().map(|(j, cmd, c)| self.describe(j, cmd, &c)).collect()
    }

    /// The earliest step at which any joint's error or command crossed.
    pub fn first_step(&self) -> Option<u64> {
        self.crossings().map(|(_, _, c)| c.step).min()
    }

    /// Why the run is unstable: the earliest crossing (and how many others
    /// the warnings list); `None` when nothing crossed.
    pub fn reason(&self) -> Option<String> {
        let first = self.crossings().min_by_key(|(_, _, c)| c.step)?;
        let others = self.crossings().count() - 1;
        let more = if others > 0 { format!(" ({others} more in the warnings)") } else { String::new() };
        Some(format!("{}{more}", self.describe(first.0, first.1, &first.2)))
    }
}
