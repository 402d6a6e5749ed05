//! `elbow3`: the 3-DOF anthropomorphic (elbow) arm of docs/papers/000.md (Table A1,
//! closed form of §2.4), with its forward and inverse kinematics for the
//! Cartesian path of the FNN-PPCM scenario.
//!
//! Joint 1 is a vertical yaw axis; joints 2 and 3 are parallel horizontal
//! pitch axes; q2 is the elevation of link 2, q3 the angle of link 3 relative
//! to link 2. Link inertias are diagonal in SolidWorks-style frames (x along
//! the link, y the pitch axis, z up at the zero pose).

use super::{Trig, trig};
use serde::{Deserialize, Serialize};

use crate::chain::{ChainSpec, Convention, LinkSpec};
use crate::dynamics::Terms;
use crate::{Dynamics, Mat3, Matrix, Vec3, Vector};

/// Parameters of [`Elbow3`] (docs/papers/000.md Table A1; `h` and `g` are spec ASSUMPTIONS).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Elbow3Params {
    /// Shoulder height above the base (m); docs/papers/000.md A1: h = l1 = 0.25.
    pub h: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Length of link 3 (m).
    pub l3: f64,
    /// Masses of links 1–3 (kg).
    pub m: [f64; 3],
    /// Centre of mass of link 2 from joint 2 (m).
    pub lc2: f64,
    /// Centre of mass of link 3 from joint 3 (m).
    pub lc3: f64,
    /// Height of link 1's centre of mass (m); it does not enter the dynamics.
    pub lc1z: f64,
    /// Link-1 inertia `[Ixx, Iyy, Izz]` (kg·m²); only `Izz` (yaw) enters.
    pub i1: [f64; 3],
    /// Link-2 inertia `[Ixx, Iyy, Izz]` (kg·m²).
    pub i2: [f64; 3],
    /// Link-3 inertia `[Ixx, Iyy, Izz]` (kg·m²).
    pub i3: [f64; 3],
    /// Gravity (m/s²).
    pub g: f64,
}

impl Default for Elbow3Params {
    fn default() -> Self {
        Elbow3Params {
            h: 0.25,
            l2: 0.7,
            l3: 0.6,
            m: [33.429, 34.129, 15.612],
            lc2: 0.3477,
            lc3: 0.3142,
            lc1z: 0.7461,
            i1: [0.7486, 0.5518, 0.5570],
            i2: [0.3080, 2.4655, 2.3938],
            i3: [0.0446, 0.7092, 0.7207],
            g: 9.81,
        }
    }
}

/// Which inverse-kinematics solution: the sign of q3 (docs/papers/000.md §2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum ElbowBranch {
    /// `q3 = −acos D` (the spec's choice).
    #[default]
    Up,
    /// `q3 = +acos D`: the mirror solution, the elbow on the other side of the wrist line.
    Down,
}

/// Closed-form model of docs/papers/000.md §2.4.
#[derive(Clone, Debug)]
pub struct Elbow3 {
    /// The parameters.
    pub p: Elbow3Params,
}

impl Elbow3 {
    /// The equivalent standard-DH chain.
    pub fn chain(p: &Elbow3Params) -> ChainSpec {
        use std::f64::consts::FRAC_PI_2;
        ChainSpec {
            convention: Convention::Standard,
            gravity: [0.0, 0.0, -p.g],
            link: vec![
                // Frame 1: x horizontal, y up (the yaw axis), z the pitch axis.
                LinkSpec::dh(0.0, FRAC_PI_2, p.h, 0.0).body(p.m[0], [0.0, p.lc1z - p.h, 0.0], [p.i1[0], p.i1[2], p.i1[1]]),
                // Frames 2, 3: x along the link, y up at the zero pose, z the pitch axis.
                LinkSpec::dh(p.l2, 0.0, 0.0, 0.0).body(p.m[1], [p.lc2 - p.l2, 0.0, 0.0], [p.i2[0], p.i2[2], p.i2[1]]),
                LinkSpec::dh(p.l3, 0.0, 0.0, 0.0).body(p.m[2], [p.lc3 - p.l3, 0.0, 0.0], [p.i3[0], p.i3[2], p.i3[1]]),
            ],
        }
    }

    fn b23(&self, t: &Trig) -> (f64, f64, f64) {
        let p = &self.p;
        let m3 = p.m[2];
        let r = p.l2 * t.c2 + p.lc3 * t.c23;
        let b2 = t.s2 * t.c2 * (p.i2[0] - p.i2[2] - p.m[1] * p.lc2 * p.lc2) + t.s23 * t.c23 * (p.i3[0] - p.i3[2])
            - m3 * r * (p.l2 * t.s2 + p.lc3 * t.s23);
        let b3 = t.s23 * t.c23 * (p.i3[0] - p.i3[2]) - m3 * r * p.lc3 * t.s23;
        let h3 = m3 * p.l2 * p.lc3 * t.s3;
        (b2, b3, h3)
    }

    /// End-effector position (m) for joint angles `q`.
    pub fn forward_kinematics(&self, q: &Vector<3>) -> Vec3 {
        let p = &self.p;
        let t = trig(q);
        let r = p.l2 * t.c2 + p.l3 * t.c23;
        Vec3::new(r * q[0].cos(), r * q[0].sin(), p.h + p.l2 * t.s2 + p.l3 * t.s23)
    }

    /// Elbow-up inverse kinematics (docs/papers/000.md §2.4); `None` out of reach.
    pub fn inverse_kinematics(&self, x: &Vec3) -> Option<Vector<3>> {
        self.inverse_kinematics_branch(x, ElbowBranch::Up)
    }

    /// Inverse kinematics on `branch`; `None` out of reach.
    pub fn inverse_kinematics_branch(&self, x: &Vec3, branch: ElbowBranch) -> Option<Vector<3>> {
        self.inverse_kinematics_sc3(x, branch).map(|(q, _)| q)
    }

    /// The IK and `(sin q3, cos q3)`, which it computes anyway.
    fn inverse_kinematics_sc3(&self, x: &Vec3, branch: ElbowBranch) -> Option<(Vector<3>, (f64, f64))> {
        let p = &self.p;
        let q1 = x.y.atan2(x.x);
        let r = x.x.hypot(x.y);
        let z = x.z - p.h;
        let dk = (r * r + z * z - p.l2 * p.l2 - p.l3 * p.l3) / (2.0 * p.l2 * p.l3);
        if !(-1.0..=1.0).contains(&dk) {
            return None;
        }
        let q3 = match branch {
            ElbowBranch::Up => -dk.acos(),
            ElbowBranch::Down => dk.acos(),
        };
        let (s3, c3) = q3.sin_cos();
        let q2 = z.atan2(r) - (p.l3 * s3).atan2(p.l2 + p.l3 * c3);
        Some((Vector::<3>::new(q1, q2, q3), (s3, c3)))
    }

    /// Geometric Jacobian of the end-effector position.
    pub fn jacobian(&self, q: &Vector<3>) -> Mat3 {
        self.jacobian_at(q[0].sin_cos(), &trig(q))
    }

    fn jacobian_at(&self, (s1, c1): (f64, f64), t: &Trig) -> Mat3 {
        let p = &self.p;
        let r = p.l2 * t.c2 + p.l3 * t.c23;
        let zz = p.l2 * t.s2 + p.l3 * t.s23;
        Mat3::new(-r * s1, -zz * c1, -p.l3 * t.s23 * c1, r * c1, -zz * s1, -p.l3 * t.s23 * s1, 0.0, r, p.l3 * t.c23)
    }

    /// `J̇(q, q̇) q̇`: the end-effector acceleration at zero joint acceleration.
    pub fn jacobian_dot_qd(&self, q: &Vector<3>, qd: &Vector<3>) -> Vec3 {
        self.jacobian_dot_qd_at(q[0].sin_cos(), qd, &trig(q))
    }

    fn jacobian_dot_qd_at(&self, (s1, c1): (f64, f64), qd: &Vector<3>, t: &Trig) -> Vec3 {
        let p = &self.p;
        let w23 = qd[1] + qd[2];
        let r = p.l2 * t.c2 + p.l3 * t.c23;
        let rd = -(p.l2 * t.s2 * qd[1] + p.l3 * t.s23 * w23);
        let rdd = -(p.l2 * t.c2 * qd[1] * qd[1] + p.l3 * t.c23 * w23 * w23);
        let zdd = -(p.l2 * t.s2 * qd[1] * qd[1] + p.l3 * t.s23 * w23 * w23);
        let w1 = qd[0];
        Vec3::new(rdd * c1 - 2.0 * rd * s1 * w1 - r * c1 * w1 * w1, rdd * s1 + 2.0 * rd * c1 * w1 - r * s1 * w1 * w1, zdd)
    }

    /// Joint position, velocity and acceleration along a Cartesian path
    /// point `(x, ẋ, ẍ)`: elbow-up IK, then `q̇ = J⁻¹ẋ`, `q̈ = J⁻¹(ẍ − J̇q̇)`.
    pub fn joint_path(&self, x: &Vec3, xd: &Vec3, xdd: &Vec3) -> Option<(Vector<3>, Vector<3>, Vector<3>)> {
        self.joint_path_branch(x, xd, xdd, ElbowBranch::Up)
    }

    /// [`Elbow3::joint_path`] on `branch`.
    pub fn joint_path_branch(&self, x: &Vec3, xd: &Vec3, xdd: &Vec3, branch: ElbowBranch) -> Option<(Vector<3>, Vector<3>, Vector<3>)> {
        let (q, (s3, c3)) = self.inverse_kinematics_sc3(x, branch)?;
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let t = Trig { s2, c2, s3, c3, s23, c23 };
        let sc1 = q[0].sin_cos();
        let lu = self.jacobian_at(sc1, &t).lu();
        let qd = lu.solve(xd)?;
        let qdd = lu.solve(&(xdd - self.jacobian_dot_qd_at(sc1, &qd, &t)))?;
        Some((q, qd, qdd))
    }
}

impl Elbow3 {
    fn mass_matrix_at(&self, t: &Trig) -> Matrix<3> {
        let p = &self.p;
        let (m2, m3) = (p.m[1], p.m[2]);
        let r = p.l2 * t.c2 + p.lc3 * t.c23;
        let m11 = p.i1[2]
            + p.i2[0] * t.s2 * t.s2
            + (p.i2[2] + m2 * p.lc2 * p.lc2) * t.c2 * t.c2
            + p.i3[0] * t.s23 * t.s23
            + p.i3[2] * t.c23 * t.c23
            + m3 * r * r;
        let m22 = p.i2[1] + p.i3[1] + m2 * p.lc2 * p.lc2 + m3 * (p.l2 * p.l2 + p.lc3 * p.lc3 + 2.0 * p.l2 * p.lc3 * t.c3);
        let m23 = p.i3[1] + m3 * (p.lc3 * p.lc3 + p.l2 * p.lc3 * t.c3);
        let m33 = p.i3[1] + m3 * p.lc3 * p.lc3;
        Matrix::<3>::new(m11, 0.0, 0.0, 0.0, m22, m23, 0.0, m23, m33)
    }

    fn gravity_at(&self, t: &Trig) -> Vector<3> {
        let p = &self.p;
        let g3 = p.g * p.m[2] * p.lc3 * t.c23;
        Vector::<3>::new(0.0, p.g * (p.m[1] * p.lc2 + p.m[2] * p.l2) * t.c2 + g3, g3)
    }

    fn coriolis_matrix_at(&self, qd: &Vector<3>, t: &Trig) -> Matrix<3> {
        let (b2, b3, h3) = self.b23(t);
        Matrix::<3>::new(
            b2 * qd[1] + b3 * qd[2],
            b2 * qd[0],
            b3 * qd[0],
            -b2 * qd[0],
            -h3 * qd[2],
            -h3 * (qd[1] + qd[2]),
            -b3 * qd[0],
            h3 * qd[1],
            0.0,
        )
    }
}

impl Dynamics<3> for Elbow3 {
    fn mass_matrix(&self, q: &Vector<3>) -> Matrix<3> {
        self.mass_matrix_at(&trig(q))
    }
    fn coriolis(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.coriolis_matrix(q, qd) * qd
    }
    fn gravity(&self, q: &Vector<3>) -> Vector<3> {
        self.gravity_at(&trig(q))
    }
    fn coriolis_matrix(&self, q: &Vector<3>, qd: &Vector<3>) -> Matrix<3> {
        self.coriolis_matrix_at(qd, &trig(q))
    }
    /// `M` is block diagonal (`m12 = m13 = 0`, docs/papers/000.md §2.4): nalgebra's
    /// Cholesky steps in its order, without the terms that are products with
    /// those zeros (so the result is the same to the bit).
    fn solve_mass(&self, m: &Matrix<3>, b: &Vector<3>) -> Option<Vector<3>> {
        if m[(0, 1)] != 0.0 || m[(0, 2)] != 0.0 || m[(1, 0)] != 0.0 || m[(2, 0)] != 0.0 {
            return m.cholesky().map(|c| c.solve(b));
        }
        let root = |v: f64| if v > 0.0 { Some(v.sqrt()) } else { None };
        let l00 = root(m[(0, 0)])?;
        let l11 = root(m[(1, 1)])?;
        let l21 = m[(2, 1)] / l11;
        let l22 = root(-l21 * l21 + m[(2, 2)])?;
        // L y = b, then Lᵀ x = y.
        let y0 = b[0] / l00;
        let y1 = b[1] / l11;
        let y2 = (-y1 * l21 + b[2]) / l22;
        let x2 = y2 / l22;
        let x1 = (y1 - l21 * x2) / l11;
        let x0 = y0 / l00;
        Some(Vector::<3>::new(x0, x1, x2))
    }
    /// One evaluation of the trigonometry for M, C q̇ and G.
    fn terms(&self, q: &Vector<3>, qd: &Vector<3>) -> Terms<3> {
        let t = trig(q);
        Terms { m: self.mass_matrix_at(&t), cqd: self.coriolis_matrix_at(qd, &t) * qd, g: self.gravity_at(&t) }
    }
}
