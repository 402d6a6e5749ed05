//! Rigid-body manipulator models, friction, disturbances, model uncertainty
//! and integrators: the "drive electronics" side of cosim.
//!
//! Every model implements [`Dynamics`] for a fixed joint count `N` (const
//! generic, fixed-size nalgebra types, no heap on the hot path). The generic
//! [`chain::SerialChain`] builds any robot from a DH table; the named models in
//! [`models`] add the closed forms of the specs, which the tests check against
//! the chain.

pub mod chain;
pub mod config;
pub mod disturbance;
pub mod dynamics;
pub mod friction;
pub mod integrator;
pub mod models;
pub mod plant;

pub use dynamics::{Dynamics, Terms};
pub use plant::Plant;

/// Joint-space vector of `N` joints.
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// `N`×`N` joint-space matrix.
pub type Matrix<const N: usize> = nalgebra::SMatrix<f64, N, N>;
/// Cartesian 3-vector.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix (rotations, inertia tensors).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// `sign(x)` with `sign(0) = 0`, as every spec asks.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `sig^a(x) = |x|^a sign(x)`, with `sig^a(0) = 0`.
#[inline]
pub fn sig(x: f64, a: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x.abs().powf(a) * sign(x) }
}
