//! Position kinematics of a robot's tip: `p(q)`, the 3×N Jacobian `J(q)`
//! and `J̇(q, q̇) q̇`, for any serial chain (a DH table, named robots
//! included, or a URDF chain up to its `tip_link`).
//!
//! The chain is a list of joints, each a fixed placement in the previous
//! joint's frame followed by a rotation about (or a translation along) a
//! unit axis, and a fixed tip placement after the last joint. Locked joints
//! are joints at a constant angle and have no column. Everything is
//! fixed-size: no heap.

use crate::chain::{ChainSpec, Convention, MAX_LINKS};
use crate::config::{ModelName, RobotSpec};
use crate::urdf::{Transform, UrdfChain, transform::axis_angle};
use crate::{Mat3, Vec3, Vector};

/// The 3×N position Jacobian.
pub type Jacobian<const N: usize> = nalgebra::SMatrix<f64, 3, N>;

#[derive(Clone, Copy, Debug)]
struct Joint {
    /// The joint frame at zero motion, in the previous joint's moved frame.
    placement: Transform,
    /// Unit axis in the joint frame.
    axis: Vec3,
    rotates: bool,
    /// Added to the joint coordinate (a DH `offset`).
    offset: f64,
    /// A locked joint's coordinate; `None` for an active joint.
    locked: Option<f64>,
}

/// The tip position kinematics of a chain with `N` active joints.
#[derive(Clone, Debug)]
pub struct TipKinematics<const N: usize> {
    joints: [Joint; MAX_LINKS],
    n_joints: usize,
    /// The tip frame in the last joint's moved frame.
    tip: Transform,
}

/// Base-frame axis and a point on it of each active joint, and the tip.
struct Axes<const N: usize> {
    axis: [Vec3; N],
    origin: [Vec3; N],
    rotates: [bool; N],
    tip: Vec3,
}

impl<const N: usize> Axes<N> {
    /// The velocity at point `x` (base frame) that joint `j` moving at unit
    /// rate gives to a point carried past it.
    fn column(&self, j: usize, x: &Vec3) -> Vec3 {
        if self.rotates[j] { self.axis[j].cross(&(x - self.origin[j])) } else { self.axis[j] }
    }

    /// The velocity of point `x`, moved by the joints before `end`.
    fn velocity(&self, end: usize, x: &Vec3, qd: &Vector<N>) -> Vec3 {
        (0..end).map(|k| self.column(k, x) * qd[k]).sum()
    }
}

/// Why a chain's tip kinematics could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TipError {
    /// The chain has another number of active joints than `N`, or more links than the model holds.
    #[error("the chain has {found} active joints in {links} links, {expected} active joints (at most {MAX_LINKS} links) expected")]
    Size {
        /// Active joints wanted.
        expected: usize,
        /// Active joints found.
        found: usize,
        /// Links found.
        links: usize,
    },
}

impl<const N: usize> TipKinematics<N> {
    fn from_joints(list: &[Joint], tip: Transform) -> Result<Self, TipError> {
        let found = list.iter().filter(|j| j.locked.is_none()).count();
        if found != N || list.len() > MAX_LINKS {
            return Err(TipError::Size { expected: N, found, links: list.len() });
        }
        let blank = Joint { placement: Transform::identity(), axis: Vec3::z(), rotates: true, offset: 0.0, locked: Some(0.0) };
        let mut joints = [blank; MAX_LINKS];
        joints[..list.len()].copy_from_slice(list);
        Ok(TipKinematics { joints, n_joints: list.len(), tip })
    }

    /// The origin of the last link's frame of a DH table (the flange, as
    /// [`crate::chain::SerialChain::flange`]).
    pub fn from_dh(spec: &ChainSpec) -> Result<Self, TipError> {
        let rx = |alpha: f64| {
            let (s, c) = alpha.sin_cos();
            Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
        };
        let joint =
            |placement, l: &crate::chain::LinkSpec| Joint { placement, axis: Vec3::z(), rotates: true, offset: l.offset, locked: l.locked };
        let mut list = Vec::with_capacity(spec.link.len());
        let tip = match spec.convention {
            // A_i = Rz(θ_i) · [Tz(d_i) Tx(a_i) Rx(α_i)]: the bracket places joint i + 1.
            Convention::Standard => {
                let mut placement = Transform::identity();
                for l in &spec.link {
                    list.push(joint(placement, l));
                    placement = Transform { rotation: rx(l.alpha), translation: Vec3::new(l.a, 0.0, l.d) };
                }
                placement
            }
            // A_i = [Rx(α_{i−1}) Tx(a_{i−1}) Tz(d_i)] · Rz(θ_i).
            Convention::Modified => {
                for l in &spec.link {
                    let r = rx(l.alpha);
                    list.push(joint(Transform { rotation: r, translation: Vec3::new(l.a, 0.0, 0.0) + r * Vec3::new(0.0, 0.0, l.d) }, l));
                }
                Transform::identity()
            }
        };
        Self::from_joints(&list, tip)
    }

    /// The origin of `tip_link`'s frame of a URDF chain.
    pub fn from_urdf(chain: &UrdfChain) -> Result<Self, TipError> {
        let list: Vec<Joint> = chain
            .joints
            .iter()
            .map(|j| Joint { placement: j.placement, axis: j.axis, rotates: j.kind.rotates(), offset: 0.0, locked: None })
            .collect();
        Self::from_joints(&list, chain.tip_placement)
    }

    /// The tip kinematics of `robot`: its URDF chain up to `tip_link`, or
    /// the end of its DH table (named models included).
    pub fn of_robot(robot: &RobotSpec) -> Result<Self, crate::config::RobotError> {
        let built = match (robot.model, robot.urdf_chain()?) {
            (ModelName::Urdf, Some(chain)) => Self::from_urdf(&chain),
            _ => Self::from_dh(&robot.chain_spec()),
        };
        built.map_err(|e| crate::config::RobotError::Field(crate::FieldError::new("robot", e.to_string())))
    }

    fn axes(&self, q: &Vector<N>) -> Axes<N> {
        let mut out = Axes { axis: [Vec3::zeros(); N], origin: [Vec3::zeros(); N], rotates: [true; N], tip: Vec3::zeros() };
        let mut frame = Transform::identity();
        let mut j = 0;
        for joint in &self.joints[..self.n_joints] {
            frame = frame.then(&joint.placement);
            let qi = match joint.locked {
                Some(v) => v,
                None => {
                    out.axis[j] = frame.rotation * joint.axis;
                    out.origin[j] = frame.translation;
                    out.rotates[j] = joint.rotates;
                    j += 1;
                    q[j - 1]
                }
            } + joint.offset;
            let motion =
                if joint.rotates { Transform::rotation(axis_angle(&joint.axis, qi)) } else { Transform::translation(joint.axis * qi) };
            frame = frame.then(&motion);
        }
        out.tip = frame.point(&self.tip.translation);
        out
    }

    /// The tip position in the base frame (m).
    pub fn position(&self, q: &Vector<N>) -> Vec3 {
        self.axes(q).tip
    }

    /// The tip position and its Jacobian `∂p/∂q`.
    pub fn jacobian(&self, q: &Vector<N>) -> (Vec3, Jacobian<N>) {
        let a = self.axes(q);
        (a.tip, Jacobian::<N>::from_fn(|r, c| a.column(c, &a.tip)[r]))
    }

    /// The tip position, the Jacobian and `J̇(q, q̇) q̇` (m/s²): the tip
    /// acceleration at `q̈ = 0`.
    pub fn jacobian_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> (Vec3, Jacobian<N>, Vec3) {
        let a = self.axes(q);
        let tip_velocity = a.velocity(N, &a.tip, qd);
        let mut omega = Vec3::zeros(); // angular velocity of the frame before joint j
        let mut jdqd = Vec3::zeros();
        for j in 0..N {
            let axis_rate = omega.cross(&a.axis[j]);
            jdqd += qd[j]
                * if a.rotates[j] {
                    axis_rate.cross(&(a.tip - a.origin[j])) + a.axis[j].cross(&(tip_velocity - a.velocity(j, &a.origin[j], qd)))
                } else {
                    axis_rate
                };
            if a.rotates[j] {
                omega += a.axis[j] * qd[j];
            }
        }
        (a.tip, Jacobian::<N>::from_fn(|r, c| a.column(c, &a.tip)[r]), jdqd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::SerialChain;
    use crate::models::elbow3::{Elbow3, Elbow3Params};
    use crate::models::puma560::{Puma560, Puma560Variant};

    fn probe<const N: usize>(k: f64) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| (0.7 * k + 1.3 * i as f64).sin() * 1.4)
    }

    /// Every DH table's tip is the chain's flange, and elbow3's is its closed form.
    #[test]
    fn dh_tip_is_the_flange() {
        let elbow = Elbow3 { p: Elbow3Params::default() };
        let e = TipKinematics::<3>::from_dh(&Elbow3::chain(&elbow.p)).unwrap();
        for variant in [Puma560Variant::Toolbox, Puma560Variant::Akb] {
            let spec = Puma560::chain(variant);
            let (tip, chain) = (TipKinematics::<3>::from_dh(&spec).unwrap(), SerialChain::<3>::new(&spec).unwrap());
            for k in 0..20 {
                let q = probe::<3>(k as f64);
                assert!((tip.position(&q) - chain.flange(&q)).norm() < 1e-14, "{variant:?} k={k}");
                assert!((e.position(&q) - elbow.forward_kinematics(&q)).norm() < 1e-14, "elbow3 k={k}");
            }
        }
    }

    /// J against central differences of p, J̇q̇ against those of J q̇ along q + q̇ t.
    #[test]
    fn jacobian_and_its_rate_are_the_derivatives() {
        let spec = Puma560::chain(Puma560Variant::Akb);
        let unlocked = ChainSpec { link: spec.link.iter().map(|l| crate::chain::LinkSpec { locked: None, ..l.clone() }).collect(), ..spec };
        let tip = TipKinematics::<6>::from_dh(&unlocked).unwrap();
        let h = 1e-6;
        for k in 0..10 {
            let (q, qd) = (probe::<6>(k as f64), probe::<6>(k as f64 + 0.5));
            let (_, j, jdqd) = tip.jacobian_dot(&q, &qd);
            for c in 0..6 {
                let e = Vector::<6>::from_fn(|i, _| if i == c { h } else { 0.0 });
                let fd = (tip.position(&(q + e)) - tip.position(&(q - e))) / (2.0 * h);
                assert!((j.column(c) - fd).norm() < 1e-8, "k={k} column {c}");
            }
            let jq = |s: f64| tip.jacobian(&(q + qd * s)).1 * qd;
            assert!((jdqd - (jq(h) - jq(-h)) / (2.0 * h)).norm() < 1e-7, "k={k}: J̇q̇ {jdqd:?}");
        }
    }
}
