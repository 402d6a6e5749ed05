//! Gaussian radial-basis-function features `Ψ_l(x) = exp(−‖x − c_l‖² / w_l²)`
//! with fixed-size storage. The weights and their update laws live in the
//! laws that use them (docs/papers/000.md Eq. 25–30, docs/papers/001.md Eq. 6 and 13).

use plant::FieldError;
use serde::{Deserialize, Serialize};

/// Largest input dimension.
pub const MAX_IN: usize = 2 * bus::MAX_DOF;
/// Largest node count (the specs use 5 and 7; 64 leaves room for a
/// layout study; storage is fixed, the work is over the nodes given).
pub const MAX_NODES: usize = 64;

/// `[controller.rbf]`: node layout of a Gaussian network.
///
/// In a scenario every key is optional: the missing ones keep the law's
/// defaults ([`RbfFields::over`]; each law deserializes its `rbf` table with
/// its own defaults, e.g. [`crate::fnn_ppcm::FnnPpcmGains::default`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RbfSpec {
    /// Node centre values: node `l` has centre `scale · centres[l]` in every
    /// input dimension (the "grid" of docs/papers/000.md and docs/papers/001.md).
    pub centres: Vec<f64>,
    /// Factor on the centre values.
    pub scale: f64,
    /// Width `w` in `exp(−‖x − c‖²/w²)`.
    pub width: f64,
    /// Weight update gain.
    pub gain: f64,
    /// σ-modification (leakage) rate on the weights; 0 = off.
    pub leakage: f64,
}

/// The scenario form of [`RbfSpec`]: every key optional.
#[derive(Clone, Debug, Default, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RbfFields {
    /// Node centre values: node `l` has centre `scale · centres[l]` in every input dimension.
    centres: Option<Vec<f64>>,
    /// Factor on the centre values.
    scale: Option<f64>,
    /// Width `w` in `exp(−‖x − c‖²/w²)`.
    width: Option<f64>,
    /// Weight update gain.
    gain: Option<f64>,
    /// σ-modification (leakage) rate on the weights; 0 = off.
    leakage: Option<f64>,
}

impl RbfFields {
    /// The spec, with the missing keys from `base`.
    pub fn over(self, base: RbfSpec) -> RbfSpec {
        RbfSpec {
            centres: self.centres.unwrap_or(base.centres),
            scale: self.scale.unwrap_or(base.scale),
            width: self.width.unwrap_or(base.width),
            gain: self.gain.unwrap_or(base.gain),
            leakage: self.leakage.unwrap_or(base.leakage),
        }
    }
}

/// Deserializes a partial `rbf` table over `base()` (for
/// `#[serde(deserialize_with)]` through a law's own wrapper function).
pub fn deserialize_over<'de, D: serde::Deserializer<'de>>(d: D, base: impl FnOnce() -> RbfSpec) -> Result<RbfSpec, D::Error> {
    Ok(RbfFields::deserialize(d)?.over(base()))
}

impl RbfSpec {
    /// Checks ranges; `field` prefixes the messages.
    pub fn validate(&self, field: &str) -> Result<(), FieldError> {
        if self.centres.is_empty() || self.centres.len() > MAX_NODES {
            return Err(FieldError::new(format!("{field}.centres"), format!("needs 1 to {MAX_NODES} nodes")));
        }
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(FieldError::new(format!("{field}.width"), "must be > 0"));
        }
        if !(self.gain.is_finite() && self.gain >= 0.0 && self.leakage.is_finite() && self.leakage >= 0.0) {
            return Err(FieldError::new(format!("{field}.gain"), "gain and leakage must be ≥ 0"));
        }
        if !self.centres.iter().chain([&self.scale]).all(|v| v.is_finite()) {
            return Err(FieldError::new(format!("{field}.centres"), "must be finite"));
        }
        Ok(())
    }
}

/// The feature map of a network.
#[derive(Clone, Copy, Debug)]
pub struct Rbf {
    centre: [f64; MAX_NODES],
    inv_w2: f64,
    nodes: usize,
}

impl Rbf {
    /// The features of a spec.
    pub fn new(spec: &RbfSpec) -> Self {
        let mut centre = [0.0; MAX_NODES];
        for (c, v) in centre.iter_mut().zip(&spec.centres) {
            *c = v * spec.scale;
        }
        Rbf { centre, inv_w2: 1.0 / (spec.width * spec.width), nodes: spec.centres.len() }
    }

    /// Node count.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// The output `wᵀΨ(x)`, then the update `w ← w + rate·Ψ(x) − leak·w`
    /// (forward Euler of `ẇ = γ Ψ s − σ w` with `rate = dt γ s`, `leak = dt σ`).
    #[inline]
    pub fn estimate_and_adapt(&self, x: &[f64], w: &mut [f64; MAX_NODES], rate: f64, leak: f64) -> f64 {
        let mut psi = [0.0; MAX_NODES];
        self.features(x, &mut psi);
        let out = (0..self.nodes).map(|l| w[l] * psi[l]).sum();
        for l in 0..self.nodes {
            w[l] += rate * psi[l] - leak * w[l];
        }
        out
    }

    /// Writes `Ψ(x)` into `out[..nodes]`.
    #[inline]
    pub fn features(&self, x: &[f64], out: &mut [f64; MAX_NODES]) {
        for l in 0..self.nodes {
            let c = self.centre[l];
            let d2: f64 = x.iter().map(|xi| (xi - c) * (xi - c)).sum();
            out[l] = (-d2 * self.inv_w2).exp();
        }
    }
}
