//! Tools that read or produce many runs: `report.html` (zoomable
//! figures), the sweeps' SVG figures, the MCAP export, parameter sweeps, the reproduction of the five papers and the
//! lockstep bench.

pub mod bench;
pub mod drive_fmu_bench;
pub mod export;
pub mod report;
pub mod reproduce;
pub mod scenario_doc;
pub mod scenario_init;
pub mod svg;
pub mod sweep;

/// Why a study (bench, reproduction) could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A scenario is not valid.
    #[error(transparent)]
    Scenario(#[from] supervisor::scenario::ScenarioError),
    /// An in-process run could not be carried out.
    #[error(transparent)]
    Run(#[from] supervisor::run::RunError),
    /// A part could not be built.
    #[error(transparent)]
    Build(#[from] supervisor::engine::BuildError),
    /// A distributed run could not be carried out.
    #[error(transparent)]
    Graph(#[from] graph::distributed::GraphError),
    /// A scratch or output file.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Anything else, said in words.
    #[error("{0}")]
    Failed(String),
}
