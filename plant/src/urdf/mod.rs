//! Robots from URDF: serial chains read with urdf-rs, modelled by RNEA and
//! CRBA, and checked against Pinocchio (`plant/tests/urdf.rs`).
//!
//! A [`UrdfSpec`] names the file, the chain (`base_link`, `tip_link`) and
//! the locked joints; [`UrdfSpec::chain`] reads and selects the chain
//! ([`UrdfChain`], with the joint limits):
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
//! # Ok::<(), plant::urdf::UrdfError>(())
//! ```
//!
//! Supported: revolute, continuous, prismatic and fixed joints; joint
//! origins as full `xyz`/`rpy` transforms; arbitrary (normalised) axes; link
//! inertia with its own `<origin xyz rpy>`; links without `<inertial>`
//! (massless). Fixed and locked joints merge their child's mass properties
//! into the parent body. Refused, naming the joint: `mimic` joints that
//! move, and floating, planar and spherical joints in the chain.

pub mod chain;
pub mod error;
pub mod inertia;
pub mod joint;
pub mod read;
pub mod transform;

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use chain::{ChainJoint, UrdfChain};
pub use error::UrdfError;
pub use inertia::BodyInertia;
pub use joint::{JointKind, JointLimits};
pub use transform::Transform;

/// A robot from a URDF file: which chain, which joints locked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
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
}

impl UrdfSpec {
    /// Reads [`Self::path`] and selects the chain.
    pub fn chain(&self) -> Result<UrdfChain, UrdfError> {
        self.select(&read::read_file(&self.path)?)
    }

    /// Selects the chain from the URDF text `xml` ([`Self::path`] unused).
    pub fn parse(&self, xml: &str) -> Result<UrdfChain, UrdfError> {
        self.select(&read::read_str(xml)?)
    }

    fn select(&self, robot: &urdf_rs::Robot) -> Result<UrdfChain, UrdfError> {
        chain::select(
            robot,
            self.base_link.as_deref(),
            self.tip_link.as_deref(),
            &self.locked,
        )
    }
}
