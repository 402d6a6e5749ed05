//! The rigid-body dynamics interface `M(q) q̈ + C(q,q̇) q̇ + G(q) = τ`.

use crate::{Matrix, Vector};

/// The three model terms at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms<const N: usize> {
    /// Inertia matrix `M(q)` (armature included).
    pub m: Matrix<N>,
    /// Coriolis and centripetal torque `C(q,q̇) q̇`.
    pub cqd: Vector<N>,
    /// Gravity torque `G(q)`.
    pub g: Vector<N>,
}

/// A rigid-body model of an `N`-joint manipulator.
pub trait Dynamics<const N: usize>: Send + Sync {
    /// Inertia matrix `M(q)`, symmetric positive definite.
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N>;
    /// `C(q, q̇) q̇`.
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N>;
    /// Gravity torque `G(q)`.
    fn gravity(&self, q: &Vector<N>) -> Vector<N>;

    /// All three terms; models that share work between them override this.
    fn terms(&self, q: &Vector<N>, qd: &Vector<N>) -> Terms<N> {
        Terms { m: self.mass_matrix(q), cqd: self.coriolis(q, qd), g: self.gravity(q) }
    }

    /// `M⁻¹ b` for this model's `M` by Cholesky; `None` when `M` is not
    /// positive definite. Models with a sparse `M` override it with the same
    /// steps minus the zero terms.
    fn solve_mass(&self, m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
        cholesky_solve(m, b)
    }

    /// The Coriolis matrix `C(q, q̇)` of the Christoffel symbols (so that
    /// `Ṁ − 2C` is skew-symmetric). The default differentiates `M` numerically
    /// (central differences); closed-form models override it.
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        christoffel_coriolis(|x| self.mass_matrix(x), q, qd)
    }
}

/// `M⁻¹ b` by Cholesky, equal to the bit to nalgebra's
/// `m.cholesky().map(|c| c.solve(b))`: its steps in its order (the
/// factor column by column from the lower triangle, `L y = b`, then
/// `Lᵀ x = y` with its dot products), on fixed-size arrays. nalgebra
/// accumulates dot products of 8 or more terms in 8 lanes, so `N > 8`
/// calls nalgebra itself.
pub fn cholesky_solve<const N: usize>(m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
    if N > 8 {
        return m.cholesky().map(|c| c.solve(b));
    }
    let mut l = *m;
    for j in 0..N {
        for k in 0..j {
            let f = -l[(j, k)];
            for i in j..N {
                l[(i, j)] += f * l[(i, k)];
            }
        }
        // nalgebra refuses a zero pivot and one without a real root.
        let d = l[(j, j)];
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in j + 1..N {
            l[(i, j)] /= d;
        }
    }
    let mut x = *b;
    for i in 0..N {
        let c = x[i] / l[(i, i)];
        x[i] = c;
        for r in i + 1..N {
            x[r] += -c * l[(r, i)];
        }
    }
    for i in (0..N).rev() {
        let mut dot = 0.0;
        for r in i + 1..N {
            dot += l[(r, i)] * x[r];
        }
        x[i] = (x[i] - dot) / l[(i, i)];
    }
    Some(x)
}

/// `C_kj = Σ_i ½ (∂m_kj/∂q_i + ∂m_ki/∂q_j − ∂m_ij/∂q_k) q̇_i`, with the
/// partial derivatives of `M` taken by central differences (step 1e-6).
pub fn christoffel_coriolis<const N: usize>(mass: impl Fn(&Vector<N>) -> Matrix<N>, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
    let h = 1e-6;
    let mut dm = [Matrix::<N>::zeros(); N];
    for (i, d) in dm.iter_mut().enumerate() {
        let mut qp = *q;
        let mut qm = *q;
        qp[i] += h;
        qm[i] -= h;
        *d = (mass(&qp) - mass(&qm)) / (2.0 * h);
    }
    let mut c = Matrix::<N>::zeros();
    for k in 0..N {
        for j in 0..N {
            let mut s = 0.0;
            for i in 0..N {
                s += 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i];
            }
            c[(k, j)] = s;
        }
    }
    c
}

/// A model whose terms are those of another model scaled by constant factors:
/// the "true plant = (1 + δ) × nominal" uncertainty of docs/papers/000.md Table 1.
pub struct Scaled<const N: usize> {
    /// The underlying model.
    pub inner: Box<dyn Dynamics<N>>,
    /// Factor on `M`.
    pub m: f64,
    /// Factor on `C q̇`.
    pub c: f64,
    /// Factor on `G`.
    pub g: f64,
}

impl<const N: usize> Dynamics<N> for Scaled<N> {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.inner.mass_matrix(q) * self.m
    }
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.inner.coriolis(q, qd) * self.c
    }
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.inner.gravity(q) * self.g
    }
    fn terms(&self, q: &Vector<N>, qd: &Vector<N>) -> Terms<N> {
        let t = self.inner.terms(q, qd);
        Terms { m: t.m * self.m, cqd: t.cqd * self.c, g: t.g * self.g }
    }
    /// A scalar factor keeps the inner model's zero pattern.
    fn solve_mass(&self, m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
        self.inner.solve_mass(m, b)
    }
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        self.inner.coriolis_matrix(q, qd) * self.c
    }
}
