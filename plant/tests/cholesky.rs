//! `plant::dynamics::cholesky_solve` against nalgebra's Cholesky: the same
//! bits for every size, on well- and ill-conditioned matrices, and `None`
//! exactly where nalgebra refuses.

use nalgebra::SMatrix;
use plant::dynamics::cholesky_solve;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn nalgebra_solve<const N: usize>(m: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, 1>) -> Option<SMatrix<f64, N, 1>> {
    m.cholesky().map(|c| c.solve(b))
}

fn bits<const N: usize>(x: &Option<SMatrix<f64, N, 1>>) -> Option<Vec<u64>> {
    x.map(|x| x.iter().map(|v| v.to_bits()).collect())
}

/// `A Aᵀ + ε I` with entries over several decades, so the pivots round.
fn spd<const N: usize>(rng: &mut ChaCha8Rng, eps: f64) -> SMatrix<f64, N, N> {
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-3..3)));
    a * a.transpose() + SMatrix::<f64, N, N>::identity() * eps
}

fn check<const N: usize>(seed: u64) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut solved = 0;
    for n in 0..400 {
        let eps = [1.0, 1e-6, 1e-12, 0.0, -1e-3][n % 5];
        let mut m = spd::<N>(&mut rng, eps);
        if n % 7 == 6 {
            m[(N - 1, N - 1)] = [0.0, -1.0, f64::NAN][n % 3];
        }
        let b = SMatrix::<f64, N, 1>::from_fn(|_, _| rng.random_range(-100.0..100.0));
        let want = nalgebra_solve(&m, &b);
        let got = cholesky_solve(&m, &b);
        assert_eq!(bits(&got), bits(&want), "N = {N}, case {n}: {m} b = {b}");
        solved += want.is_some() as usize;
    }
    solved
}

#[test]
fn equals_nalgebra_to_the_bit_and_refuses_where_it_refuses() {
    let solved = [
        check::<1>(1),
        check::<2>(2),
        check::<3>(3),
        check::<4>(4),
        check::<5>(5),
        check::<6>(6),
        check::<7>(7),
        check::<8>(8),
        check::<9>(9),
    ];
    // Both outcomes occur at every size.
    for (k, s) in solved.iter().enumerate() {
        assert!(*s > 100 && *s < 400, "N = {}: {s} of 400 solved", k + 1);
    }
}

#[test]
fn solves_m_x_equals_b() {
    let m = SMatrix::<f64, 3, 3>::new(4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0);
    let x = SMatrix::<f64, 3, 1>::new(1.0, -2.0, 0.5);
    let got = cholesky_solve(&m, &(m * x)).unwrap();
    assert!((got - x).amax() < 1e-15, "{got}");
}
