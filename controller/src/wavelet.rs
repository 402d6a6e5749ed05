//! The Mexican-hat wavelet network of docs/papers/002.md §4.4 with its sensitivities.
//!
//! Node `i` outputs `ϑ_i = Π_j φ(x_ij)`, `x_ij = δ_ij (z_j − ζ_ij)`,
//! `φ(x) = (1 − x²) e^{−x²/2}` (the standard separable form, ASSUMPTION A5),
//! with `Y_ij = ∂ϑ_i/∂δ_ij` and `Z_ij = ∂ϑ_i/∂ζ_ij` computed from prefix and
//! suffix products (never by dividing by φ). The literal eq. (3.5) form is
//! [`Mother::Literal`].

use serde::{Deserialize, Serialize};

/// Largest input dimension (5 signals × 12 joints).
pub const MAX_P: usize = 5 * bus::MAX_DOF;
/// Largest node count (docs/papers/002.md names N = 10 and 20; 64 leaves
/// room for a node-count study; storage is fixed, the work is over `nodes`).
pub const MAX_W: usize = 64;

/// Which hidden-layer formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Mother {
    /// `Π_j (1 − x_ij²) e^{−x_ij²/2}`.
    #[default]
    Standard,
    /// docs/papers/002.md eq. (3.5) as printed: `Π_j (1 − δ_ij² z_j²) · exp(−½ Σ_j δ_ij (z_j − ζ_ij)²)`.
    Literal,
}

/// Mother wavelet `φ(x) = (1 − x²) e^{−x²/2}`.
#[inline]
pub fn mexican_hat(x: f64) -> f64 {
    (1.0 - x * x) * (-0.5 * x * x).exp()
}

/// `φ'(x) = x (x² − 3) e^{−x²/2}`.
#[inline]
pub fn mexican_hat_d(x: f64) -> f64 {
    x * (x * x - 3.0) * (-0.5 * x * x).exp()
}

/// Hidden outputs and sensitivities of `nodes` nodes over `p` inputs.
pub struct Layer {
    /// `ϑ_i`.
    pub out: [f64; MAX_W],
    /// `Y_ij = ∂ϑ_i/∂δ_ij`.
    pub y: [[f64; MAX_P]; MAX_W],
    /// `Z_ij = ∂ϑ_i/∂ζ_ij`.
    pub z: [[f64; MAX_P]; MAX_W],
}

impl Layer {
    /// An all-zero layer.
    pub fn zeros() -> Self {
        Layer { out: [0.0; MAX_W], y: [[0.0; MAX_P]; MAX_W], z: [[0.0; MAX_P]; MAX_W] }
    }
}

/// Evaluates the layer at input `z` with dilations `d` and translations `c`.
pub fn evaluate(mother: Mother, z: &[f64], d: &[[f64; MAX_P]; MAX_W], c: &[[f64; MAX_P]; MAX_W], nodes: usize, out: &mut Layer) {
    let p = z.len();
    for i in 0..nodes {
        match mother {
            Mother::Standard => {
                let mut f = [0.0; MAX_P];
                let mut fd = [0.0; MAX_P];
                for j in 0..p {
                    let x = d[i][j] * (z[j] - c[i][j]);
                    f[j] = mexican_hat(x);
                    fd[j] = mexican_hat_d(x);
                }
                // others[j] = Π_{k≠j} f[k]
                let mut others = [1.0; MAX_P];
                let mut acc = 1.0;
                for j in 0..p {
                    others[j] = acc;
                    acc *= f[j];
                }
                out.out[i] = acc;
                let mut acc = 1.0;
                for j in (0..p).rev() {
                    others[j] *= acc;
                    acc *= f[j];
                }
                for j in 0..p {
                    out.y[i][j] = fd[j] * (z[j] - c[i][j]) * others[j];
                    out.z[i][j] = -d[i][j] * fd[j] * others[j];
                }
            }
            Mother::Literal => {
                let mut pf = [0.0; MAX_P];
                let mut sum = 0.0;
                for j in 0..p {
                    pf[j] = 1.0 - d[i][j] * d[i][j] * z[j] * z[j];
                    sum += d[i][j] * (z[j] - c[i][j]).powi(2);
                }
                let ex = (-0.5 * sum).exp();
                let mut others = [1.0; MAX_P];
                let mut acc = 1.0;
                for j in 0..p {
                    others[j] = acc;
                    acc *= pf[j];
                }
                let prod = acc;
                let mut acc = 1.0;
                for j in (0..p).rev() {
                    others[j] *= acc;
                    acc *= pf[j];
                }
                let th = prod * ex;
                out.out[i] = th;
                for j in 0..p {
                    let dz = z[j] - c[i][j];
                    out.y[i][j] = -2.0 * d[i][j] * z[j] * z[j] * others[j] * ex - 0.5 * dz * dz * th;
                    out.z[i][j] = d[i][j] * dz * th;
                }
            }
        }
    }
}
