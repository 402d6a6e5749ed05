//! The variants of issue 22 at the level of the laws: ζ̂(0) initialisations
//! against their closed forms, partial `rbf` tables over each law's
//! defaults, and the elbow-down branch of the Cartesian reference against
//! forward kinematics written out here.

use controller::aftsmc_wnn::{AftsmcWnn, AftsmcWnnGains, ZetaInit};
use controller::reference::{Reference, ReferenceSpec};
use controller::spec::ControllerSpec;

fn wnn(nodes: usize, zeta0: ZetaInit, seed: u64) -> AftsmcWnn<2> {
    AftsmcWnn::<2>::new(&AftsmcWnnGains { nodes, zeta0, ..Default::default() }, 1e-3, seed)
}

#[test]
fn zeta_linspace_and_spread_give_the_documented_values() {
    for n in [1usize, 10, 20, 32, 64] {
        let lin = wnn(n, ZetaInit::Linspace, 1);
        let spr = wnn(n, ZetaInit::Spread, 1);
        let level = |k: usize| if n > 1 { -1.0 + 2.0 * k as f64 / (n - 1) as f64 } else { 0.0 };
        for i in 0..n {
            for j in 0..10 {
                assert_eq!(lin.zeta()[i][j], level(i), "linspace N={n} i={i} j={j}");
                assert_eq!(spr.zeta()[i][j], level((i + j) % n), "spread N={n} i={i} j={j}");
            }
        }
        // Ends of the grid: −1 and +1 (N > 1).
        if n > 1 {
            assert_eq!(lin.zeta()[0][0], -1.0);
            assert!((lin.zeta()[n - 1][0] - 1.0).abs() < 1e-15);
        }
    }
}

#[test]
fn zeta_random_is_uniform_on_the_unit_interval_and_reproducible_per_seed() {
    let a = wnn(20, ZetaInit::Random, 1);
    let b = wnn(20, ZetaInit::Random, 1);
    let c = wnn(20, ZetaInit::Random, 2);
    let used = |w: &AftsmcWnn<2>| (0..20).flat_map(|i| (0..10).map(move |j| (i, j))).map(|(i, j)| w.zeta()[i][j]).collect::<Vec<_>>();
    let (va, vb, vc) = (used(&a), used(&b), used(&c));
    assert_eq!(va, vb, "same seed, same ζ̂(0)");
    assert!(va.iter().zip(&vc).filter(|(x, y)| x != y).count() == va.len(), "another seed draws every entry anew");
    for v in [&va, &vc] {
        assert!(v.iter().all(|x| (-1.0..=1.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        // 200 draws of U[−1, 1]: σ of the mean = 0.577/√200 ≈ 0.041.
        assert!(mean.abs() < 0.15, "mean {mean}");
        assert!(v.iter().cloned().fold(f64::INFINITY, f64::min) < -0.9 && v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) > 0.9);
        // Not a grid: many distinct values.
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        s.dedup();
        assert_eq!(s.len(), v.len());
    }
}

fn parse(text: &str) -> ControllerSpec {
    toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

#[test]
fn a_partial_rbf_table_keeps_the_law_defaults_of_its_siblings() {
    use controller::fnn_ppcm::FnnPpcmGains;
    use controller::pt_ntsmc::PtNtsmcGains;
    let ControllerSpec::FnnPpcm(g) = parse("kind = \"fnn_ppcm\"\n[rbf]\ngain = 1.0\n") else { panic!() };
    // docs/papers/000.md §4.2: 7 nodes, centres 0.2 × [−1.5 … 1.5], width 5.
    assert_eq!(g.rbf.centres, vec![-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5]);
    assert_eq!((g.rbf.scale, g.rbf.width, g.rbf.gain, g.rbf.leakage), (0.2, 5.0, 1.0, 0.0));
    assert_eq!(FnnPpcmGains { rbf: g.rbf.clone(), ..Default::default() }, g);
    // docs/papers/001.md: 5 nodes on [−1, 1], width 1, gain 200.
    let ControllerSpec::PtNtsmc(g) = parse("kind = \"pt_ntsmc\"\n[rbf]\nwidth = 2.0\n") else { panic!() };
    assert_eq!(g.rbf.centres, vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
    assert_eq!((g.rbf.scale, g.rbf.width, g.rbf.gain), (1.0, 2.0, 200.0));
    assert_eq!(g.tc, PtNtsmcGains::default().tc);
    let ControllerSpec::NnNtsmc(g) = parse("kind = \"nn_ntsmc\"\n[rbf]\nleakage = 0.1\n") else { panic!() };
    assert_eq!((g.rbf.centres.len(), g.rbf.gain, g.rbf.leakage), (5, 200.0, 0.1));
    // Unknown keys are still refused.
    assert!(toml::from_str::<ControllerSpec>("kind = \"fnn_ppcm\"\n[rbf]\ngian = 1.0\n").is_err());
}

/// elbow3's forward kinematics (docs/papers/000.md §2.4) with the default
/// parameters h = 0.25, l2 = 0.7, l3 = 0.6.
fn fk(q: &[f64]) -> [f64; 3] {
    let r = 0.7 * q[1].cos() + 0.6 * (q[1] + q[2]).cos();
    [r * q[0].cos(), r * q[0].sin(), 0.25 + 0.7 * q[1].sin() + 0.6 * (q[1] + q[2]).sin()]
}

#[test]
fn elbow_down_is_the_mirror_solution_on_the_same_path() {
    let up: ReferenceSpec = toml::from_str("kind = \"cartesian_helix\"\n").unwrap();
    let down: ReferenceSpec = toml::from_str("kind = \"cartesian_helix\"\nelbow = \"down\"\n").unwrap();
    assert_eq!(up, ReferenceSpec::spec000());
    let elbow3 = plant::config::RobotSpec::named(plant::config::ModelName::Elbow3);
    let (ru, rd) = (Reference::<3>::new(&up, &elbow3, None).unwrap(), Reference::<3>::new(&down, &elbow3, None).unwrap());
    for k in 0..=200 {
        let t = 0.1 * k as f64;
        let (s, c) = (0.5 * t).sin_cos();
        let x = [0.85 - 0.01 * t, 0.2 + 0.2 * s, 0.7 + 0.2 * c];
        let (pu, pd) = (ru.at(t), rd.at(t));
        for (p, name) in [(&pu, "up"), (&pd, "down")] {
            let f = fk(p.q.as_slice());
            for i in 0..3 {
                assert!((f[i] - x[i]).abs() < 1e-12, "{name} t={t}: fk {f:?} vs path {x:?}");
            }
        }
        assert!(pu.q[2] < 0.0 && pd.q[2] > 0.0, "t={t}: q3 up {} down {}", pu.q[2], pd.q[2]);
        assert!((pu.q[2] + pd.q[2]).abs() < 1e-12, "q3 mirrors");
        assert_eq!(pu.q[0], pd.q[0], "same base yaw");
        // Elbow height: above the shoulder–wrist line for up, below for down.
        let elbow_z = |q: &plant::Vector<3>| 0.25 + 0.7 * q[1].sin();
        assert!(elbow_z(&pd.q) < elbow_z(&pu.q));
        // Velocities by central differences of the positions.
        let h = 1e-6;
        let (m, p) = (rd.at(t - h).q, rd.at(t + h).q);
        for i in 0..3 {
            assert!(((p[i] - m[i]) / (2.0 * h) - pd.qd[i]).abs() < 1e-6, "down q̇{i} at t={t}");
        }
    }
}
