//! Adaptive fast terminal SMC with a wavelet network and an adaptive bound,
//! docs/papers/002.md §4 (Rani & Kumar). With `e = ψd − ψ` (note the sign):
//!
//! ```text
//! κ = ė + Υ1 e + Υ2 sig^η(e)                   z = [e; ė; ψd; ψ̇d; ψ̈d]
//! μ = Ω̂ᵀϑ(z) + Q1 sign(κ) + Q2 sig^η(κ) + φ̂²κ / (φ̂‖κ‖ + ξ),   φ̂ = Uᵀν̂,  U = [1, ‖ψ̇‖, 1, 1, 1]
//! dΩ̂/dt = ΓΩ (ϑ − Yδ̂ − Zζ̂) κᵀ,  dδ̂/dt = Γδ Yᵀ Ω̂ κ,  dζ̂/dt = Γζ Zᵀ Ω̂ κ,
//! dν̂/dt = Γν U ‖κ‖,  ξ = ξ0 e^{−βt}
//! ```
//!
//! Deviations: A5 standard Mexican hat (`mother = "literal"` for eq. 3.5);
//! A7 χ̃ read as χ̂; A10 U with 5 entries; A14 Θ = 0 when the denominator is
//! ≤ 1e-300. Optional, off by default: σ-modification (A12) and a tanh
//! boundary layer for sign(κ) (A18). `learning = false` keeps Ω̂ = 0.

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::Vector;
use plant::math::{sig, sign};

use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::reference::RefPoint;
use crate::wavelet::{Layer, MAX_P, MAX_W, Mother, evaluate};

/// The initial translations ζ̂(0) (docs/papers/002.md §6.2, A17): node `i`,
/// input `j`, both counted from 0, `N` nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum ZetaInit {
    /// `ζ̂_ij(0) = −1 + 2i/(N − 1)` for every input j (0 if N = 1).
    #[default]
    Linspace,
    /// `ζ̂_ij(0) = −1 + 2((i + j) mod N)/(N − 1)` (0 if N = 1): the same N
    /// levels, shifted by one per input so that the nodes cover the grid's
    /// diagonals instead of the main diagonal only.
    Spread,
    /// Independent uniform draws on [−1, 1] from a ChaCha8 generator seeded
    /// by `run.seed`.
    Random,
}

impl ZetaInit {
    /// Writes ζ̂(0) for `nodes` nodes over `p` inputs into `zeta` (the rest
    /// stays 0); `seed` drives [`ZetaInit::Random`].
    pub fn fill(self, nodes: usize, p: usize, seed: u64, zeta: &mut [[f64; MAX_P]; MAX_W]) {
        use rand::{Rng, SeedableRng};
        let level = |k: usize| if nodes > 1 { -1.0 + 2.0 * k as f64 / (nodes - 1) as f64 } else { 0.0 };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7a65_7461_3069_6e69);
        for (i, row) in zeta.iter_mut().enumerate().take(nodes) {
            for (j, v) in row.iter_mut().enumerate() {
                *v = match self {
                    ZetaInit::Linspace => level(i),
                    ZetaInit::Spread if j < p => level((i + j) % nodes),
                    ZetaInit::Random if j < p => rng.random_range(-1.0..=1.0),
                    _ => 0.0,
                };
            }
        }
    }
}

/// Gains of AFTSMC-WNN (docs/papers/002.md §6.2 defaults; the paper gives none).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct AftsmcWnnGains {
    /// Υ1.
    pub upsilon1: PerJoint,
    /// Υ2.
    pub upsilon2: PerJoint,
    /// η ∈ (1/2, 1).
    pub eta: f64,
    /// Q1 (switching).
    pub q1: PerJoint,
    /// Q2 (terminal reaching).
    pub q2: PerJoint,
    /// Hidden nodes N.
    pub nodes: usize,
    /// Mother wavelet form.
    pub mother: Mother,
    /// Initial dilation δ̂(0).
    pub delta0: f64,
    /// Initial translations ζ̂(0): `"linspace"` (default), `"spread"`, `"random"`.
    pub zeta0: ZetaInit,
    /// ΓΩ.
    pub gamma_omega: f64,
    /// Γδ.
    pub gamma_delta: f64,
    /// Γζ.
    pub gamma_zeta: f64,
    /// Γν.
    pub gamma_nu: f64,
    /// ξ(0) > 0.
    pub xi0: f64,
    /// β > 0.
    pub beta: f64,
    /// Adapt the network (false: Ω̂ stays 0).
    pub learning: bool,
    /// σ-modification rate on Ω̂, δ̂, ζ̂, ν̂ (A12); 0 = off.
    pub sigma: f64,
    /// Boundary-layer width for sign(κ) as tanh(κ/ε_b) (A18); 0 = sign.
    pub boundary_layer: f64,
}

impl Default for AftsmcWnnGains {
    fn default() -> Self {
        AftsmcWnnGains {
            upsilon1: 5.0.into(),
            upsilon2: 2.0.into(),
            eta: 5.0 / 7.0,
            q1: 2.0.into(),
            q2: 30.0.into(),
            nodes: 10,
            mother: Mother::Standard,
            delta0: 0.5,
            zeta0: ZetaInit::Linspace,
            gamma_omega: 10.0,
            gamma_delta: 0.1,
            gamma_zeta: 0.1,
            gamma_nu: 0.5,
            xi0: 1.0,
            beta: 1.0,
            learning: true,
            sigma: 0.0,
            boundary_layer: 0.0,
        }
    }
}

impl AftsmcWnnGains {
    /// Checks ranges: η ∈ (1/2, 1), gains > 0, ξ0 > 0, 1 ≤ N ≤ [`MAX_W`].
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        let pos = |v: f64| v > 0.0;
        self.upsilon1.check("controller.upsilon1", dof, pos, "must be > 0")?;
        self.upsilon2.check("controller.upsilon2", dof, pos, "must be > 0")?;
        self.q1.check("controller.q1", dof, pos, "must be > 0")?;
        self.q2.check("controller.q2", dof, pos, "must be > 0")?;
        if !(self.eta > 0.5 && self.eta < 1.0) {
            return Err(E::new("controller.eta", format!("{} is outside (1/2, 1)", self.eta)));
        }
        if self.nodes == 0 || self.nodes > MAX_W {
            return Err(E::new("controller.nodes", format!("must be in 1..={MAX_W}")));
        }
        for (k, v) in [
            ("gamma_omega", self.gamma_omega),
            ("gamma_delta", self.gamma_delta),
            ("gamma_zeta", self.gamma_zeta),
            ("gamma_nu", self.gamma_nu),
            ("xi0", self.xi0),
            ("beta", self.beta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(E::new(format!("controller.{k}"), format!("{v} must be > 0")));
            }
        }
        if !(self.sigma >= 0.0 && self.boundary_layer >= 0.0 && self.delta0.is_finite()) {
            return Err(E::new("controller.sigma", "sigma and boundary_layer must be ≥ 0"));
        }
        Ok(())
    }
}

/// The law's adaptive state.
pub struct AftsmcWnn<const N: usize> {
    g: AftsmcWnnGains,
    ups1: Vector<N>,
    ups2: Vector<N>,
    q1: Vector<N>,
    q2: Vector<N>,
    omega: [[f64; N]; MAX_W],
    delta: [[f64; MAX_P]; MAX_W],
    zeta: [[f64; MAX_P]; MAX_W],
    nu: [f64; 5],
    layer: Box<Layer>,
    dt: f64,
}

impl<const N: usize> AftsmcWnn<N> {
    /// The law with control period `dt`; ζ̂(0) from `g.zeta0` (`seed` for
    /// the random one).
    pub fn new(g: &AftsmcWnnGains, dt: f64, seed: u64) -> Self {
        let mut zeta = [[0.0; MAX_P]; MAX_W];
        g.zeta0.fill(g.nodes, 5 * N, seed, &mut zeta);
        AftsmcWnn {
            g: g.clone(),
            ups1: g.upsilon1.vec(),
            ups2: g.upsilon2.vec(),
            q1: g.q1.vec(),
            q2: g.q2.vec(),
            omega: [[0.0; N]; MAX_W],
            delta: [[g.delta0; MAX_P]; MAX_W],
            zeta,
            nu: [0.0; 5],
            layer: Box::new(Layer::zeros()),
            dt,
        }
    }

    /// The current translations ζ̂ (rows `0..nodes`, columns `0..5N` used).
    pub fn zeta(&self) -> &[[f64; MAX_P]; MAX_W] {
        &self.zeta
    }

    /// The sliding variable κ and the torque at time `t` (no adaptation).
    fn law(&mut self, t: f64, qd: &Vector<N>, e: &Vector<N>, ed: &Vector<N>, r: &RefPoint<N>) -> (Vector<N>, Vector<N>, f64, f64) {
        let p = 5 * N;
        let kappa = Vector::<N>::from_fn(|i, _| ed[i] + self.ups1[i] * e[i] + self.ups2[i] * sig(e[i], self.g.eta));
        let mut z = [0.0; MAX_P];
        for i in 0..N {
            z[i] = e[i];
            z[N + i] = ed[i];
            z[2 * N + i] = r.q[i];
            z[3 * N + i] = r.qd[i];
            z[4 * N + i] = r.qdd[i];
        }
        evaluate(self.g.mother, &z[..p], &self.delta, &self.zeta, self.g.nodes, &mut self.layer);
        let u = [1.0, qd.norm(), 1.0, 1.0, 1.0];
        let phi_hat: f64 = u.iter().zip(&self.nu).map(|(a, b)| a * b).sum();
        let xi = self.g.xi0 * (-self.g.beta * t).exp();
        let kn = kappa.norm();
        let den = phi_hat * kn + xi;
        let mut tau = Vector::<N>::zeros();
        for k in 0..N {
            let wnn: f64 = (0..self.g.nodes).map(|i| self.omega[i][k] * self.layer.out[i]).sum();
            let sw = if self.g.boundary_layer > 0.0 { (kappa[k] / self.g.boundary_layer).tanh() } else { sign(kappa[k]) };
            let robust = if den > 1e-300 { phi_hat * phi_hat * kappa[k] / den } else { 0.0 };
            tau[k] = wnn + self.q1[k] * sw + self.q2[k] * sig(kappa[k], self.g.eta) + robust;
        }
        (kappa, tau, phi_hat, xi)
    }
}

const AUX: [&str; 4] = ["omega_norm", "phi_hat", "nu_sum", "xi"];

impl<const N: usize> Law<N> for AftsmcWnn<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = r.q - q;
        let ed = r.qd - qd;
        let (kappa, tau, phi_hat, xi) = self.law(t, qd, &e, &ed, r);
        let (dt, p, nodes, sg) = (self.dt, 5 * N, self.g.nodes, self.g.sigma);
        if self.g.learning {
            for i in 0..nodes {
                let a = self.layer.out[i]
                    - (0..p).map(|j| self.layer.y[i][j] * self.delta[i][j] + self.layer.z[i][j] * self.zeta[i][j]).sum::<f64>();
                let s_i: f64 = (0..N).map(|k| self.omega[i][k] * kappa[k]).sum();
                for k in 0..N {
                    self.omega[i][k] += dt * (self.g.gamma_omega * a * kappa[k] - sg * self.omega[i][k]);
                }
                for j in 0..p {
                    self.delta[i][j] += dt * (self.g.gamma_delta * self.layer.y[i][j] * s_i - sg * self.delta[i][j]);
                    self.zeta[i][j] += dt * (self.g.gamma_zeta * self.layer.z[i][j] * s_i - sg * self.zeta[i][j]);
                }
            }
        }
        let u = [1.0, qd.norm(), 1.0, 1.0, 1.0];
        let kn = kappa.norm();
        for l in 0..5 {
            self.nu[l] += dt * (self.g.gamma_nu * u[l] * kn - sg * self.nu[l]);
        }
        let mut aux = [0.0; bus::AUX];
        aux[0] = self.omega[..nodes].iter().flat_map(|r| r.iter()).map(|w| w * w).sum::<f64>().sqrt();
        aux[1] = phi_hat;
        aux[2] = self.nu.iter().sum();
        aux[3] = xi;
        Output { tau, s: kappa, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &AUX
    }
}
