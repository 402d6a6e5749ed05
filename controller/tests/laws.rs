//! Unit values from the specs and every analytic derivative a law uses,
//! checked against central finite differences at random points.

use controller::law::Law;
use controller::reference::{RefPoint, Reference, ReferenceSpec};
use plant::config::{ModelName, RobotSpec};
use plant::models::exo3::{Exo3, Exo3Params};
use plant::{Dynamics, Vector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want} (±{tol})");
}

/// Central difference of `f` at `x` with step `h`.
fn fd(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

#[test]
fn spec000_ppc_transformation_rates_match_finite_differences() {
    use controller::ppc::{Bounds, bound, transform};
    let b = Bounds { b0: 0.34, b1: 0.06, b_inf: 0.0006, lambda: 8.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        // A smooth error trajectory e(t) = a + c t + d t², inside the bound.
        let t0: f64 = rng.random_range(0.0..0.3);
        let (p0, _, _) = bound(&b, true, t0);
        let a = rng.random_range(-0.5..0.5) * p0;
        let c = rng.random_range(-0.2..0.2);
        let d = rng.random_range(-0.5..0.5);
        let e = |t: f64| a + c * (t - t0) + d * (t - t0).powi(2);
        let ed = |t: f64| c + 2.0 * d * (t - t0);
        let edd = 2.0 * d;
        let e0 = if a >= 0.0 { 1.0 } else { -1.0 };
        let tr = |t: f64| transform(&b, t, e(t), ed(t), e0);
        let h = 1e-6;
        let x = tr(t0);
        // ϱ̇ = dϱ/dt, and ϱ̈ = Θ (ë − P̄) = d ϱ̇/dt.
        let rho_rate = fd(|t| tr(t).rho, t0, h);
        close("ϱ̇", x.rho_dot, rho_rate, 1e-6 * (1.0 + rho_rate.abs()));
        let rho_acc = fd(|t| tr(t).rho_dot, t0, h);
        close("ϱ̈", x.theta * (edd - x.p_bar), rho_acc, 1e-4 * (1.0 + rho_acc.abs()));
        assert!(!x.violated);
    }
}

#[test]
fn spec000_fixed_time_surface_derivative() {
    use controller::ft_smc::{SurfaceGains, surface};
    let g = SurfaceGains { gamma: 10.0, alpha: 2.0, xi: 1.4, omega: 0.8 };
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..200 {
        let (x0, v0, acc) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-2.0..2.0));
        let x = |t: f64| x0 + v0 * t + 0.5 * acc * t * t;
        let v = |t: f64| v0 + acc * t;
        let f = surface(&g, x0, v0);
        // ṡ = ẋ + A (γξ|x|^{ξ−1}ẋ + ẍ) and A⁻¹ẋ · A = ẋ.
        let sd = fd(|t| surface(&g, x(t), v(t)).s, 0.0, 1e-7);
        close("ṡ", v0 + f.a * (f.power_rate + acc), sd, 1e-5 * (1.0 + sd.abs()));
        close("A⁻¹ẋ·A", f.a_inv_xd * f.a, v0, 1e-9 * (1.0 + v0.abs()));
    }
}

#[test]
fn spec001_sliding_variable_derivative_is_h() {
    use controller::pt_ntsmc::sliding;
    let (n, tc, iota) = (0.45, 4.0, 0.01);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for k in 0..400 {
        // Half the points inside the band |e1| ≤ ι (the C¹ patch), half outside.
        let e1: f64 =
            if k % 2 == 0 { rng.random_range(-0.0095..0.0095) } else { rng.random_range(0.02..1.0) * if k % 4 == 1 { 1.0 } else { -1.0 } };
        let e2 = rng.random_range(-0.5..0.5);
        let part = |x: f64| sliding(x, 0.0, n, tc, iota).s; // the e1-part of s (e2 = 0)
        let h = 1e-8 * e1.abs().max(1e-4);
        let want = fd(part, e1, h) * e2;
        let got = sliding(e1, e2, n, tc, iota).h;
        close(&format!("H at e1 = {e1}"), got, want, 1e-5 * (1.0 + want.abs()));
    }
    // Continuity of s across |e1| = ι.
    let a = sliding(iota * (1.0 - 1e-12), 0.1, n, tc, iota).s;
    let b = sliding(iota * (1.0 + 1e-12), 0.1, n, tc, iota).s;
    close("s continuous at ι", a, b, 1e-9);
}

#[test]
fn spec003_surface_rate_gamma_matches_finite_differences() {
    use controller::cafntsm_ftc::{CafntsmFtcGains, surface};
    let g = CafntsmFtcGains::default();
    // Inside |e| ≤ ε, β = j1 e + j2 sig²(e) is the C¹ patch of sig^{a/b}:
    // s and Γ are continuous across ε, and at ε they are the closed form
    // ė + K1 ε^{p/q} + K2 ε^{a/b} (with ė = 0).
    let (pq, ab) = (g.p / g.q, g.a / g.b);
    for side in [1.0, -1.0] {
        let (inner, outer) = (surface(&g, side * g.eps * (1.0 - 1e-12), 0.7), surface(&g, side * g.eps * (1.0 + 1e-12), 0.7));
        close("s across ε", inner.0, outer.0, 1e-9);
        close("Γ across ε", inner.1, outer.1, 1e-9);
        let at = surface(&g, side * g.eps * (1.0 - 1e-15), 0.0).0;
        close("s at ε", at, side * (g.k1 * g.eps.powf(pq) + g.k2 * g.eps.powf(ab)), 1e-12);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for k in 0..300 {
        let e0: f64 = if k % 2 == 0 { rng.random_range(-0.009..0.009) } else { rng.random_range(-1.0..1.0) };
        let (v0, acc) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let (s0, gamma) = surface(&g, e0, v0);
        let sd = fd(|t| surface(&g, e0 + v0 * t + 0.5 * acc * t * t, v0 + acc * t).0, 0.0, 1e-8);
        close(&format!("Γ at e = {e0}"), gamma + acc, sd, 1e-5 * (1.0 + sd.abs()));
        assert!(s0.is_finite());
    }
    close("T_s,max", g.settling_bound(), 0.8, 1e-12);
}

#[test]
fn spec002_wavelet_sensitivities_and_unit_values() {
    use controller::aftsmc_wnn::{AftsmcWnn, AftsmcWnnGains};
    use controller::wavelet::{Layer, MAX_P, MAX_W, Mother, evaluate, mexican_hat, mexican_hat_d};
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    for _ in 0..100 {
        let x: f64 = rng.random_range(-3.0..3.0);
        close("φ'", mexican_hat_d(x), fd(mexican_hat, x, 1e-6), 1e-8);
    }
    for mother in [Mother::Standard, Mother::Literal] {
        let p = 6;
        let mut d = [[0.0; MAX_P]; MAX_W];
        let mut c = [[0.0; MAX_P]; MAX_W];
        let z: Vec<f64> = (0..p).map(|_| rng.random_range(-1.0..1.0)).collect();
        for i in 0..3 {
            for j in 0..p {
                d[i][j] = rng.random_range(0.2..0.8);
                c[i][j] = rng.random_range(-1.0..1.0);
            }
        }
        let mut l = Layer::zeros();
        evaluate(mother, &z, &d, &c, 3, &mut l);
        for i in 0..3 {
            for j in 0..p {
                let node = |dd: f64, cc: f64| {
                    let (mut d2, mut c2) = (d, c);
                    d2[i][j] = dd;
                    c2[i][j] = cc;
                    let mut l2 = Layer::zeros();
                    evaluate(mother, &z, &d2, &c2, 3, &mut l2);
                    l2.out[i]
                };
                close("Y", l.y[i][j], fd(|v| node(v, c[i][j]), d[i][j], 1e-6), 1e-7);
                close("Z", l.z[i][j], fd(|v| node(d[i][j], v), c[i][j], 1e-6), 1e-7);
            }
        }
    }
    // docs/papers/002.md §5 t = 0 values: κ(0) = [−2.71901, 3.71901], μ(0) = [−63.294, 78.660].
    let r = Reference::<2>::new(
        &ReferenceSpec::Sine {
            offset: 0.0.into(),
            amplitude: 1.0.into(),
            omega: 1.0.into(),
            phase: [0.0, std::f64::consts::FRAC_PI_2].into(),
        },
        &elbow3(),
        None,
    )
    .unwrap();
    let mut law = AftsmcWnn::<2>::new(&AftsmcWnnGains::default(), 1e-3, 1);
    let out = law.update(0.0, &Vector::<2>::new(0.5, 0.5), &Vector::<2>::zeros(), &r.at(0.0));
    close("κ1(0)", out.s[0], -2.71901, 1e-5);
    close("κ2(0)", out.s[1], 3.71901, 1e-5);
    close("μ1(0)", out.tau[0], -63.294, 1e-3);
    close("μ2(0)", out.tau[1], 78.660, 1e-3);
}

fn spec004_reference() -> RefPoint<3> {
    Reference::<3>::new(&ReferenceSpec::spec004(), &elbow3(), None).unwrap().at(0.0)
}

#[test]
fn spec004_t0_torques() {
    use controller::fat::{Fat, FatGains};
    use controller::smfat::{Mfat, MfatGains};
    let r = spec004_reference();
    for (i, want) in [0.20, 2.00, -0.05].iter().enumerate() {
        close("q_d(0)", r.q[i], *want, 1e-12);
    }
    for (i, want) in [4.2, -3.0, 4.2].iter().enumerate() {
        close("q̈_d(0)", r.qdd[i], *want, 1e-12);
    }
    let q = Vector::<3>::new(0.0, 1.25, 0.0);
    let qd = Vector::<3>::zeros();
    #[allow(clippy::type_complexity)]
    let cases: [(&str, Box<dyn Law<3>>, [f64; 3], f64); 3] = [
        ("SMFAT", Box::new(Mfat::<3>::new(&MfatGains::smfat(), 1e-4)), [37.503, 82.466, -2.121], 1e-3),
        ("OMFAT", Box::new(Mfat::<3>::new(&MfatGains::omfat(), 1e-4)), [38.703, 314.466, -2.121], 1e-3),
        ("FAT", Box::new(Fat::<3>::new(&FatGains::default(), 1e-4)), [18.6, 80.5, 3.1], 1e-9),
    ];
    for (name, mut law, want, tol) in cases {
        let out = law.update(0.0, &q, &qd, &r);
        for i in 0..3 {
            close(&format!("{name} τ{}(0)", i + 1), out.tau[i], want[i], tol);
        }
    }
    // The model-based DINTSMC at t = 0 uses the true exo3 model: finite and
    // equal to its formula with sign(η).
    let m = Exo3 { p: Exo3Params::default() };
    let mut d = controller::dintsmc::Dintsmc::<3>::new(&Default::default(), Box::new(m.clone()), 1e-4);
    let out = d.update(0.0, &q, &qd, &r);
    // docs/papers/004.md §5 (S-REC, q̇ = 0, I = 0): α = λq̇_d − λ1 e and
    // ζ = λq̈_d − λ1 ė − λ2 sig^β(e), with λ = 2, λ1 = 5.2, λ2 = 3.5, β = 1/2;
    // the paper prints α(0) = [1.04, 3.90, −0.26], ζ(0) = [9.9652, −2.9689, 7.6174].
    let e = q - r.q;
    let (alpha, zeta) = (2.0 * r.qd - 5.2 * e, 2.0 * r.qdd + 5.2 * r.qd - 3.5 * e.map(|x| plant::sig(x, 0.5)));
    for (i, (a, z)) in [(1.04, 9.9652), (3.90, -2.9689), (-0.26, 7.6174)].into_iter().enumerate() {
        close("α(0)", alpha[i], a, 1e-12);
        close("ζ(0)", zeta[i], z, 5e-5);
    }
    let want = Vector::<3>::new(30.0, 80.0, -30.0) + m.gravity(&q) + (m.mass_matrix(&q) * zeta + m.coriolis_matrix(&q, &qd) * alpha) / 2.0;
    for i in 0..3 {
        close("DINTSMC τ(0)", out.tau[i], want[i], 1e-9);
    }
}

#[test]
fn dintsmc_at_a_moving_state_matches_its_formula() {
    // Eq. 18 with S-REC away from rest, after one step has charged the
    // integral: every gain enters with its own value (λ1 ≠ λ2 ≠ λ, K per
    // joint), and q̇ ≠ 0 so that C(q, q̇) α counts.
    use controller::dintsmc::{Dintsmc, DintsmcGains};
    use controller::gains::PerJoint;
    let m = Exo3 { p: Exo3Params::default() };
    let (lambda, l1, l2, beta, dt) = (1.7, 6.3, 2.9, 0.6, 1e-3);
    let k = Vector::<3>::new(11.0, 23.0, 37.0);
    let gains =
        DintsmcGains { k: PerJoint::Each(k.iter().copied().collect()), lambda, lambda1: l1, lambda2: l2, beta, ..Default::default() };
    let mut law = Dintsmc::<3>::new(&gains, Box::new(m.clone()), dt);
    let r = Reference::<3>::new(&ReferenceSpec::spec004(), &elbow3(), None).unwrap();
    let (q0, qd0) = (Vector::<3>::new(0.1, 1.4, 0.2), Vector::<3>::new(0.3, -0.2, 0.5));
    law.update(0.0, &q0, &qd0, &r.at(0.0));
    let integral = (q0 - r.at(0.0).q).map(|x| plant::sig(x, beta)) * dt;
    let (q, qd) = (Vector::<3>::new(0.12, 1.38, 0.23), Vector::<3>::new(-0.4, 0.9, -1.1));
    let p = r.at(dt);
    let out = law.update(dt, &q, &qd, &p);
    let (e, ed) = (q - p.q, qd - p.qd);
    let alpha = lambda * p.qd - l1 * e - l2 * integral;
    let zeta = lambda * p.qdd - l1 * ed - l2 * e.map(|x| plant::sig(x, beta));
    let eta = lambda * qd - alpha;
    let robust = Vector::<3>::from_fn(|i, _| k[i] * eta[i].signum());
    let want = -robust + m.gravity(&q) + (m.mass_matrix(&q) * zeta + m.coriolis_matrix(&q, &qd) * alpha) / lambda;
    assert!(m.coriolis_matrix(&q, &qd).norm() > 0.1, "the state must make C(q, q̇) count");
    for i in 0..3 {
        close("DINTSMC η", out.s[i], eta[i], 1e-12);
        close("DINTSMC τ", out.tau[i], want[i], 1e-9);
    }
}

#[test]
fn reference_derivatives_match_finite_differences() {
    let specs = [
        ReferenceSpec::spec004(),
        ReferenceSpec::spec000(),
        ReferenceSpec::Sine { offset: 0.3.into(), amplitude: [0.5, 0.2, 0.1].into(), omega: 0.7.into(), phase: 0.2.into() },
        ReferenceSpec::Polynomial { coef: vec![0.1.into(), 0.2.into(), (-0.3).into(), 0.05.into()] },
    ];
    for spec in specs {
        let r = Reference::<3>::new(&spec, &elbow3(), None).unwrap();
        for t in [0.3, 1.7, 6.1, 13.9] {
            let p = r.at(t);
            let h = 1e-5;
            for i in 0..3 {
                close("q̇_d", p.qd[i], (r.at(t + h).q[i] - r.at(t - h).q[i]) / (2.0 * h), 1e-7);
                close("q̈_d", p.qdd[i], (r.at(t + h).qd[i] - r.at(t - h).qd[i]) / (2.0 * h), 1e-7);
            }
        }
    }
}

#[test]
fn levant_differentiator_converges_on_a_smooth_signal() {
    use observer::{GainForm, Levant};
    // The docs/papers/004.md reference itself, sampled at 0.1 ms: after the first
    // second |q⃛_d| < ι = 4.2 and the estimate must settle.
    let r = Reference::<3>::new(&ReferenceSpec::spec004(), &elbow3(), None).unwrap();
    for form in [GainForm::Printed, GainForm::Standard] {
        let mut l = Levant::<3>::new(4.2, form, 1e-4, 1);
        let mut worst_after_2s: f64 = 0.0;
        for k in 0..50_000 {
            let t = k as f64 * 1e-4;
            let p = r.at(t);
            let v = l.update(&p.q);
            if t >= 2.0 {
                worst_after_2s = worst_after_2s.max((v - p.qd).abs().max());
            }
        }
        assert!(worst_after_2s < 5e-3, "{form:?}: velocity error after 2 s is {worst_after_2s}");
    }
}

/// The robot of the references' own paper (docs/papers/000.md's Cartesian path is elbow3's).
fn elbow3() -> RobotSpec {
    RobotSpec::named(ModelName::Elbow3)
}
