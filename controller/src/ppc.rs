//! Prescribed-performance functions and the arctan error transformation of
//! docs/papers/000.md §4.2.1–4.2.2 (Eq. 18–24, App. A.2), per joint.

/// Parameters of the two bounds `B_t` (convergence) and `B_b` (overshoot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// `B0`: initial upper bound (> |e(0)|).
    pub b0: f64,
    /// `B1`: initial overshoot bound.
    pub b1: f64,
    /// `B∞`: final bound.
    pub b_inf: f64,
    /// Decay rate λ (1/s).
    pub lambda: f64,
}

/// `P, Ṗ, P̈` at time `t` for the branch `B0` (`upper`) or `B1`.
#[inline]
pub fn bound(b: &Bounds, upper: bool, t: f64) -> (f64, f64, f64) {
    let bx = if upper { b.b0 } else { b.b1 };
    let d = (bx - b.b_inf) * (-b.lambda * t).exp();
    (d + b.b_inf, -b.lambda * d, b.lambda * b.lambda * d)
}

/// The transformed error and its rates at one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transformed {
    /// `ϱ1 = tan(π e / (2P))`.
    pub rho: f64,
    /// `ϱ̇1 = Θ (ė − (2/π) Ṗ arctan ϱ1)`.
    pub rho_dot: f64,
    /// `Θ = π (1 + ϱ1²) / (2P)`.
    pub theta: f64,
    /// `P̄` with `ϱ̈1 = Θ (ë − P̄)`.
    pub p_bar: f64,
    /// The bound `P` in force.
    pub p: f64,
    /// Whether `|e/P|` reached 1 (clipped; the performance was violated).
    pub violated: bool,
}

/// Largest `|e/P|` used; beyond it the transformation is clipped.
pub const CLIP: f64 = 1.0 - 1e-9;

/// Transforms error `e`, rate `ed` at `t`; `e0` is the initial error.
#[inline]
pub fn transform(b: &Bounds, t: f64, e: f64, ed: f64, e0: f64) -> Transformed {
    use std::f64::consts::{FRAC_2_PI, PI};
    let (p, pd, pdd) = bound(b, e * e0 >= 0.0, t);
    let mut r = e / p;
    let violated = r.abs() >= CLIP;
    r = r.clamp(-CLIP, CLIP);
    let rho = (0.5 * PI * r).tan();
    let one = 1.0 + rho * rho;
    let theta = PI * one / (2.0 * p);
    let at = rho.atan();
    let rho_dot = theta * (ed - FRAC_2_PI * pd * at);
    let p_bar = FRAC_2_PI * (pdd * at + 2.0 * pd * rho_dot / one - 2.0 * p * rho * rho_dot * rho_dot / (one * one));
    Transformed { rho, rho_dot, theta, p_bar, p, violated }
}
