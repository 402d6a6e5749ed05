//! `[controller]`: the law and its gains, selected by `kind`.

use serde::{Deserialize, Serialize};

use plant::Dynamics;

use crate::ConfigError;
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

/// Every selectable law with its gains (defaults are the specs').
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// PD.
    Pd(PdGains),
    /// PD with nominal gravity compensation.
    PdGravity(PdGains),
    /// Computed-torque control (spec/003 §5.9).
    Ctc(CtcGains),
    /// FNN-PPCM (spec/000 §4.2).
    FnnPpcm(FnnPpcmGains),
    /// Fixed-time SMC with a known bound (spec/000 §4.1, Theorem 1).
    FtSmc(FtSmcGains),
    /// Conventional SMC (spec/000 App. A.3).
    Smc(SmcGains),
    /// Terminal SMC (spec/000 App. A.3).
    Tsmc(SmcGains),
    /// Fast terminal SMC (spec/000 App. A.3).
    Ftsmc(SmcGains),
    /// Predefined-time NTSMC with RBF network (spec/001, Groups 1–3).
    PtNtsmc(PtNtsmcGains),
    /// Traditional NN-NTSMC (spec/001 Group 4).
    NnNtsmc(NnNtsmcGains),
    /// Adaptive fast terminal SMC with wavelet network (spec/002).
    AftsmcWnn(AftsmcWnnGains),
    /// CAFNTSMFTC (spec/003).
    CafntsmFtc(CafntsmFtcGains),
    /// ANFTSMC (spec/003 comparison).
    Anftsmc(AnftsmcGains),
    /// Li fixed-time controller (spec/003 comparison).
    LiFixedTime(LiFixedTimeGains),
    /// SMFAT, state feedback (spec/004 Eq. 23).
    Smfat(SmfatGains),
    /// OMFAT, output feedback (spec/004 Eq. 41).
    Omfat(OmfatGains),
    /// Conventional FAT (spec/004 comparison).
    Fat(FatGains),
    /// Model-based DINTSMC (spec/004 Eq. 18).
    Dintsmc(DintsmcGains),
}

/// What a law may use besides its gains.
pub struct Context<const N: usize> {
    /// The nominal model (the plant crate's model with nominal parameters).
    pub nominal: Box<dyn Dynamics<N>>,
    /// Control period (s).
    pub dt: f64,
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
        }
    }

    /// Checks gain lengths against `dof` and the ranges each law requires;
    /// `e0 = q(0) − q_d(0)` for laws with conditions on the initial error.
    pub fn validate(&self, dof: usize, e0: &[f64]) -> Result<(), ConfigError> {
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
                    return Err(ConfigError::new("controller.omega", format!("{} is outside (1/2, 1)", g.omega)));
                }
                if !(g.xi > 1.0 && g.gamma > 0.0 && g.alpha > 0.0 && g.rho > 0.0 && g.rho < 1.0) {
                    return Err(ConfigError::new("controller.xi", "needs xi > 1, gamma, alpha > 0, rho in (0, 1)"));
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
        }
    }

    /// Builds the law.
    pub fn build<const N: usize>(&self, cx: Context<N>) -> Box<dyn Law<N>> {
        let (m, dt) = (cx.nominal, cx.dt);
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
            ControllerSpec::AftsmcWnn(g) => Box::new(AftsmcWnn::new(g, dt)),
            ControllerSpec::CafntsmFtc(g) => Box::new(CafntsmFtc::new(g, m, dt)),
            ControllerSpec::Anftsmc(g) => Box::new(Anftsmc::new(g, m, dt)),
            ControllerSpec::LiFixedTime(g) => Box::new(LiFixedTime::new(g, m, dt)),
            ControllerSpec::Smfat(g) => Box::new(Mfat::new(&g.0, dt)),
            ControllerSpec::Omfat(g) => Box::new(Mfat::new(&g.0, dt)),
            ControllerSpec::Fat(g) => Box::new(Fat::new(g, dt)),
            ControllerSpec::Dintsmc(g) => Box::new(Dintsmc::new(g, m, dt)),
        }
    }
}
