//! Rigid transforms: a URDF `<origin xyz rpy>` and their composition.

use crate::{Mat3, Vec3};

/// A rigid transform `x ↦ R x + p` from a child frame into its parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation: the child frame's axes as columns, in the parent frame.
    pub rotation: Mat3,
    /// Position of the child frame's origin in the parent frame (m).
    pub translation: Vec3,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Transform { rotation: Mat3::identity(), translation: Vec3::zeros() }
    }

    /// A URDF `<origin xyz="…" rpy="…"/>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`
    /// (roll, pitch, yaw about the fixed parent axes x, y, z, in that order).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Transform { rotation: rpy_matrix(rpy), translation: Vec3::from(xyz) }
    }

    /// A pure rotation.
    pub fn rotation(rotation: Mat3) -> Self {
        Transform { rotation, translation: Vec3::zeros() }
    }

    /// A pure translation.
    pub fn translation(translation: Vec3) -> Self {
        Transform { rotation: Mat3::identity(), translation }
    }

    /// `self ∘ inner`: first `inner` (grandchild → child), then `self`
    /// (child → parent).
    pub fn then(&self, inner: &Transform) -> Transform {
        Transform { rotation: self.rotation * inner.rotation, translation: self.rotation * inner.translation + self.translation }
    }

    /// A point of the child frame in the parent frame.
    pub fn point(&self, x: &Vec3) -> Vec3 {
        self.rotation * x + self.translation
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation.iter().chain(self.translation.iter()).all(|v| v.is_finite())
    }
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_matrix([roll, pitch, yaw]: [f64; 3]) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues).
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let k = axis.cross_matrix();
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// A rotation whose third column is the unit vector `axis`: the frame in
/// which a joint about (or along) `axis` turns about (or slides along) `z`.
/// It is the identity for `axis = z`, and exact (entries 0, ±1) for
/// the coordinate axes.
pub fn z_to(axis: &Vec3) -> Mat3 {
    let helper = if axis.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let x = (helper - axis * helper.dot(axis)).normalize();
    let y = axis.cross(&x);
    Mat3::from_columns(&[x, y, *axis])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        let (r, p, y) = (0.3, -0.7, 1.9);
        let want = axis_angle(&Vec3::z(), y) * axis_angle(&Vec3::y(), p) * axis_angle(&Vec3::x(), r);
        assert!((rpy_matrix([r, p, y]) - want).abs().max() < 1e-15);
    }

    #[test]
    fn z_to_is_a_rotation_onto_the_axis() {
        for a in [Vec3::z(), -Vec3::z(), Vec3::x(), -Vec3::y(), Vec3::new(0.3, -0.4, 0.5).normalize()] {
            let r = z_to(&a);
            assert!((r.transpose() * r - Mat3::identity()).abs().max() < 1e-15);
            assert!((r.determinant() - 1.0).abs() < 1e-15);
            assert!((r.column(2) - a).abs().max() < 1e-15);
        }
        assert_eq!(z_to(&Vec3::z()), Mat3::identity());
    }

    #[test]
    fn composition_applies_the_inner_transform_first() {
        let a = Transform::from_xyz_rpy([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]);
        let b = Transform::from_xyz_rpy([-0.5, 0.4, 0.1], [-0.3, 0.9, 2.0]);
        let x = Vec3::new(0.7, -0.2, 0.4);
        assert!((a.then(&b).point(&x) - a.point(&b.point(&x))).norm() < 1e-14);
    }
}
