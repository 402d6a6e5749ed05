//! `exo3`: the 3-DOF shoulder–elbow exoskeleton surrogate of docs/papers/004.md §2.3.
//! Joint 1 vertical, joint 2 measured from the downward vertical, joint 3
//! relative to link 2; links 2 and 3 are slender rods.

use serde::{Deserialize, Serialize};

use crate::chain::{ChainSpec, Convention, LinkSpec};
use crate::{Dynamics, Matrix, Vector};

/// Parameters of [`Exo3`] (docs/papers/004.md §2.3 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Exo3Params {
    /// Yaw inertia of link 1 (kg·m²).
    pub i1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Centre of mass of link 2 from joint 2 (m).
    pub lc2: f64,
    /// Transverse inertia of link 2 about its centre of mass (kg·m²).
    pub i2: f64,
    /// Mass of link 3 (kg).
    pub m3: f64,
    /// Length of link 3 (m): where the tip is, which a Cartesian reference
    /// tracks (the dynamics see link 3 through `m3`, `lc3` and `i3`).
    pub l3: f64,
    /// Centre of mass of link 3 from joint 3 (m).
    pub lc3: f64,
    /// Transverse inertia of link 3 about its centre of mass (kg·m²).
    pub i3: f64,
    /// Gravity (m/s²).
    pub g: f64,
    /// Reflected rotor inertia per joint (kg·m²), default 0.
    pub armature: [f64; 3],
}

impl Default for Exo3Params {
    fn default() -> Self {
        Exo3Params {
            i1: 0.05,
            m2: 4.0,
            l2: 0.30,
            lc2: 0.15,
            i2: 4.0 * 0.30 * 0.30 / 12.0,
            m3: 2.5,
            l3: 0.35,
            lc3: 0.17,
            i3: 2.5 * 0.35 * 0.35 / 12.0,
            g: 9.81,
            armature: [0.0; 3],
        }
    }
}

/// Closed-form model of docs/papers/004.md §2.3.
#[derive(Clone, Debug)]
pub struct Exo3 {
    /// The parameters.
    pub p: Exo3Params,
}

impl Exo3 {
    /// The equivalent DH chain.
    pub fn chain(p: &Exo3Params) -> ChainSpec {
        use std::f64::consts::FRAC_PI_2;
        ChainSpec {
            convention: Convention::Standard,
            gravity: [0.0, 0.0, -p.g],
            link: vec![
                LinkSpec::dh(0.0, FRAC_PI_2, 0.0, 0.0).body(0.0, [0.0; 3], [0.0, p.i1, 0.0]).armature(p.armature[0]),
                LinkSpec::dh(p.l2, 0.0, 0.0, -FRAC_PI_2).body(p.m2, [p.lc2 - p.l2, 0.0, 0.0], [0.0, p.i2, p.i2]).armature(p.armature[1]),
                LinkSpec::dh(p.l3, 0.0, 0.0, 0.0).body(p.m3, [p.lc3 - p.l3, 0.0, 0.0], [0.0, p.i3, p.i3]).armature(p.armature[2]),
            ],
        }
    }

    fn shorthands(&self, q: &Vector<3>) -> (f64, f64, f64, f64, f64) {
        let p = &self.p;
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let a2 = p.m2 * p.lc2 * p.lc2 + p.i2;
        let h2 = a2 * s2 * c2 + p.i3 * s23 * c23 + p.m3 * (p.l2 * s2 + p.lc3 * s23) * (p.l2 * c2 + p.lc3 * c23);
        let h3 = p.i3 * s23 * c23 + p.m3 * (p.l2 * s2 + p.lc3 * s23) * p.lc3 * c23;
        let h = p.m3 * p.l2 * p.lc3 * q[2].sin();
        (a2, h2, h3, h, s23)
    }
}

impl Dynamics<3> for Exo3 {
    fn mass_matrix(&self, q: &Vector<3>) -> Matrix<3> {
        let p = &self.p;
        let (a2, _, _, _, s23) = self.shorthands(q);
        let s2 = q[1].sin();
        let c3 = q[2].cos();
        let r = p.l2 * s2 + p.lc3 * s23;
        let m11 = p.i1 + a2 * s2 * s2 + p.i3 * s23 * s23 + p.m3 * r * r + p.armature[0];
        let m22 = a2 + p.i3 + p.m3 * (p.l2 * p.l2 + p.lc3 * p.lc3 + 2.0 * p.l2 * p.lc3 * c3) + p.armature[1];
        let m23 = p.i3 + p.m3 * (p.lc3 * p.lc3 + p.l2 * p.lc3 * c3);
        let m33 = p.i3 + p.m3 * p.lc3 * p.lc3 + p.armature[2];
        Matrix::<3>::new(m11, 0.0, 0.0, 0.0, m22, m23, 0.0, m23, m33)
    }
    fn coriolis(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.coriolis_matrix(q, qd) * qd
    }
    fn gravity(&self, q: &Vector<3>) -> Vector<3> {
        let p = &self.p;
        let s2 = q[1].sin();
        let s23 = (q[1] + q[2]).sin();
        let g3 = p.m3 * p.lc3 * p.g * s23;
        Vector::<3>::new(0.0, (p.m2 * p.lc2 + p.m3 * p.l2) * p.g * s2 + g3, g3)
    }
    fn coriolis_matrix(&self, q: &Vector<3>, qd: &Vector<3>) -> Matrix<3> {
        let (_, h2, h3, h, _) = self.shorthands(q);
        Matrix::<3>::new(
            h2 * qd[1] + h3 * qd[2],
            h2 * qd[0],
            h3 * qd[0],
            -h2 * qd[0],
            -h * qd[2],
            -h * (qd[1] + qd[2]),
            -h3 * qd[0],
            h * qd[1],
            0.0,
        )
    }
}
