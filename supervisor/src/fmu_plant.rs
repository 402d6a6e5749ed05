//! `[plant.fmu]`: an FMI 2.0 or 3.0 FMU as the whole plant (torques in, `q` and
//! `q̇` out) in place of cosim's rigid body, friction, disturbance and (for
//! a co-simulation FMU) integrator (docs/guide/fmi.md). `[robot]` stays
//! the controller's nominal model and the reference's kinematics.
//!
//! The FMU is stepped on the plant's segments: the substep grid
//! (`timing.substep`) and every instant at which the torque changes
//! (actuation, fault switches), under the torque held over the segment. A
//! co-simulation FMU steps itself over each; a model-exchange FMU's states
//! are integrated over each by `timing.integrator` ([`crate::fmu_exchange`]).
//! Its state at t = 0 is its outputs after initialisation.

use std::collections::BTreeMap;
use std::path::PathBuf;

use bus::{Time, secs};
use plant::integrator::Integrator;
use plant::{FieldError, Vector};
use serde::{Deserialize, Serialize};

use crate::fmu_exchange::Exchange;
use crate::fmu_vars::Group;

/// `[plant]`: what the true plant is, when it is not cosim's own.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// An FMU of the whole plant; none: cosim's rigid body of `[robot]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu: Option<FmuPlantSpec>,
}

impl PlantSpec {
    /// cosim's own plant.
    pub fn is_default(&self) -> bool {
        self.fmu.is_none()
    }
}

/// `[plant.fmu]`: the FMU and how its variables map onto the joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FmuPlantSpec {
    /// The FMU file (FMI 2.0 or 3.0), relative to the scenario file.
    pub path: PathBuf,
    /// Which of its interfaces runs it; default: co-simulation if it offers
    /// it, else model exchange.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<FmuInterface>,
    /// Its parameters, by name, set before initialisation (`--set` and
    /// `--vary plant.fmu.parameters.NAME=…` reach them).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
    /// Its torque inputs, joint by joint (N·m where it declares a unit); default `tau1` … `tauN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<String>,
    /// Its joint-position outputs (rad); default `q1` … `qN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub positions: Vec<String>,
    /// Its joint-velocity outputs (rad/s); default `qd1` … `qdN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocities: Vec<String>,
}

pub use plant::fmu_interface::FmuInterface;

impl FmuPlantSpec {
    /// Loads the FMU, checks its variables against a robot of `N` joints
    /// and initialises it with the parameters: the body of the plant, and
    /// its state at t = 0. A model-exchange FMU's states are integrated by
    /// `integrator`. Errors name the key (`plant.fmu.…`) and the file.
    pub fn load<const N: usize>(&self, integrator: Integrator) -> Result<(FmuBody<N>, Vector<N>, Vector<N>), FieldError> {
        let groups = [
            Group::required("inputs", &self.inputs, "tau", "N.m", fmi::Causality::Input),
            Group::required("positions", &self.positions, "q", "rad", fmi::Causality::Output),
            Group::required("velocities", &self.velocities, "qd", "rad/s", fmi::Causality::Output),
        ];
        let (mut fmu, refs) = crate::fmu_vars::open::<N>("plant.fmu", &self.path, self.interface, &self.parameters, &groups)?;
        let [tau, q, qd] = [0, 1, 2].map(|g| refs[g].expect("a required group"));
        let exchange = Exchange::for_fmu(&mut fmu, integrator, "plant.fmu")?;
        let mut body = FmuBody { fmu, exchange, tau, q, qd };
        let (q0, qd0) = body.state().map_err(|e| FieldError::new("plant.fmu.path", e))?;
        Ok((body, q0, qd0))
    }
}

/// The FMU advancing over the plant's segments.
pub struct FmuBody<const N: usize> {
    fmu: fmi::Fmu,
    /// Integrates a model-exchange FMU's states; none: it steps itself.
    exchange: Option<Exchange>,
    tau: [u32; N],
    q: [u32; N],
    qd: [u32; N],
}

impl<const N: usize> FmuBody<N> {
    fn state(&mut self) -> Result<(Vector<N>, Vector<N>), String> {
        let (mut q, mut qd) = ([0.0; N], [0.0; N]);
        self.fmu.get(&self.q, &mut q).map_err(|e| e.to_string())?;
        self.fmu.get(&self.qd, &mut qd).map_err(|e| e.to_string())?;
        Ok((Vector::from(q), Vector::from(qd)))
    }
}

impl<const N: usize> plant::plant::Body<N> for FmuBody<N> {
    fn step(&mut self, t: Time, dt: Time, tau: &Vector<N>) -> Result<(Vector<N>, Vector<N>), String> {
        self.fmu.set(&self.tau, tau.as_slice()).map_err(|e| e.to_string())?;
        match &mut self.exchange {
            None => self.fmu.do_step(secs(t), secs(dt)),
            Some(me) => me.advance(&mut self.fmu, secs(t), secs(dt)),
        }
        .map_err(|e| e.to_string())?;
        self.state()
    }
}

/// A plant state `(q, q̇)` of any joint count.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// `q` (rad).
    pub q: Vec<f64>,
    /// `q̇` (rad/s).
    pub qd: Vec<f64>,
}

impl State {
    /// The state of fixed-size vectors.
    pub fn of<const N: usize>(q: &Vector<N>, qd: &Vector<N>) -> State {
        State { q: q.iter().copied().collect(), qd: qd.iter().copied().collect() }
    }

    /// An FMU plant starts where its outputs are after initialisation: a
    /// scenario's `[initial]` that puts it elsewhere (by more than 1e-12)
    /// is refused rather than ignored.
    pub fn check_initial(&self, scenario: &State) -> Result<(), FieldError> {
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12);
        if close(&self.q, &scenario.q) && close(&self.qd, &scenario.qd) {
            return Ok(());
        }
        Err(FieldError::new(
            "initial",
            format!(
                "the FMU plant starts at q = {:?}, q̇ = {:?} (its outputs after initialisation), [initial] at q = {:?}, q̇ = {:?}: remove [initial], or give the FMU those start values",
                self.q, self.qd, scenario.q, scenario.qd
            ),
        ))
    }
}

/// The keys of the true plant that an FMU plant replaces: refused beside
/// `[plant.fmu]`, so that none is silently ignored.
pub fn check_alone(s: &crate::scenario::Scenario) -> Result<(), FieldError> {
    if s.plant.fmu.is_none() {
        return Ok(());
    }
    let u = &s.uncertainty;
    let replaced = [
        ("friction", s.friction != Default::default(), " (for a URDF robot, also set robot.urdf.joint_dynamics = false)"),
        ("disturbance", s.disturbance != Default::default(), ""),
        ("drive", s.drive.is_some(), ""),
        (
            "uncertainty",
            u.m_scale != 1.0 || u.c_scale != 1.0 || u.g_scale != 1.0 || !u.payload.is_empty(),
            " (its true-model keys; nominal_link_scale stays)",
        ),
    ];
    for (key, given, hint) in replaced {
        if given {
            return Err(FieldError::new(
                key,
                format!("acts on cosim's own plant, which [plant.fmu] replaces: remove it{hint}, or model it in the FMU"),
            ));
        }
    }
    Ok(())
}
