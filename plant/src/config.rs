//! Scenario-facing descriptions of the robot and its uncertainty, and the
//! builders that turn them into models for the plant and for a controller's
//! nominal model.

use serde::{Deserialize, Serialize};

use crate::Dynamics;
use crate::chain::{ChainError, ChainSpec, SerialChain};
use crate::dynamics::Scaled;
use crate::friction::FrictionSpec;
use crate::models::elbow3::{Elbow3, Elbow3Params};
use crate::models::exo3::{Exo3, Exo3Params};
use crate::models::planar2::{Planar2, Planar2Params};
use crate::models::puma560::{Puma560, Puma560Variant};
use crate::models::srs4;
use crate::urdf::{ChainReport, UrdfChain, UrdfError, UrdfSpec};

/// The named models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// A URDF file in `robot.urdf` (the default when `robot.urdf` is given).
    Urdf,
}

impl ModelName {
    /// True when `[robot]` key `key` (`planar2`, `elbow3`, `exo3`,
    /// `variant`, `chain`, `urdf`, `form`) applies to this model; the
    /// others are refused. `model` and keys of every model are true.
    pub fn takes(self, key: &str) -> bool {
        use ModelName::*;
        match key {
            "planar2" => self == Planar2,
            "elbow3" => self == Elbow3,
            "exo3" => self == Exo3,
            "variant" => self == Puma560,
            "chain" => matches!(self, Chain | Srs4 | Puma560),
            "urdf" => self == Urdf,
            "form" => self != Urdf,
            _ => true,
        }
    }
}

fn urdf_model() -> ModelName {
    ModelName::Urdf
}

/// Closed form or generic chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Form {
    /// The model's closed form where it has one, else the chain.
    #[default]
    Closed,
    /// The generic serial chain from the model's DH table.
    Chain,
}

impl Form {
    /// The default, [`Form::Closed`].
    pub fn is_closed(&self) -> bool {
        *self == Form::Closed
    }
}

/// `[robot]`: which robot, in which form, with which parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Named model; may be left out when `robot.urdf` is given (it is
    /// then `urdf`).
    #[serde(default = "urdf_model")]
    #[cfg_attr(feature = "schema", schemars(extend("x-default-text" = "**required** without `robot.urdf`")))]
    pub model: ModelName,
    /// Closed form or chain (a URDF robot has one form, RNEA/CRBA). The
    /// resolved scenario writes it only when `chain`.
    #[serde(default, skip_serializing_if = "Form::is_closed")]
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
    /// A robot from a URDF file: `urdf = "path"` or a `[robot.urdf]` table
    /// (`path`, `base_link`, `tip_link`, `locked`, `gravity`, `armature`,
    /// `joint_dynamics`); `--set robot.urdf.KEY=…` works on either form. A
    /// relative path is resolved against the scenario file's directory
    /// when the scenario is loaded.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "urdf_path_or_table")]
    pub urdf: Option<UrdfSpec>,
}

/// `urdf = "path"` is short for `[robot.urdf] path = "path"`.
fn urdf_path_or_table<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<UrdfSpec>, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = UrdfSpec;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a URDF file path or a table with `path`")
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<UrdfSpec, E> {
            Ok(UrdfSpec { path: v.into(), ..Default::default() })
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<UrdfSpec, A::Error> {
            UrdfSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(V).map(Some)
}

/// The scenario field a URDF error belongs to: the chain settings by name,
/// everything about the file's content `robot.urdf`. The message starts
/// with the file.
fn urdf_err(spec: &UrdfSpec, e: UrdfError) -> RobotError {
    let key = match &e {
        UrdfError::UnknownLink { role, .. } => role,
        UrdfError::SeveralRoots(_) => "base_link",
        UrdfError::NotBelow { .. } | UrdfError::SeveralLeaves { .. } | UrdfError::NoMovingJoint { .. } => "tip_link",
        UrdfError::UnknownJoint { .. } | UrdfError::CannotLock { .. } => "locked",
        UrdfError::NotInChain(_) => "armature",
        UrdfError::Changed { .. } => "sha256",
        UrdfError::BadValue { what, .. } => ["locked", "armature", "gravity"].into_iter().find(|k| what.starts_with(k)).unwrap_or(""),
        _ => "",
    };
    let path = if key.is_empty() { "robot.urdf".to_string() } else { format!("robot.urdf.{key}") };
    let msg = match e {
        UrdfError::Io { .. } | UrdfError::Changed { .. } => e.to_string(),
        _ => format!("{}: {e}", spec.path.display()),
    };
    field(&path, msg)
}

/// `M` positive definite at the probe state for a chain of `dof` joints
/// (the model's own check, run at the chain's joint count).
fn check_urdf(spec: &UrdfSpec, chain: &UrdfChain) -> Result<(), UrdfError> {
    match chain.dof() {
        1 => spec.dynamics::<1>(chain).map(drop),
        2 => spec.dynamics::<2>(chain).map(drop),
        3 => spec.dynamics::<3>(chain).map(drop),
        4 => spec.dynamics::<4>(chain).map(drop),
        5 => spec.dynamics::<5>(chain).map(drop),
        6 => spec.dynamics::<6>(chain).map(drop),
        7 => spec.dynamics::<7>(chain).map(drop),
        _ => Ok(()),
    }
}

/// A change of one link's mass at an instant (docs/papers/002.md's payload test).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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

fn missing_model() -> RobotError {
    field("robot.model", "missing: name a model (planar2, elbow3, puma560, srs4, exo3, chain) or give robot.urdf")
}

impl RobotSpec {
    /// A named model with defaults.
    pub fn named(model: ModelName) -> Self {
        RobotSpec { model, form: Form::Closed, variant: None, planar2: None, elbow3: None, exo3: None, chain: None, urdf: None }
    }

    /// A robot from a URDF.
    pub fn from_urdf(urdf: UrdfSpec) -> Self {
        RobotSpec { urdf: Some(urdf), ..RobotSpec::named(ModelName::Urdf) }
    }

    /// The URDF chain of a `urdf` robot (read from the file), `None` for
    /// the other models.
    pub fn urdf_chain(&self) -> Result<Option<UrdfChain>, RobotError> {
        match (self.model, &self.urdf) {
            (ModelName::Urdf, Some(u)) => u.chain().map(Some).map_err(|e| urdf_err(u, e)),
            (ModelName::Urdf, None) => Err(missing_model()),
            _ => Ok(None),
        }
    }

    /// Reads a `urdf` robot's file once ([`UrdfSpec::read`]): later chains
    /// come from that text, and [`UrdfSpec::sha256`] records it (a hash
    /// given and not matched is refused, naming `robot.urdf.sha256`).
    pub fn read_urdf(&mut self) -> Result<(), RobotError> {
        match (self.model, &mut self.urdf) {
            (ModelName::Urdf, Some(u)) => u.read().map_err(|e| urdf_err(u, e)),
            _ => Ok(()),
        }
    }

    /// Resolves a relative URDF path against `dir` (the scenario file's
    /// directory) and makes it absolute, so that the resolved scenario
    /// works from anywhere.
    pub fn resolve_paths(&mut self, dir: &std::path::Path) {
        if let Some(u) = &mut self.urdf {
            u.path = absolute_in(dir, &u.path);
        }
    }

    /// For a URDF robot, fills each key of `friction` (the scenario's
    /// `[friction]`) that the scenario left empty with the joints'
    /// `<dynamics>` ([`UrdfSpec::friction`]: `viscous` from `damping`,
    /// `coulomb` from `friction`); a key given in the scenario replaces
    /// the URDF's. Returns what the chain became and what was applied;
    /// `None` for the other models.
    pub fn apply_joint_dynamics(&self, friction: &mut FrictionSpec) -> Result<Option<ChainReport>, RobotError> {
        let (Some(u), Some(chain)) = (&self.urdf, self.urdf_chain()?) else { return Ok(None) };
        let applied = match u.friction(&chain) {
            None if !u.joint_dynamics => "none: <dynamics> ignored (robot.urdf.joint_dynamics = false)".to_string(),
            None => "none: no moving joint has a non-zero <dynamics damping friction>".to_string(),
            Some(urdf) => {
                let mut said = Vec::new();
                for (key, tag, ours, theirs) in [
                    ("viscous", "damping", &mut friction.viscous, urdf.viscous),
                    ("coulomb", "friction", &mut friction.coulomb, urdf.coulomb),
                ] {
                    if theirs.values().iter().all(|v| *v == 0.0) {
                        continue;
                    }
                    if ours.is_empty() || ours.expand(chain.dof()) == theirs.values() {
                        said.push(format!("friction.{key} = <dynamics {tag}> {:?}", theirs.values()));
                        *ours = theirs;
                    } else {
                        said.push(format!("friction.{key} of the scenario replaces <dynamics {tag}> {:?}", theirs.values()));
                    }
                }
                said.join("; ")
            }
        };
        Ok(Some(ChainReport::new(&u.path.display().to_string(), &chain, applied)))
    }

    /// Symmetric torque limits from the URDF's `<limit effort>` (N·m or
    /// N; infinite where a joint has none), `None` for the other models.
    pub fn effort_limits(&self) -> Result<Option<Vec<f64>>, RobotError> {
        Ok(self.urdf_chain()?.map(|c| c.limits().iter().map(|l| l.effort.unwrap_or(f64::INFINITY)).collect()))
    }

    /// Position limits `[lower, upper]` from the URDF's `<limit lower upper>`
    /// (±∞ where a joint has none, e.g. a continuous joint), `None` for the
    /// other models.
    pub fn position_limits(&self) -> Result<Option<Vec<[f64; 2]>>, RobotError> {
        let all = [f64::NEG_INFINITY, f64::INFINITY];
        Ok(self.urdf_chain()?.map(|c| c.limits().iter().map(|l| l.position.map_or(all, |(lo, hi)| [lo, hi])).collect()))
    }

    /// Symmetric velocity limits from the URDF's `<limit velocity>` (rad/s
    /// or m/s; infinite where a joint has none), `None` for the other models.
    pub fn velocity_limits(&self) -> Result<Option<Vec<f64>>, RobotError> {
        Ok(self.urdf_chain()?.map(|c| c.limits().iter().map(|l| l.velocity.unwrap_or(f64::INFINITY)).collect()))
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
            ModelName::Urdf => self.urdf_chain()?.map_or(0, |c| c.dof()),
        })
    }

    /// Checks that override tables match the model.
    pub fn validate(&self) -> Result<(), RobotError> {
        let wrong = |name: &str, given: bool| {
            if given && !self.model.takes(name) {
                Err(field(&format!("robot.{name}"), format!("given, but robot.model is {:?}", self.model)))
            } else {
                Ok(())
            }
        };
        if let Some(c) = &self.chain {
            c.check_physical()?;
        }
        wrong("planar2", self.planar2.is_some())?;
        wrong("elbow3", self.elbow3.is_some())?;
        wrong("exo3", self.exo3.is_some())?;
        wrong("variant", self.variant.is_some())?;
        wrong("chain", self.chain.is_some())?;
        wrong("urdf", self.urdf.is_some())?;
        if self.model == ModelName::Urdf && self.form != Form::Closed {
            return Err(field("robot.form", "a URDF robot has one form (RNEA/CRBA); leave robot.form out"));
        }
        let dof = self.dof()?;
        if !(1..=bus::MAX_DOF).contains(&dof) {
            let key = if self.model == ModelName::Urdf { "robot.urdf" } else { "robot" };
            return Err(field(key, format!("{dof} active joints; 1 to {} are supported", bus::MAX_DOF)));
        }
        if let (Some(u), Some(c)) = (&self.urdf, self.urdf_chain()?) {
            check_urdf(u, &c).map_err(|e| urdf_err(u, e))?;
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
            ModelName::Urdf => unreachable!("a URDF robot has no DH table; its models come from build and build_urdf"),
        }
    }

    /// The URDF model with every moving body's mass and inertia scaled by
    /// `k` and then the masses of `payload` (link `i` = the body moved by
    /// joint `i`, 1-based) set; armature unscaled.
    pub fn build_urdf<const N: usize>(&self, k: f64, payload: &[(usize, f64)]) -> Result<Box<dyn Dynamics<N>>, RobotError> {
        let (Some(u), Some(mut chain)) = (&self.urdf, self.urdf_chain()?) else {
            return Err(field("robot.urdf", format!("robot.model is {:?}, not urdf", self.model)));
        };
        for j in &mut chain.joints {
            j.body.mass *= k;
            j.body.inertia *= k;
        }
        for &(link, mass) in payload {
            let n = chain.dof();
            let j = chain.joints.get_mut(link.wrapping_sub(1)).ok_or_else(|| {
                field("uncertainty.payload.link", format!("link {link} does not exist (the chain has {n} moving bodies)"))
            })?;
            j.body.mass = mass;
        }
        if chain.dof() != N {
            return Err(field("robot", format!("model has {} joints, engine built for {N}", chain.dof())));
        }
        Ok(Box::new(u.dynamics::<N>(&chain).map_err(|e| urdf_err(u, e))?))
    }

    /// The same robot with link `link` (1-based) of mass `mass`.
    pub fn with_link_mass(&self, link: usize, mass: f64) -> Result<RobotSpec, RobotError> {
        if self.model == ModelName::Urdf {
            return Err(field("uncertainty.payload", "a URDF robot's payload goes through build_urdf"));
        }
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
                r = self.with_chain(c);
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
        if self.model == ModelName::Urdf {
            return self.build_urdf::<N>(1.0, &[]);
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
        if self.model == ModelName::Urdf {
            return self.build_urdf::<N>(k, &[]);
        }
        self.with_chain(self.chain_spec().scale_links(k)).build()
    }

    /// The same robot computed by the generic chain from table `c`. The
    /// models whose `[robot]` cannot carry a table (planar2, elbow3, exo3)
    /// become `model = "chain"`.
    fn with_chain(&self, c: ChainSpec) -> RobotSpec {
        match self.model {
            ModelName::Chain | ModelName::Srs4 | ModelName::Puma560 => {
                let form = if self.model == ModelName::Chain { self.form } else { Form::Chain };
                RobotSpec { chain: Some(c), form, ..self.clone() }
            }
            _ => RobotSpec { chain: Some(c), ..RobotSpec::named(ModelName::Chain) },
        }
    }
}

/// `path` resolved against `dir` (unchanged when absolute), made absolute:
/// canonical when it exists.
pub fn absolute_in(dir: &std::path::Path, path: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join(path);
    std::fs::canonicalize(&p).or_else(|_| std::path::absolute(&p)).unwrap_or(p)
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
            if robot.model == ModelName::Urdf {
                let n = robot.dof()?;
                if !(1..=n).contains(&p.link) {
                    return Err(field(
                        "uncertainty.payload.link",
                        format!("link {} does not exist (the chain has {n} moving bodies)", p.link),
                    ));
                }
            } else {
                robot.with_link_mass(p.link, p.mass)?;
            }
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
        if robot.model == ModelName::Urdf {
            let mut masses = Vec::new();
            for p in &sorted {
                masses.push((p.link, p.mass));
                switches
                    .push(crate::plant::ModelSwitch { at: bus::from_secs(p.at), model: self.scale(robot.build_urdf::<N>(1.0, &masses)?) });
            }
            return Ok((base, switches));
        }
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
