//! Closed forms against the generic serial chain, model properties and the
//! specs' unit-test values.

mod common;

use common::{agree, properties, rel};
use plant::chain::SerialChain;
use plant::models::{elbow3, exo3, planar2, puma560, srs4};
use plant::{Dynamics, Matrix, Vector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn planar2_closed_form_equals_chain() {
    let p = planar2::Planar2Params::default();
    let chain = SerialChain::<2>::new(&planar2::Planar2::chain(&p)).unwrap();
    agree(&planar2::Planar2 { p }, &chain, 1e-9, 1);
}

#[test]
fn elbow3_closed_form_equals_chain() {
    let p = elbow3::Elbow3Params::default();
    let chain = SerialChain::<3>::new(&elbow3::Elbow3::chain(&p)).unwrap();
    agree(&elbow3::Elbow3 { p }, &chain, 1e-9, 2);
}

#[test]
fn exo3_closed_form_equals_chain() {
    let p = exo3::Exo3Params::default();
    let chain = SerialChain::<3>::new(&exo3::Exo3::chain(&p)).unwrap();
    agree(&exo3::Exo3 { p }, &chain, 1e-9, 3);
}

#[test]
fn puma560_closed_form_equals_chain() {
    for v in [puma560::Puma560Variant::Toolbox, puma560::Puma560Variant::Akb] {
        let chain = SerialChain::<3>::new(&puma560::Puma560::chain(v)).unwrap();
        agree(&puma560::Puma560::new(v), &chain, 1e-9, 4);
    }
}

#[test]
fn puma560_identified_constants_match_the_printed_tables() {
    for v in [puma560::Puma560Variant::Toolbox, puma560::Puma560Variant::Akb] {
        let fitted = puma560::Puma560::new(v).k;
        let printed = puma560::Puma560::printed(v).k;
        for n in 0..13 {
            let r = rel(fitted.i[n], printed.i[n], printed.i[n].abs());
            assert!(r < 5e-6, "{v:?} I{}: identified {} vs printed {} ({r:e})", n + 1, fitted.i[n], printed.i[n]);
        }
        for n in 0..4 {
            let r = rel(fitted.g[n], printed.g[n], printed.g[n].abs());
            assert!(r < 5e-6, "{v:?} g{}: {} vs {}", n + 1, fitted.g[n], printed.g[n]);
        }
        for n in 0..3 {
            assert!(rel(fitted.im[n], printed.im[n], printed.im[n]) < 5e-6, "{v:?} Im{}", n + 1);
        }
    }
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want} (±{tol})");
}

fn check_vec<const N: usize>(what: &str, got: &Vector<N>, want: &[f64], tol: f64) {
    for i in 0..N {
        assert_close(&format!("{what}[{i}]"), got[i], want[i], tol);
    }
}

fn check_mat<const N: usize>(what: &str, got: &Matrix<N>, want: &[&[f64]], tol: f64) {
    for r in 0..N {
        for c in 0..N {
            assert_close(&format!("{what}[{r},{c}]"), got[(r, c)], want[r][c], tol);
        }
    }
}

#[test]
fn spec000_reference_and_model_unit_values() {
    let m = elbow3::Elbow3 { p: elbow3::Elbow3Params::default() };
    // spec/000 §3: X = 0.85 − 0.01t, Y = 0.2 + 0.2 sin(0.5t), Z = 0.7 + 0.2 cos(0.5t) at t = 0.
    let x = plant::Vec3::new(0.85, 0.2, 0.9);
    let xd = plant::Vec3::new(-0.01, 0.1, 0.0);
    let xdd = plant::Vec3::new(0.0, 0.0, -0.05);
    let (q, qd, qdd) = m.joint_path(&x, &xd, &xdd).unwrap();
    check_vec("qd(0)", &q, &[0.231091, 1.169796, -1.160578], 1e-6);
    check_vec("q̇d(0)", &qd, &[0.114098, -0.020515, 0.029858], 1e-6);
    check_vec("q̈d(0)", &qdd, &[-0.003442, -0.017255, -0.057771], 1e-6);
    check_mat("Mc", &m.mass_matrix(&q), &[&[7.919307, 0.0, 0.0], &[0.0, 19.230645, 3.619836], &[0.0, 3.619836, 2.250442]], 1e-5);
    check_vec("Gc", &m.gravity(&q), &[0.0, 135.406463, 48.118855], 1e-5);
    // The forward kinematics closes the loop of the inverse.
    assert!((m.forward_kinematics(&q) - x).norm() < 1e-12);
}

#[test]
fn spec001_srs4_unit_values() {
    let c = SerialChain::<4>::new(&srs4::chain()).unwrap();
    let qd = Vector::<4>::new(0.5, -0.3, 0.4, 0.2);
    let q = Vector::<4>::new(0.0, 0.5, 0.0, -1.2);
    check_mat(
        "M(q_a)",
        &c.mass_matrix(&q),
        &[&[1.09314, 0.0, 0.30737, 0.0], &[0.0, 1.73292, 0.0, -0.29146], &[0.30737, 0.0, 0.37410, 0.0], &[0.0, -0.29146, 0.0, 0.39000]],
        1e-5,
    );
    check_vec("G(q_a)", &c.gravity(&q), &[0.0, -19.50831, 0.0, 6.80976], 1e-5);
    check_vec("Cq̇(q_a)", &c.coriolis(&q, &qd), &[-0.186836, -0.322439, -0.066080, -0.033300], 1e-5);
    let q = Vector::<4>::new(0.3, 0.8, -0.4, -0.9);
    check_mat(
        "M(q_b)",
        &c.mass_matrix(&q),
        &[
            &[1.47223, 0.05482, 0.29242, 0.10170],
            &[0.05482, 1.86117, 0.11992, -0.33531],
            &[0.29242, 0.11992, 0.32768, 0.0],
            &[0.10170, -0.33531, 0.0, 0.39],
        ],
        1e-5,
    );
    check_vec("G(q_b)", &c.gravity(&q), &[0.0, -25.51454, -1.50266, 6.56804], 1e-5);
    check_vec("Cq̇(q_b)", &c.coriolis(&q, &qd), &[-0.191453, -0.318541, -0.067257, -0.027073], 1e-5);
    let q = Vector::<4>::zeros();
    check_mat(
        "M(0)",
        &c.mass_matrix(&q),
        &[&[0.436, 0.0, 0.016, 0.0], &[0.0, 2.09, 0.0, -0.47], &[0.016, 0.0, 0.216, 0.0], &[0.0, -0.47, 0.0, 0.39]],
        1e-9,
    );
    check_vec("G(0)", &c.gravity(&q), &[0.0; 4], 1e-9);
}

#[test]
fn puma560_reference_values() {
    // spec/puma560.md §7, toolbox standard model in the spec's convention.
    for model in [
        Box::new(puma560::Puma560::new(puma560::Puma560Variant::Toolbox)) as Box<dyn Dynamics<3>>,
        Box::new(SerialChain::<3>::new(&puma560::Puma560::chain(puma560::Puma560Variant::Toolbox)).unwrap()),
    ] {
        let q = Vector::<3>::new(0.1, 0.2, 0.3);
        let qd = Vector::<3>::new(0.4, -0.5, 0.6);
        check_mat(
            "M(R1)",
            &model.mass_matrix(&q),
            &[&[4.28274, 0.0367034, -0.123734], &[0.0367034, 4.64199, 0.465418], &[-0.123734, 0.465418, 0.938653]],
            1e-5,
        );
        check_vec("G(R1)", &model.gravity(&q), &[0.0, -40.2762, -3.98716], 1e-4);
        check_vec("Cq̇(R1)", &model.coriolis(&q, &qd), &[0.347411, -0.107738, -0.167988], 1e-6);
        let q = Vector::<3>::new(0.7, -1.2, 2.0);
        let qd = Vector::<3>::new(-1.0, 0.8, 1.5);
        check_mat(
            "M(R2)",
            &model.mass_matrix(&q),
            &[&[2.90437, -0.734379, -0.0995135], &[-0.734379, 5.14602, 0.717437], &[-0.0995135, 0.717437, 0.938653]],
            1e-5,
        );
        check_vec("G(R2)", &model.gravity(&q), &[0.0, -20.5662, -6.11936], 1e-4);
        check_vec("Cq̇(R2)", &model.coriolis(&q, &qd), &[-1.80193, -1.76197, -0.167382], 1e-5);
        let q = Vector::<3>::zeros();
        check_mat(
            "M(0)",
            &model.mass_matrix(&q),
            &[&[3.9173, -0.115163, -0.138914], &[-0.115163, 4.41279, 0.350822], &[-0.138914, 0.350822, 0.938653]],
            1e-5,
        );
        check_vec("G(0)", &model.gravity(&q), &[0.0, -36.9858, 0.248929], 1e-4);
    }
}

fn every_model() -> Vec<(&'static str, plant::chain::ChainSpec)> {
    vec![
        ("planar2", planar2::Planar2::chain(&Default::default())),
        ("elbow3", elbow3::Elbow3::chain(&Default::default())),
        ("exo3", exo3::Exo3::chain(&Default::default())),
        ("puma560", puma560::Puma560::chain(puma560::Puma560Variant::Toolbox)),
        ("puma560-akb", puma560::Puma560::chain(puma560::Puma560Variant::Akb)),
        ("srs4", srs4::chain()),
    ]
}

#[test]
fn mass_matrix_spd_and_passivity() {
    properties("planar2", &planar2::Planar2 { p: Default::default() });
    properties("elbow3", &elbow3::Elbow3 { p: Default::default() });
    properties("exo3", &exo3::Exo3 { p: Default::default() });
    properties("puma560", &puma560::Puma560::new(puma560::Puma560Variant::Toolbox));
    for (name, spec) in every_model() {
        match spec.dof() {
            2 => properties(name, &SerialChain::<2>::new(&spec).unwrap()),
            3 => properties(name, &SerialChain::<3>::new(&spec).unwrap()),
            4 => properties(name, &SerialChain::<4>::new(&spec).unwrap()),
            _ => unreachable!(),
        }
    }
}

fn energy_drift<const N: usize>(spec: &plant::chain::ChainSpec, method: plant::integrator::Method, h: f64) -> f64 {
    let chain = SerialChain::<N>::new(spec).unwrap();
    common::energy_drift(&chain, &|q| chain.potential(q), method, h)
}

#[test]
fn energy_is_conserved_by_rk4_and_dopri5() {
    use plant::integrator::Method;
    for (name, spec) in every_model() {
        for (method, h) in [(Method::Rk4, 1e-4), (Method::Dopri5, 1e-3)] {
            let drift = match spec.dof() {
                2 => energy_drift::<2>(&spec, method, h),
                3 => energy_drift::<3>(&spec, method, h),
                4 => energy_drift::<4>(&spec, method, h),
                _ => unreachable!(),
            };
            assert!(drift < 1e-6, "{name} {method:?}: relative energy drift {drift:e} over 10 s");
        }
    }
}

#[test]
fn elbow3_block_mass_solve_equals_cholesky_to_the_bit() {
    let model = elbow3::Elbow3 { p: elbow3::Elbow3Params::default() };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20_000 {
        let q = Vector::<3>::from_fn(|_, _| rng.random_range(-3.2..3.2));
        let b = Vector::<3>::from_fn(|_, _| rng.random_range(-500.0..500.0));
        let scale = rng.random_range(0.5..1.5);
        let m = model.mass_matrix(&q) * scale;
        let fast = model.solve_mass(&m, &b).unwrap();
        let chol = m.cholesky().unwrap().solve(&b);
        for i in 0..3 {
            assert_eq!(fast[i].to_bits(), chol[i].to_bits(), "q = {q:?}, b = {b:?}, joint {i}");
        }
    }
    // Not positive definite: no solution, as with Cholesky.
    let mut m = model.mass_matrix(&Vector::<3>::zeros());
    m[(2, 2)] = -1.0;
    assert!(model.solve_mass(&m, &Vector::<3>::zeros()).is_none());
    // A full matrix falls back to Cholesky.
    let mut full = model.mass_matrix(&Vector::<3>::zeros());
    full[(0, 1)] = 0.01;
    full[(1, 0)] = 0.01;
    let b = Vector::<3>::new(1.0, 2.0, 3.0);
    assert_eq!(model.solve_mass(&full, &b).unwrap(), full.cholesky().unwrap().solve(&b));
}

/// `[uncertainty] nominal_link_scale` on a model with a closed form (which
/// cannot carry a `[robot.chain]` table) builds its chain scaled: equal to
/// the closed form with every mass and inertia scaled; a payload on the
/// chain form of one equals the closed form with that mass.
#[test]
fn scaled_links_and_payloads_of_closed_form_models_build_as_chains() {
    use plant::config::{Form, ModelName, RobotSpec, UncertaintySpec};
    let u = UncertaintySpec { nominal_link_scale: 0.85, ..Default::default() };
    let k = 0.85;
    let e = elbow3::Elbow3Params::default();
    let scaled = elbow3::Elbow3Params {
        m: e.m.map(|m| k * m),
        i1: e.i1.map(|i| k * i),
        i2: e.i2.map(|i| k * i),
        i3: e.i3.map(|i| k * i),
        ..e.clone()
    };
    agree(&elbow3::Elbow3 { p: scaled }, &*u.nominal_model::<3>(&RobotSpec::named(ModelName::Elbow3)).unwrap(), 1e-9, 5);
    let p = planar2::Planar2Params::default();
    let scaled = planar2::Planar2Params { m1: k * p.m1, m2: k * p.m2, ..p };
    agree(&planar2::Planar2 { p: scaled }, &*u.nominal_model::<2>(&RobotSpec::named(ModelName::Planar2)).unwrap(), 1e-9, 6);

    let chain = RobotSpec { form: Form::Chain, ..RobotSpec::named(ModelName::Elbow3) };
    let heavy = elbow3::Elbow3Params { m: [e.m[0], e.m[1], 3.0], ..e };
    agree(&elbow3::Elbow3 { p: heavy }, &*chain.with_link_mass(3, 3.0).unwrap().build::<3>().unwrap(), 1e-9, 7);
}
