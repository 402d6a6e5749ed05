//! Rigid-body manipulator models, friction, disturbances, model uncertainty
//! and integrators: the "drive electronics" side of cosim.
//!
//! Every model implements [`Dynamics`] for a fixed joint count `N` (const
//! generic, fixed-size nalgebra types, no heap on the hot path). The generic
//! [`chain::SerialChain`] builds any robot from a DH table; the named models in
//! [`models`] add the closed forms of the specs, which the tests check against
//! the chain.

pub mod bounded;
pub mod chain;
pub mod config;
pub mod disturbance;
pub mod drive;
pub mod dynamics;
pub mod external;
pub mod field;
pub mod fmu_interface;
pub mod friction;
pub mod integrator;
pub mod math;
pub mod models;
pub mod per_joint;
pub mod plant;
pub mod tip;
pub mod urdf;

pub use dynamics::{Dynamics, Terms};
pub use field::FieldError;
pub use per_joint::PerJoint;
pub use plant::Plant;

/// Joint-space vector of `N` joints.
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// `N`×`N` joint-space matrix.
pub type Matrix<const N: usize> = nalgebra::SMatrix<f64, N, N>;
/// Cartesian 3-vector.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix (rotations, inertia tensors).
pub type Mat3 = nalgebra::Matrix3<f64>;

pub use math::{sig, sign};
