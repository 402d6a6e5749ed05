//! URDF chains (`plant::urdf`) against independent references: Pinocchio's
//! M, Cq̇ and G for UR5, Panda and a synthetic oblique-axis robot (the
//! fixture of scripts/pinocchio_fixture.py) and their tip positions,
//! cosim's closed forms for the
//! elbow3 and puma560 URDFs, the structure of M and C, energy under RK4,
//! locking, chain selection, and malformed URDFs.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};

use common::{agree, energy_drift, max_rel_mat, max_rel_vec, properties, random_state};
use plant::disturbance::Disturbance;
use plant::friction::Friction;
use plant::integrator::{Integrator, Method, Tolerance};
use plant::models::{elbow3, puma560};
use plant::urdf::{JointLimits, UrdfDynamics, UrdfError, UrdfSpec};
use plant::{Dynamics, Matrix, Plant, Vector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

// ---------------------------------------------------------------- robots

/// The repository root: the nearest ancestor of this crate holding `robots/`.
fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("robots").is_dir())
        .expect("a robots/ directory above the plant crate")
        .to_path_buf()
}

fn spec(path: &str) -> UrdfSpec {
    UrdfSpec { path: repo().join(path), ..Default::default() }
}

fn ur5() -> UrdfSpec {
    spec("robots/ur5/ur5_robot.urdf")
}

/// The 7-joint arm up to the hand, both fingers locked at 0.02 m (as in the fixture).
fn panda() -> UrdfSpec {
    UrdfSpec {
        tip_link: Some("panda_hand".into()),
        locked: [("panda_finger_joint1".into(), 0.02), ("panda_finger_joint2".into(), 0.02)].into(),
        ..spec("robots/panda/panda.urdf")
    }
}

fn oblique() -> UrdfSpec {
    UrdfSpec { locked: [("j_lock".into(), 0.7)].into(), ..spec("plant/tests/fixtures/oblique.urdf") }
}

fn elbow3_urdf() -> UrdfSpec {
    spec("robots/elbow3/elbow3.urdf")
}

/// The AKB PUMA560 with the wrist locked at 0, and optionally the reflected
/// motor inertias of joints 1–3 from cosim's own table as armature.
fn puma560_urdf(armature: bool) -> UrdfSpec {
    let table = puma560::Puma560::chain(puma560::Puma560Variant::Akb);
    let mut s = spec("robots/puma560/puma560.urdf");
    s.locked = ["joint4", "joint5", "joint6"].iter().map(|j| (j.to_string(), 0.0)).collect();
    if armature {
        s.armature = (0..3).map(|i| (format!("joint{}", i + 1), table.link[i].armature)).collect();
    }
    s
}

fn model<const N: usize>(s: &UrdfSpec) -> UrdfDynamics<N> {
    s.dynamics::<N>(&s.chain().unwrap()).unwrap()
}

// ------------------------------------------------------------- Pinocchio

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/pinocchio.json")).expect("fixture JSON")
}

fn vector<const N: usize>(v: &Value) -> Vector<N> {
    let a = v.as_array().expect("array");
    assert_eq!(a.len(), N);
    Vector::<N>::from_fn(|i, _| a[i].as_f64().unwrap())
}

fn matrix<const N: usize>(v: &Value) -> Matrix<N> {
    let rows: Vec<Vector<N>> = v.as_array().unwrap().iter().map(vector::<N>).collect();
    assert_eq!(rows.len(), N);
    Matrix::<N>::from_fn(|r, c| rows[r][c])
}

/// The spec of a fixture robot: the same file and chain Pinocchio was given.
fn spec_of(robot: &Value) -> UrdfSpec {
    let name = |k: &str| robot[k].as_str().map(String::from);
    UrdfSpec {
        base_link: name("base_link"),
        tip_link: name("tip_link"),
        locked: robot["locked"].as_object().unwrap().iter().map(|(k, v)| (k.clone(), v.as_f64().unwrap())).collect(),
        ..spec(robot["urdf"].as_str().unwrap())
    }
}

/// M, Cq̇ and G at the fixture's 100 states equal Pinocchio's: per state and
/// term, `‖ours − Pinocchio‖∞ / ‖Pinocchio‖∞ < 1e-9` (the largest entry of
/// the difference over the largest entry of the reference; for a vector the
/// larger of the two ∞-norms).
fn against_pinocchio<const N: usize>(name: &str) {
    let doc = fixture();
    let robot = doc["robots"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap();
    let spec = spec_of(robot);
    let chain = spec.chain().unwrap();
    let joints: Vec<&str> = robot["joints"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
    assert_eq!(chain.joint_names(), joints, "{name}: not the chain Pinocchio has");
    let gravity = vector::<3>(&robot["gravity"]);
    let model = spec.dynamics::<N>(&chain).unwrap();
    assert_eq!(model.gravity_vector(), gravity);
    let (mut wm, mut wc, mut wg): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let states = robot["states"].as_array().unwrap();
    assert_eq!(states.len(), 100);
    for s in states {
        let (q, qd) = (vector::<N>(&s["q"]), vector::<N>(&s["qd"]));
        let (m, cqd, g) = (matrix::<N>(&s["m"]), vector::<N>(&s["cqd"]), vector::<N>(&s["g"]));
        // terms() and the separate functions, each against Pinocchio.
        let t = model.terms(&q, &qd);
        for (mm, cc, gg) in [(t.m, t.cqd, t.g), (model.mass_matrix(&q), model.coriolis(&q, &qd), model.gravity(&q))] {
            wm = wm.max(max_rel_mat(&m, &mm));
            wc = wc.max(max_rel_vec(&cqd, &cc));
            wg = wg.max(max_rel_vec(&g, &gg));
        }
    }
    let version = doc["pinocchio_version"].as_str().unwrap();
    eprintln!("{name} vs Pinocchio {version}: worst relative difference M {wm:.1e}, Cq̇ {wc:.1e}, G {wg:.1e}");
    for (what, w) in [("M", wm), ("Cq̇", wc), ("G", wg)] {
        assert!(w < 1e-9, "{name}: {what} differs from Pinocchio by {w:e} (relative)");
    }
}

#[test]
fn ur5_equals_pinocchio() {
    against_pinocchio::<6>("ur5");
}

#[test]
fn panda_equals_pinocchio() {
    against_pinocchio::<7>("panda");
}

#[test]
fn oblique_axes_prismatic_and_locked_joints_equal_pinocchio() {
    against_pinocchio::<4>("oblique");
}

/// More than 7 joints (issue 30): the Panda on a linear axis (8) and a
/// 12-joint arm with oblique axes.
#[test]
fn panda_on_a_rail_equals_pinocchio() {
    against_pinocchio::<8>("panda_rail");
}

#[test]
fn twelve_joints_equal_pinocchio() {
    against_pinocchio::<12>("snake12");
}

/// The tip position of `tip_link` (plant::tip) at the fixture's 50
/// configurations equals Pinocchio's frame placement to 1e-12 m; the
/// Jacobian and J̇q̇ equal central differences of it.
fn tip_against_pinocchio<const N: usize>(name: &str) {
    let doc: Value = serde_json::from_str(include_str!("fixtures/pinocchio_fk.json")).expect("fixture JSON");
    let robot = doc["robots"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap();
    let tip = plant::tip::TipKinematics::<N>::from_urdf(&spec_of(robot).chain().unwrap()).unwrap();
    let tips = robot["tips"].as_array().unwrap();
    assert_eq!(tips.len(), 50);
    let mut worst: f64 = 0.0;
    for s in tips {
        let q = vector::<N>(&s["q"]);
        worst = worst.max((tip.position(&q) - vector::<3>(&s["p"])).amax());
        let (qd, h) = (Vector::<N>::from_fn(|i, _| (1.0 + i as f64).sin()), 1e-6);
        let (_, j, jdqd) = tip.jacobian_dot(&q, &qd);
        let fd = |f: &dyn Fn(f64) -> plant::Vec3| (f(h) - f(-h)) / (2.0 * h);
        assert!((j * qd - fd(&|e| tip.position(&(q + qd * e)))).amax() < 1e-8, "{name}: J q̇");
        assert!((jdqd - fd(&|e| tip.jacobian(&(q + qd * e)).1 * qd)).amax() < 1e-7, "{name}: J̇ q̇");
    }
    eprintln!("{name} tip vs Pinocchio: worst {worst:.1e} m");
    assert!(worst < 1e-12, "{name}: tip differs from Pinocchio by {worst:e} m");
}

#[test]
fn ur5_tip_equals_pinocchio() {
    tip_against_pinocchio::<6>("ur5");
}

#[test]
fn panda_tip_equals_pinocchio() {
    tip_against_pinocchio::<7>("panda");
}

#[test]
fn oblique_tip_equals_pinocchio() {
    tip_against_pinocchio::<4>("oblique");
}

#[test]
fn panda_on_a_rail_tip_equals_pinocchio() {
    tip_against_pinocchio::<8>("panda_rail");
}

#[test]
fn twelve_joint_tip_equals_pinocchio() {
    tip_against_pinocchio::<12>("snake12");
}

// ------------------------------------- joint friction against Pinocchio

/// Acceleration and free motion with each joint's `<dynamics damping
/// friction>` applied (`UrdfSpec::friction`), against Pinocchio's ABA with
/// τ = −d·q̇ − f·sign(q̇) (plant/tests/fixtures/pinocchio_friction.json):
/// q̈ at 100 states to 1e-9 relative, and 0.5 s of free motion (τ = 0)
/// in the plant (RK4, 1 ms substep), with the friction and with
/// `joint_dynamics = false`, to 1e-9 in q and q̇ every 10 ms.
fn friction_against_pinocchio<const N: usize>(name: &str) -> (Vector<N>, Vector<N>) {
    let doc: Value = serde_json::from_str(include_str!("fixtures/pinocchio_friction.json")).expect("fixture JSON");
    let robot = doc["robots"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap();
    let spec = spec_of(robot);
    let chain = spec.chain().unwrap();
    let joints: Vec<&str> = robot["joints"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
    assert_eq!(chain.joint_names(), joints, "{name}: not the chain Pinocchio has");
    assert_eq!(chain.ignored_joints, robot["left_out"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect::<Vec<_>>());
    let friction = spec.friction(&chain).expect("the URDF has <dynamics>");
    let numbers = |k: &str| robot[k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<_>>();
    assert_eq!((friction.viscous.values(), friction.coulomb.values()), (&numbers("damping")[..], &numbers("friction")[..]));
    let model = spec.dynamics::<N>(&chain).unwrap();
    let (with, none, calm) = (Friction::<N>::new(&friction), Friction::<N>::none(), Disturbance::<N>::none());
    let zero = Vector::<N>::zeros();
    let mut worst: f64 = 0.0;
    for s in robot["states"].as_array().unwrap() {
        let (q, qd) = (vector::<N>(&s["q"]), vector::<N>(&s["qd"]));
        let qdd = plant::plant::forward_dynamics(&model, &with, &calm, 0.0, &q, &qd, &zero);
        worst = worst.max(max_rel_vec(&vector::<N>(&s["qdd"]), &qdd));
    }
    assert!(worst < 1e-9, "{name}: q̈ differs from Pinocchio's ABA by {worst:e} (relative)");
    let free = |key: &str, friction: Friction<N>| {
        let samples = robot[key].as_array().unwrap();
        let (q0, qd0) = (vector::<N>(&samples[0]["q"]), vector::<N>(&samples[0]["qd"]));
        let integ = Integrator::new(Method::Rk4, Tolerance::default());
        let mut p = Plant::new(Box::new(model.clone()), friction, Disturbance::none(), integ, 1_000_000, q0, qd0);
        let mut gap: f64 = 0.0;
        for s in samples {
            p.advance_to(bus::from_secs(s["t"].as_f64().unwrap()));
            let (q, qd) = p.state();
            gap = gap.max((q - vector::<N>(&s["q"])).abs().max()).max((qd - vector::<N>(&s["qd"])).abs().max());
        }
        assert!(gap < 1e-9, "{name} {key}: the plant's free motion is {gap:e} from Pinocchio's");
        p.state().0 - q0
    };
    let off = UrdfSpec { joint_dynamics: false, ..spec.clone() };
    assert!(off.friction(&chain).is_none());
    eprintln!("{name} vs Pinocchio ABA with <dynamics>: q̈ {worst:.1e}");
    (free("free", with), free("free_frictionless", none))
}

/// The TIAGo-like torso falls 0.22 m in 0.5 s on its lift's damping and
/// friction, against 1.25 m without them (about g·t²/2 = 1.23 m: the arm
/// swings as it falls).
#[test]
fn joint_damping_and_friction_equal_pinocchio_aba_torso() {
    let (with, without) = friction_against_pinocchio::<3>("torso");
    eprintln!("torso lift after 0.5 s: {:.3} m with <dynamics>, {:.3} m without", with[0], without[0]);
    assert!(with[0] > -0.25 && with[0] < -0.2, "{}", with[0]);
    assert!(without[0] < -1.2, "{}", without[0]);
}

#[test]
fn joint_damping_equals_pinocchio_aba_panda() {
    friction_against_pinocchio::<7>("panda");
}

#[test]
fn negative_joint_damping_is_refused_naming_the_joint() {
    let xml =
        std::fs::read_to_string(repo().join("plant/tests/fixtures/torso.urdf")).unwrap().replace("damping=\"0.8\"", "damping=\"-0.8\"");
    let s = UrdfSpec { tip_link: Some("forearm".into()), ..Default::default() };
    assert_eq!(s.parse(&xml).unwrap_err().to_string(), "joint `shoulder_joint` <dynamics damping>: -0.8 is not finite and ≥ 0");
}

/// What the chain became, for `cosim check` and summary.json: q1 … qN,
/// merged links, the left-out wheel.
#[test]
fn the_chain_report_names_the_state_joints_merged_links_and_left_out_branches() {
    let s = UrdfSpec { tip_link: Some("forearm".into()), ..spec("plant/tests/fixtures/torso.urdf") };
    let chain = s.chain().unwrap();
    let r = plant::urdf::ChainReport::new("torso.urdf", &chain, "applied".into());
    assert_eq!(
        r.lines(),
        [
            "URDF torso.urdf: chain base → forearm",
            "  q1 = torso_lift_joint (prismatic, moves torso, merged: head)",
            "  q2 = shoulder_joint (revolute, moves upper_arm)",
            "  q3 = elbow_joint (revolute, moves forearm, merged: tool)",
            "  left out (moving joints off the base, with everything below them): wheel_joint",
            "  joint friction: applied",
        ]
    );
}

// ---------------------------------------------------------- closed forms

#[test]
fn elbow3_urdf_equals_the_closed_form() {
    let worst = agree(&elbow3::Elbow3 { p: Default::default() }, &model::<3>(&elbow3_urdf()), 1e-9, 21);
    eprintln!("elbow3 URDF vs closed form: {worst:.1e}");
}

#[test]
fn puma560_urdf_equals_the_closed_form_with_and_without_armature() {
    let closed = puma560::Puma560::new(puma560::Puma560Variant::Akb);
    let worst = agree(&closed, &model::<3>(&puma560_urdf(true)), 1e-9, 22);
    eprintln!("puma560 (AKB) URDF + armature vs closed form: {worst:.1e}");
    let mut bare = closed.clone();
    bare.k.im = [0.0; 3];
    let worst = agree(&bare, &model::<3>(&puma560_urdf(false)), 1e-9, 23);
    eprintln!("puma560 (AKB) URDF vs closed form without armature: {worst:.1e}");
}

// ------------------------------------------------------------ properties

#[test]
fn mass_matrix_spd_and_passivity() {
    properties("ur5", &model::<6>(&ur5()));
    properties("panda", &model::<7>(&panda()));
    properties("oblique", &model::<4>(&oblique()));
    properties("elbow3", &model::<3>(&elbow3_urdf()));
    properties("puma560", &model::<3>(&puma560_urdf(true)));
}

fn drift<const N: usize>(name: &str, s: &UrdfSpec) {
    let m = model::<N>(s);
    let d = energy_drift(&m, &|q| m.potential(q), Method::Rk4, 1e-4);
    assert!(d < 1e-6, "{name}: relative energy drift {d:e} over 10 s under RK4");
}

#[test]
fn energy_is_conserved_by_rk4() {
    drift::<6>("ur5", &ur5());
    drift::<7>("panda", &panda());
    drift::<4>("oblique", &oblique());
    drift::<3>("puma560", &puma560_urdf(true));
}

#[test]
fn locking_a_joint_equals_restricting_the_model() {
    let full = model::<7>(&panda());
    let mut s = panda();
    s.locked.insert("panda_joint4".into(), -1.2);
    let six = model::<6>(&s);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let widen = |v: &Vector<6>, x: f64| Vector::<7>::from_fn(|i, _| [v[0], v[1], v[2], x, v[3], v[4], v[5]][i]);
    let keep = [0, 1, 2, 4, 5, 6];
    for _ in 0..50 {
        let (q, qd) = random_state::<6>(&mut rng);
        let t7 = full.terms(&widen(&q, -1.2), &widen(&qd, 0.0));
        let t6 = six.terms(&q, &qd);
        let m7 = Matrix::<6>::from_fn(|r, c| t7.m[(keep[r], keep[c])]);
        let pick = |v: &Vector<7>| Vector::<6>::from_fn(|i, _| v[keep[i]]);
        assert!(max_rel_mat(&m7, &t6.m) < 1e-13);
        assert!(max_rel_vec(&pick(&t7.cqd), &t6.cqd) < 1e-13);
        assert!(max_rel_vec(&pick(&t7.g), &t6.g) < 1e-13);
    }
}

// ------------------------------------------------------ chain selection

#[test]
fn ur5_chain_merges_its_fixed_links_and_any_tip_beyond_gives_the_same_model() {
    let chain = ur5().chain().unwrap();
    assert_eq!((chain.base_link.as_str(), chain.tip_link.as_str()), ("world", "wrist_3_link"));
    assert_eq!(chain.base_links, ["world", "base_link", "base"]);
    assert_eq!(chain.joints[5].links, ["wrist_3_link", "ee_link", "tool0"]);
    let default = model::<6>(&ur5());
    for (base, tip) in [(None, Some("tool0")), (Some("base_link"), Some("ee_link")), (Some("base_link"), None)] {
        let s = UrdfSpec { base_link: base.map(Into::into), tip_link: tip.map(Into::into), ..ur5() };
        let other = model::<6>(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20 {
            let (q, qd) = random_state::<6>(&mut rng);
            assert_eq!(default.terms(&q, &qd), other.terms(&q, &qd), "{base:?} → {tip:?}");
        }
    }
}

#[test]
fn panda_needs_a_tip_and_locked_fingers() {
    let bare = spec("robots/panda/panda.urdf");
    assert_eq!(
        bare.chain().unwrap_err(),
        UrdfError::SeveralLeaves {
            base: "panda_link0".into(),
            leaves: vec!["panda_hand_tcp".into(), "panda_leftfinger".into(), "panda_rightfinger".into()],
        }
    );
    let unlocked = UrdfSpec { tip_link: Some("panda_hand".into()), ..bare.clone() };
    assert_eq!(
        unlocked.chain().unwrap_err().to_string(),
        "joint `panda_finger_joint1` moves link `panda_leftfinger`, which hangs off the chain at \
         `panda_hand`: lock it, or choose a tip_link beyond it"
    );
    // A tip before the hand: the same 7 joints, the hand and fingers merged into link 7.
    let link8 = UrdfSpec { tip_link: Some("panda_link8".into()), ..panda() };
    let (a, b) = (panda().chain().unwrap(), link8.chain().unwrap());
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.joints[6].links, ["panda_link7", "panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"]);
    assert_eq!(a.locked.len(), 2);
    assert!((a.joints[6].body.mass - (0.735522 + 0.73 + 2.0 * 0.015)).abs() < 1e-12);
}

#[test]
fn joint_limits_are_on_the_chain() {
    let limits = panda().chain().unwrap().limits();
    assert_eq!(limits[3], JointLimits { position: Some((-3.0718, -0.0698)), velocity: Some(2.175), effort: Some(87.0) });
    assert_eq!(limits[6].effort, Some(12.0));
    let ur5 = ur5().chain().unwrap().limits();
    let pi_as_written: f64 = "3.14159265359".parse().unwrap(); // the elbow's limit in the URDF
    assert_eq!(ur5[2], JointLimits { position: Some((-pi_as_written, pi_as_written)), velocity: Some(3.15), effort: Some(150.0) });
    // Continuous joints without <limit>: nothing.
    let e = elbow3_urdf().chain().unwrap().limits();
    assert_eq!(e[0], JointLimits { position: None, velocity: None, effort: None });
}

#[test]
fn the_spec_deserialises_and_refuses_unknown_keys() {
    let s: UrdfSpec = serde_json::from_str(
        r#"{"path": "robots/panda/panda.urdf", "tip_link": "panda_hand",
            "locked": {"panda_finger_joint1": 0.02}, "armature": {"panda_joint1": 0.1}}"#,
    )
    .unwrap();
    assert_eq!(s.locked["panda_finger_joint1"], 0.02);
    assert!(serde_json::from_str::<UrdfSpec>(r#"{"path": "x", "tip": "y"}"#).is_err());
}

// ------------------------------------------------------------ allocation

/// Counts this thread's allocations (tests run on threads of their own).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards to the system allocator; the count is a thread-local cell.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

#[test]
fn the_state_functions_do_not_allocate() {
    let m = model::<7>(&panda());
    let (fr, di) = (Friction::<7>::none(), Disturbance::<7>::none());
    let states: Vec<_> = {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..50).map(|_| random_state::<7>(&mut rng)).collect()
    };
    let before = ALLOCATIONS.with(Cell::get);
    let mut sink = 0.0;
    for (q, qd) in &states {
        let t = m.terms(q, qd);
        sink += t.m[(0, 0)] + t.cqd[0] + t.g[1];
        sink += m.mass_matrix(q)[(1, 1)] + m.coriolis(q, qd)[2] + m.gravity(q)[3] + m.potential(q);
        sink += plant::plant::forward_dynamics(&m, &fr, &di, 0.0, q, qd, &Vector::<7>::zeros())[4];
    }
    assert_eq!(ALLOCATIONS.with(Cell::get), before, "allocations in the state functions");
    assert!(sink.is_finite());
}

// ------------------------------------------------------------ malformed

/// A valid two-joint arm that the cases below break one way each.
const ARM: &str = include_str!("fixtures/two-joint-arm.urdf");

/// The arm with its first `from` replaced by `to`.
fn arm(from: &str, to: &str) -> String {
    assert!(ARM.contains(from), "{from}");
    ARM.replacen(from, to, 1)
}

/// The arm with `extra` added before `</robot>`.
fn arm_plus(extra: &str) -> String {
    arm("</robot>", &format!("{extra}\n</robot>"))
}

const FORE: &str = r#"<link name="fore">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>"#;

fn two_joints(s: &UrdfSpec, xml: &str) -> Result<UrdfDynamics<2>, UrdfError> {
    s.dynamics::<2>(&s.parse(xml)?)
}

#[test]
fn the_template_arm_is_valid() {
    let m = two_joints(&UrdfSpec::default(), ARM).unwrap();
    assert!(m.mass_matrix(&Vector::<2>::zeros()).cholesky().is_some());
}

#[test]
fn malformed_urdfs_give_one_error_naming_the_element() {
    let d = UrdfSpec::default();
    let with = |f: fn(&mut UrdfSpec)| {
        let mut s = UrdfSpec::default();
        f(&mut s);
        s
    };
    // A moving joint below `fore` to its own leaf (shared with the other URDF test set).
    let branch =
        |name: &str, child: &str| include_str!("fixtures/leaf-branch.urdf.part").trim_end().replace("NAME", name).replace("CHILD", child);
    let broken = arm("</link>\n</robot>", "\n</robot>");
    let urdf_rs_says = urdf_rs::read_from_string(&broken).unwrap_err().to_string();
    let cases: Vec<(&str, UrdfSpec, String, String)> = vec![
        (
            "singular M: nothing beyond the elbow",
            d.clone(),
            arm(FORE, r#"<link name="fore"/>"#),
            "joint `elbow`: the mass matrix is singular".into(),
        ),
        (
            "singular M: a point mass on the elbow axis",
            d.clone(),
            arm(
                FORE,
                r#"<link name="fore"><inertial><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
            ),
            "joint `elbow`: the mass matrix is singular".into(),
        ),
        (
            "negative mass",
            d.clone(),
            arm(r#"value="1.0""#, r#"value="-1.0""#),
            "link `upper`: <inertial> mass value: -1 is negative".into(),
        ),
        (
            "inertia violating the triangle inequality",
            d.clone(),
            arm(r#"izz="0.02""#, r#"izz="0.05""#),
            "link `upper`: <inertial> inertia: principal moments".into(),
        ),
        (
            "inertia not positive semi-definite",
            d.clone(),
            arm(r#"ixy="0" ixz="0" iyy="0.02""#, r#"ixy="0.5" ixz="0" iyy="0.02""#),
            "link `upper`: <inertial> inertia: not positive semi-definite".into(),
        ),
        (
            "several leaves and no tip_link",
            d.clone(),
            arm_plus(&(branch("wrist_a", "a") + &branch("wrist_b", "b"))),
            "the tree below `base` branches into more than one moving chain; its leaf links are a, b: give tip_link".into(),
        ),
        (
            "a mimic joint",
            d.clone(),
            arm(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1 0"/><mimic joint="shoulder" multiplier="2"/>"#),
            "joint `elbow`: <mimic joint=\"shoulder\">: mimic joints are not supported; lock it".into(),
        ),
        (
            "an unknown joint type",
            d.clone(),
            arm(r#"name="elbow" type="revolute""#, r#"name="elbow" type="hinge""#),
            "joint `elbow`: type `hinge` is not a URDF joint type".into(),
        ),
        ("broken XML", d.clone(), broken, format!("invalid URDF: {urdf_rs_says}")),
        (
            "a floating joint",
            d.clone(),
            arm(r#"name="elbow" type="revolute""#, r#"name="elbow" type="floating""#),
            "joint `elbow`: floating joints are not supported".into(),
        ),
        (
            "a planar joint",
            d.clone(),
            arm(r#"name="elbow" type="revolute""#, r#"name="elbow" type="planar""#),
            "joint `elbow`: planar joints are not supported".into(),
        ),
        (
            "a missing child link",
            d.clone(),
            arm(r#"<child link="fore"/>"#, r#"<child link="hand"/>"#),
            "joint `elbow`: child link `hand` is not defined".into(),
        ),
        (
            "a malformed number",
            d.clone(),
            arm(r#"value="1.0""#, r#"value="heavy""#),
            "link `upper`: <mass value=\"heavy\">: not a number".into(),
        ),
        (
            "a short vector",
            d.clone(),
            arm(r#"<origin xyz="0.4 0 0"/>"#, r#"<origin xyz="0.4 0"/>"#),
            "joint `elbow`: <origin xyz=\"0.4 0\">: not 3 numbers".into(),
        ),
        (
            "a zero axis",
            d.clone(),
            arm(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
            "joint `elbow`: <axis xyz=\"0 0 0\">: zero".into(),
        ),
        (
            "a non-finite origin",
            d.clone(),
            arm(r#"<origin xyz="0.4 0 0"/>"#, r#"<origin xyz="0.4 nan 0"/>"#),
            "joint `elbow`: <origin>: non-finite xyz or rpy".into(),
        ),
        ("a link defined twice", d.clone(), arm_plus(r#"<link name="upper"/>"#), "link `upper` is defined twice".into()),
        (
            "a link with two parents",
            d.clone(),
            arm_plus(r#"<joint name="again" type="fixed"><parent link="base"/><child link="fore"/></joint>"#),
            "link `fore` is the child of two joints, `elbow` and `again`".into(),
        ),
        (
            "several roots",
            d.clone(),
            arm_plus(r#"<link name="stray"/>"#),
            "the URDF has several root links (base, stray): give base_link".into(),
        ),
        ("an unknown tip_link", with(|s| s.tip_link = Some("hand".into())), ARM.into(), "tip_link `hand`: no such link".into()),
        (
            "a tip_link above the base",
            with(|s| {
                s.base_link = Some("upper".into());
                s.tip_link = Some("base".into());
            }),
            ARM.into(),
            "tip_link `base` is not below base_link `upper`".into(),
        ),
        (
            "locking an unknown joint",
            with(|s| s.locked = [("wrist".into(), 0.0)].into()),
            ARM.into(),
            "locked `wrist`: no such joint".into(),
        ),
        (
            "locking a fixed joint",
            with(|s| s.locked = [("tool".into(), 0.0)].into()),
            arm_plus(r#"<joint name="tool" type="fixed"><parent link="fore"/><child link="t"/></joint><link name="t"/>"#),
            "locked `tool`: a fixed joint cannot be locked".into(),
        ),
        (
            "a moving joint off the chain",
            with(|s| s.tip_link = Some("fore".into())),
            arm_plus(&branch("wrist_a", "a").replace(r#"<parent link="fore"/>"#, r#"<parent link="upper"/>"#)),
            "joint `wrist_a` moves link `a`, which hangs off the chain at `upper`".into(),
        ),
        (
            "an unknown armature joint",
            with(|s| s.armature = [("wrist".into(), 0.1)].into()),
            ARM.into(),
            "armature `wrist`: not a moving joint of the chain".into(),
        ),
        (
            "a negative armature",
            with(|s| s.armature = [("elbow".into(), -0.1)].into()),
            ARM.into(),
            "armature `elbow`: -0.1 is not finite and ≥ 0".into(),
        ),
        ("no moving joint", d.clone(), ARM.replace(r#"type="revolute""#, r#"type="fixed""#), "no moving joint below `base`".into()),
    ];
    for (what, s, xml, want) in &cases {
        let got = two_joints(s, xml).err().unwrap_or_else(|| panic!("{what}: accepted")).to_string();
        assert!(got.starts_with(want.as_str()), "{what}:\n  got  {got}\n  want {want}…");
    }
    // The model's joint count must match N.
    let s = UrdfSpec::default();
    let e = s.dynamics::<3>(&s.parse(ARM).unwrap()).err().unwrap();
    assert_eq!(e.to_string(), "the chain from `base` to `fore` has 2 moving joints, 3 expected");
    // A file that is not there.
    let e = UrdfSpec { path: "/nonexistent/robot.urdf".into(), ..Default::default() }.chain().unwrap_err();
    assert!(e.to_string().starts_with("/nonexistent/robot.urdf: "), "{e}");
}
