//! The named robots of the five papers.

pub mod elbow3;
pub mod exo3;
pub mod planar2;
pub mod puma560;
pub mod srs4;
