//! SMFAT (state feedback, Eq. 23) and OMFAT (output feedback, Eq. 41–42):
//! the modified function-approximation technique of docs/papers/004.md §5.3–5.5
//! (Brahmi et al., Sensors 2024). The model is estimated directly:
//!
//! ```text
//! τ = −K s(η) + Ĝ + F̂ + (M̂ ζ + Ĉ α)/λ
//! dM̂/dt = −Λ_M⁻¹ (η ζᵀ + Π M̂),  dĈ/dt = −Λ_C⁻¹ (η αᵀ + Π Ĉ),
//! dĜ/dt = −Λ_G⁻¹ (λ η + Π Ĝ),    dF̂/dt = −Λ_F⁻¹ (λ η + Π F̂),   Π = 1/(1 + t²)
//! ```
//!
//! SMFAT receives the true velocity (pass-through observer); OMFAT receives
//! the Levant observer's estimate through the same interface, so η̂ and ζ̂
//! are computed from it. Deviations: the switching function s(·) is
//! `sat(η/Φ)`, Φ = 1 for SMFAT (A8: the printed sign() contradicts Table 1),
//! linear for OMFAT (as printed); S-REC surface by default (A4); initial
//! off-diagonal estimates 0 (A13).

use plant::FieldError;
use serde::{Deserialize, Serialize};

use plant::math::sign;
use plant::{Matrix, Vector};

use crate::dintsm::{Dintsm, DintsmGains, SurfaceForm};
use crate::gains::PerJoint;
use crate::law::{Law, Output};
use crate::reference::RefPoint;

/// The robust term `−K s(η)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Switching {
    /// `sign(η)` (as printed in Eq. 23).
    Sign,
    /// `sat(η/Φ)`.
    Sat,
    /// `η` (Eq. 41).
    Linear,
}

/// Gains of SMFAT / OMFAT.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MfatGains {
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
    /// Λ (the same for M, C, G, F; the rate is 1/Λ).
    pub big_lambda: f64,
    /// Robust term.
    pub switching: Switching,
    /// Boundary-layer width Φ of `sat`.
    pub phi: f64,
    /// Sliding variable.
    pub surface: SurfaceForm,
}

/// The scenario form of [`MfatGains`]: every field optional, filled from
/// the SMFAT or OMFAT defaults.
#[derive(Clone, Debug, Default, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct MfatFields {
    /// K (per joint).
    k: Option<PerJoint>,
    /// λ.
    lambda: Option<f64>,
    /// λ1.
    lambda1: Option<f64>,
    /// λ2.
    lambda2: Option<f64>,
    /// β.
    beta: Option<f64>,
    /// Λ (the same for M, C, G, F; the rate is 1/Λ).
    big_lambda: Option<f64>,
    /// Robust term: "sign", "sat" or "linear".
    switching: Option<Switching>,
    /// Boundary-layer width Φ of `sat`.
    phi: Option<f64>,
    /// Sliding variable.
    surface: Option<SurfaceForm>,
}

impl MfatFields {
    /// The gains, with the missing ones from `base`.
    pub fn over(self, base: MfatGains) -> MfatGains {
        MfatGains {
            k: self.k.unwrap_or(base.k),
            lambda: self.lambda.unwrap_or(base.lambda),
            lambda1: self.lambda1.unwrap_or(base.lambda1),
            lambda2: self.lambda2.unwrap_or(base.lambda2),
            beta: self.beta.unwrap_or(base.beta),
            big_lambda: self.big_lambda.unwrap_or(base.big_lambda),
            switching: self.switching.unwrap_or(base.switching),
            phi: self.phi.unwrap_or(base.phi),
            surface: self.surface.unwrap_or(base.surface),
        }
    }
}

/// SMFAT gains in a scenario (defaults of docs/papers/004.md §4.1).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct SmfatGains(pub MfatGains);

/// OMFAT gains in a scenario (defaults of docs/papers/004.md §4.2).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct OmfatGains(pub MfatGains);

impl<'de> Deserialize<'de> for SmfatGains {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(SmfatGains(MfatFields::deserialize(d)?.over(MfatGains::smfat())))
    }
}

impl<'de> Deserialize<'de> for OmfatGains {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(OmfatGains(MfatFields::deserialize(d)?.over(MfatGains::omfat())))
    }
}

fn k_default() -> PerJoint {
    PerJoint::Paper(vec![30.0, 80.0, 30.0])
}

impl MfatGains {
    /// SMFAT defaults (§4.1): Λ = 10, sat with Φ = 1.
    pub fn smfat() -> Self {
        MfatGains {
            k: k_default(),
            lambda: 2.0,
            lambda1: 5.2,
            lambda2: 3.5,
            beta: 0.5,
            big_lambda: 10.0,
            switching: Switching::Sat,
            phi: 1.0,
            surface: SurfaceForm::Recommended,
        }
    }

    /// OMFAT defaults (§4.2): Λ = 0.1, linear.
    pub fn omfat() -> Self {
        MfatGains { big_lambda: 0.1, switching: Switching::Linear, ..Self::smfat() }
    }

    /// Checks ranges: λ > 0, λK − ½I > 0 (Theorem 3), Λ > 0, Φ > 0, β ∈ (0, 1).
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        use plant::FieldError as E;
        if !(self.lambda > 0.0 && self.lambda.is_finite()) {
            return Err(E::new("controller.lambda", "must be > 0"));
        }
        let lam = self.lambda;
        self.k.check("controller.k", dof, |k| lam * k - 0.5 > 0.0, "Theorem 3 needs λK − ½I > 0")?;
        if !(self.big_lambda > 0.0 && self.phi > 0.0 && self.lambda1 >= 0.0 && self.lambda2 >= 0.0) {
            return Err(E::new("controller.big_lambda", "big_lambda and phi must be > 0, lambda1 and lambda2 ≥ 0"));
        }
        if !(self.beta > 0.0 && self.beta < 1.0) {
            return Err(E::new("controller.beta", format!("{} is outside (0, 1)", self.beta)));
        }
        Ok(())
    }
}

/// The robust term of one joint.
#[inline]
pub fn switch(kind: Switching, x: f64, phi: f64) -> f64 {
    match kind {
        Switching::Sign => sign(x),
        Switching::Sat => (x / phi).clamp(-1.0, 1.0),
        Switching::Linear => x,
    }
}

/// The law (SMFAT or OMFAT by its gains).
pub struct Mfat<const N: usize> {
    g: MfatGains,
    k: Vector<N>,
    sv: Dintsm<N>,
    m: Matrix<N>,
    c: Matrix<N>,
    gv: Vector<N>,
    f: Vector<N>,
    dt: f64,
}

impl<const N: usize> Mfat<N> {
    /// The law with control period `dt`; M̂(0) = Ĉ(0) = I, Ĝ(0) = F̂(0) = 1.
    pub fn new(g: &MfatGains, dt: f64) -> Self {
        let sg = DintsmGains { lambda: g.lambda, lambda1: g.lambda1, lambda2: g.lambda2, beta: g.beta };
        Mfat {
            g: g.clone(),
            k: g.k.vec(),
            sv: Dintsm::new(sg, g.surface),
            m: Matrix::identity(),
            c: Matrix::identity(),
            gv: Vector::repeat(1.0),
            f: Vector::repeat(1.0),
            dt,
        }
    }
}

const AUX: [&str; 4] = ["m_hat_norm", "c_hat_norm", "g_hat_norm", "f_hat_norm"];

impl<const N: usize> Law<N> for Mfat<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let e = q - r.q;
        let ed = qd - r.qd;
        let x = self.sv.terms(&e, &ed, qd, r);
        let lam = self.g.lambda;
        let robust = Vector::<N>::from_fn(|i, _| self.k[i] * switch(self.g.switching, x.eta[i], self.g.phi));
        let tau = -robust + self.gv + self.f + (self.m * x.zeta + self.c * x.alpha) / lam;
        let pi = 1.0 / (1.0 + t * t);
        let rate = self.dt / self.g.big_lambda;
        self.m -= (x.eta * x.zeta.transpose() + self.m * pi) * rate;
        self.c -= (x.eta * x.alpha.transpose() + self.c * pi) * rate;
        self.gv -= (x.eta * lam + self.gv * pi) * rate;
        self.f -= (x.eta * lam + self.f * pi) * rate;
        self.sv.advance(&e, &ed, self.dt);
        let aux = {
            let mut a = [0.0; bus::AUX];
            a[0] = self.m.norm();
            a[1] = self.c.norm();
            a[2] = self.gv.norm();
            a[3] = self.f.norm();
            a
        };
        Output { tau, s: x.eta, aux }
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &AUX
    }
}

#[cfg(feature = "schema")]
/// The schema of [`MfatFields`] with each key's default from `base`.
fn mfat_schema(generator: &mut schemars::SchemaGenerator, base: MfatGains, what: &str) -> schemars::Schema {
    let mut schema = <MfatFields as schemars::JsonSchema>::json_schema(generator);
    if let (Some(props), Ok(serde_json::Value::Object(defaults))) =
        (schema.get_mut("properties").and_then(|p| p.as_object_mut()), serde_json::to_value(&base))
    {
        for (k, v) in defaults {
            if let Some(serde_json::Value::Object(p)) = props.get_mut(&k) {
                p.insert("default".into(), v);
            }
        }
    }
    schema.insert("description".into(), format!("{what} gains; every key optional (defaults of docs/papers/004.md).").into());
    schema
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for SmfatGains {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SmfatGains".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        mfat_schema(generator, MfatGains::smfat(), "SMFAT")
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for OmfatGains {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "OmfatGains".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        mfat_schema(generator, MfatGains::omfat(), "OMFAT")
    }
}
