//! The safety policy at the actuator boundary, in the order
//! command → actuator faults → drive limit → plant. A command that holds NaN
//! or Inf is caught on the command ([`Safety::command`]: zeroed, switched off
//! or aborted); the torque limit acts on the torque the drive would apply
//! after the faults ([`Safety::limit`]): it is saturated to ±limit, switched
//! off (safe torque off: zero torque from then on) or aborts the run, so the
//! applied torque never exceeds the limit.
//!
//! The position and velocity limits act on the plant's true state at the
//! step's sample instant ([`Safety::state`], before the command): a state
//! beyond its limit is flagged and counted under every policy; safe torque
//! off then latches the torque off and abort stops the run, while saturate
//! only records it (a torque limit cannot bring a joint back inside its
//! range; the drives' own torque limit still applies).

use serde::{Deserialize, Serialize};

/// What to do with an unsafe command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SafetySpec {
    /// Symmetric torque limit (N·m), per joint: `torque_limit = 100` on
    /// every joint or one value per joint; `inf` for no limit on a joint.
    /// Left out, it is filled in when the scenario is loaded (so
    /// `config.toml` shows it): for a `robot.urdf` robot the URDF's
    /// `<limit effort>` per joint, else the model's default on every joint
    /// (planar2 1000, elbow3 5000, puma560 100000, srs4 1000, exo3 5000,
    /// chain 10000), above the largest torque any shipped scenario commands
    /// on that robot (ten times it, but for elbow3: 1.25 times FNN-PPCM's
    /// 4.0e3 N·m at t = 0), so that only a blown-up command is clipped (and
    /// counted as a safety event).
    pub torque_limit: plant::PerJoint,
    /// Position range `[lower, upper]` per joint (rad or m); none if
    /// empty, `[-inf, inf]` for no limit on a joint. Left out for a
    /// `robot.urdf` robot, it is the URDF's `<limit lower upper>` per joint.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub position_limit: Vec<[f64; 2]>,
    /// Symmetric velocity limit per joint (rad/s or m/s); none if empty,
    /// `inf` for no limit on a joint. Left out for a `robot.urdf` robot, it
    /// is the URDF's `<limit velocity>` per joint.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub velocity_limit: Vec<f64>,
    /// What to do: on a torque beyond its limit, clip it (`saturate`),
    /// latch safe torque off, or abort; on a position or velocity beyond
    /// its limit, only flag it (`saturate`), latch safe torque off, or abort.
    pub policy: Policy,
}

/// The torque limit (N·m, every joint) of a scenario that sets none, by
/// model: at least ten times the largest torque a shipped scenario
/// commands on it (puma560 8.5e3, 003 s3-ic3; exo3 332; planar2 100; srs4
/// 54; the chain rotor 9.6), but for elbow3: 5e3, a drive sized for 000
/// FNN-PPCM's 4.0e3 N·m spike at t = 0 (no lower: that spike would be
/// clipped and the paper's run changed), so that a blown-up command is
/// clipped where such a drive saturates (the others peak at 1.7e3).
/// `None` for a URDF robot, whose limits are its `<limit effort>`.
pub fn default_torque_limit(model: plant::config::ModelName) -> Option<f64> {
    use plant::config::ModelName as M;
    match model {
        M::Planar2 | M::Srs4 => Some(1e3),
        M::Elbow3 => Some(5e3),
        M::Puma560 => Some(1e5),
        M::Exo3 => Some(5e3),
        M::Chain => Some(1e4),
        M::Urdf => None,
    }
}

/// Trace bits of the `safety` column.
pub mod flag {
    /// A torque was clipped to its limit.
    pub const SATURATED: u32 = 1;
    /// Safe torque off is latched.
    pub const TORQUE_OFF: u32 = 2;
    /// The command held NaN or Inf.
    pub const NON_FINITE: u32 = 4;
    /// A joint position was outside its limits.
    pub const POSITION: u32 = 8;
    /// A joint speed was beyond its limit.
    pub const VELOCITY: u32 = 16;
}

/// The policy's state in one run.
#[derive(Clone, Debug)]
pub struct Safety {
    limit: [f64; bus::MAX_DOF],
    lower: [f64; bus::MAX_DOF],
    upper: [f64; bus::MAX_DOF],
    speed: [f64; bus::MAX_DOF],
    policy: Policy,
    dof: usize,
    off: bool,
    /// Steps at which the policy acted or flagged a limit.
    pub events: u64,
    /// First step at which it acted.
    pub first: Option<u64>,
    /// Steps with a position outside its limits.
    pub position_steps: u64,
    /// Steps with a speed beyond its limit.
    pub velocity_steps: u64,
}

impl Safety {
    /// The policy of a scenario for `dof` joints.
    pub fn new(spec: &SafetySpec, dof: usize) -> Self {
        let mut limit = [f64::INFINITY; bus::MAX_DOF];
        for (j, l) in limit.iter_mut().enumerate().take(dof) {
            *l = spec.torque_limit.get(j).unwrap_or(f64::INFINITY);
        }
        let (mut lower, mut upper, mut speed) =
            ([f64::NEG_INFINITY; bus::MAX_DOF], [f64::INFINITY; bus::MAX_DOF], [f64::INFINITY; bus::MAX_DOF]);
        for (i, [lo, hi]) in spec.position_limit.iter().enumerate() {
            (lower[i], upper[i]) = (*lo, *hi);
        }
        for (l, v) in speed.iter_mut().zip(&spec.velocity_limit) {
            *l = *v;
        }
        Safety {
            limit,
            lower,
            upper,
            speed,
            policy: spec.policy,
            dof,
            off: false,
            events: 0,
            first: None,
            position_steps: 0,
            velocity_steps: 0,
        }
    }

    fn act(&mut self, k: u64) {
        self.events += 1;
        self.first.get_or_insert(k);
    }

    /// Checks the command `tau` of step `k` for NaN or Inf (before the
    /// faults): such entries become 0, and the policy switches the torque
    /// off or asks to abort (`Err`). Returns the step's safety bits so far.
    pub fn command(&mut self, tau: &mut bus::Joints, k: u64) -> Result<u32, String> {
        let mut bits = 0;
        for v in tau.iter_mut().take(self.dof) {
            if !v.is_finite() {
                bits |= flag::NON_FINITE;
                *v = 0.0;
            }
        }
        if bits != 0 {
            match self.policy {
                Policy::Abort => {
                    self.act(k);
                    return Err(format!("the controller commanded a non-finite torque at step {k} (safety policy: abort)"));
                }
                Policy::SafeTorqueOff => self.off = true,
                Policy::Saturate => {}
            }
        }
        Ok(bits)
    }

    /// Checks the true state `(q, q̇)` of step `k` against the position and
    /// velocity limits: a joint beyond one sets its bit, and the policy
    /// switches the torque off (latched) or asks to abort (`Err`); under
    /// saturate the bits are only recorded. Returns `bits` with the state's.
    pub fn state(&mut self, q: &bus::Joints, qd: &bus::Joints, k: u64, bits: u32) -> Result<u32, String> {
        let mut own = 0;
        let mut why = None;
        for i in 0..self.dof {
            if q[i] < self.lower[i] || q[i] > self.upper[i] {
                own |= flag::POSITION;
                why.get_or_insert_with(|| {
                    format!("joint {} at {} is outside its position limits [{}, {}]", i + 1, q[i], self.lower[i], self.upper[i])
                });
            }
            if qd[i].abs() > self.speed[i] {
                own |= flag::VELOCITY;
                why.get_or_insert_with(|| format!("joint {} at {} /s is beyond its velocity limit {}", i + 1, qd[i], self.speed[i]));
            }
        }
        self.position_steps += u64::from(own & flag::POSITION != 0);
        self.velocity_steps += u64::from(own & flag::VELOCITY != 0);
        if let Some(why) = why {
            match self.policy {
                Policy::Abort => {
                    self.act(k);
                    return Err(format!("{why} at step {k} (safety policy: abort)"));
                }
                Policy::SafeTorqueOff => self.off = true,
                Policy::Saturate => {}
            }
        }
        Ok(bits | own)
    }

    /// The drive limit on a mid-period torque switch `tau` (an actuator
    /// fault starting or ending between two actuations): zero under safe
    /// torque off, else clipped to ±limit whatever the policy (a policy acts
    /// at the actuation instants; the switch is not a step, so it neither
    /// latches nor aborts nor counts as an event).
    pub fn deliver(&self, tau: &mut bus::Joints) {
        for (i, v) in tau.iter_mut().enumerate().take(self.dof) {
            *v = if self.off { 0.0 } else { v.clamp(-self.limit[i], self.limit[i]) };
        }
    }

    /// The drive limit on `tau`, the torque after the actuator faults, at
    /// step `k` whose command gave `bits`: beyond its limit a torque is
    /// clipped, switched off (latched) or aborts the run (`Err`); under safe
    /// torque off every torque is 0. Returns the step's safety bits.
    pub fn limit(&mut self, tau: &mut bus::Joints, k: u64, bits: u32) -> Result<u32, String> {
        let mut bits = bits;
        for (i, v) in tau.iter().enumerate().take(self.dof) {
            if v.abs() > self.limit[i] {
                bits |= flag::SATURATED;
            }
        }
        if bits & flag::SATURATED != 0 {
            match self.policy {
                Policy::Abort => {
                    self.act(k);
                    return Err(format!("the drive would apply a torque beyond its limit at step {k} (safety policy: abort)"));
                }
                Policy::SafeTorqueOff => self.off = true,
                Policy::Saturate => {
                    for (i, v) in tau.iter_mut().enumerate().take(self.dof) {
                        *v = v.clamp(-self.limit[i], self.limit[i]);
                    }
                }
            }
        }
        if bits != 0 {
            self.act(k);
        }
        if self.off {
            tau.iter_mut().for_each(|v| *v = 0.0);
            bits |= flag::TORQUE_OFF;
            bits &= !flag::SATURATED;
        }
        Ok(bits)
    }
}
