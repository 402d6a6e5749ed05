//! [`RunView`]: what a node takes of the run from the supervisor's CONFIG.
//!
//! CONFIG carries the resolved scenario as TOML (what `config.toml` holds:
//! durations in seconds, paths absolute, a URDF's SHA-256 recorded). A
//! node reads the keys it needs and leaves the rest, which only the
//! supervisor acts on; it still checks what it reads (the URDF against its
//! hash, the joint count, the reference), because a node may run another
//! build than its supervisor's (docs/ARCHITECTURE.md, "Handshake").

use bus::PlacementSpec;
use controller::reference::{Reference, ReferenceSpec};
use plant::PerJoint;
use plant::config::{RobotSpec, UncertaintySpec};
use serde::Deserialize;

use crate::NodeError;

/// The run as a node sees it.
#[derive(Clone, Debug)]
pub struct RunView {
    /// Joint count of the robot (1 to [`bus::MAX_DOF`]).
    pub dof: usize,
    /// Control period (s).
    pub period: f64,
    /// The run's last step ([`bus::step_count`]): steps 0 to `steps`.
    pub steps: u64,
    /// Which host each node runs on.
    pub placement: PlacementSpec,
    /// The robot, its URDF (if any) read and checked against its hash.
    pub robot: RobotSpec,
    /// How the controller's nominal model differs from the robot.
    pub uncertainty: UncertaintySpec,
    /// The reference trajectory.
    pub reference: ReferenceSpec,
    /// `initial.q`, where a Cartesian reference's inverse kinematics starts.
    pub initial_q: Option<PerJoint>,
}

/// The keys of CONFIG a node reads (serde leaves the others).
#[derive(Deserialize)]
struct Keys {
    run: RunKeys,
    timing: TimingKeys,
    robot: RobotSpec,
    #[serde(default)]
    initial: InitialKeys,
    #[serde(default)]
    uncertainty: UncertaintySpec,
    reference: ReferenceSpec,
    #[serde(default)]
    placement: PlacementSpec,
}

#[derive(Deserialize)]
struct RunKeys {
    duration: f64,
}

#[derive(Deserialize)]
struct TimingKeys {
    period: f64,
}

#[derive(Default, Deserialize)]
struct InitialKeys {
    #[serde(default)]
    q: Option<PerJoint>,
}

impl RunView {
    /// Reads CONFIG's `text` (the resolved scenario).
    pub fn parse(text: &str) -> Result<Self, NodeError> {
        let bad = |e: String| NodeError::Scenario(e);
        let k: Keys = toml::from_str(text).map_err(|e| bad(e.message().to_string()))?;
        let mut robot = k.robot;
        robot.read_urdf().map_err(|e| bad(format!("robot: {e}")))?;
        let dof = robot.dof().map_err(|e| bad(format!("robot: {e}")))?;
        if !(1..=bus::MAX_DOF).contains(&dof) {
            return Err(bad(format!("robot: {dof} joints, this node runs 1 to {}", bus::MAX_DOF)));
        }
        if !(k.timing.period > 0.0 && k.timing.period.is_finite()) {
            return Err(bad(format!("timing.period: {} is not a positive duration", k.timing.period)));
        }
        Ok(RunView {
            dof,
            period: k.timing.period,
            steps: bus::step_count(k.run.duration, k.timing.period),
            placement: k.placement.clone(),
            robot,
            uncertainty: k.uncertainty,
            reference: k.reference,
            initial_q: k.initial.q,
        })
    }

    /// The reference on `N` joints (`N` = [`RunView::dof`]).
    pub fn reference<const N: usize>(&self) -> Result<Reference<N>, NodeError> {
        Reference::of_run(&self.reference, &self.robot, self.initial_q.as_ref()).map_err(|e| NodeError::Build(format!("{e}")))
    }

    /// The controller's nominal model on `N` joints.
    pub fn nominal<const N: usize>(&self) -> Result<Box<dyn plant::Dynamics<N>>, NodeError> {
        self.uncertainty.nominal_model::<N>(&self.robot).map_err(|e| NodeError::Build(e.to_string()))
    }
}
