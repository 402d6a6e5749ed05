//! The named robots of the five papers.

pub mod elbow3;
pub mod exo3;
pub mod planar2;
pub mod puma560;
pub mod srs4;

use crate::Vector;

/// The sines and cosines of joints 2 and 3 and of their sum: the
/// trigonometry of the arms whose joints 2 and 3 are parallel (elbow3,
/// puma560's first three joints).
struct Trig {
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
}

/// The [`Trig`] of `q`, one `sin_cos` per angle.
fn trig(q: &Vector<3>) -> Trig {
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = q[2].sin_cos();
    let (s23, c23) = (q[1] + q[2]).sin_cos();
    Trig { s2, c2, s3, c3, s23, c23 }
}
