//! A model-exchange FMU integrated by cosim's integrators: its continuous
//! states advanced by `timing.integrator` over each segment the caller
//! gives (the plant's substeps, split at every instant at which an input
//! changes), with the derivatives the FMU computes at the time, states and
//! inputs set (docs/guide/fmi.md).
//!
//! Events are not handled: an FMU with event indicators is refused, and
//! one that asks for a time or step event stops with an error.

use plant::FieldError;
use plant::integrator::{Integrator, Method, Stages};

/// The integrator of a model-exchange FMU's states.
pub struct Exchange {
    integrator: Integrator,
    x: Vec<f64>,
    stages: Stages,
}

impl Exchange {
    /// For `fmu`, opened for the scenario's table `table` (`plant.fmu`,
    /// `drive.fmu`) and initialised: none if it steps itself (co-simulation),
    /// else its states' integrator. Semi-implicit Euler is refused under
    /// `timing.integrator`, an FMU with events under `table.path`.
    pub fn for_fmu(fmu: &mut fmi::Fmu, integrator: Integrator, table: &str) -> Result<Option<Exchange>, FieldError> {
        if fmu.interface() == fmi::Interface::CoSimulation {
            return Ok(None);
        }
        if integrator.method == Method::SemiImplicitEuler {
            return Err(FieldError::new(
                "timing.integrator",
                format!(
                    "semi_implicit_euler needs cosim's own (q, q̇) split, which the model-exchange FMU {} does not give: use euler, rk4 or dopri5",
                    fmu.file()
                ),
            ));
        }
        Exchange::new(fmu, integrator).map(Some).map_err(|e| FieldError::new(format!("{table}.path"), e.to_string()))
    }

    /// For `fmu`, instantiated for model exchange and initialised: reads
    /// its states. `integrator` must not be semi-implicit Euler (it needs
    /// the `(q, v)` split; the scenario refuses it).
    pub fn new(fmu: &mut fmi::Fmu, integrator: Integrator) -> Result<Exchange, fmi::FmuError> {
        debug_assert_ne!(integrator.method, Method::SemiImplicitEuler, "refused by the scenario");
        let (nx, indicators) = fmu.sizes()?;
        if indicators > 0 {
            return Err(fmi::FmuError {
                file: fmu.file().to_string(),
                kind: fmi::FmuErrorKind::Event(format!(
                    "it has {indicators} event indicator{} (state events)",
                    if indicators == 1 { "" } else { "s" }
                )),
            });
        }
        let mut x = vec![0.0; nx];
        fmu.states(&mut x)?;
        Ok(Exchange { integrator, x, stages: Stages::new(nx) })
    }

    /// Integrates `fmu`'s states from `t` by `h` (s) under the inputs set,
    /// and leaves it at `t + h` with the states reached, so that its
    /// outputs are theirs.
    pub fn advance(&mut self, fmu: &mut fmi::Fmu, t: f64, h: f64) -> Result<(), fmi::FmuError> {
        let Exchange { integrator, x, stages } = self;
        integrator.step_states(t, h, x, stages, |t, x, dx| {
            fmu.set_time(t)?;
            fmu.set_states(x)?;
            fmu.derivatives(dx)
        })?;
        fmu.set_time(t + h)?;
        fmu.set_states(x)?;
        fmu.completed_integrator_step()
    }

    /// Its continuous states.
    pub fn states(&self) -> &[f64] {
        &self.x
    }
}
