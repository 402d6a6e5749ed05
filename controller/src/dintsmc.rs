//! The model-based DINTSMC of docs/papers/004.md Eq. 18 (reference only; not in the
//! paper's Table 1):
//!
//! `τ = −K s(η) + G(q) + f̂_ex + (1/λ)(M(q) ζ + C(q, q̇) α)`
//!
//! with the nominal model's M, C (Christoffel matrix) and G. The lumped
//! external term f_ex (friction and disturbance) is unknown to the
//! controller and taken as 0 (a deviation: Eq. 18 assumes it known).
//! The robust term is `sign(η)` as printed, or `sat`/linear by option.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::{Dynamics, Vector};

use crate::dintsm::{Dintsm, DintsmGains, SurfaceForm};
use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::reference::RefPoint;
use crate::smfat::{Switching, switch};

/// Gains of DINTSMC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct DintsmcGains {
    /// K (default: the paper's per joint, the last repeating beyond its robot's joints).
    pub k: PerJoint,
    /// λ.
    pub lambda: f64,
    /// λ1.
    pub lambda1: f64,
    /// λ2.
    pub lambda2: f64,
    /// β.
    pub beta: f64,
    /// Robust term.
    pub switching: Switching,
    /// sat width Φ.
    pub phi: f64,
    /// Sliding variable.
    pub surface: SurfaceForm,
}

impl Default for DintsmcGains {
    fn default() -> Self {
        DintsmcGains {
            k: PerJoint::Paper(vec![30.0, 80.0, 30.0]),
            lambda: 2.0,
            lambda1: 5.2,
            lambda2: 3.5,
            beta: 0.5,
            switching: Switching::Sign,
            phi: 1.0,
            surface: SurfaceForm::Recommended,
        }
    }
}

impl DintsmcGains {
    /// Checks ranges.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        self.k.check("controller.k", dof, |v| v >= 0.0, "must be ≥ 0")?;
        if !(self.lambda > 0.0 && self.phi > 0.0 && self.beta > 0.0 && self.beta < 1.0) {
            return Err(E::new("controller.lambda", "lambda, phi > 0 and beta in (0, 1)"));
        }
        Ok(())
    }
}

/// The law.
pub struct Dintsmc<const N: usize> {
    g: DintsmcGains,
    k: Vector<N>,
    sv: Dintsm<N>,
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> Dintsmc<N> {
    /// The law on the nominal `model`.
    pub fn new(g: &DintsmcGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        let sg = DintsmGains { lambda: g.lambda, lambda1: g.lambda1, lambda2: g.lambda2, beta: g.beta };
        Dintsmc { g: g.clone(), k: g.k.vec(), sv: Dintsm::new(sg, g.surface), model, dt }
    }
}

impl<const N: usize> Law<N> for Dintsmc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let x = self.sv.terms(&e, &ed, qd, r);
        let robust = Vector::<N>::from_fn(|i, _| self.k[i] * switch(self.g.switching, x.eta[i], self.g.phi));
        let m = self.model.mass_matrix(q);
        let c = self.model.coriolis_matrix(q, qd);
        let tau = -robust + self.model.gravity(q) + (m * x.zeta + c * x.alpha) / self.g.lambda;
        self.sv.advance(&e, &ed, self.dt);
        Output { tau, s: x.eta, aux: [0.0; bus::AUX] }
    }
}
