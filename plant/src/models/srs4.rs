//! `srs4`: the 4-DOF SRS-type surrogate of docs/papers/001.md §2.4 (yaw, shoulder
//! pitch, upper-arm roll, elbow pitch; wrist locked and lumped into link 4).
//! Defined by its DH table only; the generic chain computes its dynamics.

use std::f64::consts::FRAC_PI_2;

use crate::chain::{ChainSpec, Convention, LinkSpec};

/// The docs/papers/001.md §2.4 table: standard DH, inertial data in DH frame `i`,
/// armature (0.4, 0.4, 0.2, 0.2) kg·m².
pub fn chain() -> ChainSpec {
    ChainSpec {
        convention: Convention::Standard,
        gravity: [0.0, 0.0, -9.81],
        link: vec![
            LinkSpec::dh(0.0, -FRAC_PI_2, 0.34, 0.0).body(4.0, [0.0, 0.05, 0.0], [0.030, 0.010, 0.030]).armature(0.4),
            LinkSpec::dh(0.0, FRAC_PI_2, 0.0, 0.0).body(4.0, [0.0, 0.0, 0.10], [0.040, 0.040, 0.010]).armature(0.4),
            LinkSpec::dh(0.0, FRAC_PI_2, 0.40, 0.0).body(3.0, [0.0, -0.10, 0.0], [0.030, 0.008, 0.030]).armature(0.2),
            LinkSpec::dh(0.0, -FRAC_PI_2, 0.0, 0.0).body(3.5, [0.0, 0.0, 0.20], [0.050, 0.050, 0.008]).armature(0.2),
        ],
    }
}
