//! Joint friction: viscous plus Coulomb, the Coulomb part either a hard
//! `sign(q̇)` (docs/papers/000.md, docs/papers/003.md) or `tanh(q̇/width)` (docs/papers/001.md, 002, 004).

use serde::{Deserialize, Serialize};

use crate::{PerJoint, Vector, sign};

/// Friction of every joint (N·m): `F_i = b_i q̇_i + c_i s(q̇_i)`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct FrictionSpec {
    /// Viscous coefficients `b_i` (N·m·s/rad): per joint, none if empty.
    pub viscous: PerJoint,
    /// Coulomb levels `c_i` (N·m): per joint, none if empty.
    pub coulomb: PerJoint,
    /// Width of the tanh smoothing (rad/s); 0 uses `sign(q̇)` with sign(0) = 0.
    pub tanh_width: f64,
}

/// Friction model with fixed-size per-joint coefficients.
#[derive(Clone, Copy, Debug)]
pub struct Friction<const N: usize> {
    viscous: Vector<N>,
    coulomb: Vector<N>,
    width: f64,
}

impl<const N: usize> Friction<N> {
    /// Builds from a spec; empty lists mean zero.
    pub fn new(spec: &FrictionSpec) -> Self {
        let pick = |v: &PerJoint| Vector::<N>::from_fn(|i, _| v.get(i).unwrap_or(0.0));
        Friction { viscous: pick(&spec.viscous), coulomb: pick(&spec.coulomb), width: spec.tanh_width }
    }

    /// No friction.
    pub fn none() -> Self {
        Friction { viscous: Vector::zeros(), coulomb: Vector::zeros(), width: 0.0 }
    }

    /// Friction torque at joint velocity `qd`.
    #[inline]
    pub fn torque(&self, qd: &Vector<N>) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| {
            let s = if self.width > 0.0 { (qd[i] / self.width).tanh() } else { sign(qd[i]) };
            self.viscous[i] * qd[i] + self.coulomb[i] * s
        })
    }
}
