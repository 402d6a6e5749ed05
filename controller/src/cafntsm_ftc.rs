//! CAFNTSMFTC: continuous adaptive fixed-time nonsingular terminal SMC for
//! fault-tolerant tracking, docs/papers/003.md §5.1–5.6 (Anjum, Sun, Ahmed & Azar,
//! PLoS ONE 2025). Every equation is a reconstruction (docs/papers/003.md A1).
//!
//! ```text
//! s = ė + K1 sig^{p/q}(e) + K2 β(e),  β = sig^{a/b}(e) for |e| > ε, j1 e + j2 sig²(e) inside
//! τ = M [q̈d − Γ − R1 s − R2 sig^{ρ1}(s) − R3 sig^{ρ2}(s) − u_r] + C q̇ + G
//! u_r = s (θ̂1 + θ̂2 G²) / (2η²),   G = ‖q‖ + ‖q̇‖²
//! dθ̂1/dt = γ1 s²/(2η²) − ϖ1 θ̂1^{ρ1} − ϖ2 θ̂1^{ρ2},  dθ̂2/dt = γ2 s² G²/(2η²) − …
//! ```
//!
//! Deviations: the branch is chosen by |e| > ε alone (A13); the powers use
//! max(θ̂, 0) and θ̂ is clamped at 0 (A26); γ2 = 0.001 for numerical safety
//! (§5.12); the controller is sampled and held at the control period (ZOH),
//! not evaluated inside every RK stage (docs/papers/003.md §4 allows this variant).
//! Diagnostics: `theta1_i`, `theta2_i` per joint, and `kappa_h`, max_i (r1 + (θ̂1 + θ̂2 G²)/(2η²))·T, the stiffness
//! docs/papers/003.md §5.12 asks to watch.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sig;
use plant::{Dynamics, Vector};

use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// Gains of CAFNTSMFTC (docs/papers/003.md §5.8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct CafntsmFtcGains {
    /// r1 (gain on s).
    pub r1: f64,
    /// r2 (gain on sig^ρ1(s)).
    pub r2: f64,
    /// r3 (gain on sig^ρ2(s)).
    pub r3: f64,
    /// k1 (surface gain on sig^{p/q}(e)).
    pub k1: f64,
    /// k2 (surface gain on β(e)).
    pub k2: f64,
    /// p/q > 1 as integers p, q.
    pub p: f64,
    /// q.
    pub q: f64,
    /// a/b < 1 as integers a, b.
    pub a: f64,
    /// b.
    pub b: f64,
    /// Regularisation band ε (rad).
    pub eps: f64,
    /// ρ1 ∈ (0, 1).
    pub rho1: f64,
    /// ρ2 > 1.
    pub rho2: f64,
    /// Young constant η.
    pub eta: f64,
    /// γ1.
    pub gamma1: f64,
    /// γ2.
    pub gamma2: f64,
    /// ϖ1.
    pub varpi1: f64,
    /// ϖ2.
    pub varpi2: f64,
    /// θ̂1(0) = θ̂2(0) > 0.
    pub theta0: f64,
}

impl Default for CafntsmFtcGains {
    fn default() -> Self {
        CafntsmFtcGains {
            r1: 30.0,
            r2: 30.0,
            r3: 50.0,
            k1: 5.0,
            k2: 5.0,
            p: 5.0,
            q: 3.0,
            a: 3.0,
            b: 5.0,
            eps: 0.01,
            rho1: 0.5,
            rho2: 1.5,
            eta: 1.0,
            gamma1: 5.0,
            gamma2: 0.001,
            varpi1: 0.01,
            varpi2: 0.01,
            theta0: 0.01,
        }
    }
}

impl CafntsmFtcGains {
    /// Checks ranges: p > q, a < b, 0 < ρ1 < 1 < ρ2, positive gains.
    pub fn validate(&self) -> Result<(), FieldError> {
        use plant::FieldError as E;
        if !(self.p > self.q && self.q > 0.0) {
            return Err(E::new("controller.p", format!("needs p > q > 0 (p = {}, q = {})", self.p, self.q)));
        }
        if !(self.a < self.b && self.a > 0.0) {
            return Err(E::new("controller.a", format!("needs 0 < a < b (a = {}, b = {})", self.a, self.b)));
        }
        if !(self.rho1 > 0.0 && self.rho1 < 1.0 && self.rho2 > 1.0) {
            return Err(E::new("controller.rho1", "needs 0 < rho1 < 1 < rho2"));
        }
        for (k, v) in [
            ("r1", self.r1),
            ("r2", self.r2),
            ("r3", self.r3),
            ("k1", self.k1),
            ("k2", self.k2),
            ("eps", self.eps),
            ("eta", self.eta),
            ("theta0", self.theta0),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be > 0")));
            }
        }
        for (k, v) in [("gamma1", self.gamma1), ("gamma2", self.gamma2), ("varpi1", self.varpi1), ("varpi2", self.varpi2)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be ≥ 0")));
            }
        }
        Ok(())
    }

    /// Theorem-1 settling bound on the surface `q/(k1(p − q)) + b/(k2(b − a))` (s).
    pub fn settling_bound(&self) -> f64 {
        self.q / (self.k1 * (self.p - self.q)) + self.b / (self.k2 * (self.b - self.a))
    }
}

/// `s` and `Γ = ds/dt − ë` of the FFNTSS at one joint.
#[inline]
pub fn surface(g: &CafntsmFtcGains, e: f64, ed: f64) -> (f64, f64) {
    let pq = g.p / g.q;
    let ab = g.a / g.b;
    let (beta, beta_d) = if e.abs() > g.eps {
        (sig(e, ab), ab * e.abs().max(g.eps).powf(ab - 1.0) * ed)
    } else {
        let j1 = (2.0 - ab) * g.eps.powf(ab - 1.0);
        let j2 = (ab - 1.0) * g.eps.powf(ab - 2.0);
        (j1 * e + j2 * e.abs() * e, (j1 + 2.0 * j2 * e.abs()) * ed)
    };
    let s = ed + g.k1 * sig(e, pq) + g.k2 * beta;
    let gamma = g.k1 * pq * e.abs().powf(pq - 1.0) * ed + g.k2 * beta_d;
    (s, gamma)
}

/// The law.
pub struct CafntsmFtc<const N: usize> {
    g: CafntsmFtcGains,
    theta1: Vector<N>,
    theta2: Vector<N>,
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> CafntsmFtc<N> {
    /// The law on the nominal `model`.
    pub fn new(g: &CafntsmFtcGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        CafntsmFtc { g: g.clone(), theta1: Vector::repeat(g.theta0), theta2: Vector::repeat(g.theta0), model, dt }
    }
}

/// The diagnostic columns of `n` joints, at index `n`: θ̂1 and θ̂2 per
/// joint, then κ_h (made once; the names live as long as the process).
static AUX: std::sync::LazyLock<[&'static [&'static str]; bus::MAX_DOF + 1]> = std::sync::LazyLock::new(|| {
    std::array::from_fn(|n| {
        let per_joint = |k: usize| (1..=n).map(move |j| &*format!("theta{k}_{j}").leak());
        let names: Vec<&'static str> = per_joint(1).chain(per_joint(2)).chain(["kappa_h"]).collect();
        &*names.leak()
    })
});

impl<const N: usize> Law<N> for CafntsmFtc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let g = &self.g;
        let big_g = q.norm() + qd.norm_squared();
        let g2 = big_g * big_g;
        let two_eta2 = 2.0 * g.eta * g.eta;
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        let mut kappa_h: f64 = 0.0;
        for i in 0..N {
            let (si, gamma) = surface(g, q[i] - r.q[i], qd[i] - r.qd[i]);
            s[i] = si;
            let gain = (self.theta1[i] + self.theta2[i] * g2) / two_eta2;
            kappa_h = kappa_h.max((g.r1 + gain) * self.dt);
            v[i] = r.qdd[i] - gamma - g.r1 * si - g.r2 * sig(si, g.rho1) - g.r3 * sig(si, g.rho2) - gain * si;
        }
        for i in 0..N {
            let leak = |th: f64| g.varpi1 * th.max(0.0).powf(g.rho1) + g.varpi2 * th.max(0.0).powf(g.rho2);
            let s2 = s[i] * s[i] / two_eta2;
            self.theta1[i] = (self.theta1[i] + self.dt * (g.gamma1 * s2 - leak(self.theta1[i]))).max(0.0);
            self.theta2[i] = (self.theta2[i] + self.dt * (g.gamma2 * s2 * g2 - leak(self.theta2[i]))).max(0.0);
        }
        let mut aux = [0.0; bus::AUX];
        for i in 0..N {
            aux[i] = self.theta1[i];
            aux[N + i] = self.theta2[i];
        }
        aux[2 * N] = kappa_h;
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        AUX[N]
    }
}
