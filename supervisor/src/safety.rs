//! The safety policy at the actuator boundary: a commanded torque that is
//! NaN, infinite or beyond the configured limit is saturated, switched off
//! (safe torque off: zero torque from then on) or aborts the run.

use serde::{Deserialize, Serialize};

/// What to do with an unsafe command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// Clip to ±limit (a non-finite torque becomes 0).
    #[default]
    Saturate,
    /// Zero torque from this step on (latched).
    SafeTorqueOff,
    /// Stop the run with status aborted.
    Abort,
}

/// `[safety]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SafetySpec {
    /// Symmetric torque limit per joint (N·m); none if empty, `inf` for
    /// no limit on a joint. Left out for a `robot.urdf` robot, it is the
    /// URDF's `<limit effort>` per joint (filled in when the scenario is
    /// loaded, so `config.toml` shows it).
    pub torque_limit: Vec<f64>,
    /// What to do.
    pub policy: Policy,
}

/// Trace bits of the `safety` column.
pub mod flag {
    /// A torque was clipped to its limit.
    pub const SATURATED: u32 = 1;
    /// Safe torque off is latched.
    pub const TORQUE_OFF: u32 = 2;
    /// The command held NaN or Inf.
    pub const NON_FINITE: u32 = 4;
}

/// The policy's state in one run.
#[derive(Clone, Debug)]
pub struct Safety {
    limit: [f64; bus::MAX_DOF],
    policy: Policy,
    dof: usize,
    off: bool,
    /// Steps at which the policy acted.
    pub events: u64,
    /// First step at which it acted.
    pub first: Option<u64>,
}

impl Safety {
    /// The policy of a scenario for `dof` joints.
    pub fn new(spec: &SafetySpec, dof: usize) -> Self {
        let mut limit = [f64::INFINITY; bus::MAX_DOF];
        for (l, v) in limit.iter_mut().zip(&spec.torque_limit) {
            *l = *v;
        }
        Safety { limit, policy: spec.policy, dof, off: false, events: 0, first: None }
    }

    /// Checks (and fixes) `tau` at step `k`; `Err` asks to abort.
    pub fn apply(&mut self, tau: &mut bus::Joints, k: u64) -> Result<u32, String> {
        let mut bits = 0;
        for (i, v) in tau.iter().enumerate().take(self.dof) {
            if !v.is_finite() {
                bits |= flag::NON_FINITE;
            } else if v.abs() > self.limit[i] {
                bits |= flag::SATURATED;
            }
        }
        if bits != 0 {
            self.events += 1;
            self.first.get_or_insert(k);
            match self.policy {
                Policy::Abort => {
                    let what = if bits & flag::NON_FINITE != 0 { "a non-finite torque" } else { "a torque beyond its limit" };
                    return Err(format!("the controller commanded {what} at step {k} (safety policy: abort)"));
                }
                Policy::SafeTorqueOff => self.off = true,
                Policy::Saturate => {
                    for (i, v) in tau.iter_mut().enumerate().take(self.dof) {
                        *v = if v.is_finite() { v.clamp(-self.limit[i], self.limit[i]) } else { 0.0 };
                    }
                }
            }
        }
        if self.off {
            tau.iter_mut().for_each(|v| *v = 0.0);
            bits |= flag::TORQUE_OFF;
            bits &= !flag::SATURATED;
        }
        Ok(bits)
    }
}
