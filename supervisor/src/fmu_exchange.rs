//! A model-exchange FMU integrated by cosim's integrators: its continuous
//! states advanced by `timing.integrator` over each segment the caller
//! gives (the plant's substeps, split at every instant at which an input
//! changes), with the derivatives the FMU computes at the time, states and
//! inputs set (docs/guide/fmi.md).
//!
//! Events are not handled: an FMU with event indicators is refused, and
//! one that asks for a time or step event stops with an error.

use plant::integrator::{Integrator, Method, Stages};

/// The integrator of a model-exchange FMU's states.
pub struct Exchange {
    integrator: Integrator,
    x: Vec<f64>,
    stages: Stages,
}

impl Exchange {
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
