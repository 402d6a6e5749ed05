//! Baseline laws that close a loop with no adaptation: PD, PD with gravity
//! compensation, and computed-torque control (docs/papers/003.md §5.9).

use serde::{Deserialize, Serialize};

use plant::{Dynamics, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// Gains of the PD laws: `τ = −Kp e − Kd ė (+ G0(q))`, `e = q − q_d`.
/// No paper specifies them: cosim's defaults are Kp = 100 N·m/rad and
/// Kd = 20 N·m·s/rad on every joint, a starting point to tune.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gain (N·m/rad).
    #[serde(default = "kp100")]
    pub kp: PerJoint,
    /// Derivative gain (N·m·s/rad).
    #[serde(default = "kd20")]
    pub kd: PerJoint,
}

fn kp100() -> PerJoint {
    100.0.into()
}

/// PD, optionally with the nominal gravity torque added.
pub struct Pd<const N: usize> {
    kp: Vector<N>,
    kd: Vector<N>,
    gravity: Option<Box<dyn Dynamics<N>>>,
}

impl<const N: usize> Pd<N> {
    /// PD; with `Some(model)` its gravity is compensated.
    pub fn new(g: &PdGains, gravity: Option<Box<dyn Dynamics<N>>>) -> Self {
        Pd { kp: g.kp.vec(), kd: g.kd.vec(), gravity }
    }
}

impl<const N: usize> Law<N> for Pd<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let mut tau = -self.kp.component_mul(&e) - self.kd.component_mul(&ed);
        if let Some(m) = &self.gravity {
            tau += m.gravity(q);
        }
        Output { tau, s: ed + e, aux: [0.0; bus::AUX] }
    }
}

/// Gains of computed-torque control (docs/papers/003.md §5.9: Kp = 150, Kd = 20).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CtcGains {
    /// Proportional gain (1/s²).
    #[serde(default = "kp150")]
    pub kp: PerJoint,
    /// Derivative gain (1/s).
    #[serde(default = "kd20")]
    pub kd: PerJoint,
}

fn kp150() -> PerJoint {
    PerJoint::All(150.0)
}
fn kd20() -> PerJoint {
    PerJoint::All(20.0)
}

impl Default for CtcGains {
    fn default() -> Self {
        CtcGains { kp: kp150(), kd: kd20() }
    }
}

/// `τ = M0(q)(q̈_d − Kd ė − Kp e) + C0(q,q̇)q̇ + G0(q)`.
pub struct Ctc<const N: usize> {
    kp: Vector<N>,
    kd: Vector<N>,
    model: Box<dyn Dynamics<N>>,
}

impl<const N: usize> Ctc<N> {
    /// CTC on the nominal `model`.
    pub fn new(g: &CtcGains, model: Box<dyn Dynamics<N>>) -> Self {
        Ctc { kp: g.kp.vec(), kd: g.kd.vec(), model }
    }
}

impl<const N: usize> Law<N> for Ctc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let v = r.qdd - self.kd.component_mul(&ed) - self.kp.component_mul(&e);
        Output { tau: computed_torque(&*self.model, q, qd, &v), s: ed, aux: [0.0; bus::AUX] }
    }
}
