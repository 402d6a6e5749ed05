//! FNN-PPCM: fixed-time RBFNN-based prescribed-performance control,
//! docs/papers/000.md §4.2 (Vo, Truong & Kang, Mathematics 2023).
//!
//! Per joint: prescribed bounds `P(t)` (Eq. 18–20), the arctan transformation
//! `ϱ1 = tan(πe/2P)` (Eq. 22–24), the fixed-time surface on `ϱ1` (Eq. 31–32),
//! an RBF estimate `φ̂ = Ŵᵀ Ψ([ϱ1; ϱ̇1])` of the lumped uncertainty (Eq. 25–30)
//! and the reaching law (Eq. 35–37):
//!
//! ```text
//! τ = Mc [q̈d + P̄ − φ̂ − Θ⁻¹(γξ|ϱ1|^{ξ−1}ϱ̇1 + A⁻¹ϱ̇1) − Ξ sign(s) − κr Γ sig^ρ(s)] + Cc q̇ + Gc
//! dŴ_i/dt = Kw Θ_i A_i Ψ(X) s_i        (forward Euler)
//! ```
//!
//! Deviations (docs/papers/000.md §6, all recorded in REPRODUCTION.md):
//! - A4: the reaching gain κr is a parameter, default 1 (κ2 = 2 diverges at
//!   1 ms with explicit Euler); κ2 = 2 stays in the theoretical bounds.
//! - A5: the weight gain is `Kw = 0.01` (Table 2's K_i read as the gain);
//!   `adaptation = "literal"` uses the printed `K⁻¹ = 100`, which diverges.
//! - A6: Θ⁻¹ multiplies only the two ϱ̇ terms. A7: |ϑ| ≥ 1e-12 in A⁻¹.
//! - §4.2.2: |e/P| is clipped below 1; a clip is counted as a violation.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sign;
use plant::{Dynamics, Vector};

use crate::ft_smc::{SurfaceGains, reaching, surface};
use crate::gains::PerJoint;
use crate::law::{Law, Output, computed_torque};
use crate::ppc::{Bounds, transform};
use crate::rbf::{MAX_NODES, Rbf, RbfSpec};
use crate::reference::RefPoint;

/// Which weight-update gain (docs/papers/000.md A5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Adaptation {
    /// `dŴ/dt = Kw Θ A Ψ s` with `Kw = rbf.gain` (0.01).
    #[default]
    Recommended,
    /// The printed `K⁻¹` with `K_i = rbf.gain`, i.e. a gain of 100.
    Literal,
}

/// Gains of FNN-PPCM (docs/papers/000.md Table 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct FnnPpcmGains {
    /// `B0` per joint (> |e(0)|) (default: the paper's per joint, the last repeating beyond its robot's joints).
    pub b0: PerJoint,
    /// `B1`.
    pub b1: PerJoint,
    /// `B∞`.
    pub b_inf: PerJoint,
    /// λ (1/s).
    pub lambda: f64,
    /// γ2 > 0.
    pub gamma2: f64,
    /// α2 > 0.
    pub alpha2: f64,
    /// ξ2 > 1.
    pub xi2: f64,
    /// ω2 ∈ (1/2, 1).
    pub omega2: f64,
    /// κ2 of the theory (bounds only).
    pub kappa2: f64,
    /// κr used in the control (A4).
    pub kappa_r: f64,
    /// ψ2.
    pub psi2: f64,
    /// ρ2 ∈ (0, 1).
    pub rho2: f64,
    /// Ξ: switching gain covering the approximation error.
    pub xi_sw: PerJoint,
    /// The RBF network (7 nodes, centres 0.2×[−1.5 … 1.5], width 5, gain 0.01).
    #[serde(deserialize_with = "fnn_rbf")]
    #[cfg_attr(feature = "schema", schemars(with = "crate::rbf::RbfFields"))]
    pub rbf: RbfSpec,
    /// Weight-gain reading.
    pub adaptation: Adaptation,
    /// Use the network (false: φ̂ = 0, no learning).
    pub nn: bool,
}

impl Default for FnnPpcmGains {
    fn default() -> Self {
        FnnPpcmGains {
            b0: PerJoint::Paper(vec![0.34, 0.15, 0.3]),
            b1: 0.06.into(),
            b_inf: 0.0006.into(),
            lambda: 8.0,
            gamma2: 10.0,
            alpha2: 2.0,
            xi2: 1.4,
            omega2: 0.8,
            kappa2: 2.0,
            kappa_r: 1.0,
            psi2: 0.2,
            rho2: 0.8,
            xi_sw: 0.01.into(),
            rbf: RbfSpec { centres: vec![-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5], scale: 0.2, width: 5.0, gain: 0.01, leakage: 0.0 },
            adaptation: Adaptation::Recommended,
            nn: true,
        }
    }
}

impl FnnPpcmGains {
    /// Range checks of docs/papers/000.md: ω2 ∈ (1/2, 1), ξ2 > 1, B0 > |e0| > 0,
    /// B0 ≥ B1 ≥ B∞ > 0, λ > 0, ρ2 ∈ (0, 1).
    pub fn validate(&self, dof: usize, e0: &[f64]) -> Result<(), FieldError> {
        use plant::FieldError as E;
        let pos = |v: f64| v > 0.0;
        self.b0.check("controller.b0", dof, pos, "must be > 0")?;
        self.b1.check("controller.b1", dof, pos, "must be > 0")?;
        self.b_inf.check("controller.b_inf", dof, pos, "must be > 0")?;
        self.xi_sw.check("controller.xi_sw", dof, |v| v >= 0.0, "must be ≥ 0")?;
        if !(self.omega2 > 0.5 && self.omega2 < 1.0) {
            return Err(E::new("controller.omega2", format!("{} is outside (1/2, 1)", self.omega2)));
        }
        if !(self.xi2 > 1.0) {
            return Err(E::new("controller.xi2", format!("{} must be > 1", self.xi2)));
        }
        if !(self.rho2 > 0.0 && self.rho2 < 1.0) {
            return Err(E::new("controller.rho2", format!("{} is outside (0, 1)", self.rho2)));
        }
        for (k, v) in [("gamma2", self.gamma2), ("alpha2", self.alpha2), ("lambda", self.lambda), ("kappa_r", self.kappa_r)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be > 0")));
            }
        }
        for (k, v) in [("psi2", self.psi2), ("kappa2", self.kappa2)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be ≥ 0")));
            }
        }
        self.rbf.validate("controller.rbf")?;
        for i in 0..dof {
            let pick = |p: &PerJoint| p.get(i).or(p.values().first().copied()).unwrap_or(0.0);
            let (b0, b1, binf) = (pick(&self.b0), pick(&self.b1), pick(&self.b_inf));
            if !(b0 >= b1 && b1 >= binf) {
                return Err(E::new("controller.b1", format!("joint {}: needs B0 ≥ B1 ≥ B∞ ({b0} ≥ {b1} ≥ {binf})", i + 1)));
            }
            if let Some(&e) = e0.get(i)
                && !(e.abs() > 0.0 && e.abs() < b0)
            {
                return Err(E::new(
                    "controller.b0",
                    format!("joint {}: needs B0 > |e(0)| > 0, but B0 = {b0} and e(0) = {e} (set initial.q_offset)", i + 1),
                ));
            }
        }
        Ok(())
    }
}

/// The FNN-PPCM law.
pub struct FnnPpcm<const N: usize> {
    g: FnnPpcmGains,
    bounds: [Bounds; N],
    xi_sw: Vector<N>,
    rbf: Rbf,
    kw: f64,
    w: [[f64; MAX_NODES]; N],
    e0: Option<Vector<N>>,
    model: Box<dyn Dynamics<N>>,
    dt: f64,
    violations: f64,
}

impl<const N: usize> FnnPpcm<N> {
    /// The law on the nominal `model` with control period `dt`.
    pub fn new(g: &FnnPpcmGains, model: Box<dyn Dynamics<N>>, dt: f64) -> Self {
        let (b0, b1, bi) = (g.b0.vec::<N>(), g.b1.vec::<N>(), g.b_inf.vec::<N>());
        let bounds = std::array::from_fn(|i| Bounds { b0: b0[i], b1: b1[i], b_inf: bi[i], lambda: g.lambda });
        let kw = match g.adaptation {
            Adaptation::Recommended => g.rbf.gain,
            Adaptation::Literal => 1.0 / g.rbf.gain,
        };
        FnnPpcm {
            g: g.clone(),
            bounds,
            xi_sw: g.xi_sw.vec(),
            rbf: Rbf::new(&g.rbf),
            kw,
            w: [[0.0; MAX_NODES]; N],
            e0: None,
            model,
            dt,
            violations: 0.0,
        }
    }
}

const AUX3: [&str; 8] = ["w_norm", "ppc_violations", "phi_hat1", "phi_hat2", "phi_hat3", "P1", "P2", "P3"];

impl<const N: usize> Law<N> for FnnPpcm<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let e0 = *self.e0.get_or_insert(e);
        let sg = SurfaceGains { gamma: self.g.gamma2, alpha: self.g.alpha2, xi: self.g.xi2, omega: self.g.omega2 };
        let mut x = [0.0; 2 * bus::MAX_DOF];
        let tr: [_; N] = std::array::from_fn(|i| transform(&self.bounds[i], t, e[i], ed[i], e0[i]));
        for i in 0..N {
            x[i] = tr[i].rho;
            x[N + i] = tr[i].rho_dot;
            if tr[i].violated {
                self.violations += 1.0;
            }
        }
        let mut psi = [0.0; MAX_NODES];
        let nodes = self.rbf.nodes();
        self.rbf.features(&x[..2 * N], &mut psi);
        let mut v = Vector::<N>::zeros();
        let mut s = Vector::<N>::zeros();
        let mut phi_hat = [0.0; N];
        for i in 0..N {
            let f = surface(&sg, tr[i].rho, tr[i].rho_dot);
            s[i] = f.s;
            if self.g.nn {
                phi_hat[i] = (0..nodes).map(|l| self.w[i][l] * psi[l]).sum();
            }
            v[i] = r.qdd[i] + tr[i].p_bar
                - phi_hat[i]
                - (f.power_rate + f.a_inv_xd) / tr[i].theta
                - self.xi_sw[i] * sign(f.s)
                - reaching(self.g.kappa_r, self.g.psi2, self.g.rho2, f.s);
            if self.g.nn {
                let k = self.dt * self.kw * tr[i].theta * f.a * f.s;
                let leak = self.dt * self.g.rbf.leakage;
                for l in 0..nodes {
                    self.w[i][l] += k * psi[l] - leak * self.w[i][l];
                }
            }
        }
        let mut aux = [0.0; bus::AUX];
        aux[0] = self.w.iter().flat_map(|r| r[..nodes].iter()).map(|w| w * w).sum::<f64>().sqrt();
        aux[1] = self.violations;
        if N == 3 {
            for i in 0..3 {
                aux[2 + i] = phi_hat[i];
                aux[5 + i] = tr[i].p;
            }
        }
        Output { tau: computed_torque(&*self.model, q, qd, &v), s, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        if N == 3 { &AUX3 } else { &AUX3[..2] }
    }
}

/// `[controller.rbf]` with the missing keys from this law's defaults.
fn fnn_rbf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RbfSpec, D::Error> {
    crate::rbf::deserialize_over(d, || FnnPpcmGains::default().rbf)
}
