//! Fixed-time SMC with a known uncertainty bound: docs/papers/000.md §4.1 (Section 3,
//! Theorem 1). The paper does not simulate it and gives no gains; the
//! defaults reuse FNN-PPCM's surface and reaching gains (docs/papers/000.md A12), with
//! the reaching gain κ = 1 of A4 and the switching gain W = 10 of §4.3.
//!
//! Surface (8): `ϑ = γ sig^ξ(e) + ė`, `s = e + (1/α)^{1/ω} sig^{1/ω}(ϑ)`.
//! Control (12)–(14), torque form:
//! `τ = Mc[q̈d − γξ|e|^{ξ−1}ė − A⁻¹ė − W sign(s) − κ Γ sig^ρ(s)] + Cc q̇ + Gc`,
//! `Γ = 1 + ψ²|s|^{2(1−ρ)}`. Deviation: `|ϑ|` is clamped ≥ 1e-12 inside
//! `A⁻¹ė` (docs/papers/000.md A7).

use serde::{Deserialize, Serialize};

use plant::math::{sig, sign};
use plant::{Dynamics, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// The fixed-time surface and the terms of its derivative at one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// `s`.
    pub s: f64,
    /// `A = (1/α)^{1/ω} (1/ω) |ϑ|^{1/ω − 1}` (so `ṡ = ẋ + A(γξ|x|^{ξ−1}ẋ + ẍ)`).
    pub a: f64,
    /// `A⁻¹ ẋ = α^{1/ω} ω |ϑ|^{1 − 1/ω} ẋ` (|ϑ| clamped ≥ 1e-12).
    pub a_inv_xd: f64,
    /// `γ ξ |x|^{ξ−1} ẋ`.
    pub power_rate: f64,
}

/// Surface gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceGains {
    /// γ > 0.
    pub gamma: f64,
    /// α > 0.
    pub alpha: f64,
    /// ξ > 1.
    pub xi: f64,
    /// ω ∈ (1/2, 1).
    pub omega: f64,
}

/// `s = x + (1/α)^{1/ω} sig^{1/ω}(γ sig^ξ(x) + ẋ)` and its derivative terms.
#[inline]
pub fn surface(g: &SurfaceGains, x: f64, xd: f64) -> Surface {
    let vt = g.gamma * sig(x, g.xi) + xd;
    let k = (1.0 / g.alpha).powf(1.0 / g.omega);
    let av = vt.abs().max(1e-12);
    Surface {
        s: x + k * sig(vt, 1.0 / g.omega),
        a: k / g.omega * av.powf(1.0 / g.omega - 1.0),
        a_inv_xd: g.alpha.powf(1.0 / g.omega) * g.omega * av.powf(1.0 - 1.0 / g.omega) * xd,
        power_rate: g.gamma * g.xi * x.abs().powf(g.xi - 1.0) * xd,
    }
}

/// The fixed-time reaching term `κ (1 + ψ²|s|^{2(1−ρ)}) sig^ρ(s)`.
#[inline]
pub fn reaching(kappa: f64, psi: f64, rho: f64, s: f64) -> f64 {
    kappa * (1.0 + psi * psi * s.abs().powf(2.0 * (1.0 - rho))) * sig(s, rho)
}

/// Gains of [`FtSmc`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct FtSmcGains {
    /// γ1.
    pub gamma: f64,
    /// α1.
    pub alpha: f64,
    /// ξ1 > 1.
    pub xi: f64,
    /// ω1 ∈ (1/2, 1).
    pub omega: f64,
    /// Switching gain W_i ≥ |φ_i|.
    pub w: PerJoint,
    /// Reaching gain κ.
    pub kappa: f64,
    /// ψ.
    pub psi: f64,
    /// ρ ∈ (0, 1).
    pub rho: f64,
}

impl Default for FtSmcGains {
    fn default() -> Self {
        FtSmcGains { gamma: 10.0, alpha: 2.0, xi: 1.4, omega: 0.8, w: PerJoint::All(10.0), kappa: 1.0, psi: 0.2, rho: 0.8 }
    }
}

/// The Theorem-1 controller.
pub struct FtSmc<const N: usize> {
    g: FtSmcGains,
    w: Vector<N>,
    model: Box<dyn Dynamics<N>>,
}

impl<const N: usize> FtSmc<N> {
    /// The law on the nominal `model`.
    pub fn new(g: &FtSmcGains, model: Box<dyn Dynamics<N>>) -> Self {
        FtSmc { g: g.clone(), w: g.w.vec(), model }
    }
}

impl<const N: usize> Law<N> for FtSmc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let sg = SurfaceGains { gamma: self.g.gamma, alpha: self.g.alpha, xi: self.g.xi, omega: self.g.omega };
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        for i in 0..N {
            let f = surface(&sg, q[i] - r.q[i], qd[i] - r.qd[i]);
            s[i] = f.s;
            v[i] = r.qdd[i] - f.power_rate - f.a_inv_xd - self.w[i] * sign(f.s) - reaching(self.g.kappa, self.g.psi, self.g.rho, f.s);
        }
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux: [0.0; bus::AUX] }
    }
}
