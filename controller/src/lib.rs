//! Reference trajectories, approximators and control laws of the five
//! papers: the "control PC" side of cosim. One module per law, named after
//! the method; each module's doc cites its spec section and its deviations.

pub mod aftsmc_wnn;
pub mod anftsmc;
pub mod baseline;
pub mod cafntsm_ftc;
pub mod cartesian;
pub mod dintsm;
pub mod dintsmc;
pub mod fat;
pub mod fnn_ppcm;
pub mod ft_smc;
pub mod gains;
pub mod law;
pub mod li_fixed_time;
pub mod nn_ntsmc;
pub mod ppc;
pub mod pt_ntsmc;
pub mod rbf;
pub mod reference;
pub mod smc;
pub mod smfat;
pub mod spec;
pub mod wavelet;

pub use law::{Controller, Law, Output};
pub use spec::ControllerSpec;

pub use plant::FieldError;
