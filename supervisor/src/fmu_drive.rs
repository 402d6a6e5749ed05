//! `[drive.fmu]`: an FMI 2.0 or 3.0 FMU as the motors and current loops of
//! every joint (docs/guide/fmi.md), in place of the built-in
//! model of `plant::drive`. `[drive]` keeps its rate and the mechanical
//! keys (the rotors' reflected inertia, the encoder).
//!
//! Per joint the FMU gets the torque command and the joint velocity, held
//! over each of the drive's segments (its own grid and every instant at
//! which the plant's input changes), and gives the torque it applies (a
//! co-simulation FMU steps itself over each segment; a model-exchange
//! FMU's states are integrated over it by `timing.integrator`); its
//! current and voltage go to the trace if it has them. The drive faults
//! act as on the built-in drive: an open phase scales the FMU's torque
//! (the lost fraction of `k_t`), a current-sensor bias and a bus sag set
//! the FMU's inputs for them, which it must then have.

use bus::{Time, secs};
use plant::drive::{FmuDriveSpec, Impairment, MotorModel};
use plant::integrator::Integrator;
use plant::{FieldError, Vector};

use crate::fmu_exchange::Exchange;
use crate::fmu_vars::Group;

/// What the scenario's drive faults ask of the FMU.
#[derive(Clone, Copy, Debug, Default)]
pub struct FaultInputs {
    /// A current-sensor bias fault: the FMU needs `current_bias` inputs.
    pub current_bias: bool,
    /// A bus-sag fault: the FMU needs `bus_factor` inputs.
    pub bus_sag: bool,
}

/// The FMU stepping the drive's segments, and its last outputs.
pub struct FmuMotors<const N: usize> {
    fmu: fmi::Fmu,
    /// Integrates a model-exchange FMU's states; none: it steps itself.
    exchange: Option<Exchange>,
    commands: [u32; N],
    velocities: [u32; N],
    torques: [u32; N],
    currents: Option<[u32; N]>,
    voltages: Option<[u32; N]>,
    bias: Option<[u32; N]>,
    bus: Option<[u32; N]>,
    torque: [f64; N],
    current: [f64; N],
    voltage: [f64; N],
    /// The fault inputs last set: current bias, bus factor.
    entered: ([f64; N], [f64; N]),
    /// Why setting them failed, for the next step to return.
    failed: Option<String>,
}

/// Loads the FMU of `spec` for `N` joints and initialises it; a
/// model-exchange FMU's states are integrated by `integrator`. Errors name
/// the key (`drive.fmu.…`, `timing.integrator`) and the file.
pub fn load<const N: usize>(spec: &FmuDriveSpec, faults: FaultInputs, integrator: Integrator) -> Result<FmuMotors<N>, FieldError> {
    use fmi::Causality::{Input, Output};
    let groups = [
        Group::required("commands", &spec.commands, "tau_cmd", "N.m", Input),
        Group::required("velocities", &spec.velocities, "qd", "rad/s", Input),
        Group::required("torques", &spec.torques, "tau", "N.m", Output),
        Group::optional("currents", &spec.currents, "i", "A", Output),
        Group::optional("voltages", &spec.voltages, "u", "V", Output),
        Group::optional("current_bias", &spec.current_bias, "current_bias", "A", Input),
        Group::optional("bus_factor", &spec.bus_factor, "bus_factor", "1", Input),
    ];
    let (mut fmu, refs) = crate::fmu_vars::open::<N>("drive.fmu", &spec.path, spec.interface, &spec.parameters, &groups)?;
    let file = spec.path.display();
    for (needed, group, fault) in [(faults.current_bias, 5, "current_bias"), (faults.bus_sag, 6, "bus_sag")] {
        if needed && refs[group].is_none() {
            return Err(FieldError::new(
                format!("drive.fmu.{}", groups[group].key),
                format!("{file}: a {fault} drive fault needs the FMU's inputs for it ({}1 …), which it lacks", groups[group].prefix),
            ));
        }
    }
    let exchange = Exchange::for_fmu(&mut fmu, integrator, "drive.fmu")?;
    let required = |g: usize| refs[g].expect("a required group");
    let mut m = FmuMotors {
        fmu,
        exchange,
        commands: required(0),
        velocities: required(1),
        torques: required(2),
        currents: refs[3],
        voltages: refs[4],
        bias: refs[5],
        bus: refs[6],
        torque: [0.0; N],
        current: [f64::NAN; N],
        voltage: [f64::NAN; N],
        entered: ([0.0; N], [1.0; N]),
        failed: None,
    };
    m.read().map_err(|e| FieldError::new("drive.fmu.path", e))?;
    Ok(m)
}

impl<const N: usize> FmuMotors<N> {
    /// Reads the outputs into the held values.
    fn read(&mut self) -> Result<(), String> {
        self.fmu.get(&self.torques, &mut self.torque).map_err(|e| e.to_string())?;
        if let Some(r) = &self.currents {
            self.fmu.get(r, &mut self.current).map_err(|e| e.to_string())?;
        }
        if let Some(r) = &self.voltages {
            self.fmu.get(r, &mut self.voltage).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

impl<const N: usize> MotorModel<N> for FmuMotors<N> {
    /// Sets the fault inputs when they change, and reads the outputs that
    /// follow from them at once (the voltage the trace records).
    fn enter(&mut self, impaired: &[Impairment; N]) {
        let entered = (impaired.map(|w| w.bias), impaired.map(|w| w.bus));
        if entered == self.entered || self.failed.is_some() {
            return;
        }
        self.entered = entered;
        let mut set = || -> Result<(), String> {
            if let Some(r) = self.bias {
                self.fmu.set(&r, &entered.0).map_err(|e| e.to_string())?;
            }
            if let Some(r) = self.bus {
                self.fmu.set(&r, &entered.1).map_err(|e| e.to_string())?;
            }
            self.read()
        };
        self.failed = set().err();
    }

    fn step(&mut self, t: Time, dt: Time, tau: &Vector<N>, qd: &Vector<N>) -> Result<(), String> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        self.fmu.set(&self.commands, tau.as_slice()).map_err(|e| e.to_string())?;
        self.fmu.set(&self.velocities, qd.as_slice()).map_err(|e| e.to_string())?;
        match &mut self.exchange {
            None => self.fmu.do_step(secs(t), secs(dt)),
            Some(me) => me.advance(&mut self.fmu, secs(t), secs(dt)),
        }
        .map_err(|e| e.to_string())?;
        self.read()
    }

    fn torque(&self) -> Vector<N> {
        Vector::from(self.torque)
    }

    fn current(&self) -> Vector<N> {
        Vector::from(self.current)
    }

    fn voltage(&self) -> Vector<N> {
        Vector::from(self.voltage)
    }
}
