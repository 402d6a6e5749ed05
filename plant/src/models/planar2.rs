//! `planar2`: the 2-link vertical planar arm with point masses at the link
//! tips (docs/papers/002.md §6.2, after Lewis, Dawson & Abdallah). Joint 1 is measured
//! from the horizontal, joint 2 relative to link 1.

use serde::{Deserialize, Serialize};

use crate::chain::{ChainSpec, Convention, LinkSpec};
use crate::{Dynamics, Matrix, Terms, Vector};

/// Parameters of [`Planar2`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Planar2Params {
    /// Tip mass of link 1 (kg).
    pub m1: f64,
    /// Tip mass of link 2 (kg).
    pub m2: f64,
    /// Length of link 1 (m).
    pub l1: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Gravity (m/s²).
    pub g: f64,
}

impl Default for Planar2Params {
    fn default() -> Self {
        Planar2Params { m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0, g: 9.8 }
    }
}

/// Closed-form model of docs/papers/002.md §6.2.
#[derive(Clone, Debug)]
pub struct Planar2 {
    /// The parameters.
    pub p: Planar2Params,
}

impl Planar2 {
    /// The equivalent DH chain: the base z axis is the (horizontal) joint
    /// axis, gravity acts along −y.
    pub fn chain(p: &Planar2Params) -> ChainSpec {
        ChainSpec {
            convention: Convention::Standard,
            gravity: [0.0, -p.g, 0.0],
            link: vec![
                LinkSpec::dh(p.l1, 0.0, 0.0, 0.0).body(p.m1, [0.0; 3], [0.0; 3]),
                LinkSpec::dh(p.l2, 0.0, 0.0, 0.0).body(p.m2, [0.0; 3], [0.0; 3]),
            ],
        }
    }
}

impl Dynamics<2> for Planar2 {
    fn mass_matrix(&self, q: &Vector<2>) -> Matrix<2> {
        let Planar2Params { m1, m2, l1, l2, .. } = self.p;
        let c2 = q[1].cos();
        let b11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let b12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        Matrix::<2>::new(b11, b12, b12, m2 * l2 * l2)
    }
    fn coriolis(&self, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
        let h = self.p.m2 * self.p.l1 * self.p.l2 * q[1].sin();
        Vector::<2>::new(-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0])
    }
    fn gravity(&self, q: &Vector<2>) -> Vector<2> {
        let Planar2Params { m1, m2, l1, l2, g } = self.p;
        let c12 = (q[0] + q[1]).cos();
        Vector::<2>::new((m1 + m2) * g * l1 * q[0].cos() + m2 * g * l2 * c12, m2 * g * l2 * c12)
    }
    fn coriolis_matrix(&self, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2> {
        let h = self.p.m2 * self.p.l1 * self.p.l2 * q[1].sin();
        Matrix::<2>::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0)
    }
    fn terms(&self, q: &Vector<2>, qd: &Vector<2>) -> Terms<2> {
        Terms { m: self.mass_matrix(q), cqd: self.coriolis(q, qd), g: self.gravity(q) }
    }
}
