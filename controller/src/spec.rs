//! `[controller]`: the law and its gains, selected by `kind`.

use serde::{Deserialize, Serialize};

use plant::Dynamics;

use crate::baseline::{Ctc, CtcGains, Pd, PdGains};
use crate::law::Law;
use crate::ConfigError;

/// Every selectable law with its gains (defaults are the specs').
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerSpec {
    /// PD.
    Pd(PdGains),
    /// PD with nominal gravity compensation.
    PdGravity(PdGains),
    /// Computed-torque control.
    Ctc(CtcGains),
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
        }
    }

    /// Checks gain lengths against `dof` and the ranges each law requires;
    /// `e0 = q(0) − q_d(0)` for laws with conditions on the initial error.
    pub fn validate(&self, dof: usize, e0: &[f64]) -> Result<(), ConfigError> {
        let _ = e0;
        let pos = |v: f64| v >= 0.0;
        match self {
            ControllerSpec::Pd(g) | ControllerSpec::PdGravity(g) => {
                g.kp.check("controller.kp", dof, pos, "must be ≥ 0")?;
                g.kd.check("controller.kd", dof, pos, "must be ≥ 0")?;
            }
            ControllerSpec::Ctc(g) => {
                g.kp.check("controller.kp", dof, pos, "must be ≥ 0")?;
                g.kd.check("controller.kd", dof, pos, "must be ≥ 0")?;
            }
        }
        Ok(())
    }

    /// Builds the law.
    pub fn build<const N: usize>(&self, cx: Context<N>) -> Box<dyn Law<N>> {
        match self {
            ControllerSpec::Pd(g) => Box::new(Pd::new(g, None)),
            ControllerSpec::PdGravity(g) => Box::new(Pd::new(g, Some(cx.nominal))),
            ControllerSpec::Ctc(g) => Box::new(Ctc::new(g, cx.nominal)),
        }
    }
}
