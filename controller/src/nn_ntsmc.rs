//! The "traditional" NN-NTSMC of docs/papers/001.md's Group 4 (refs [35]–[37]), §4.9:
//!
//! ```text
//! s = e1 + (1/σ) sig^γ(e2)                                   (ASSUMPTION A14)
//! v = −f_NN − (σ/γ) sig^{2−γ}(e2) − K11 s − K12 tanh(s/ρ) + ẍd,   τ = M0(q) v
//! dθ̂_i/dt = P_i Φ_i(z_i) s_i                                 (ASSUMPTION A14)
//! ```
//!
//! σ = 3, γ = 103/79, K11 = diag(4, 5, 10, 20), K12 = diag(6, 8, 10, 20),
//! ρ = 0.1 as printed; the network is Group 1's. `k11_form = "scaled"` is the
//! alternative reading `−K11 (σ/γ)|e2|^{γ−1} s` of A15.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sig;
use plant::{Dynamics, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::rbf::{MAX_NODES, Rbf, RbfSpec};
use crate::reference::RefPoint;

/// Reading of the garbled K11 factor (docs/papers/001.md A15).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum K11Form {
    /// `−K11 s`.
    #[default]
    Plain,
    /// `−K11 (σ/γ) |e2|^{γ−1} s`.
    Scaled,
}

/// Gains of Group 4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct NnNtsmcGains {
    /// σ.
    pub sigma: f64,
    /// γ ∈ (1, 2).
    pub gamma: f64,
    /// K11 (default: the paper's per joint, the last repeating beyond its robot's joints).
    pub k11: PerJoint,
    /// K12 (default: the paper's per joint, the last repeating beyond its robot's joints).
    pub k12: PerJoint,
    /// ρ (tanh width).
    pub rho: f64,
    /// K11 reading.
    pub k11_form: K11Form,
    /// The network (Group 1's).
    #[serde(deserialize_with = "nn_rbf")]
    #[cfg_attr(feature = "schema", schemars(with = "crate::rbf::RbfFields"))]
    pub rbf: RbfSpec,
}

impl Default for NnNtsmcGains {
    fn default() -> Self {
        NnNtsmcGains {
            sigma: 3.0,
            gamma: 103.0 / 79.0,
            k11: PerJoint::Paper(vec![4.0, 5.0, 10.0, 20.0]),
            k12: PerJoint::Paper(vec![6.0, 8.0, 10.0, 20.0]),
            rho: 0.1,
            k11_form: K11Form::Plain,
            rbf: crate::pt_ntsmc::PtNtsmcGains::default().rbf,
        }
    }
}

impl NnNtsmcGains {
    /// Checks ranges: 1 < γ < 2, σ, ρ > 0, K ≥ 0.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        if !(self.gamma > 1.0 && self.gamma < 2.0) {
            return Err(E::new("controller.gamma", format!("{} is outside (1, 2)", self.gamma)));
        }
        if !(self.sigma > 0.0 && self.rho > 0.0) {
            return Err(E::new("controller.sigma", "sigma and rho must be > 0"));
        }
        self.k11.check("controller.k11", dof, |v| v >= 0.0, "must be ≥ 0")?;
        self.k12.check("controller.k12", dof, |v| v >= 0.0, "must be ≥ 0")?;
        self.rbf.validate("controller.rbf")
    }
}

/// The law.
pub struct NnNtsmc<const N: usize> {
    g: NnNtsmcGains,
    k11: Vector<N>,
    k12: Vector<N>,
    rbf: Rbf,
    theta: [[f64; MAX_NODES]; N],
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> NnNtsmc<N> {
    /// The law on the nominal inertia of `model`.
    pub fn new(g: &NnNtsmcGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        NnNtsmc { g: g.clone(), k11: g.k11.vec(), k12: g.k12.vec(), rbf: Rbf::new(&g.rbf), theta: [[0.0; MAX_NODES]; N], model, dt }
    }
}

impl<const N: usize> Law<N> for NnNtsmc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let (sg, gm) = (self.g.sigma, self.g.gamma);
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        for i in 0..N {
            let e1 = q[i] - r.q[i];
            let e2 = qd[i] - r.qd[i];
            let si = e1 + sig(e2, gm) / sg;
            s[i] = si;
            let nn = self.rbf.estimate_and_adapt(&[e1, e2], &mut self.theta[i], self.dt * self.g.rbf.gain * si, 0.0);
            let k11 = match self.g.k11_form {
                K11Form::Plain => self.k11[i],
                K11Form::Scaled => self.k11[i] * sg / gm * e2.abs().powf(gm - 1.0),
            };
            v[i] = -nn - sg / gm * sig(e2, 2.0 - gm) - k11 * si - self.k12[i] * (si / self.g.rho).tanh() + r.qdd[i];
        }
        Output { tau: self.model.mass_matrix(q) * v, s, aux: [0.0; bus::AUX] }
    }
}

/// `[controller.rbf]` with the missing keys from this law's defaults.
fn nn_rbf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RbfSpec, D::Error> {
    crate::rbf::deserialize_over(d, || NnNtsmcGains::default().rbf)
}
