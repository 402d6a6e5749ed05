//! Mass properties of links: from `<inertial>`, moved between frames,
//! merged across fixed joints, and checked for physical consistency.

use super::error::UrdfError;
use super::transform::Transform;
use crate::{Mat3, Vec3};

/// Mass, centre of mass and rotational inertia of a rigid body, expressed
/// in some frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, in the frame's axes (kg·m²).
    pub inertia: Mat3,
}

impl BodyInertia {
    /// No mass, no inertia (a link without `<inertial>`).
    pub fn zero() -> Self {
        BodyInertia { mass: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros() }
    }

    /// A link's `<inertial>` in the link frame: the tensor is given in the
    /// frame of `<origin xyz rpy>`, centred at the centre of mass, and is
    /// rotated into the link's axes here.
    pub fn from_urdf(inertial: &urdf_rs::Inertial) -> Self {
        let i = &inertial.inertia;
        let local = Mat3::new(
            i.ixx, i.ixy, i.ixz, //
            i.ixy, i.iyy, i.iyz, //
            i.ixz, i.iyz, i.izz,
        );
        let frame = Transform::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
        BodyInertia { mass: inertial.mass.value, com: frame.translation, inertia: frame.rotation * local * frame.rotation.transpose() }
    }

    /// The same body expressed in the parent frame of `t`.
    pub fn transformed(&self, t: &Transform) -> Self {
        BodyInertia { mass: self.mass, com: t.point(&self.com), inertia: t.rotation * self.inertia * t.rotation.transpose() }
    }

    /// The rigid union of two bodies given in one frame: masses add, the
    /// centre of mass is the mass-weighted mean, and each tensor is shifted
    /// to it by the parallel-axis theorem.
    pub fn merged(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 { (self.com * self.mass + other.com * other.mass) / mass } else { Vec3::zeros() };
        let shift = |b: &Self| {
            let d = b.com - com;
            (Mat3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        BodyInertia { mass, com, inertia: self.inertia + other.inertia + shift(self) + shift(other) }
    }
}

/// Relative tolerance of the physical checks, on the trace of the tensor.
pub const PHYSICAL_TOLERANCE: f64 = 1e-9;

/// Checks a link's `<inertial>`: finite values, mass ≥ 0, and a tensor that
/// is symmetric positive semi-definite with principal moments satisfying
/// the triangle inequality (`I1 + I2 ≥ I3` for every ordering), each up to
/// [`PHYSICAL_TOLERANCE`] × trace.
pub fn check(link: &str, inertial: &urdf_rs::Inertial) -> Result<(), UrdfError> {
    let bad = |attribute: &'static str, problem: String| UrdfError::Inertial { link: link.to_string(), attribute, problem };
    let o = &inertial.origin;
    if !o.xyz.iter().chain(o.rpy.iter()).all(|v| v.is_finite()) {
        return Err(bad("origin", "non-finite xyz or rpy".into()));
    }
    let m = inertial.mass.value;
    if !m.is_finite() {
        return Err(bad("mass value", format!("{m} is not finite")));
    }
    if m < 0.0 {
        return Err(bad("mass value", format!("{m} is negative")));
    }
    let i = &inertial.inertia;
    let entries = [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz];
    if !entries.iter().all(|v| v.is_finite()) {
        return Err(bad("inertia", "non-finite entry".into()));
    }
    let tensor = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    physical_tensor(&tensor).map_err(|p| bad("inertia", p))
}

/// Checks a symmetric inertia tensor: positive semi-definite, with
/// principal moments satisfying the triangle inequality, each up to
/// [`PHYSICAL_TOLERANCE`] × trace. The error says what is wrong.
pub fn physical_tensor(tensor: &Mat3) -> Result<(), String> {
    let mut l: Vec<f64> = tensor.symmetric_eigenvalues().iter().copied().collect();
    l.sort_by(f64::total_cmp);
    let tol = PHYSICAL_TOLERANCE * (tensor[(0, 0)].abs() + tensor[(1, 1)].abs() + tensor[(2, 2)].abs());
    if l[0] < -tol {
        return Err(format!("not positive semi-definite: principal moments {:e}, {:e}, {:e}", l[0], l[1], l[2]));
    }
    if l[0] + l[1] < l[2] - tol {
        return Err(format!(
            "principal moments {:e}, {:e}, {:e} violate the triangle inequality ({:e} + {:e} < {:e})",
            l[0], l[1], l[2], l[0], l[1], l[2]
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(mass: f64, at: [f64; 3]) -> BodyInertia {
        BodyInertia { mass, com: Vec3::from(at), inertia: Mat3::zeros() }
    }

    #[test]
    fn merging_two_point_masses_gives_the_dumbbell() {
        let b = point(1.0, [1.0, 0.0, 0.0]).merged(&point(3.0, [-1.0, 0.0, 0.0]));
        assert_eq!(b.mass, 4.0);
        assert!((b.com - Vec3::new(-0.5, 0.0, 0.0)).norm() < 1e-15);
        // Σ m d² about the common centre: 1·1.5² + 3·0.5² = 3.
        assert!((b.inertia - Mat3::from_diagonal(&Vec3::new(0.0, 3.0, 3.0))).abs().max() < 1e-14);
    }

    /// The body of point masses `(m, x)` computed directly.
    fn of_points(points: &[(f64, Vec3)]) -> BodyInertia {
        points.iter().fold(BodyInertia::zero(), |b, (m, x)| b.merged(&point(*m, [x.x, x.y, x.z])))
    }

    #[test]
    fn a_transformed_body_equals_its_transformed_points() {
        // Six unequal point masses around a centre: a full, non-diagonal tensor.
        let points: Vec<(f64, Vec3)> = [
            (0.5, [0.3, 0.1, -0.2]),
            (1.5, [-0.2, 0.4, 0.1]),
            (0.7, [0.1, -0.3, 0.5]),
            (1.1, [-0.4, -0.1, -0.3]),
            (0.9, [0.2, 0.2, 0.2]),
            (0.3, [0.0, -0.5, 0.1]),
        ]
        .iter()
        .map(|(m, x)| (*m, Vec3::from(*x)))
        .collect();
        let t = Transform::from_xyz_rpy([0.5, 0.1, -0.4], [0.3, -1.1, 2.2]);
        let moved: Vec<(f64, Vec3)> = points.iter().map(|(m, x)| (*m, t.point(x))).collect();
        let (a, b) = (of_points(&points).transformed(&t), of_points(&moved));
        assert!((a.mass - b.mass).abs() < 1e-15);
        assert!((a.com - b.com).norm() < 1e-15);
        assert!((a.inertia - b.inertia).abs().max() < 1e-15);
    }

    fn inertial(mass: f64, d: [f64; 6]) -> urdf_rs::Inertial {
        let [ixx, iyy, izz, ixy, ixz, iyz] = d;
        urdf_rs::Inertial {
            mass: urdf_rs::Mass { value: mass },
            inertia: urdf_rs::Inertia { ixx, ixy, ixz, iyy, iyz, izz },
            origin: Default::default(),
        }
    }

    #[test]
    fn physical_checks() {
        assert!(check("l", &inertial(1.0, [0.1, 0.2, 0.3, 0.0, 0.0, 0.0])).is_ok());
        // A massless link (UR's tool0) and a thin rod (0 + I = I) are physical.
        assert!(check("l", &inertial(0.0, [0.0; 6])).is_ok());
        assert!(check("l", &inertial(1.0, [0.0, 0.2, 0.2, 0.0, 0.0, 0.0])).is_ok());
        let msg = |r: Result<(), UrdfError>| r.unwrap_err().to_string();
        assert_eq!(msg(check("l", &inertial(-1.0, [0.1, 0.1, 0.1, 0.0, 0.0, 0.0]))), "link `l`: <inertial> mass value: -1 is negative");
        assert!(msg(check("l", &inertial(1.0, [0.1, 0.1, 0.1, 0.2, 0.0, 0.0]))).contains("not positive semi-definite"));
        // Robotics Toolbox PUMA560 link 3: 0.066 + 0.0125 < 0.086.
        assert!(msg(check("l", &inertial(4.8, [0.066, 0.086, 0.0125, 0.0, 0.0, 0.0]))).contains("triangle inequality"));
        assert!(msg(check("l", &inertial(f64::NAN, [0.0; 6]))).contains("mass value"));
    }
}
