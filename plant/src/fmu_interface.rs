//! Which of an FMU's interfaces runs it where it stands in for a part of
//! the plant (`plant.fmu.interface`, `drive.fmu.interface`).

use serde::{Deserialize, Serialize};

/// An FMU's interface, as a scenario names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum FmuInterface {
    /// The FMU steps itself over each segment, with its own solver.
    CoSimulation,
    /// cosim integrates its states with `timing.integrator` (not
    /// `semi_implicit_euler`) over each segment, locating its events.
    ModelExchange,
}
