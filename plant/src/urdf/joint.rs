//! The moving joints of a chain: their kind, limits and motion.

use urdf_rs::JointType;

use super::transform::{Transform, axis_angle};
use crate::Vec3;

/// A joint of the chain that moves: one degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis within position limits (rad).
    Revolute,
    /// Rotation about the axis without position limits (rad).
    Continuous,
    /// Translation along the axis (m).
    Prismatic,
}

impl JointKind {
    /// The one-DOF kinds; `None` for fixed, floating, planar and spherical.
    pub fn of(t: &JointType) -> Option<Self> {
        match t {
            JointType::Revolute => Some(JointKind::Revolute),
            JointType::Continuous => Some(JointKind::Continuous),
            JointType::Prismatic => Some(JointKind::Prismatic),
            _ => None,
        }
    }

    /// Its URDF name: `revolute`, `continuous` or `prismatic`.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }

    /// True for revolute and continuous joints.
    pub fn rotates(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }

    /// The joint's motion at position `q` about or along the unit `axis`:
    /// the transform from the child link frame into the joint frame.
    pub fn motion(self, axis: &Vec3, q: f64) -> Transform {
        if self.rotates() { Transform::rotation(axis_angle(axis, q)) } else { Transform::translation(axis * q) }
    }
}

/// The URDF name of a joint type (`revolute`, `fixed`, …).
pub fn type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// A joint's `<limit>`, for the supervisor's safety limits. `None` means
/// no limit: a continuous joint has no position limits, and a value the
/// URDF leaves out is `None` (urdf-rs reads an omitted `<limit>` of URDF
/// 1.0 as zeros and an omitted attribute of URDF 1.2 as infinite; both
/// become `None`, so do `lower = upper = 0`, a zero velocity and a zero
/// effort, which no real joint has).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower and upper position (rad or m).
    pub position: Option<(f64, f64)>,
    /// Largest speed (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Largest torque or force (N·m or N).
    pub effort: Option<f64>,
}

impl JointLimits {
    /// The limits of a joint of `kind` from its `<limit>`.
    pub fn from_urdf(kind: JointKind, l: &urdf_rs::JointLimit) -> Self {
        let given = |v: f64| (v.is_finite() && v != 0.0).then_some(v.abs());
        let position = match kind {
            JointKind::Continuous => None,
            _ if l.lower == 0.0 && l.upper == 0.0 => None,
            _ if l.lower.is_finite() || l.upper.is_finite() => Some((l.lower, l.upper)),
            _ => None,
        };
        JointLimits { position, velocity: given(l.velocity), effort: given(l.effort) }
    }
}
