//! One instance of the exported plant: the scenario's [`Plant`] stepped by
//! an FMI master, its torque inputs held over each communication step.

use std::path::Path;

use bus::{Actuation, Time, from_secs, secs};
use plant::{Plant, Vector};
use supervisor::fmu::{SCENARIO_FILE, Variable, instantiation_token};

/// Why an instance could not be made or stepped.
#[derive(Debug, thiserror::Error)]
pub enum InstanceError {
    /// The resources directory lacks the scenario.
    #[error("{path}: {error} (the FMU's resources/{SCENARIO_FILE}, written by cosim export-fmu)")]
    Resources {
        /// The file.
        path: String,
        /// What failed.
        error: std::io::Error,
    },
    /// The model description and the resources disagree.
    #[error(
        "instantiation token {given} does not match resources/{SCENARIO_FILE} ({expected}): the FMU was altered after cosim export-fmu wrote it"
    )]
    Token {
        /// The master's token.
        given: String,
        /// The scenario's.
        expected: String,
    },
    /// The scenario is refused.
    #[error("{0}")]
    Scenario(String),
    /// A value reference that names no variable, or one that cannot be set.
    #[error("value reference {0} is not {1}")]
    Reference(u32, &'static str),
    /// A step that does not start where the last one ended.
    #[error("a step from t = {from} s, but the FMU is at t = {at} s (steps must follow one another)")]
    Discontinuous {
        /// The requested start.
        from: f64,
        /// The FMU's time.
        at: f64,
    },
    /// A start other than the plant's.
    #[error("start time {0} s: cosim's plant starts at t = 0 (shift the master's time axis)")]
    Start(f64),
    /// A step of no length or a negative one.
    #[error("communication step {0} s: it must be above 0 and at least 1 ns")]
    Step(f64),
    /// The state left the finite numbers.
    #[error("the plant diverged at t = {0} s (q or q̇ not finite)")]
    Diverged(f64),
}

/// The plant of an `N`-joint robot, behind the joint count.
trait Stepped: Send {
    fn time(&self) -> Time;
    fn get(&self, v: Variable) -> f64;
    fn set_tau(&mut self, j: usize, tau: f64);
    fn step_to(&mut self, until: Time) -> bool;
}

struct Typed<const N: usize> {
    plant: Plant<N>,
    tau: Vector<N>,
}

impl<const N: usize> Stepped for Typed<N> {
    fn time(&self) -> Time {
        self.plant.time()
    }
    fn get(&self, v: Variable) -> f64 {
        let (q, qd) = self.plant.state();
        match v {
            Variable::Time => secs(self.plant.time()),
            Variable::Tau(j) => self.tau[j],
            Variable::Q(j) => q[j],
            Variable::Qd(j) => qd[j],
        }
    }
    fn set_tau(&mut self, j: usize, tau: f64) {
        self.tau[j] = tau;
    }
    fn step_to(&mut self, until: Time) -> bool {
        // The inputs apply from the step's start, as a run's actuation does
        // from its `apply_at`, and are held to its end.
        let act =
            Actuation { dof: N as u32, tau: bus::joints(&self.tau), apply_at: self.plant.time(), next_sample: until, ..Default::default() };
        self.plant.push(&act);
        self.plant.advance_to(until);
        let (q, qd) = self.plant.state();
        q.iter().chain(qd.iter()).all(|v| v.is_finite())
    }
}

/// An instance of the exported plant.
pub struct Instance {
    dof: usize,
    model: Box<dyn Stepped>,
}

impl Instance {
    /// The plant of the scenario in `resources` (`resources/scenario.toml`),
    /// refused unless `token` is its instantiation token.
    pub fn new(resources: &Path, token: &str) -> Result<Instance, InstanceError> {
        let path = resources.join(SCENARIO_FILE);
        let text = std::fs::read_to_string(&path).map_err(|error| InstanceError::Resources { path: path.display().to_string(), error })?;
        let expected = instantiation_token(&text);
        if token != expected {
            return Err(InstanceError::Token { given: token.to_string(), expected });
        }
        let loaded =
            supervisor::scenario::load_checked(&path.display().to_string(), &text).map_err(|e| InstanceError::Scenario(e.to_string()))?;
        let s = &loaded.scenario;
        let model: Box<dyn Stepped> = bus::with_dof!(loaded.dof, N => {
            let plant = supervisor::engine::build_plant::<N>(s, 0).map_err(|e| InstanceError::Scenario(e.to_string()))?;
            Box::new(Typed::<N> { plant, tau: Vector::zeros() })
        });
        Ok(Instance { dof: loaded.dof, model })
    }

    /// The joint count.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The value of the variable of value reference `vr`.
    pub fn get(&self, vr: u32) -> Result<f64, InstanceError> {
        Variable::of(vr, self.dof).map(|v| self.model.get(v)).ok_or(InstanceError::Reference(vr, "a variable of this FMU"))
    }

    /// Sets the input of value reference `vr`.
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), InstanceError> {
        match Variable::of(vr, self.dof) {
            Some(Variable::Tau(j)) => {
                self.model.set_tau(j, value);
                Ok(())
            }
            _ => Err(InstanceError::Reference(vr, "an input (tau1 … tauN)")),
        }
    }

    /// Steps from `from` by `h` seconds under the inputs set; the instants
    /// are taken to the nearest nanosecond, the plant's time grid.
    pub fn do_step(&mut self, from: f64, h: f64) -> Result<(), InstanceError> {
        let (start, until) = (from_secs(from), from_secs(from + h));
        if start != self.model.time() {
            return Err(InstanceError::Discontinuous { from, at: secs(self.model.time()) });
        }
        if !(h.is_finite() && until > start) {
            return Err(InstanceError::Step(h));
        }
        if self.model.step_to(until) { Ok(()) } else { Err(InstanceError::Diverged(secs(until))) }
    }
}
