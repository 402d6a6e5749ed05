//! `puma560`: the first three joints of a PUMA560 with the wrist locked at
//! zero (docs/papers/003.md §2.3 formulas, docs/papers/puma560.md constants and tables).
//!
//! Angles are in the spec's (Armstrong's) convention. The default variant is
//! the Robotics Toolbox standard table (docs/papers/puma560.md §2.1, standard DH with
//! joint offsets 0, π, π); the `akb` variant is Armstrong's link data (§2.2,
//! modified DH). The closed form uses the lumped constants of §5.1 / §5.2.

use super::{Trig, trig};
use std::f64::consts::{FRAC_PI_2, PI};

use serde::{Deserialize, Serialize};

use nalgebra::{DMatrix, DVector};

use crate::chain::{ChainSpec, Convention, LinkSpec, SerialChain};
use crate::{Dynamics, Matrix, Vector};

/// Which published parameter set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Puma560Variant {
    /// Robotics Toolbox standard `Puma560` (docs/papers/puma560.md §2.1, §5.1).
    #[default]
    Toolbox,
    /// Armstrong, Khatib & Burdick link data (§2.2, §5.2).
    Akb,
}

/// Armstrong's lumped constants (kg·m² and N·m) for the locked-wrist model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub struct Puma560Constants {
    pub i: [f64; 23],
    pub im: [f64; 3],
    pub g: [f64; 5],
}

impl Puma560Constants {
    /// The corrected constants of docs/papers/puma560.md §5.1 or §5.2 (the small
    /// wrist-coupling constants kept at docs/papers/003.md's values).
    pub fn of(variant: Puma560Variant) -> Self {
        let mut i = [0.0; 23];
        // Wrist-coupling constants shared by both sets (1-based names).
        i[14] = 0.00125; // I15
        i[15] = 0.00124; // I16
        i[17] = 0.000431; // I18
        i[20] = -0.0001; // I21
        i[21] = -0.000058; // I22
        let (main, im, g): ([f64; 13], [f64; 3], [f64; 4]) = match variant {
            Puma560Variant::Toolbox => (
                [
                    1.553321,
                    1.748114,
                    1.601861,
                    0.6903913,
                    0.3848799,
                    0.3592794,
                    0.3241092,
                    -0.1384828,
                    0.02375100,
                    -0.02254733,
                    -0.01419840,
                    -0.01095692,
                    -0.003807519,
                ],
                [0.7840300, 2.324815, 0.5768733],
                [-37.23474, -8.744000, 1.024164, 0.2489287],
            ),
            Puma560Variant::Akb => (
                [
                    1.553261,
                    1.748114,
                    1.601861,
                    0.6903147,
                    0.3721267,
                    0.3137421,
                    0.2985718,
                    -0.1340607,
                    0.02375100,
                    -0.02134820,
                    -0.01419840,
                    -0.01095692,
                    -0.003808788,
                ],
                [1.140764, 4.754246, 0.8624256],
                [-37.23474, -8.454262, 1.024164, 0.2489288],
            ),
        };
        i[..13].copy_from_slice(&main);
        Puma560Constants { i, im, g: [g[0], g[1], g[2], g[3], -0.0282] }
    }
}

impl Puma560Constants {
    /// Identifies the lumped constants of the closed form from a locked-wrist
    /// chain: each entry of `M` and `G` is linear in the constants over the
    /// closed form's basis functions, so a least-squares fit over sampled
    /// configurations recovers them exactly (residual at rounding level). The
    /// small wrist-coupling constants stay at docs/papers/003.md's values, as in
    /// docs/papers/puma560.md §5; the armature comes from the table.
    pub fn identify(chain: &SerialChain<3>, spec: &ChainSpec) -> Self {
        let mut k = Puma560Constants::of(Puma560Variant::Toolbox);
        let arm: Vec<f64> = spec.link.iter().filter(|l| l.locked.is_none()).map(|l| l.armature).collect();
        k.im = [arm[0], arm[1], arm[2]];
        let samples: Vec<Vector<3>> = (0..24)
            .map(|n| {
                let x = n as f64;
                Vector::<3>::new(0.3 * x, 0.7 * x.sin() + 0.37 * x, 1.3 * (0.5 * x).cos() - 0.11 * x)
            })
            .collect();
        let fit = |basis: &dyn Fn(&Trig) -> Vec<f64>, value: &dyn Fn(&Vector<3>) -> f64| -> Vec<f64> {
            let p = basis(&trig(&samples[0])).len();
            let a = DMatrix::from_fn(samples.len(), p, |r, c| basis(&trig(&samples[r]))[c]);
            let b = DVector::from_fn(samples.len(), |r, _| value(&samples[r]));
            let x = a.svd(true, true).solve(&b, 1e-14).expect("SVD solve");
            x.iter().copied().collect()
        };
        let m = |r: usize, c: usize| move |q: &Vector<3>| chain.mass_matrix(q)[(r, c)];
        let i = |n: usize| k.i[n - 1];
        let (i15, i16, i18, i21, i22) = (i(15), i(16), i(18), i(21), i(22));
        let c = fit(&|t| vec![1.0, t.c2 * t.c2, t.s23 * t.s23, t.s23 * t.c23, t.s2 * t.c2, t.c2 * t.s23, t.c2 * t.c23], &m(0, 0));
        let d = fit(&|t| vec![t.s2, t.c23, t.c2, t.s23], &m(0, 1));
        let e = fit(&|t| vec![1.0, t.s3, t.c3], &m(1, 1));
        let f = fit(&|t| vec![1.0, t.s3, t.c3], &m(1, 2));
        let g = fit(&|t| vec![t.c2, t.s23, t.s2, t.c23], &|q| chain.gravity(q)[1]);
        let i6 = f[0] - 2.0 * i15;
        let main = [
            c[0] - k.im[0],
            e[0] - k.im[1] - i6 - 2.0 * i15,
            c[1],
            d[0],
            c[5] / 2.0 - i16,
            i6,
            c[2] - i21 - 2.0 * i15,
            d[1] + i18,
            d[2],
            c[3] - 2.0 * i22,
            c[4],
            c[6] / 2.0,
            d[3],
        ];
        k.i[..13].copy_from_slice(&main);
        k.g = [g[0], g[1] - k.g[4], g[2], g[3], k.g[4]];
        k
    }
}

/// Closed-form PUMA560 (docs/papers/003.md §2.3 formulas).
#[derive(Clone, Debug)]
pub struct Puma560 {
    /// The lumped constants.
    pub k: Puma560Constants,
}

impl Puma560 {
    /// Closed form of the given variant with constants identified exactly
    /// from its link table (see [`Puma560Constants::identify`]).
    pub fn new(variant: Puma560Variant) -> Self {
        let chain = SerialChain::<3>::new(&Self::chain(variant)).expect("built-in PUMA560 table is valid");
        Puma560 { k: Puma560Constants::identify(&chain, &Self::chain(variant)) }
    }

    /// Closed form with the rounded constants printed in docs/papers/puma560.md.
    pub fn printed(variant: Puma560Variant) -> Self {
        Puma560 { k: Puma560Constants::of(variant) }
    }

    /// The 6-link table of the variant with joints 4–6 locked at 0 and the
    /// reflected motor inertias `Jm·G²` of joints 1–3 as armature.
    pub fn chain(variant: Puma560Variant) -> ChainSpec {
        let d = |x: f64| x.to_radians();
        let full = |a, alpha, dd, offset, m, r: [f64; 3], i: [f64; 3]| LinkSpec::dh(a, alpha, dd, offset).body(m, r, i);
        match variant {
            Puma560Variant::Toolbox => {
                let jm = |g: f64| 200e-6 * g * g;
                ChainSpec {
                    convention: Convention::Standard,
                    gravity: [0.0, 0.0, -9.81],
                    link: vec![
                        full(0.0, d(90.0), 0.67183, 0.0, 0.0, [0.0; 3], [0.0, 0.35, 0.0]).armature(jm(62.6111)),
                        full(0.4318, 0.0, 0.0, PI, 17.4, [-0.3638, 0.006, 0.2275], [0.13, 0.524, 0.539]).armature(jm(107.815)),
                        full(0.0203, d(-90.0), 0.15005, PI, 4.8, [-0.0203, -0.0141, 0.070], [0.066, 0.086, 0.0125]).armature(jm(53.7063)),
                        full(0.0, d(90.0), 0.4318, 0.0, 0.82, [0.0, 0.019, 0.0], [1.8e-3, 1.3e-3, 1.8e-3]).locked_at(0.0),
                        full(0.0, d(-90.0), 0.0, 0.0, 0.34, [0.0; 3], [0.3e-3, 0.4e-3, 0.3e-3]).locked_at(0.0),
                        full(0.0, 0.0, 0.0, 0.0, 0.09, [0.0, 0.0, 0.032], [0.15e-3, 0.15e-3, 0.04e-3]).locked_at(0.0),
                    ],
                }
            }
            Puma560Variant::Akb => ChainSpec {
                convention: Convention::Modified,
                gravity: [0.0, 0.0, -9.81],
                link: vec![
                    full(0.0, 0.0, 0.0, 0.0, 0.0, [0.0; 3], [0.0, 0.0, 0.35]).armature(291e-6 * 62.6111f64.powi(2)),
                    full(0.0, -FRAC_PI_2, 0.2435, 0.0, 17.4, [0.068, 0.006, -0.016], [0.13, 0.524, 0.539])
                        .armature(409e-6 * 107.815f64.powi(2)),
                    full(0.4318, 0.0, -0.0934, 0.0, 4.8, [0.0, -0.070, 0.014], [0.066, 0.0125, 0.066])
                        .armature(299e-6 * 53.7063f64.powi(2)),
                    full(-0.0203, FRAC_PI_2, 0.4331, 0.0, 0.82, [0.0, 0.0, -0.019], [1.8e-3, 1.8e-3, 1.3e-3]).locked_at(0.0),
                    full(0.0, -FRAC_PI_2, 0.0, 0.0, 0.34, [0.0; 3], [0.3e-3, 0.3e-3, 0.4e-3]).locked_at(0.0),
                    full(0.0, FRAC_PI_2, 0.0, 0.0, 0.09, [0.0, 0.0, 0.032], [0.15e-3, 0.15e-3, 0.04e-3]).locked_at(0.0),
                ],
            },
        }
    }
}

impl Puma560 {
    fn mass_matrix_at(&self, t: &Trig) -> Matrix<3> {
        let i = |n: usize| self.k.i[n - 1];
        let im = self.k.im;
        let (ss23, sc23, sc2, cc2) = (t.s23 * t.s23, t.s23 * t.c23, t.s2 * t.c2, t.c2 * t.c2);
        let m11 = im[0]
            + i(1)
            + i(3) * cc2
            + i(7) * ss23
            + i(10) * sc23
            + i(11) * sc2
            + i(21) * ss23
            + 2.0 * (i(5) * t.c2 * t.s23 + i(12) * t.c2 * t.c23 + i(15) * ss23 + i(16) * t.c2 * t.s23 + i(22) * sc23);
        let m12 = i(4) * t.s2 + i(8) * t.c23 + i(9) * t.c2 + i(13) * t.s23 - i(18) * t.c23;
        let m13 = i(8) * t.c23 + i(13) * t.s23 - i(18) * t.c23;
        let m22 = im[1] + i(2) + i(6) + 2.0 * (i(5) * t.s3 + i(12) * t.c3 + i(15) + i(16) * t.s3);
        let m23 = i(5) * t.s3 + i(6) + i(12) * t.c3 + i(16) * t.s3 + 2.0 * i(15);
        let m33 = im[2] + i(6) + 2.0 * i(15);
        Matrix::<3>::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
    }
    fn coriolis_at(&self, t: &Trig, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        let i = |n: usize| self.k.i[n - 1];
        let (ss2, ss23, sc23, sc2) = (t.s2 * t.s2, t.s23 * t.s23, t.s23 * t.c23, t.s2 * t.c2);
        let (s223, c223) = (2.0 * q[1] + q[2]).sin_cos();
        let b112 = 2.0
            * (-i(3) * sc2 + i(5) * c223 + i(7) * sc23 - i(12) * s223
                + 2.0 * i(15) * sc23
                + i(16) * c223
                + i(21) * sc23
                + i(22) * (1.0 - 2.0 * ss23))
            + i(10) * (1.0 - 2.0 * ss23)
            + i(11) * (1.0 - 2.0 * ss2);
        let b113 = 2.0
            * (i(5) * t.c2 * t.c23 + i(7) * sc23 - i(12) * t.c2 * t.s23
                + 2.0 * i(15) * sc23
                + i(16) * t.c2 * t.c23
                + i(21) * sc23
                + i(22) * (1.0 - 2.0 * ss23))
            + i(10) * (1.0 - 2.0 * ss23);
        let b123 = 2.0 * (-i(8) * t.s23 + i(13) * t.c23 + i(18) * t.s23);
        let b223 = 2.0 * (i(5) * t.c3 - i(12) * t.s3 + i(16) * t.c3);
        let c12 = i(4) * t.c2 - i(8) * t.s23 - i(9) * t.s2 + i(13) * t.c23 + i(18) * t.s23;
        let c13 = b123 / 2.0;
        let c21 = -b112 / 2.0;
        let c23 = b223 / 2.0;
        let c31 = -b113 / 2.0;
        let c32 = -c23;
        let [w1, w2, w3] = [qd[0], qd[1], qd[2]];
        Vector::<3>::new(
            b112 * w1 * w2 + b113 * w1 * w3 + b123 * w2 * w3 + c12 * w2 * w2 + c13 * w3 * w3,
            b223 * w2 * w3 + c21 * w1 * w1 + c23 * w3 * w3,
            c31 * w1 * w1 + c32 * w2 * w2,
        )
    }
    fn gravity_at(&self, t: &Trig) -> Vector<3> {
        let g = self.k.g;
        let g3 = g[1] * t.s23 + g[3] * t.c23 + g[4] * t.s23;
        Vector::<3>::new(0.0, g[0] * t.c2 + g3 + g[2] * t.s2, g3)
    }
}

impl Dynamics<3> for Puma560 {
    fn mass_matrix(&self, q: &Vector<3>) -> Matrix<3> {
        self.mass_matrix_at(&trig(q))
    }
    fn coriolis(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.coriolis_at(&trig(q), q, qd)
    }
    fn gravity(&self, q: &Vector<3>) -> Vector<3> {
        self.gravity_at(&trig(q))
    }
    /// One [`trig`] for the three terms.
    fn terms(&self, q: &Vector<3>, qd: &Vector<3>) -> crate::Terms<3> {
        let t = trig(q);
        crate::Terms { m: self.mass_matrix_at(&t), cqd: self.coriolis_at(&t, q, qd), g: self.gravity_at(&t) }
    }
}
