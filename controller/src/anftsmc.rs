//! ANFTSMC: adaptive nonsingular fast terminal SMC, the comparison law of
//! docs/papers/003.md §5.10 (after Boukattaya, Mezghani & Damak 2018; the paper's Eq. 53
//! and gains are lost, so structure and gains are ASSUMPTIONS, A20):
//!
//! ```text
//! s = e + α sig^λ(e) + βa sig^γa(ė)
//! τ = M [q̈d − (1/(βa γa)) sig^{2−γa}(ė) (1 + αλ|e|^{λ−1}) − K s/(|s| + δ)] + C q̇ + G
//! K_i = ηa + K̂0i + K̂1i‖x‖ + K̂2i‖x‖²,   dK̂_ji/dt = (1/ε_j) |s_i| βa γa |ė_i|^{γa−1} ‖x‖^j
//! ```

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sig;
use plant::{Dynamics, Vector};

use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// Gains (docs/papers/003.md §5.10 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct AnftsmcGains {
    /// α.
    pub alpha: f64,
    /// λ > γa.
    pub lambda: f64,
    /// βa.
    pub beta: f64,
    /// γa ∈ (1, 2).
    pub gamma: f64,
    /// δ (smoothing of sign).
    pub delta: f64,
    /// ηa.
    pub eta: f64,
    /// 1/ε_j, j = 0, 1, 2.
    pub inv_eps: [f64; 3],
}

impl Default for AnftsmcGains {
    fn default() -> Self {
        AnftsmcGains { alpha: 1.0, lambda: 2.0, beta: 0.05, gamma: 1.5, delta: 0.01, eta: 10.0, inv_eps: [500.0; 3] }
    }
}

impl AnftsmcGains {
    /// Checks ranges: 1 < γa < 2, λ > γa, α, βa, δ > 0.
    pub fn validate(&self) -> Result<(), FieldError> {
        use plant::FieldError as E;
        if !(self.gamma > 1.0 && self.gamma < 2.0) {
            return Err(E::new("controller.gamma", format!("{} is outside (1, 2)", self.gamma)));
        }
        if !(self.lambda > self.gamma) {
            return Err(E::new("controller.lambda", "must exceed gamma"));
        }
        if !(self.alpha > 0.0 && self.beta > 0.0 && self.delta > 0.0 && self.eta >= 0.0) {
            return Err(E::new("controller.alpha", "alpha, beta, delta must be > 0 and eta ≥ 0"));
        }
        if !self.inv_eps.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(E::new("controller.inv_eps", "must be ≥ 0"));
        }
        Ok(())
    }
}

/// The law.
pub struct Anftsmc<const N: usize> {
    g: AnftsmcGains,
    k_hat: [Vector<N>; 3],
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> Anftsmc<N> {
    /// The law on the nominal `model`.
    pub fn new(g: &AnftsmcGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        Anftsmc { g: g.clone(), k_hat: [Vector::zeros(); 3], model, dt }
    }
}

const AUX: [&str; 3] = ["k0_sum", "k1_sum", "k2_sum"];

impl<const N: usize> Law<N> for Anftsmc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let g = &self.g;
        let xn = (q.norm_squared() + qd.norm_squared()).sqrt();
        let pw = [1.0, xn, xn * xn];
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        for i in 0..N {
            let e = q[i] - r.q[i];
            let ed = qd[i] - r.qd[i];
            let si = e + g.alpha * sig(e, g.lambda) + g.beta * sig(ed, g.gamma);
            s[i] = si;
            let k = g.eta + (0..3).map(|j| self.k_hat[j][i] * pw[j]).sum::<f64>();
            v[i] = r.qdd[i]
                - sig(ed, 2.0 - g.gamma) * (1.0 + g.alpha * g.lambda * e.abs().powf(g.lambda - 1.0)) / (g.beta * g.gamma)
                - k * si / (si.abs() + g.delta);
            let rate = si.abs() * g.beta * g.gamma * ed.abs().powf(g.gamma - 1.0);
            for j in 0..3 {
                self.k_hat[j][i] += self.dt * g.inv_eps[j] * rate * pw[j];
            }
        }
        let mut aux = [0.0; bus::AUX];
        for j in 0..3 {
            aux[j] = self.k_hat[j].sum();
        }
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &AUX
    }
}
