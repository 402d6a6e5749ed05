//! Conventional regressor-free FAT (Huang–Chien type), the comparison law of
//! docs/papers/004.md §5.6 (ASSUMPTION A15: the paper gives no basis, surface or
//! initial weights). Every model entry is a weighted Fourier series:
//!
//! ```text
//! z(t) = [1, cos ωt, sin ωt, …, cos Hωt, sin Hωt]   (H = 5 harmonics, ω = 2π/10)
//! s = ė + Λf e,  q̇r = q̇d − Λf e,  q̈r = q̈d − Λf ė
//! τ = M̂ q̈r + Ĉ q̇r + Ĝ + F̂ − K sat(s/Φ),   M̂_ij = w_Mijᵀ z, …
//! dw_Mij/dt = −Q⁻¹ z s_i q̈r_j,  dw_Cij/dt = −Q⁻¹ z s_i q̇r_j,  dw_Gi/dt = dw_Fi/dt = −Q⁻¹ z s_i
//! ```
//!
//! Initial weights: 1 on the constant term of diagonal M, C and of every G
//! and F entry, so the initial estimates equal MFAT's.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::{Matrix, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::reference::RefPoint;
use crate::smfat::{Switching, switch};

/// Largest number of harmonics (docs/papers/004.md uses 5; 32 leaves room
/// for a basis-size study; storage is fixed, the work is over 2H + 1 terms).
pub const MAX_HARMONICS: usize = 32;
const MAX_TERMS: usize = 2 * MAX_HARMONICS + 1;

/// The Fourier basis `z(t)`.
#[derive(Clone, Copy, Debug)]
pub struct FourierBasis {
    /// Harmonics H.
    pub harmonics: usize,
    /// Fundamental ω (rad/s).
    pub omega: f64,
}

impl FourierBasis {
    /// Number of terms, 2H + 1.
    pub fn terms(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// Writes `z(t)`.
    pub fn eval(&self, t: f64, z: &mut [f64; MAX_TERMS]) {
        z[0] = 1.0;
        for h in 1..=self.harmonics {
            let (s, c) = (h as f64 * self.omega * t).sin_cos();
            z[2 * h - 1] = c;
            z[2 * h] = s;
        }
    }
}

/// Gains of FAT.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct FatGains {
    /// K (default: the paper's per joint, the last repeating beyond its robot's joints).
    pub k: PerJoint,
    /// Λf (surface slope).
    pub lambda: f64,
    /// Q (rate 1/Q).
    pub q: f64,
    /// Harmonics H.
    pub harmonics: usize,
    /// Basis period (s).
    pub period: f64,
    /// sat width Φ.
    pub phi: f64,
}

impl Default for FatGains {
    fn default() -> Self {
        FatGains { k: PerJoint::Paper(vec![30.0, 80.0, 30.0]), lambda: 2.0, q: 0.1, harmonics: 5, period: 10.0, phi: 1.0 }
    }
}

impl FatGains {
    /// Checks ranges.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        self.k.check("controller.k", dof, |v| v >= 0.0, "must be ≥ 0")?;
        if self.harmonics > MAX_HARMONICS {
            return Err(E::new("controller.harmonics", format!("at most {MAX_HARMONICS}")));
        }
        if !(self.lambda > 0.0 && self.q > 0.0 && self.period > 0.0 && self.phi > 0.0) {
            return Err(E::new("controller.q", "lambda, q, period, phi must be > 0"));
        }
        Ok(())
    }
}

/// The law.
pub struct Fat<const N: usize> {
    g: FatGains,
    k: Vector<N>,
    basis: FourierBasis,
    wm: [[[f64; MAX_TERMS]; N]; N],
    wc: [[[f64; MAX_TERMS]; N]; N],
    wg: [[f64; MAX_TERMS]; N],
    wf: [[f64; MAX_TERMS]; N],
    dt: f64,
}

impl<const N: usize> Fat<N> {
    /// The law with control period `dt`.
    pub fn new(g: &FatGains, dt: f64) -> Self {
        let mut wm = [[[0.0; MAX_TERMS]; N]; N];
        let mut wc = [[[0.0; MAX_TERMS]; N]; N];
        for i in 0..N {
            wm[i][i][0] = 1.0;
            wc[i][i][0] = 1.0;
        }
        let mut one = [0.0; MAX_TERMS];
        one[0] = 1.0;
        Fat {
            g: g.clone(),
            k: g.k.vec(),
            basis: FourierBasis { harmonics: g.harmonics, omega: 2.0 * std::f64::consts::PI / g.period },
            wm,
            wc,
            wg: [one; N],
            wf: [one; N],
            dt,
        }
    }
}

fn dot(w: &[f64; MAX_TERMS], z: &[f64; MAX_TERMS], n: usize) -> f64 {
    (0..n).map(|k| w[k] * z[k]).sum()
}

impl<const N: usize> Law<N> for Fat<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let lf = self.g.lambda;
        let s = ed + e * lf;
        let qdr = r.qd - e * lf;
        let qddr = r.qdd - ed * lf;
        let mut z = [0.0; MAX_TERMS];
        self.basis.eval(t, &mut z);
        let nt = self.basis.terms();
        let m = Matrix::<N>::from_fn(|i, j| dot(&self.wm[i][j], &z, nt));
        let c = Matrix::<N>::from_fn(|i, j| dot(&self.wc[i][j], &z, nt));
        let gv = Vector::<N>::from_fn(|i, _| dot(&self.wg[i], &z, nt));
        let f = Vector::<N>::from_fn(|i, _| dot(&self.wf[i], &z, nt));
        let robust = Vector::<N>::from_fn(|i, _| self.k[i] * switch(Switching::Sat, s[i], self.g.phi));
        let tau = m * qddr + c * qdr + gv + f - robust;
        let rate = self.dt / self.g.q;
        for i in 0..N {
            for k in 0..nt {
                let zs = rate * z[k] * s[i];
                for j in 0..N {
                    self.wm[i][j][k] -= zs * qddr[j];
                    self.wc[i][j][k] -= zs * qdr[j];
                }
                self.wg[i][k] -= zs;
                self.wf[i][k] -= zs;
            }
        }
        Output { tau, s, aux: [0.0; bus::AUX] }
    }
}
