//! Per-joint gains: a scalar (the same on every joint) or a list
//! ([`plant::per_joint`]).

pub use plant::per_joint::PerJoint;
