//! Robots from URDF: serial chains read with urdf-rs, modelled by RNEA and
//! CRBA, and checked against Pinocchio (`plant/tests/urdf.rs`).
//!
//! A [`UrdfSpec`] names the file, the chain (`base_link`, `tip_link`), the
//! locked joints, gravity and armature; [`UrdfSpec::chain`] reads and
//! selects the chain ([`UrdfChain`], with the joint limits), and
//! [`UrdfSpec::build`] makes the [`Dynamics`] model:
//!
//! ```no_run
//! use plant::urdf::UrdfSpec;
//! let spec = UrdfSpec {
//!     path: "robots/panda/panda.urdf".into(),
//!     tip_link: Some("panda_hand".into()),
//!     locked: [("panda_finger_joint1".into(), 0.02), ("panda_finger_joint2".into(), 0.02)].into(),
//!     ..Default::default()
//! };
//! let chain = spec.chain()?; // 7 moving joints, the limits in chain.limits()
//! let model: Box<dyn plant::Dynamics<7>> = spec.build::<7>()?;
//! # Ok::<(), plant::urdf::UrdfError>(())
//! ```
//!
//! Supported: revolute, continuous, prismatic and fixed joints; joint
//! origins as full `xyz`/`rpy` transforms; arbitrary (normalised) axes; link
//! inertia with its own `<origin xyz rpy>`; links without `<inertial>`
//! (massless). Fixed and locked joints merge their child's mass properties
//! into the parent body. Each moving joint's `<dynamics damping friction>`
//! becomes the plant's viscous and Coulomb friction ([`UrdfSpec::friction`];
//! off with [`UrdfSpec::joint_dynamics`]). Refused, naming the joint: `mimic` joints that
//! move, and floating, planar and spherical joints in the chain. URDF
//! carries no rotor inertia; give it as [`UrdfSpec::armature`].
//!
//! Physical checks: every moving link's mass is ≥ 0 and its inertia
//! positive semi-definite within the triangle inequality
//! ([`inertia::check`]), and `M` is positive definite at a probe state
//! ([`UrdfDynamics::new`]).

pub mod chain;
pub mod dynamics;
pub mod error;
pub mod inertia;
pub mod joint;
pub mod read;
pub mod report;
pub mod transform;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub use chain::{ChainJoint, UrdfChain};
pub use dynamics::{DEFAULT_GRAVITY, UrdfDynamics};
pub use error::UrdfError;
pub use inertia::BodyInertia;
pub use joint::{JointKind, JointLimits};
pub use report::ChainReport;
pub use transform::Transform;

use crate::friction::FrictionSpec;
use crate::{Dynamics, PerJoint};

/// A robot from a URDF file: which chain, which joints locked, gravity,
/// armature and whether the joints' `<dynamics>` are applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    /// The URDF file.
    pub path: PathBuf,
    /// The chain's base; default: the tree's root link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// The chain's tip; default: the end of the only moving chain below the
    /// base (an error lists the leaves when it branches).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// Joints held at a position (rad or m), by name: they have no state and
    /// their child links join the parent's body.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub locked: BTreeMap<String, f64>,
    /// Gravity acceleration in the base link's frame (m/s²); default
    /// [`DEFAULT_GRAVITY`], −9.81 along its `z` axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<[f64; 3]>,
    /// Reflected rotor inertia added to the diagonal of `M`, by moving joint
    /// name (kg·m² or kg); URDF has no such element.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub armature: BTreeMap<String, f64>,
    /// Apply each moving joint's `<dynamics damping friction>` as the true
    /// plant's viscous (N·m·s/rad or N·s/m) and Coulomb (N·m or N) joint
    /// friction, default true; false ignores them. A `[friction]` key given
    /// in the scenario replaces the URDF's values of that key on every
    /// joint: `viscous` replaces `damping`, `coulomb` replaces `friction`
    /// (`friction.tanh_width` smooths the Coulomb part as for any joint).
    #[serde(default = "yes")]
    pub joint_dynamics: bool,
    /// SHA-256 of the file's content (64 hex digits). `cosim run` records
    /// the file it read in the run's resolved config.toml; when given, a
    /// file whose content has another hash is refused (it changed since).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
    /// The file's text as [`Self::read`] read it (not part of the scenario).
    #[serde(skip)]
    pub text: Option<Arc<str>>,
}

fn yes() -> bool {
    true
}

impl Default for UrdfSpec {
    fn default() -> Self {
        UrdfSpec {
            path: PathBuf::new(),
            base_link: None,
            tip_link: None,
            locked: BTreeMap::new(),
            gravity: None,
            armature: BTreeMap::new(),
            joint_dynamics: true,
            sha256: None,
            text: None,
        }
    }
}

impl UrdfSpec {
    /// Reads [`Self::path`] once ([`read::read_text`]: a regular file of at
    /// most [`read::MAX_URDF_BYTES`]), keeps its text for [`Self::chain`]
    /// and records its SHA-256 in [`Self::sha256`]; refuses a file whose
    /// hash is not the [`Self::sha256`] given ([`UrdfError::Changed`]).
    pub fn read(&mut self) -> Result<(), UrdfError> {
        let text = self.verified_text()?;
        self.sha256 = Some(read::sha256_hex(&text));
        self.text = Some(text.into());
        Ok(())
    }

    /// The file's text: the one [`Self::read`] kept, else read now (and
    /// checked against [`Self::sha256`] when given).
    fn source(&self) -> Result<Arc<str>, UrdfError> {
        match &self.text {
            Some(t) => Ok(t.clone()),
            None => Ok(self.verified_text()?.into()),
        }
    }

    fn verified_text(&self) -> Result<String, UrdfError> {
        let text = read::read_text(&self.path)?;
        if let Some(want) = &self.sha256 {
            let found = read::sha256_hex(&text);
            if !found.eq_ignore_ascii_case(want.trim()) {
                return Err(UrdfError::Changed { path: self.path.display().to_string(), expected: want.clone(), found });
            }
        }
        Ok(text)
    }

    /// Reads [`Self::path`] (or the text [`Self::read`] kept) and selects the chain.
    pub fn chain(&self) -> Result<UrdfChain, UrdfError> {
        self.select(&read::read_str(&self.source()?)?)
    }

    /// Selects the chain from the URDF text `xml` ([`Self::path`] unused).
    pub fn parse(&self, xml: &str) -> Result<UrdfChain, UrdfError> {
        self.select(&read::read_str(xml)?)
    }

    fn select(&self, robot: &urdf_rs::Robot) -> Result<UrdfChain, UrdfError> {
        chain::select(robot, self.base_link.as_deref(), self.tip_link.as_deref(), &self.locked)
    }

    /// The model of `chain` (selected by this spec) with this spec's gravity
    /// and armature.
    pub fn dynamics<const N: usize>(&self, chain: &UrdfChain) -> Result<UrdfDynamics<N>, UrdfError> {
        let mut armature = [0.0; N];
        for (name, &a) in &self.armature {
            let i = chain.index_of(name).ok_or_else(|| UrdfError::NotInChain(name.clone()))?;
            if i < N {
                armature[i] = a;
            }
        }
        UrdfDynamics::new(chain, self.gravity.unwrap_or(DEFAULT_GRAVITY), armature)
    }

    /// The joint friction of `chain` from its `<dynamics>`: viscous from
    /// `damping`, Coulomb (`sign(q̇)`) from `friction`, per moving joint;
    /// `None` when [`Self::joint_dynamics`] is off or every value is 0.
    pub fn friction(&self, chain: &UrdfChain) -> Option<FrictionSpec> {
        let (damping, friction): (Vec<f64>, Vec<f64>) = chain.joints.iter().map(|j| (j.damping, j.friction)).unzip();
        let any = damping.iter().chain(&friction).any(|v| *v != 0.0);
        (self.joint_dynamics && any).then_some(FrictionSpec {
            viscous: PerJoint::Each(damping),
            coulomb: PerJoint::Each(friction),
            tanh_width: 0.0,
        })
    }

    /// Reads the file and builds the model with `N` moving joints.
    pub fn build<const N: usize>(&self) -> Result<Box<dyn Dynamics<N>>, UrdfError> {
        Ok(Box::new(self.dynamics::<N>(&self.chain()?)?))
    }
}
