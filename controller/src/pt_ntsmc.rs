//! Predefined-time nonsingular terminal SMC with a per-joint RBF network,
//! docs/papers/001.md §4.4–4.7 (Sun et al., IEEE TIE 2022). Groups 1–3 of the paper
//! are configurations of this law (Group 3: `nn = false`).
//!
//! Per joint, with `a = |e1|`, `E = exp(a^n)`:
//!
//! ```text
//! ŝ = e2 + E a^{1−n} sign(e1) / (n Tc)
//! s = e2 + E (c1 ι^{−n} e1 + c2 ι^{−1−n} |e1| e1) / (n Tc)   if a ≤ ι   (C¹ patch, c1 = 1+n, c2 = −n)
//! v = −θ̂ᵀΦ − ε_max sign(s) + ẍd − H − |s|^{1−2m} exp(|s|^{2m}) sign(s)/(m Td) − λ sign(s)
//! τ = M0(q) v,      dθ̂/dt = P Φ(z) s      (z = [e1, e2], forward Euler)
//! ```
//!
//! `H` is the time derivative of the e1-part of `s` (G4 outside the band, G5
//! inside). Deviations: A9 (G5's last term uses |e1|·e2, the correct
//! derivative, not the printed e2·e1); A8 (branches per joint); the
//! measure-zero `ŝ = 0` branch (G2) is implemented as specified.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sign;
use plant::{Dynamics, Vector};

use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::rbf::{MAX_NODES, Rbf, RbfSpec};
use crate::reference::RefPoint;

/// Gains of the law (docs/papers/001.md §4.11 stand-in for the lost Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct PtNtsmcGains {
    /// Sliding-phase predefined time Tc (s).
    pub tc: f64,
    /// Reaching-phase predefined time Td (s).
    pub td: f64,
    /// Sliding exponent n ∈ (0, 1/2).
    pub n: PerJoint,
    /// Reaching exponent m ∈ (0, 1/2).
    pub m: PerJoint,
    /// Accuracy band ι (rad).
    pub iota: PerJoint,
    /// Switching gain λ (rad/s²).
    pub lambda: PerJoint,
    /// NN error bound ε_max (rad/s²).
    pub eps_max: PerJoint,
    /// Per-joint network on z = [e1, e2]: centres (c_j, c_j), width b, gain P.
    #[serde(deserialize_with = "pt_rbf")]
    #[cfg_attr(feature = "schema", schemars(with = "crate::rbf::RbfFields"))]
    pub rbf: RbfSpec,
    /// Use the network (Group 3: false).
    pub nn: bool,
}

impl Default for PtNtsmcGains {
    fn default() -> Self {
        PtNtsmcGains {
            tc: 4.0,
            td: 4.0,
            n: 0.45.into(),
            m: 0.45.into(),
            iota: 0.01.into(),
            lambda: 0.5.into(),
            eps_max: 0.5.into(),
            rbf: RbfSpec { centres: vec![-1.0, -0.5, 0.0, 0.5, 1.0], scale: 1.0, width: 1.0, gain: 200.0, leakage: 0.0 },
            nn: true,
        }
    }
}

impl PtNtsmcGains {
    /// Checks ranges: 0 < n, m < 1/2; Tc, Td, ι > 0; λ, ε_max ≥ 0.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        let half = |v: f64| v > 0.0 && v < 0.5;
        self.n.check("controller.n", dof, half, "must be in (0, 1/2)")?;
        self.m.check("controller.m", dof, half, "must be in (0, 1/2)")?;
        self.iota.check("controller.iota", dof, |v| v > 0.0, "must be > 0")?;
        self.lambda.check("controller.lambda", dof, |v| v >= 0.0, "must be ≥ 0")?;
        self.eps_max.check("controller.eps_max", dof, |v| v >= 0.0, "must be ≥ 0")?;
        for (k, v) in [("tc", self.tc), ("td", self.td)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be > 0 s")));
            }
        }
        self.rbf.validate("controller.rbf")
    }
}

/// The sliding variable and `H` (time derivative of its e1-part) at one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliding {
    /// `s`.
    pub s: f64,
    /// `H` (G2, G4 or G5 of the paper).
    pub h: f64,
}

/// The modified nonsingular variable of docs/papers/001.md Eq. 9 and its `H` term.
#[inline]
pub fn sliding(e1: f64, e2: f64, n: f64, tc: f64, iota: f64) -> Sliding {
    let a = e1.abs();
    let big_e = (a.powf(n)).exp();
    let s_hat = e2 + big_e * a.powf(1.0 - n) * sign(e1) / (n * tc);
    let (c1, c2) = (1.0 + n, -n);
    if s_hat != 0.0 && a <= iota {
        let in_n = iota.powf(-n);
        let in_1n = iota.powf(-1.0 - n);
        let s = e2 + big_e * (c1 * in_n * e1 + c2 * in_1n * a * e1) / (n * tc);
        let g5 = big_e * a.powf(n) * (c1 * in_n + c2 * in_1n * a) * e2 / tc + big_e * (c1 * in_n + 2.0 * c2 * in_1n * a) * e2 / (n * tc);
        Sliding { s, h: g5 }
    } else if s_hat != 0.0 {
        let g4 = (1.0 - n) / (n * tc) * big_e * a.powf(-n) * e2 + big_e * e2 / tc;
        Sliding { s: s_hat, h: g4 }
    } else {
        let e2x = (2.0 * a.powf(n)).exp();
        let g2 = -e2x * a.powf(1.0 - n) * sign(e1) / (n * tc * tc) - (1.0 - n) / (n * n * tc * tc) * e2x * a.powf(1.0 - 2.0 * n) * sign(e1);
        Sliding { s: 0.0, h: g2 }
    }
}

/// The predefined-time reaching term `|s|^{1−2m} exp(|s|^{2m}) sign(s) / (m Td)`.
#[inline]
pub fn reaching(s: f64, m: f64, td: f64) -> f64 {
    s.abs().powf(1.0 - 2.0 * m) * (s.abs().powf(2.0 * m)).exp() * sign(s) / (m * td)
}

/// The law.
pub struct PtNtsmc<const N: usize> {
    g: PtNtsmcGains,
    n: Vector<N>,
    m: Vector<N>,
    iota: Vector<N>,
    lambda: Vector<N>,
    eps: Vector<N>,
    rbf: Rbf,
    theta: [[f64; MAX_NODES]; N],
    model: Box<dyn Dynamics<N>>,
    dt: f64,
}

impl<const N: usize> PtNtsmc<N> {
    /// The law on the nominal inertia of `model` (only `M0` is used).
    pub fn new(g: &PtNtsmcGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        PtNtsmc {
            g: g.clone(),
            n: g.n.vec(),
            m: g.m.vec(),
            iota: g.iota.vec(),
            lambda: g.lambda.vec(),
            eps: g.eps_max.vec(),
            rbf: Rbf::new(&g.rbf),
            theta: [[0.0; MAX_NODES]; N],
            model,
            dt,
        }
    }
}

const AUX: [&str; 7] = ["theta_norm1", "theta_norm2", "theta_norm3", "theta_norm4", "theta_norm5", "theta_norm6", "theta_norm7"];

impl<const N: usize> Law<N> for PtNtsmc<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        let mut aux = [0.0; bus::AUX];
        let nodes = self.rbf.nodes();
        for i in 0..N {
            let e1 = q[i] - r.q[i];
            let e2 = qd[i] - r.qd[i];
            let sl = sliding(e1, e2, self.n[i], self.g.tc, self.iota[i]);
            s[i] = sl.s;
            let nn = if self.g.nn {
                self.rbf.estimate_and_adapt(&[e1, e2], &mut self.theta[i], self.dt * self.g.rbf.gain * sl.s, self.dt * self.g.rbf.leakage)
            } else {
                0.0
            };
            let g1 = -nn - self.eps[i] * sign(sl.s) + r.qdd[i];
            let g3 = reaching(sl.s, self.m[i], self.g.td) + self.lambda[i] * sign(sl.s);
            v[i] = g1 - sl.h - g3;
            if i < bus::AUX {
                aux[i] = self.theta[i][..nodes].iter().map(|w| w * w).sum::<f64>().sqrt();
            }
        }
        Output { tau: self.model.mass_matrix(q) * v, s, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &AUX[..N.min(7)]
    }
}

/// `[controller.rbf]` with the missing keys from this law's defaults.
fn pt_rbf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RbfSpec, D::Error> {
    crate::rbf::deserialize_over(d, || PtNtsmcGains::default().rbf)
}
