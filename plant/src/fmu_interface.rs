//! Which of an FMU's interfaces runs it where it stands in for a part of
//! the graph (`plant.fmu.interface`, `drive.fmu.interface`,
//! `controller.interface`).

use serde::{Deserialize, Serialize};

/// An FMU's interface, as a scenario names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum FmuInterface {
    /// The FMU steps itself over each segment (each control period, for
    /// the controller), with its own solver.
    CoSimulation,
    /// cosim integrates its states with `timing.integrator` (not
    /// `semi_implicit_euler`) over each segment (the controller's: the
    /// plant's substeps of each period), locating its events.
    ModelExchange,
}
