//! `cartesian_helix` on robots other than elbow3: the inverse kinematics of
//! `controller::cartesian` checked against the path itself (the tip's
//! forward kinematics of `plant::tip`, which plant's tests check against
//! Pinocchio and the DH chain), finite differences of `q_d`, and an
//! independent pseudo-inverse for the redundant arm.

use std::path::Path;

use controller::reference::{Reference, ReferenceSpec};
use nalgebra::{DMatrix, DVector};
use plant::config::{ModelName, RobotSpec};
use plant::tip::TipKinematics;
use plant::urdf::UrdfSpec;
use plant::{PerJoint, Vec3, Vector};

/// A helix of radius `a` about `(x0, y0, z0)`, drifting at `vx`, ω = 0.5 rad/s.
fn helix(x0: f64, y0: f64, z0: f64, a: f64, vx: f64, seed: Option<&[f64]>) -> ReferenceSpec {
    let ReferenceSpec::CartesianHelix { elbow, .. } = ReferenceSpec::spec000() else { unreachable!() };
    ReferenceSpec::CartesianHelix { x0, vx, y0, ay: a, z0, az: a, omega: 0.5, elbow, seed: seed.map(|s| PerJoint::Each(s.to_vec())) }
}

/// The helix written out, independently of `controller::cartesian::Helix`.
fn x_d(spec: &ReferenceSpec, t: f64) -> Vec3 {
    let ReferenceSpec::CartesianHelix { x0, vx, y0, ay, z0, az, omega, .. } = *spec else { unreachable!() };
    Vec3::new(x0 + vx * t, y0 + ay * (omega * t).sin(), z0 + az * (omega * t).cos())
}

fn ur5() -> RobotSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/ur5/ur5_robot.urdf");
    RobotSpec::from_urdf(UrdfSpec { path, tip_link: Some("tool0".into()), ..Default::default() })
}

/// puma560 with its wrist free: 6 joints, the tip its wrist centre.
fn puma560_6() -> RobotSpec {
    let mut chain = plant::models::puma560::Puma560::chain(Default::default());
    for l in &mut chain.link {
        l.locked = None;
    }
    RobotSpec { chain: Some(chain), ..RobotSpec::named(ModelName::Puma560) }
}

/// The cases: robot, path, and the joint count.
fn puma560_path() -> ReferenceSpec {
    helix(0.45, 0.15, 0.75, 0.1, -0.005, Some(&[0.3, -0.6, 0.4]))
}
fn puma560_6_path() -> ReferenceSpec {
    helix(0.45, 0.15, 0.75, 0.1, -0.005, Some(&[0.3, -0.6, 0.4, 0.2, 0.5, -0.3]))
}
fn ur5_path() -> ReferenceSpec {
    helix(0.4, 0.25, 0.45, 0.1, -0.005, Some(&[0.2, -1.2, 1.5, -1.9, -1.57, 0.0]))
}

/// `‖p(q_d(t)) − x_d(t)‖∞` over 20 s every 10 ms, and the rates against
/// central differences of `q_d` (and of `q̇_d`).
fn check<const N: usize>(name: &str, robot: &RobotSpec, spec: &ReferenceSpec) {
    let r = Reference::<N>::new(spec, robot, None).unwrap();
    let tip = TipKinematics::<N>::of_robot(robot).unwrap();
    let (mut worst, mut worst_qd, mut worst_qdd) = (0.0f64, 0.0f64, 0.0f64);
    let h = 1e-4;
    for k in 0..=2000 {
        let t = 0.01 * k as f64;
        let p = r.at(t);
        worst = worst.max((tip.position(&p.q) - x_d(spec, t)).amax());
        if k % 50 == 25 {
            let (m, n) = (r.at(t - h), r.at(t + h));
            worst_qd = worst_qd.max(((n.q - m.q) / (2.0 * h) - p.qd).amax() / p.qd.amax().max(1e-3));
            worst_qdd = worst_qdd.max(((n.qd - m.qd) / (2.0 * h) - p.qdd).amax() / p.qdd.amax().max(1e-3));
            r.at(t); // back on the grid before the next sample
        }
    }
    eprintln!("{name}: |p(q_d) − x_d| ≤ {worst:.1e} m; q̇_d vs differences {worst_qd:.1e}, q̈_d {worst_qdd:.1e} (relative)");
    assert!(worst < 1e-9, "{name}: the tip misses the path by {worst:e} m");
    assert!(worst_qd < 1e-6, "{name}: q̇_d differs from the differences of q_d by {worst_qd:e}");
    assert!(worst_qdd < 1e-6, "{name}: q̈_d differs from the differences of q̇_d by {worst_qdd:e}");
}

#[test]
fn puma560_tip_follows_the_path_with_consistent_rates() {
    check::<3>("puma560", &RobotSpec::named(ModelName::Puma560), &puma560_path());
}

#[test]
fn puma560_with_its_wrist_free_follows_the_path_and_holds_its_wrist() {
    let spec = puma560_6_path();
    check::<6>("puma560 (6 joints)", &puma560_6(), &spec);
    // The wrist does not move its centre: the wrist joints stay at the seed.
    let r = Reference::<6>::new(&spec, &puma560_6(), None).unwrap();
    let three = Reference::<3>::new(&puma560_path(), &RobotSpec::named(ModelName::Puma560), None).unwrap();
    for k in 0..=200 {
        let t = 0.1 * k as f64;
        let (p, p3) = (r.at(t), three.at(t));
        assert!((p.q.fixed_rows::<3>(3) - Vector::<3>::new(0.2, 0.5, -0.3)).amax() < 1e-12, "t={t}: wrist {:?}", p.q);
        assert!((p.q.fixed_rows::<3>(0) - p3.q).amax() < 1e-9, "t={t}: arm joints differ from the 3-joint puma560");
    }
}

#[test]
fn ur5_tip_follows_the_path_with_consistent_rates() {
    check::<6>("ur5", &ur5(), &ur5_path());
}

/// UR5's tool0 has 3 redundant joints: at t = 0, q̇_d is the minimum-norm
/// `J⁺ ẋ_d` (pseudo-inverse by SVD), and along the path `q_d − q_d(0)`
/// stays off the null space of `J(q_d(0))`.
#[test]
fn ur5_redundancy_is_minimum_norm_at_the_start_and_holds_the_null_space() {
    let (robot, spec) = (ur5(), ur5_path());
    let r = Reference::<6>::new(&spec, &robot, None).unwrap();
    let tip = TipKinematics::<6>::of_robot(&robot).unwrap();
    let p0 = r.at(0.0);
    let j = tip.jacobian(&p0.q).1;
    let jd = DMatrix::from_fn(3, 6, |a, b| j[(a, b)]);
    let ReferenceSpec::CartesianHelix { vx, ay, omega, .. } = spec else { unreachable!() };
    let xd0 = DVector::from_vec(vec![vx, ay * omega, 0.0]);
    let min_norm = jd.clone().pseudo_inverse(1e-12).unwrap() * xd0;
    let diff = (DVector::from_iterator(6, p0.qd.iter().copied()) - &min_norm).amax();
    assert!(diff < 1e-12, "q̇_d(0) {:?} is not J⁺ẋ_d {:?}", p0.qd, min_norm);
    let svd = jd.svd(false, true);
    let v_t = svd.v_t.unwrap(); // 3×6 here (thin): the row space; its complement is the null space
    for k in 0..=100 {
        let t = 0.2 * k as f64;
        let dq = DVector::from_iterator(6, (r.at(t).q - p0.q).iter().copied());
        let along_rows = (&v_t.transpose() * (&v_t * &dq)).norm();
        assert!((dq.norm() - along_rows).abs() < 1e-9 * (1.0 + dq.norm()), "t={t}: q_d moved in the null space");
    }
}

/// The branch is the seed's: two seeds on either side of the elbow give two
/// solutions of the same path, each continuous and each nearer its own seed.
#[test]
fn the_seed_picks_the_elbow_branch() {
    let robot = RobotSpec::named(ModelName::Puma560);
    let tip = TipKinematics::<3>::of_robot(&robot).unwrap();
    let (seed_a, seed_b) = (Vector::<3>::new(0.3, -0.6, 0.4), Vector::<3>::new(0.3, 0.9, -2.8));
    let path = |s: &Vector<3>| helix(0.45, 0.15, 0.75, 0.1, -0.005, Some(s.as_slice()));
    let (a, b) = (Reference::<3>::new(&path(&seed_a), &robot, None).unwrap(), Reference::<3>::new(&path(&seed_b), &robot, None).unwrap());
    let (a0, b0) = (a.at(0.0).q, b.at(0.0).q);
    eprintln!("from {seed_a:?}: {a0:?}; from {seed_b:?}: {b0:?}");
    assert!((a0 - seed_a).norm() < (a0 - seed_b).norm() && (b0 - seed_b).norm() < (b0 - seed_a).norm(), "each solution is its seed's");
    let mut prev = (a0, b0);
    for k in 0..=2000 {
        let t = 0.01 * k as f64;
        let (qa, qb) = (a.at(t).q, b.at(t).q);
        for q in [qa, qb] {
            assert!((tip.position(&q) - x_d(&path(&seed_a), t)).amax() < 1e-9, "t={t}: off the path");
        }
        assert!((qa - qb).amax() > 0.1, "t={t}: both seeds gave the same solution");
        assert!((qa - prev.0).amax() < 0.01 && (qb - prev.1).amax() < 0.01, "t={t}: a jump");
        prev = (qa, qb);
    }
}
