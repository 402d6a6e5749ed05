//! `[controller] kind = "fmu"`: an FMI 2.0 or 3.0 FMU as the control law
//! (docs/guide/fmi.md), under cosim's observer, faults and timing: a
//! controller exported from Simulink or Modelica runs here as cosim's own.
//!
//! At each control step at `t` the FMU gets the estimate `(q̂, q̂̇)` and the
//! reference `(q_d, q̇_d[, q̈_d])`, its torque outputs are read (an output
//! that depends on its inputs gives their value at `t`), and then it is
//! advanced by one control period with those inputs held: a co-simulation
//! FMU steps itself; a model-exchange FMU's states are integrated by
//! `timing.integrator` on the plant's substep grid within the period. Its
//! clock starts at 0 and advances one period per step, whatever the sample
//! instants' jitter.

use bus::{Time, secs};
use controller::law::{Law, Output};
use controller::reference::RefPoint;
use controller::spec::FmuControllerSpec;
use plant::integrator::{Integrator, Tolerance};
use plant::{FieldError, Vector};

use crate::fmu_exchange::Exchange;
use crate::fmu_vars::Group;
use crate::scenario::TimingSpec;

/// The FMU as a law, and its variables' references.
pub struct FmuLaw<const N: usize> {
    fmu: fmi::Fmu,
    /// Integrates a model-exchange FMU's states; none: it steps itself.
    exchange: Option<Exchange>,
    inputs: [[u32; N]; 4],
    accelerations: Option<[u32; N]>,
    torques: [u32; N],
    sliding: Option<[u32; N]>,
    period: f64,
    /// The control period and the plant's substep (ns): a model-exchange
    /// FMU's pieces of each period.
    grid: (Time, Time),
    clock: f64,
    failure: Option<String>,
}

/// Loads the FMU of `spec` for `N` joints under the scenario's `timing`
/// (its period; for a model-exchange FMU its integrator and substep), and
/// initialises it; errors name the key (`controller.…`,
/// `timing.integrator`) and the file.
pub fn load<const N: usize>(spec: &FmuControllerSpec, timing: &TimingSpec) -> Result<FmuLaw<N>, FieldError> {
    use fmi::Causality::{Input, Output};
    let groups = [
        Group::required("positions", &spec.positions, "q", "rad", Input),
        Group::required("velocities", &spec.velocities, "qd", "rad/s", Input),
        Group::required("reference_positions", &spec.reference_positions, "q_ref", "rad", Input),
        Group::required("reference_velocities", &spec.reference_velocities, "qd_ref", "rad/s", Input),
        Group::optional("reference_accelerations", &spec.reference_accelerations, "qdd_ref", "rad/s2", Input),
        Group::required("torques", &spec.torques, "tau", "N.m", Output),
        Group::optional("sliding", &spec.sliding, "s", "", Output),
    ];
    let (mut fmu, refs) = crate::fmu_vars::open::<N>("controller", &spec.path, spec.interface, &spec.parameters, &groups)?;
    let integrator = Integrator::new(timing.integrator, Tolerance::default());
    let exchange = Exchange::for_fmu(&mut fmu, integrator, "controller")?;
    let required = |g: usize| refs[g].expect("a required group");
    Ok(FmuLaw {
        fmu,
        exchange,
        inputs: [required(0), required(1), required(2), required(3)],
        accelerations: refs[4],
        torques: required(5),
        sliding: refs[6],
        period: timing.period.0,
        grid: (timing.period.ns(), timing.substep().ns()),
        clock: 0.0,
        failure: None,
    })
}

impl<const N: usize> FmuLaw<N> {
    fn step(&mut self, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Result<Output<N>, fmi::FmuError> {
        for (refs, v) in self.inputs.iter().zip([q, qd, &r.q, &r.qd]) {
            self.fmu.set(refs, v.as_slice())?;
        }
        if let Some(refs) = &self.accelerations {
            self.fmu.set(refs, r.qdd.as_slice())?;
        }
        let (mut tau, mut s) = ([0.0; N], [0.0; N]);
        self.fmu.get(&self.torques, &mut tau)?;
        if let Some(refs) = &self.sliding {
            self.fmu.get(refs, &mut s)?;
        }
        match &mut self.exchange {
            None => self.fmu.do_step(self.clock, self.period)?,
            Some(me) => {
                let (period, substep) = self.grid;
                for from in (0..period).step_by(substep as usize) {
                    me.advance(&mut self.fmu, self.clock + secs(from), secs(substep.min(period - from)))?;
                }
            }
        }
        self.clock += self.period;
        Ok(Output { tau: Vector::from(tau), s: Vector::from(s), aux: [0.0; bus::AUX] })
    }
}

impl<const N: usize> Law<N> for FmuLaw<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        if self.failure.is_none() {
            match self.step(q, qd, r) {
                Ok(out) => return out,
                Err(e) => self.failure = Some(format!("at t = {t} s: {e}")),
            }
        }
        Output::torque(Vector::repeat(f64::NAN))
    }

    fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}
