//! A Cartesian position path through the inverse kinematics of any chain
//! ([`TipKinematics`]): `q_d(t)` with `p(q_d(t)) = x_d(t)`.
//!
//! - **Start.** At t = 0, damped least squares from the seed configuration
//!   (minimum-norm steps), so the solution, and with it the elbow branch, is
//!   the one the seed's neighbourhood leads to.
//! - **Redundancy** (N > 3 joints). The `N − 3` directions of the
//!   Jacobian's null space at `q_d(0)` are held at their value of t = 0: `q_d`
//!   solves the square system `p(q) = x_d(t)`, `B (q − q_d(0)) = 0`, with
//!   `B`'s rows an orthonormal basis of that null space (the augmented
//!   Jacobian `A = [J; B]`). At t = 0 this is the minimum-norm motion
//!   `q̇_d = J⁺ ẋ_d`; a joint that does not move the tip (PUMA's wrist for
//!   its wrist centre) stays where it is.
//! - **Along the path.** Newton on that system, warm-started from the
//!   previous solution and marching in steps of at most [`MAX_STEP`] of
//!   path time, so that `q_d` is continuous in time and stays on its branch.
//! - **Rates.** `q̇_d = A⁻¹ (ẋ_d, 0)`, `q̈_d = A⁻¹ (ẍ_d − J̇ q̇_d, 0)`: for
//!   N = 3, `J⁻¹ ẋ_d` and `J⁻¹ (ẍ_d − J̇ q̇_d)`.
//!
//! A point the Newton iteration cannot reach to [`TOLERANCE`] is outside the
//! workspace: the sample is NaN and [`ChainPath::leaves`] names the time.

use std::cell::Cell;

use plant::tip::{Jacobian, TipKinematics};
use plant::{Matrix, Vec3, Vector};

/// Largest step of path time (s) between two Newton solves.
pub const MAX_STEP: f64 = 1e-3;

/// Largest tip position error (m) of a solution.
pub const TOLERANCE: f64 = 1e-12;

/// Newton iterations per solve.
const ITERATIONS: usize = 30;

/// docs/papers/000.md Eq. 44: `x = x0 + vx t`, `y = y0 + ay sin ωt`, `z = z0 + az cos ωt`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub struct Helix {
    pub x0: f64,
    pub vx: f64,
    pub y0: f64,
    pub ay: f64,
    pub z0: f64,
    pub az: f64,
    pub omega: f64,
}

impl Helix {
    /// Position, velocity and acceleration at `t` (m, m/s, m/s²).
    pub fn at(&self, t: f64) -> (Vec3, Vec3, Vec3) {
        let Helix { x0, vx, y0, ay, z0, az, omega } = *self;
        let (s, c) = (omega * t).sin_cos();
        let x = Vec3::new(x0 + vx * t, y0 + ay * s, z0 + az * c);
        let xd = Vec3::new(vx, ay * omega * c, -az * omega * s);
        let xdd = Vec3::new(0.0, -ay * omega * omega * s, -az * omega * omega * c);
        (x, xd, xdd)
    }
}

/// Why a Cartesian path cannot be followed from its start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// Damped least squares from the seed ends off the path's start.
    #[error("x_d(0) = {x:?} m is out of reach: the closest tip position found from the seed is {error:.3e} m away")]
    Unreachable {
        /// The path's start.
        x: [f64; 3],
        /// Distance left.
        error: f64,
    },
    /// The Jacobian at `q_d(0)` has rank below 3.
    #[error("the tip cannot move in every direction at q_d(0) = {q:?} rad (σmin of the Jacobian {sigma:.3e} m/rad): a singular start")]
    Singular {
        /// `q_d(0)`.
        q: Vec<f64>,
        /// Smallest singular value.
        sigma: f64,
    },
}

/// A helix followed by a chain's tip.
#[derive(Clone, Debug)]
pub struct ChainPath<const N: usize> {
    tip: TipKinematics<N>,
    helix: Helix,
    /// Rows 3.. hold `B`; rows 0..3 are overwritten by `J`.
    augmented: Matrix<N>,
    /// `q_d(0)`.
    anchor: Vector<N>,
    /// The last solution and its time.
    last: Cell<(f64, Vector<N>)>,
}

/// `σmin` of a 3×N Jacobian: the square root of `J Jᵀ`'s least eigenvalue.
fn sigma_min<const N: usize>(j: &Jacobian<N>) -> f64 {
    (j * j.transpose()).symmetric_eigenvalues().min().max(0.0).sqrt()
}

impl<const N: usize> ChainPath<N> {
    /// The path `helix` on `tip`, starting from the configuration `seed`.
    pub fn new(tip: TipKinematics<N>, helix: Helix, seed: &Vector<N>) -> Result<Self, PathError> {
        let x = helix.at(0.0).0;
        let mut q = *seed;
        for k in 0..500 {
            let (p, j) = tip.jacobian(&q);
            let e = x - p;
            if e.norm() < TOLERANCE {
                break;
            }
            // Damped far from the goal, Gauss–Newton near it; steps of at most 0.5 rad.
            let damping = if e.norm() > 1e-6 && k < 450 { 1e-4 } else { 0.0 };
            let Some(w) = (j * j.transpose() + nalgebra::Matrix3::identity() * damping).try_inverse() else { break };
            let step = j.transpose() * (w * e);
            q += step * (0.5 / step.amax()).min(1.0);
        }
        let (p, j) = tip.jacobian(&q);
        let error = (x - p).norm();
        if !(error < TOLERANCE * 100.0) {
            return Err(PathError::Unreachable { x: x.into(), error });
        }
        let sigma = sigma_min(&j);
        if !(sigma > 1e-6) {
            return Err(PathError::Singular { q: q.iter().copied().collect(), sigma });
        }
        let path = ChainPath { tip, helix, augmented: null_rows(&j), anchor: q, last: Cell::new((0.0, q)) };
        let q0 = path.newton(0.0, q).ok_or(PathError::Unreachable { x: x.into(), error })?;
        path.last.set((0.0, q0));
        Ok(path)
    }

    /// The robot's tip kinematics.
    pub fn tip(&self) -> &TipKinematics<N> {
        &self.tip
    }

    /// The augmented Jacobian `[J(q); B]`.
    fn augmented(&self, j: &Jacobian<N>) -> Matrix<N> {
        let mut a = self.augmented;
        a.fixed_rows_mut::<3>(0).copy_from(j);
        a
    }

    /// The solution at `t` from the guess `q`, `None` when Newton fails.
    fn newton(&self, t: f64, mut q: Vector<N>) -> Option<Vector<N>> {
        let x = self.helix.at(t).0;
        for _ in 0..ITERATIONS {
            let (p, j) = self.tip.jacobian(&q);
            let mut residual = self.augmented * (q - self.anchor);
            residual.fixed_rows_mut::<3>(0).copy_from(&(p - x));
            if residual.amax() < TOLERANCE {
                return Some(q);
            }
            q -= solve(self.augmented(&j), residual)?;
        }
        None
    }

    /// `(q_d, q̇_d, q̈_d)` at `t`, NaN where the path is out of reach.
    pub fn at(&self, t: f64) -> Option<(Vector<N>, Vector<N>, Vector<N>)> {
        let (t_last, mut q) = self.last.get();
        if !t.is_finite() {
            return None;
        }
        let steps = ((t - t_last).abs() / MAX_STEP).ceil().max(1.0) as usize;
        for k in 1..=steps {
            q = self.newton(t_last + (t - t_last) * (k as f64 / steps as f64), q)?;
        }
        self.last.set((t, q));
        let (_, xd, xdd) = self.helix.at(t);
        let lift = |v: Vec3| Vector::<N>::from_fn(|i, _| if i < 3 { v[i] } else { 0.0 });
        let (_, j) = self.tip.jacobian(&q);
        let a = self.augmented(&j);
        let qd = solve(a, lift(xd))?;
        let (_, _, jdqd) = self.tip.jacobian_dot(&q, &qd);
        let qdd = solve(a, lift(xdd - jdqd))?;
        Some((q, qd, qdd))
    }

    /// The first sample time of `times` at which the path is out of reach,
    /// with the point `x_d` there.
    pub fn leaves(&self, mut times: impl Iterator<Item = f64>) -> Option<(f64, Vec3)> {
        times.find(|&t| self.at(t).is_none()).map(|t| (t, self.helix.at(t).0))
    }

    /// `σmin` and `σmax` of the tip Jacobian at `q`.
    pub fn singular_values(&self, q: &Vector<N>) -> (f64, f64) {
        let j = self.tip.jacobian(q).1;
        let ev = (j * j.transpose()).symmetric_eigenvalues();
        (ev.min().max(0.0).sqrt(), ev.max().max(0.0).sqrt())
    }
}

/// A matrix whose rows 3.. are an orthonormal basis of `j`'s null space
/// (Gram–Schmidt on the columns of the projector `I − J⁺J`, largest first).
fn null_rows<const N: usize>(j: &Jacobian<N>) -> Matrix<N> {
    let w = (j * j.transpose()).try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
    let projector = Matrix::<N>::identity() - j.transpose() * w * j;
    let mut out = Matrix::<N>::zeros();
    for row in 3..N {
        let residual = |c: usize| {
            let mut v = projector.column(c).into_owned();
            for k in 3..row {
                let b = out.row(k).transpose();
                v -= b * b.dot(&v);
            }
            v
        };
        let best = (0..N).map(residual).max_by(|a, b| a.norm().total_cmp(&b.norm())).expect("N > 3 columns");
        out.set_row(row, &best.normalize().transpose());
    }
    out
}

/// `a⁻¹ b` by Gaussian elimination with partial pivoting; `None` when `a`
/// is singular to working precision.
fn solve<const N: usize>(mut a: Matrix<N>, mut b: Vector<N>) -> Option<Vector<N>> {
    let scale = a.amax();
    for c in 0..N {
        let p = (c..N).max_by(|&i, &k| a[(i, c)].abs().total_cmp(&a[(k, c)].abs()))?;
        if !(a[(p, c)].abs() > 1e-14 * scale) {
            return None;
        }
        a.swap_rows(c, p);
        b.swap_rows(c, p);
        for r in c + 1..N {
            let f = a[(r, c)] / a[(c, c)];
            for k in c..N {
                a[(r, k)] -= f * a[(c, k)];
            }
            b[r] -= f * b[c];
        }
    }
    for c in (0..N).rev() {
        let tail: f64 = (c + 1..N).map(|k| a[(c, k)] * b[k]).sum();
        b[c] = (b[c] - tail) / a[(c, c)];
    }
    Some(b)
}
