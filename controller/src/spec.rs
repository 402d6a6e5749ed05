//! `[controller]`: the law and its gains, selected by `kind`.

use serde::{Deserialize, Serialize};

use plant::Dynamics;

use crate::aftsmc_wnn::{AftsmcWnn, AftsmcWnnGains};
use crate::anftsmc::{Anftsmc, AnftsmcGains};
use crate::baseline::{Ctc, CtcGains, Pd, PdGains};
use crate::cafntsm_ftc::{CafntsmFtc, CafntsmFtcGains};
use crate::dintsmc::{Dintsmc, DintsmcGains};
use crate::fat::{Fat, FatGains};
use crate::fnn_ppcm::{FnnPpcm, FnnPpcmGains};
use crate::ft_smc::{FtSmc, FtSmcGains};
use crate::law::Law;
use crate::li_fixed_time::{LiFixedTime, LiFixedTimeGains};
use crate::nn_ntsmc::{NnNtsmc, NnNtsmcGains};
use crate::pt_ntsmc::{PtNtsmc, PtNtsmcGains};
use crate::smc::{SlidingMode, SmcGains, Surface};
use crate::smfat::{Mfat, OmfatGains, SmfatGains};
use plant::FieldError;
pub use plant::external::ExternalSpec;

/// `kind = "fmu"`: the FMU and how its variables map onto the joints. Each
/// list names one variable per joint; an empty list: the default names.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FmuControllerSpec {
    /// The FMU file (FMI 2.0 or 3.0), relative to the scenario file.
    pub path: std::path::PathBuf,
    /// Which of its interfaces runs it; default: co-simulation if it offers
    /// it, else model exchange (its states integrated by `timing.integrator`
    /// over each control period, on the plant's substep grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<plant::fmu_interface::FmuInterface>,
    /// Its parameters, by name, set before initialisation (`--set` and
    /// `--vary controller.parameters.NAME=…` reach them).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub parameters: std::collections::BTreeMap<String, f64>,
    /// Inputs: the estimated position (rad); default `q1` … `qN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub positions: Vec<String>,
    /// Inputs: the estimated velocity (rad/s); default `qd1` … `qdN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocities: Vec<String>,
    /// Inputs: the reference position (rad); default `q_ref1` … `q_refN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_positions: Vec<String>,
    /// Inputs: the reference velocity (rad/s); default `qd_ref1` … `qd_refN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_velocities: Vec<String>,
    /// Inputs: the reference acceleration (rad/s²); default `qdd_ref1` … if the FMU has them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_accelerations: Vec<String>,
    /// Outputs: the commanded torque (N·m); default `tau1` … `tauN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub torques: Vec<String>,
    /// Outputs recorded as the trace's `s`; default `s1` … if the FMU has them, else 0.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sliding: Vec<String>,
}

/// Every selectable law with its gains (defaults are the specs'). Each runs
/// on any joint count from 1 to 12; a gain given as one number applies to
/// every joint. The laws that need the nominal model (`[uncertainty]`
/// `nominal_link_scale`, the robot's own model by default) say which terms
/// they use; the model-free ones use only q, q̇ and the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// PD. Model-free.
    Pd(PdGains),
    /// PD with nominal gravity compensation. Needs the nominal model: G.
    PdGravity(PdGains),
    /// Computed-torque control (docs/papers/003.md §5.9). Needs the nominal model: M, C q̇ and G.
    Ctc(CtcGains),
    /// FNN-PPCM (docs/papers/000.md §4.2). Needs the nominal model: M, C q̇ and G.
    FnnPpcm(FnnPpcmGains),
    /// Fixed-time SMC with a known bound (docs/papers/000.md §4.1, Theorem 1). Needs the nominal model: M, C q̇ and G.
    FtSmc(FtSmcGains),
    /// Conventional SMC (docs/papers/000.md App. A.3). Needs the nominal model: M, C q̇ and G.
    Smc(SmcGains),
    /// Terminal SMC (docs/papers/000.md App. A.3). Needs the nominal model: M, C q̇ and G.
    Tsmc(SmcGains),
    /// Fast terminal SMC (docs/papers/000.md App. A.3). Needs the nominal model: M, C q̇ and G.
    Ftsmc(SmcGains),
    /// Predefined-time NTSMC with RBF network (docs/papers/001.md, Groups 1–3).
    /// Needs the nominal model: M (the network learns the rest).
    PtNtsmc(PtNtsmcGains),
    /// Traditional NN-NTSMC (docs/papers/001.md Group 4). Needs the nominal
    /// model: M (the network learns the rest).
    NnNtsmc(NnNtsmcGains),
    /// Adaptive fast terminal SMC with wavelet network (docs/papers/002.md).
    /// Model-free.
    AftsmcWnn(AftsmcWnnGains),
    /// CAFNTSMFTC (docs/papers/003.md). Needs the nominal model: M, C q̇ and G.
    CafntsmFtc(CafntsmFtcGains),
    /// ANFTSMC (docs/papers/003.md comparison). Needs the nominal model: M, C q̇ and G.
    Anftsmc(AnftsmcGains),
    /// Li fixed-time controller (docs/papers/003.md comparison). Needs the nominal model: M, C q̇ and G.
    LiFixedTime(LiFixedTimeGains),
    /// SMFAT, state feedback (docs/papers/004.md Eq. 23). Model-free.
    Smfat(SmfatGains),
    /// OMFAT, output feedback (docs/papers/004.md Eq. 41). Model-free.
    Omfat(OmfatGains),
    /// Conventional FAT (docs/papers/004.md comparison). Model-free.
    Fat(FatGains),
    /// Model-based DINTSMC (docs/papers/004.md Eq. 18). Needs the nominal
    /// model: M, C and G.
    Dintsmc(DintsmcGains),
    /// An FMI 3.0 co-simulation FMU as the law (docs/guide/fmi.md): the
    /// estimate and the reference in, torques out. Model-free here (the
    /// FMU holds whatever model it has).
    Fmu(FmuControllerSpec),
    /// A user's controller in its own process (docs/protocol.md, "Node
    /// protocol"): cosim starts `command` as the controller node.
    External(ExternalSpec),
}

/// What a law may use besides its gains.
pub struct Context<const N: usize> {
    /// The nominal model (the plant crate's model with nominal parameters).
    pub nominal: Box<dyn Dynamics<N>>,
    /// Control period (s).
    pub dt: f64,
    /// `run.seed`, for laws with a random initialisation.
    pub seed: u64,
}

impl ControllerSpec {
    /// The law's `kind` name.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Pd(_) => "pd",
            ControllerSpec::PdGravity(_) => "pd_gravity",
            ControllerSpec::Ctc(_) => "ctc",
            ControllerSpec::FnnPpcm(_) => "fnn_ppcm",
            ControllerSpec::FtSmc(_) => "ft_smc",
            ControllerSpec::Smc(_) => "smc",
            ControllerSpec::Tsmc(_) => "tsmc",
            ControllerSpec::Ftsmc(_) => "ftsmc",
            ControllerSpec::PtNtsmc(_) => "pt_ntsmc",
            ControllerSpec::NnNtsmc(_) => "nn_ntsmc",
            ControllerSpec::AftsmcWnn(_) => "aftsmc_wnn",
            ControllerSpec::CafntsmFtc(_) => "cafntsm_ftc",
            ControllerSpec::Anftsmc(_) => "anftsmc",
            ControllerSpec::LiFixedTime(_) => "li_fixed_time",
            ControllerSpec::Smfat(_) => "smfat",
            ControllerSpec::Omfat(_) => "omfat",
            ControllerSpec::Fat(_) => "fat",
            ControllerSpec::Dintsmc(_) => "dintsmc",
            ControllerSpec::Fmu(_) => "fmu",
            ControllerSpec::External(_) => "external",
        }
    }

    /// The command of an external controller, if this is one.
    pub fn external(&self) -> Option<&[String]> {
        match self {
            ControllerSpec::External(e) => Some(&e.command),
            _ => None,
        }
    }

    /// Checks gain lengths against `dof` and the ranges each law requires;
    /// `e0 = q(0) − q_d(0)` for laws with conditions on the initial error.
    pub fn validate(&self, dof: usize, e0: &[f64]) -> Result<(), FieldError> {
        let pos = |v: f64| v >= 0.0;
        match self {
            ControllerSpec::Pd(g) | ControllerSpec::PdGravity(g) => {
                g.kp.check("controller.kp", dof, pos, "must be ≥ 0")?;
                g.kd.check("controller.kd", dof, pos, "must be ≥ 0")
            }
            ControllerSpec::Ctc(g) => {
                g.kp.check("controller.kp", dof, pos, "must be ≥ 0")?;
                g.kd.check("controller.kd", dof, pos, "must be ≥ 0")
            }
            ControllerSpec::FnnPpcm(g) => g.validate(dof, e0),
            ControllerSpec::FtSmc(g) => {
                g.w.check("controller.w", dof, pos, "must be ≥ 0")?;
                if !(g.omega > 0.5 && g.omega < 1.0) {
                    return Err(FieldError::new("controller.omega", format!("{} is outside (1/2, 1)", g.omega)));
                }
                if !(g.xi > 1.0 && g.gamma > 0.0 && g.alpha > 0.0 && g.rho > 0.0 && g.rho < 1.0) {
                    return Err(FieldError::new("controller.xi", "needs xi > 1, gamma, alpha > 0, rho in (0, 1)"));
                }
                Ok(())
            }
            ControllerSpec::Smc(g) | ControllerSpec::Tsmc(g) | ControllerSpec::Ftsmc(g) => g.validate(dof),
            ControllerSpec::PtNtsmc(g) => g.validate(dof),
            ControllerSpec::NnNtsmc(g) => g.validate(dof),
            ControllerSpec::AftsmcWnn(g) => g.validate(dof),
            ControllerSpec::CafntsmFtc(g) => g.validate(),
            ControllerSpec::Anftsmc(g) => g.validate(),
            ControllerSpec::LiFixedTime(g) => g.validate(),
            ControllerSpec::Smfat(g) => g.0.validate(dof),
            ControllerSpec::Omfat(g) => g.0.validate(dof),
            ControllerSpec::Fat(g) => g.validate(dof),
            ControllerSpec::Dintsmc(g) => g.validate(dof),
            ControllerSpec::Fmu(f) if f.path.as_os_str().is_empty() => Err(FieldError::new("controller.path", "needs the FMU file")),
            ControllerSpec::Fmu(_) => Ok(()),
            ControllerSpec::External(e) => match e.command.first() {
                Some(p) if !p.is_empty() => Ok(()),
                _ => Err(FieldError::new("controller.command", "needs the program to start, e.g. [\"target/release/custom-pd\"]")),
            },
        }
    }

    /// Fits the laws' paper defaults given per joint of the paper's robot
    /// to `dof` joints ([`crate::gains::PerJoint::Paper`]), so that the
    /// resolved scenario lists one value per joint.
    pub fn fit(&mut self, dof: usize) {
        match self {
            ControllerSpec::FnnPpcm(g) => g.b0.fit(dof),
            ControllerSpec::NnNtsmc(g) => {
                g.k11.fit(dof);
                g.k12.fit(dof);
            }
            ControllerSpec::Dintsmc(g) => g.k.fit(dof),
            ControllerSpec::Fat(g) => g.k.fit(dof),
            ControllerSpec::Smfat(g) => g.0.k.fit(dof),
            ControllerSpec::Omfat(g) => g.0.k.fit(dof),
            _ => {}
        }
    }

    /// Builds the law. An external controller has no law in this process:
    /// check [`ControllerSpec::external`] first (it panics), and an FMU law
    /// is loaded by the supervisor (it panics here too).
    pub fn build<const N: usize>(&self, cx: Context<N>) -> Box<dyn Law<N>> {
        let (m, dt, seed) = (cx.nominal, cx.dt, cx.seed);
        match self {
            ControllerSpec::Pd(g) => Box::new(Pd::new(g, None)),
            ControllerSpec::PdGravity(g) => Box::new(Pd::new(g, Some(m))),
            ControllerSpec::Ctc(g) => Box::new(Ctc::new(g, m)),
            ControllerSpec::FnnPpcm(g) => Box::new(FnnPpcm::new(g, m, dt)),
            ControllerSpec::FtSmc(g) => Box::new(FtSmc::new(g, m)),
            ControllerSpec::Smc(g) => Box::new(SlidingMode::new(Surface::Smc, g, m)),
            ControllerSpec::Tsmc(g) => Box::new(SlidingMode::new(Surface::Tsmc, g, m)),
            ControllerSpec::Ftsmc(g) => Box::new(SlidingMode::new(Surface::Ftsmc, g, m)),
            ControllerSpec::PtNtsmc(g) => Box::new(PtNtsmc::new(g, m, dt)),
            ControllerSpec::NnNtsmc(g) => Box::new(NnNtsmc::new(g, m, dt)),
            ControllerSpec::AftsmcWnn(g) => Box::new(AftsmcWnn::new(g, dt, seed)),
            ControllerSpec::CafntsmFtc(g) => Box::new(CafntsmFtc::new(g, m, dt)),
            ControllerSpec::Anftsmc(g) => Box::new(Anftsmc::new(g, m, dt)),
            ControllerSpec::LiFixedTime(g) => Box::new(LiFixedTime::new(g, m, dt)),
            ControllerSpec::Smfat(g) => Box::new(Mfat::new(&g.0, dt)),
            ControllerSpec::Omfat(g) => Box::new(Mfat::new(&g.0, dt)),
            ControllerSpec::Fat(g) => Box::new(Fat::new(g, dt)),
            ControllerSpec::Dintsmc(g) => Box::new(Dintsmc::new(g, m, dt)),
            ControllerSpec::External(_) => unreachable!("an external controller runs in its own process"),
            ControllerSpec::Fmu(_) => unreachable!("an FMU law is loaded by supervisor::engine::build_controller"),
        }
    }
}
