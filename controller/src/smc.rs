//! The comparison sliding-mode controllers of docs/papers/000.md Appendix A.3: SMC,
//! TSMC and FTSMC. The paper gives only their surfaces; the laws are the
//! equivalent control on the nominal model plus a common switching gain W,
//! with no boundary layer (docs/papers/000.md §4.3 ASSUMPTION, A9):
//!
//! ```text
//! SMC   s = ė + α01 e                     τ = Mc[q̈d − α01 ė − W sign(s)] + Cc q̇ + Gc
//! TSMC  s = ė + α11 sig^ω11(e)            τ = Mc[q̈d − α11 ω11 |e|^{ω11−1} ė − W sign(s)] + …
//! FTSMC s = ė + α21 e + α22 sig^ω22(e)    τ = Mc[q̈d − α21 ė − α22 ω22 |e|^{ω22−1} ė − W sign(s)] + …
//! ```
//!
//! Deviation: `|e|^{ω−1}` uses `|e| ≥ 1e-12` (docs/papers/000.md A7).

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::{sig, sign};
use plant::{Dynamics, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output, computed_torque};
use crate::reference::RefPoint;

/// Which surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// Linear.
    Smc,
    /// Terminal.
    Tsmc,
    /// Fast terminal.
    Ftsmc,
}

/// Gains of the three laws (docs/papers/000.md §4.3 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct SmcGains {
    /// Linear gain (α01 for SMC, α21 for FTSMC).
    pub alpha: f64,
    /// Terminal gain (α11 for TSMC, α22 for FTSMC).
    pub alpha_t: f64,
    /// Terminal exponent ω ∈ (0, 1) (ω11, ω22).
    pub omega: f64,
    /// Switching gain W (≥ max |φ_i| ≈ 6.1 along docs/papers/000.md's path).
    pub w: PerJoint,
}

impl Default for SmcGains {
    fn default() -> Self {
        SmcGains { alpha: 5.0, alpha_t: 5.0, omega: 0.6, w: PerJoint::All(10.0) }
    }
}

impl SmcGains {
    /// Checks ranges.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        self.w.check("controller.w", dof, |v| v >= 0.0, "must be ≥ 0")?;
        if !(self.alpha > 0.0 && self.alpha_t > 0.0) {
            return Err(E::new("controller.alpha", "alpha and alpha_t must be > 0"));
        }
        if !(self.omega > 0.0 && self.omega < 1.0) {
            return Err(E::new("controller.omega", format!("{} is outside (0, 1)", self.omega)));
        }
        Ok(())
    }
}

/// SMC, TSMC or FTSMC.
pub struct SlidingMode<const N: usize> {
    kind: Surface,
    g: SmcGains,
    w: Vector<N>,
    model: Box<dyn Dynamics<N>>,
}

impl<const N: usize> SlidingMode<N> {
    /// The law of `kind` on the nominal `model`.
    pub fn new(kind: Surface, g: &SmcGains, model: Box<dyn Dynamics<N>>) -> Self {
        SlidingMode { kind, g: g.clone(), w: g.w.vec(), model }
    }
}

impl<const N: usize> Law<N> for SlidingMode<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let (a, at, w) = (self.g.alpha, self.g.alpha_t, self.g.omega);
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        for i in 0..N {
            let e = q[i] - r.q[i];
            let ed = qd[i] - r.qd[i];
            let term = |k: f64| k * w * e.abs().max(1e-12).powf(w - 1.0) * ed;
            let (si, eq) = match self.kind {
                Surface::Smc => (ed + a * e, a * ed),
                Surface::Tsmc => (ed + at * sig(e, w), term(at)),
                Surface::Ftsmc => (ed + a * e + at * sig(e, w), a * ed + term(at)),
            };
            s[i] = si;
            v[i] = r.qdd[i] - eq - self.w[i] * sign(si);
        }
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux: [0.0; bus::AUX] }
    }
}
