//! Rigid-body dynamics of a [`UrdfChain`]: RNEA for `C(q,q̇)q̇`, CRBA for
//! `M(q)`, and `G(q)` from the CRBA's composite bodies.
//!
//! Spatial vectors are expressed in the base frame at its origin
//! (Featherstone's "world" form): the motion subspace of joint `i` is
//! `Sᵢ = (zᵢ, oᵢ × zᵢ)` for a rotation about the axis `zᵢ` through `oᵢ` and
//! `(0, zᵢ)` for a translation, a body's spatial inertia is its mass `m`,
//! first moment `h = m c` and rotational inertia about the origin, and
//! forces sum down the chain without transforms. With a serial chain the
//! composite body of joint `i` is the sum of the bodies `i..N`, so that
//!
//! - `M_ji = S_jᵀ (Iᶜᵢ Sᵢ)` for `j ≤ i` (CRBA), plus the armature on the diagonal;
//! - `G_i = Sᵢᵀ (Iᶜᵢ a_g)` with the fictitious base acceleration `a_g = (0, −g)`;
//! - `C q̇` is the RNEA at zero joint acceleration without gravity.
//!
//! Everything that does not depend on `q` is computed at construction:
//! each joint frame is turned so that its axis is `z` (the joint's motion
//! is then `Rz(q)` or a translation along `z`) and the body's inertia is
//! expressed in that frame. The state functions use arrays of size `N`
//! only, no heap.

use super::chain::UrdfChain;
use super::error::UrdfError;
use super::transform::z_to;
use crate::{Dynamics, Mat3, Matrix, Terms, Vec3, Vector};

/// Gravity in the base frame when none is given (m/s²).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The probe configuration of the mass-matrix check: `qᵢ = 0.31 + 0.17 i`.
pub fn probe<const N: usize>() -> Vector<N> {
    Vector::<N>::from_fn(|i, _| 0.31 + 0.17 * i as f64)
}

#[derive(Clone, Copy, Debug)]
struct Link {
    rotates: bool,
    /// The joint frame (axis turned onto `z`) in the previous body's frame.
    rot: Mat3,
    trans: Vec3,
    mass: f64,
    /// Centre of mass and inertia about it in the turned joint frame.
    com: Vec3,
    inertia: Mat3,
}

/// The rigid-body model of a URDF chain with `N` moving joints.
#[derive(Clone, Debug)]
pub struct UrdfDynamics<const N: usize> {
    links: [Link; N],
    /// Gravity acceleration in the base frame.
    gravity: Vec3,
    armature: [f64; N],
}

/// Base-frame kinematics at one configuration.
struct Kinematics<const N: usize> {
    /// Motion subspace: angular and linear (at the origin) parts.
    s_w: [Vec3; N],
    s_v: [Vec3; N],
    /// Spatial inertia at the origin: mass, first moment `m c`, and (when
    /// asked for) rotational inertia about the origin.
    m: [f64; N],
    h: [Vec3; N],
    io: [Mat3; N],
}

impl<const N: usize> UrdfDynamics<N> {
    /// The model of `chain` with gravity `gravity` (base frame, m/s²) and
    /// the reflected rotor inertia `armature` of each joint (kg·m² or kg,
    /// added to the diagonal of `M`). Checks that the chain has `N` moving
    /// joints, that the values are finite (armature ≥ 0), and that `M` is
    /// positive definite at the [`probe`] configuration; a singular `M`
    /// names the first joint that moves nothing new.
    pub fn new(chain: &UrdfChain, gravity: [f64; 3], armature: [f64; N]) -> Result<Self, UrdfError> {
        if chain.dof() != N {
            return Err(UrdfError::Dof { base: chain.base_link.clone(), tip: chain.tip_link.clone(), expected: N, found: chain.dof() });
        }
        for g in gravity {
            if !g.is_finite() {
                return Err(UrdfError::BadValue { what: "gravity".into(), value: g, expected: "finite" });
            }
        }
        for (j, a) in chain.joints.iter().zip(armature) {
            if !(a.is_finite() && a >= 0.0) {
                return Err(UrdfError::BadValue { what: format!("armature `{}`", j.name), value: a, expected: "finite and ≥ 0" });
            }
        }
        let mut prev = Mat3::identity(); // the previous body's turn
        let links = std::array::from_fn(|i| {
            let j = &chain.joints[i];
            let turn = z_to(&j.axis);
            let link = Link {
                rotates: j.kind.rotates(),
                rot: prev.transpose() * j.placement.rotation * turn,
                trans: prev.transpose() * j.placement.translation,
                mass: j.body.mass,
                com: turn.transpose() * j.body.com,
                inertia: turn.transpose() * j.body.inertia * turn,
            };
            prev = turn;
            link
        });
        let model = UrdfDynamics { links, gravity: Vec3::from(gravity), armature };
        let m = model.mass_matrix(&probe());
        if let Some((k, pivot)) = failed_pivot(&m) {
            return Err(UrdfError::SingularMass { joint: chain.joints[k].name.clone(), pivot });
        }
        Ok(model)
    }

    /// Gravity acceleration in the base frame (m/s²).
    pub fn gravity_vector(&self) -> Vec3 {
        self.gravity
    }

    /// Potential energy `−Σ mᵢ gᵀ cᵢ(q)` (J), zero at the base origin.
    pub fn potential(&self, q: &Vector<N>) -> f64 {
        let k = self.kinematics::<false>(q);
        -self.gravity.dot(&k.h.iter().sum::<Vec3>())
    }

    /// Motion subspaces and spatial inertias at `q`; `FULL = false` skips
    /// the rotational inertias (gravity needs mass and first moments only).
    #[inline]
    fn kinematics<const FULL: bool>(&self, q: &Vector<N>) -> Kinematics<N> {
        let mut k =
            Kinematics { s_w: [Vec3::zeros(); N], s_v: [Vec3::zeros(); N], m: [0.0; N], h: [Vec3::zeros(); N], io: [Mat3::zeros(); N] };
        let mut rot = Mat3::identity();
        let mut org = Vec3::zeros();
        for (i, l) in self.links.iter().enumerate() {
            org += rot * l.trans;
            let a = rot * l.rot;
            let z = a.column(2).into_owned();
            if l.rotates {
                let (s, c) = q[i].sin_cos();
                let (x, y) = (a.column(0).into_owned(), a.column(1).into_owned());
                rot = Mat3::from_columns(&[x * c + y * s, y * c - x * s, z]);
                k.s_w[i] = z;
                k.s_v[i] = org.cross(&z);
            } else {
                rot = a;
                org += z * q[i];
                k.s_v[i] = z;
            }
            let c = org + rot * l.com;
            k.m[i] = l.mass;
            k.h[i] = c * l.mass;
            if FULL {
                let ic = rot * l.inertia * rot.transpose();
                k.io[i] = ic + (Mat3::identity() * c.norm_squared() - c * c.transpose()) * l.mass;
            }
        }
        k
    }

    /// RNEA at zero joint acceleration without gravity: `C(q,q̇) q̇`.
    #[inline]
    fn rnea_cqd(k: &Kinematics<N>, qd: &Vector<N>) -> Vector<N> {
        let (mut vw, mut vv) = (Vec3::zeros(), Vec3::zeros());
        let (mut aw, mut av) = (Vec3::zeros(), Vec3::zeros());
        let mut fw = [Vec3::zeros(); N];
        let mut fv = [Vec3::zeros(); N];
        for i in 0..N {
            let (sw, sv) = (k.s_w[i] * qd[i], k.s_v[i] * qd[i]);
            vw += sw;
            vv += sv;
            // aᵢ = aᵢ₋₁ + vᵢ × Sᵢq̇ᵢ (the spatial acceleration at q̈ = 0).
            aw += vw.cross(&sw);
            av += vw.cross(&sv) + vv.cross(&sw);
            // fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ.
            let (m, h, io) = (k.m[i], k.h[i], &k.io[i]);
            let (pn, pf) = (io * vw + h.cross(&vv), vv * m - h.cross(&vw));
            fw[i] = io * aw + h.cross(&av) + vw.cross(&pn) + vv.cross(&pf);
            fv[i] = av * m - h.cross(&aw) + vw.cross(&pf);
        }
        let mut tau = Vector::<N>::zeros();
        let (mut nw, mut nv) = (Vec3::zeros(), Vec3::zeros());
        for i in (0..N).rev() {
            nw += fw[i];
            nv += fv[i];
            tau[i] = k.s_w[i].dot(&nw) + k.s_v[i].dot(&nv);
        }
        tau
    }

    /// `G(q)` and, when `MASS`, `M(q)` from the composite bodies `i..N`.
    #[inline]
    fn composite<const MASS: bool>(&self, k: &Kinematics<N>) -> (Matrix<N>, Vector<N>) {
        let lift = -self.gravity;
        let mut m = Matrix::<N>::zeros();
        let mut g = Vector::<N>::zeros();
        let (mut cm, mut ch, mut cio) = (0.0, Vec3::zeros(), Mat3::zeros());
        for i in (0..N).rev() {
            cm += k.m[i];
            ch += k.h[i];
            let (sw, sv) = (k.s_w[i], k.s_v[i]);
            g[i] = sw.dot(&ch.cross(&lift)) + sv.dot(&lift) * cm;
            if MASS {
                cio += k.io[i];
                let fn_ = cio * sw + ch.cross(&sv);
                let ff = sv * cm - ch.cross(&sw);
                m[(i, i)] = sw.dot(&fn_) + sv.dot(&ff) + self.armature[i];
                for j in 0..i {
                    let v = k.s_w[j].dot(&fn_) + k.s_v[j].dot(&ff);
                    m[(j, i)] = v;
                    m[(i, j)] = v;
                }
            }
        }
        (m, g)
    }
}

/// The first pivot of the Cholesky factorisation of `m` that is not
/// positive beyond rounding (≤ 1e-12 × the largest diagonal entry): its
/// index and value; `None` when `m` is positive definite.
fn failed_pivot<const N: usize>(m: &Matrix<N>) -> Option<(usize, f64)> {
    let scale = (0..N).map(|i| m[(i, i)].abs()).fold(0.0, f64::max);
    let mut l = Matrix::<N>::zeros();
    for j in 0..N {
        let d = m[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
        if d.is_nan() || d <= 1e-12 * scale {
            return Some((j, d));
        }
        let root = d.sqrt();
        l[(j, j)] = root;
        for i in j + 1..N {
            l[(i, j)] = (m[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>()) / root;
        }
    }
    None
}

impl<const N: usize> Dynamics<N> for UrdfDynamics<N> {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.composite::<true>(&self.kinematics::<true>(q)).0
    }
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        Self::rnea_cqd(&self.kinematics::<true>(q), qd)
    }
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.composite::<false>(&self.kinematics::<false>(q)).1
    }
    /// One pass of kinematics for all three terms; `M` and `G` share the
    /// composite bodies.
    fn terms(&self, q: &Vector<N>, qd: &Vector<N>) -> Terms<N> {
        let k = self.kinematics::<true>(q);
        let (m, g) = self.composite::<true>(&k);
        Terms { m, cqd: Self::rnea_cqd(&k, qd), g }
    }
}
