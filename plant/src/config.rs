//! Scenario-facing descriptions of the robot and its uncertainty, and the
//! builders that turn them into models for the plant and for a controller's
//! nominal model.

use serde::{Deserialize, Serialize};

use crate::Dynamics;
use crate::chain::{ChainError, ChainSpec, SerialChain};
use crate::dynamics::Scaled;
use crate::models::elbow3::{Elbow3, Elbow3Params};
use crate::models::exo3::{Exo3, Exo3Params};
use crate::models::planar2::{Planar2, Planar2Params};
use crate::models::puma560::{Puma560, Puma560Variant};
use crate::models::srs4;

/// The named models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ModelName {
    /// 2-link vertical planar arm (docs/papers/002.md).
    Planar2,
    /// 3-DOF elbow arm (docs/papers/000.md).
    Elbow3,
    /// PUMA560, first three joints (docs/papers/003.md).
    Puma560,
    /// 4-DOF SRS surrogate (docs/papers/001.md).
    Srs4,
    /// 3-DOF exoskeleton surrogate (docs/papers/004.md).
    Exo3,
    /// A user table in `[robot.chain]`.
    Chain,
}

/// Closed form or generic chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    /// The model's closed form where it has one, else the chain.
    #[default]
    Closed,
    /// The generic serial chain from the model's DH table.
    Chain,
}

/// `[robot]`: which robot, in which form, with which parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Named model.
    pub model: ModelName,
    /// Closed form or chain.
    #[serde(default)]
    pub form: Form,
    /// PUMA560 parameter set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Puma560Variant>,
    /// Parameter overrides of `planar2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planar2: Option<Planar2Params>,
    /// Parameter overrides of `elbow3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow3: Option<Elbow3Params>,
    /// Parameter overrides of `exo3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exo3: Option<Exo3Params>,
    /// A full DH table: required for `model = "chain"`, replaces the table
    /// of `srs4` or `puma560` when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainSpec>,
}

/// A change of one link's mass at an instant (docs/papers/002.md's payload test).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    /// Instant of the change (s).
    pub at: f64,
    /// Link number, 1-based.
    pub link: usize,
    /// New mass (kg).
    pub mass: f64,
}

/// `[uncertainty]`: how the true plant differs from the controller's model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintySpec {
    /// True `M` = m_scale × model `M` (docs/papers/000.md Table 1: 1.2).
    pub m_scale: f64,
    /// True `C q̇` = c_scale × model.
    pub c_scale: f64,
    /// True `G` = g_scale × model.
    pub g_scale: f64,
    /// The controller's nominal model has link masses and inertias scaled
    /// by this factor, armature exact (docs/papers/001.md M0: 0.85).
    pub nominal_link_scale: f64,
    /// Payload changes of the true plant (the controller is not told).
    pub payload: Vec<PayloadChange>,
}

impl Default for UncertaintySpec {
    fn default() -> Self {
        UncertaintySpec { m_scale: 1.0, c_scale: 1.0, g_scale: 1.0, nominal_link_scale: 1.0, payload: Vec::new() }
    }
}

/// Why a robot could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The chain table is wrong.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// Anything else, with the offending field.
    #[error(transparent)]
    Field(#[from] crate::FieldError),
}

fn field(field: &str, msg: impl Into<String>) -> RobotError {
    RobotError::Field(crate::FieldError::new(field, msg))
}

impl RobotSpec {
    /// A named model with defaults.
    pub fn named(model: ModelName) -> Self {
        RobotSpec { model, form: Form::Closed, variant: None, planar2: None, elbow3: None, exo3: None, chain: None }
    }

    /// Joint count of the robot.
    pub fn dof(&self) -> Result<usize, RobotError> {
        Ok(match self.model {
            ModelName::Planar2 => 2,
            ModelName::Elbow3 | ModelName::Puma560 | ModelName::Exo3 => {
                if let (Some(c), ModelName::Puma560) = (&self.chain, self.model) {
                    c.dof()
                } else {
                    3
                }
            }
            ModelName::Srs4 => self.chain.as_ref().map_or(4, |c| c.dof()),
            ModelName::Chain => {
                self.chain.as_ref().ok_or_else(|| field("robot.chain", "model = \"chain\" needs a [robot.chain] table"))?.dof()
            }
        })
    }

    /// Checks that override tables match the model.
    pub fn validate(&self) -> Result<(), RobotError> {
        let wrong = |name: &str, given: bool, ok: bool| {
            if given && !ok { Err(field(&format!("robot.{name}"), format!("given, but robot.model is {:?}", self.model))) } else { Ok(()) }
        };
        wrong("planar2", self.planar2.is_some(), self.model == ModelName::Planar2)?;
        wrong("elbow3", self.elbow3.is_some(), self.model == ModelName::Elbow3)?;
        wrong("exo3", self.exo3.is_some(), self.model == ModelName::Exo3)?;
        wrong("variant", self.variant.is_some(), self.model == ModelName::Puma560)?;
        wrong("chain", self.chain.is_some(), matches!(self.model, ModelName::Chain | ModelName::Srs4 | ModelName::Puma560))?;
        let dof = self.dof()?;
        if !(1..=bus::MAX_DOF).contains(&dof) {
            return Err(field("robot", format!("{dof} active joints; 1 to {} are supported", bus::MAX_DOF)));
        }
        Ok(())
    }

    /// The robot's DH table (every model has one).
    pub fn chain_spec(&self) -> ChainSpec {
        if let Some(c) = &self.chain {
            return c.clone();
        }
        match self.model {
            ModelName::Planar2 => Planar2::chain(&self.planar2.clone().unwrap_or_default()),
            ModelName::Elbow3 => Elbow3::chain(&self.elbow3.clone().unwrap_or_default()),
            ModelName::Exo3 => Exo3::chain(&self.exo3.clone().unwrap_or_default()),
            ModelName::Puma560 => Puma560::chain(self.variant.unwrap_or_default()),
            ModelName::Srs4 => srs4::chain(),
            ModelName::Chain => unreachable!("validated: chain models carry a table"),
        }
    }

    /// The same robot with link `link` (1-based) of mass `mass`.
    pub fn with_link_mass(&self, link: usize, mass: f64) -> Result<RobotSpec, RobotError> {
        let mut r = self.clone();
        let bad = || field("uncertainty.payload.link", format!("link {link} does not exist"));
        match (self.model, self.form, &self.chain) {
            (ModelName::Planar2, Form::Closed, None) => {
                let p = r.planar2.get_or_insert_with(Default::default);
                match link {
                    1 => p.m1 = mass,
                    2 => p.m2 = mass,
                    _ => return Err(bad()),
                }
            }
            (ModelName::Elbow3, Form::Closed, None) => {
                let p = r.elbow3.get_or_insert_with(Default::default);
                *p.m.get_mut(link.wrapping_sub(1)).ok_or_else(bad)? = mass;
            }
            (ModelName::Exo3, Form::Closed, None) => {
                let p = r.exo3.get_or_insert_with(Default::default);
                match link {
                    2 => p.m2 = mass,
                    3 => p.m3 = mass,
                    _ => return Err(bad()),
                }
            }
            _ => {
                let mut c = self.chain_spec();
                c.link.get_mut(link.wrapping_sub(1)).ok_or_else(bad)?.mass = mass;
                r.chain = Some(c);
                if r.model != ModelName::Chain {
                    r.form = Form::Chain;
                }
            }
        }
        Ok(r)
    }

    /// The model with `N` joints (closed form where one exists and asked for).
    pub fn build<const N: usize>(&self) -> Result<Box<dyn Dynamics<N>>, RobotError> {
        self.validate()?;
        let dof = self.dof()?;
        if dof != N {
            return Err(field("robot", format!("model has {dof} joints, engine built for {N}")));
        }
        let closed = self.form == Form::Closed && self.chain.is_none();
        let boxed: Box<dyn Dynamics<N>> = match (self.model, closed) {
            (ModelName::Planar2, true) => boxed(Planar2 { p: self.planar2.clone().unwrap_or_default() }),
            (ModelName::Elbow3, true) => boxed(Elbow3 { p: self.elbow3.clone().unwrap_or_default() }),
            (ModelName::Exo3, true) => boxed(Exo3 { p: self.exo3.clone().unwrap_or_default() }),
            (ModelName::Puma560, true) => boxed(Puma560::new(self.variant.unwrap_or_default())),
            _ => Box::new(SerialChain::<N>::new(&self.chain_spec())?),
        };
        Ok(boxed)
    }

    /// The model with every link mass and inertia scaled by `k`.
    pub fn build_scaled_links<const N: usize>(&self, k: f64) -> Result<Box<dyn Dynamics<N>>, RobotError> {
        if k == 1.0 {
            return self.build();
        }
        let mut r = self.clone();
        r.chain = Some(self.chain_spec().scale_links(k));
        if r.model != ModelName::Chain {
            r.form = Form::Chain;
        }
        r.build()
    }
}

/// Boxes a model of fixed joint count `M` as a model of the engine's `N`.
fn boxed<const N: usize, const M: usize, T: Dynamics<M> + 'static>(m: T) -> Box<dyn Dynamics<N>> {
    let b: Box<dyn std::any::Any> = Box::new(Box::new(m) as Box<dyn Dynamics<M>>);
    *b.downcast::<Box<dyn Dynamics<N>>>().expect("joint count checked by the caller")
}

impl UncertaintySpec {
    /// Checks ranges.
    pub fn validate(&self, robot: &RobotSpec) -> Result<(), RobotError> {
        for (name, v) in [
            ("m_scale", self.m_scale),
            ("c_scale", self.c_scale),
            ("g_scale", self.g_scale),
            ("nominal_link_scale", self.nominal_link_scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(field(&format!("uncertainty.{name}"), format!("must be a positive number, got {v}")));
            }
        }
        for p in &self.payload {
            if !(p.mass.is_finite() && p.mass >= 0.0) {
                return Err(field("uncertainty.payload.mass", "must be ≥ 0"));
            }
            if !(p.at.is_finite() && p.at >= 0.0) {
                return Err(field("uncertainty.payload.at", "must be ≥ 0"));
            }
            robot.with_link_mass(p.link, p.mass)?;
        }
        Ok(())
    }

    fn scale<const N: usize>(&self, m: Box<dyn Dynamics<N>>) -> Box<dyn Dynamics<N>> {
        if self.m_scale == 1.0 && self.c_scale == 1.0 && self.g_scale == 1.0 {
            m
        } else {
            Box::new(Scaled { inner: m, m: self.m_scale, c: self.c_scale, g: self.g_scale })
        }
    }

    /// The true plant model at t = 0 and its later payload switches.
    pub fn true_model<const N: usize>(
        &self,
        robot: &RobotSpec,
    ) -> Result<(Box<dyn Dynamics<N>>, Vec<crate::plant::ModelSwitch<N>>), RobotError> {
        let base = self.scale(robot.build::<N>()?);
        let mut switches = Vec::new();
        let mut current = robot.clone();
        let mut sorted = self.payload.clone();
        sorted.sort_by(|a, b| a.at.total_cmp(&b.at));
        for p in &sorted {
            current = current.with_link_mass(p.link, p.mass)?;
            switches.push(crate::plant::ModelSwitch { at: bus::from_secs(p.at), model: self.scale(current.build::<N>()?) });
        }
        Ok((base, switches))
    }

    /// The controller's nominal model.
    pub fn nominal_model<const N: usize>(&self, robot: &RobotSpec) -> Result<Box<dyn Dynamics<N>>, RobotError> {
        robot.build_scaled_links::<N>(self.nominal_link_scale)
    }
}
