//! The "Li fixed-time controller" compared in docs/papers/003.md's fault scenario
//! (ref. [45]; identity, law and gains lost, so this is the generic adaptive
//! fixed-time NTSMC with a boundary layer of docs/papers/003.md §5.11, A21):
//!
//! ```text
//! s = ė + c1 sig^{m1}(e) + c2 sig^{m2}(e)
//! Γ = c1 m1 max(|e|, ι)^{m1−1} ė + c2 m2 |e|^{m2−1} ė
//! τ = M [q̈d − Γ − ka sig^{0.5}(s) − kb sig^{1.5}(s) − K̂ sat(s/Φ)] + C q̇ + G
//! dK̂/dt = λL |s| − σL K̂
//! ```

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sig;
use plant::{Dynamics, Vector};

use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// Gains (docs/papers/003.md §5.11 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct LiFixedTimeGains {
    /// c1.
    pub c1: f64,
    /// c2.
    pub c2: f64,
    /// m1 ∈ (0, 1).
    pub m1: f64,
    /// m2 > 1.
    pub m2: f64,
    /// Singularity boundary ι (rad).
    pub iota: f64,
    /// ka.
    pub ka: f64,
    /// kb.
    pub kb: f64,
    /// Boundary-layer width Φ.
    pub phi: f64,
    /// λL.
    pub lambda: f64,
    /// σL.
    pub sigma: f64,
}

impl Default for LiFixedTimeGains {
    fn default() -> Self {
        LiFixedTimeGains { c1: 5.0, c2: 5.0, m1: 0.6, m2: 1.4, iota: 0.005, ka: 5.0, kb: 5.0, phi: 0.2, lambda: 20.0, sigma: 0.01 }
    }
}

impl LiFixedTimeGains {
    /// Checks ranges: 0 < m1 < 1 < m2, positive gains.
    pub fn validate(&self) -> Result<(), FieldError> {
        use plant::FieldError as E;
        if !(self.m1 > 0.0 && self.m1 < 1.0 && self.m2 > 1.0) {
            return Err(E::new("controller.m1", "needs 0 < m1 < 1 < m2"));
        }
        if !(self.c1 > 0.0 && self.c2 > 0.0 && self.iota > 0.0 && self.phi > 0.0 && self.lambda >= 0.0 && self.sigma >= 0.0) {
            return Err(E::new("controller.c1", "c1, c2, iota, phi must be > 0; lambda, sigma ≥ 0"));
        }
        Ok(())
    }
}

/// The law.
pub struct LiFixedTime<const N: usize> {
    g: LiFixedTimeGains,
    k_hat: Vector<N>,
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> LiFixedTime<N> {
    /// The law on the nominal `model`.
    pub fn new(g: &LiFixedTimeGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        LiFixedTime { g: g.clone(), k_hat: Vector::zeros(), model, dt }
    }
}

const AUX: [&str; 1] = ["k_hat_sum"];

impl<const N: usize> Law<N> for LiFixedTime<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let g = &self.g;
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        for i in 0..N {
            let e = q[i] - r.q[i];
            let ed = qd[i] - r.qd[i];
            let si = ed + g.c1 * sig(e, g.m1) + g.c2 * sig(e, g.m2);
            s[i] = si;
            let gamma = g.c1 * g.m1 * e.abs().max(g.iota).powf(g.m1 - 1.0) * ed + g.c2 * g.m2 * e.abs().powf(g.m2 - 1.0) * ed;
            v[i] = r.qdd[i] - gamma - g.ka * sig(si, 0.5) - g.kb * sig(si, 1.5) - self.k_hat[i] * (si / g.phi).clamp(-1.0, 1.0);
            self.k_hat[i] += self.dt * (g.lambda * si.abs() - g.sigma * self.k_hat[i]);
        }
        let mut aux = [0.0; bus::AUX];
        aux[0] = self.k_hat.sum();
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &AUX
    }
}
