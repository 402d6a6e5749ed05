//! Helpers shared by the model tests (`models.rs`, `urdf.rs`): relative
//! differences, agreement of two models at random states, the structural
//! properties of `M` and `C`, and energy drift under an integrator.
#![allow(dead_code)] // each test binary uses a part of it

use plant::disturbance::Disturbance;
use plant::friction::Friction;
use plant::integrator::{Integrator, Method, Tolerance};
use plant::{Dynamics, Matrix, Vector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `|a − b| / scale`.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

/// `max|a − b| / max|a|` (largest entries; `max|a|` floored at 1e-12).
pub fn max_rel_mat<const N: usize>(a: &Matrix<N>, b: &Matrix<N>) -> f64 {
    let s = a.abs().max().max(1e-12);
    (a - b).abs().max() / s
}

/// `‖a − b‖∞ / max(‖a‖∞, ‖b‖∞)` (floored at 1e-12).
pub fn max_rel_vec<const N: usize>(a: &Vector<N>, b: &Vector<N>) -> f64 {
    let s = a.abs().max().max(b.abs().max()).max(1e-12);
    (a - b).abs().max() / s
}

/// A random state: `q ∈ [−3, 3)`, `q̇ ∈ [−2, 2)` per joint.
pub fn random_state<const N: usize>(rng: &mut ChaCha8Rng) -> (Vector<N>, Vector<N>) {
    let q = Vector::<N>::from_fn(|_, _| rng.random_range(-3.0..3.0));
    let qd = Vector::<N>::from_fn(|_, _| rng.random_range(-2.0..2.0));
    (q, qd)
}

/// Two models agree on M, Cq̇ and G at 200 random states (relative to each
/// term's largest entry), and the first model's `C(q,q̇)` matrix reproduces
/// its `C(q,q̇)q̇`. Returns the worst relative difference.
pub fn agree<const N: usize>(reference: &dyn Dynamics<N>, model: &dyn Dynamics<N>, tol: f64, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    let mut worst_c: f64 = 0.0;
    for _ in 0..200 {
        let (q, qd) = random_state::<N>(&mut rng);
        worst = worst.max(max_rel_mat(&reference.mass_matrix(&q), &model.mass_matrix(&q)));
        worst = worst.max(max_rel_vec(&reference.coriolis(&q, &qd), &model.coriolis(&q, &qd)));
        worst = worst.max(max_rel_vec(&reference.gravity(&q), &model.gravity(&q)));
        // C(q,q̇) as a matrix (closed form, or central differences of M at
        // step 1e-6 where the model has none) must reproduce C(q,q̇)q̇.
        let cm = reference.coriolis_matrix(&q, &qd) * qd;
        worst_c = worst_c.max(max_rel_vec(&cm, &reference.coriolis(&q, &qd)));
    }
    assert!(worst < tol, "reference vs model: worst relative difference {worst:e} ≥ {tol:e}");
    assert!(worst_c < 1e-6, "C(q,q̇) matrix vs C(q,q̇)q̇: {worst_c:e}");
    worst
}

/// At 100 random states: `M` symmetric and positive definite, `Ṁ − 2C`
/// skew-symmetric (`Ṁ` by central differences along `q̇`).
pub fn properties<const N: usize>(name: &str, model: &dyn Dynamics<N>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..100 {
        let (q, qd) = random_state::<N>(&mut rng);
        let m = model.mass_matrix(&q);
        assert!((m - m.transpose()).abs().max() < 1e-12, "{name}: M not symmetric");
        assert!(m.cholesky().is_some(), "{name}: M not positive definite at {q:?}");
        let h = 1e-6;
        let mdot = (model.mass_matrix(&(q + qd * h)) - model.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let n = mdot - model.coriolis_matrix(&q, &qd) * 2.0;
        let skew = (n + n.transpose()).abs().max() / mdot.abs().max().max(1e-9);
        assert!(skew < 1e-5, "{name}: Ṁ − 2C not skew-symmetric ({skew:e})");
    }
}

/// Relative drift of the total energy `½q̇ᵀMq̇ + V(q)` over 10 s of free
/// motion from `q0ᵢ = 0.4 + 0.3i`, `q̇0ᵢ = 0.5 − 0.2i` with step `h`,
/// relative to the largest of `|E0|` and the kinetic energy along the way.
pub fn energy_drift<const N: usize>(model: &dyn Dynamics<N>, potential: &dyn Fn(&Vector<N>) -> f64, method: Method, h: f64) -> f64 {
    let kinetic = |q: &Vector<N>, qd: &Vector<N>| 0.5 * (qd.transpose() * model.mass_matrix(q) * qd)[0];
    let q0 = Vector::<N>::from_fn(|i, _| 0.4 + 0.3 * i as f64);
    let qd0 = Vector::<N>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    let e0 = kinetic(&q0, &qd0) + potential(&q0);
    let mut integ = Integrator::new(method, Tolerance { rtol: 1e-11, atol: 1e-13 });
    let (fr, di) = (Friction::<N>::none(), Disturbance::<N>::none());
    let tau = Vector::<N>::zeros();
    let (mut q, mut qd) = (q0, qd0);
    let steps = (10.0 / h).round() as usize;
    let mut scale: f64 = e0.abs();
    for k in 0..steps {
        let (q1, qd1) = integ.step(k as f64 * h, h, &q, &qd, |t, q, v| plant::plant::forward_dynamics(model, &fr, &di, t, q, v, &tau));
        q = q1;
        qd = qd1;
        scale = scale.max(kinetic(&q, &qd).abs());
    }
    (kinetic(&q, &qd) + potential(&q) - e0).abs() / scale
}
