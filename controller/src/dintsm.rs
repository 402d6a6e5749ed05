//! The double-integral nonsingular terminal sliding variable of docs/papers/004.md
//! §5.1, shared by SMFAT, OMFAT and the model-based DINTSMC.
//!
//! - `S-REC` (default, ASSUMPTION A4): `η = λė + λ1 e + λ2 ∫sig^β(e)`, i.e.
//!   `α = λq̇d − λ1 e − λ2 I`, `ζ = λq̈d − λ1 ė − λ2 sig^β(e)`, `İ = sig^β(e)`.
//! - `S-LIT` (the printed Eq. 2): `α = λq̇d − λ1 Ia − λ2 Ib`,
//!   `ζ = λq̈d − λ1 ė − λ2 sig^β(ė)`, `İa = ė` with `Ia(0) = e(0)` (A5),
//!   `İb = sig^β(ė)`. It only proves ė → 0 and leaves a steady offset.
//!
//! In both, `η = λ q̇ − α` (A11 restores λ in η̂).

use serde::{Deserialize, Serialize};

use plant::Vector;
use plant::math::sig;

use crate::reference::RefPoint;

/// Which sliding variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum SurfaceForm {
    /// The convergent reading S-REC.
    #[default]
    Recommended,
    /// The printed Eq. 2 (S-LIT).
    Literal,
}

/// Gains λ, λ1, λ2, β of the variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DintsmGains {
    /// λ.
    pub lambda: f64,
    /// λ1.
    pub lambda1: f64,
    /// λ2.
    pub lambda2: f64,
    /// β.
    pub beta: f64,
}

/// The variable's integrator state.
#[derive(Clone, Copy, Debug)]
pub struct Dintsm<const N: usize> {
    /// Gains.
    pub g: DintsmGains,
    /// Form.
    pub form: SurfaceForm,
    ia: Vector<N>,
    ib: Vector<N>,
    started: bool,
}

/// `α`, `ζ` and `η` at one step.
#[derive(Clone, Copy, Debug)]
pub struct Terms<const N: usize> {
    /// α (virtual velocity times λ).
    pub alpha: Vector<N>,
    /// ζ = α̇.
    pub zeta: Vector<N>,
    /// η = λ q̇ − α.
    pub eta: Vector<N>,
}

impl<const N: usize> Dintsm<N> {
    /// A fresh variable.
    pub fn new(g: DintsmGains, form: SurfaceForm) -> Self {
        Dintsm { g, form, ia: Vector::zeros(), ib: Vector::zeros(), started: false }
    }

    /// The terms for error `e`, rate `ed` (from velocity `v`), reference `r`.
    pub fn terms(&mut self, e: &Vector<N>, ed: &Vector<N>, v: &Vector<N>, r: &RefPoint<N>) -> Terms<N> {
        let g = self.g;
        if !self.started {
            self.started = true;
            if self.form == SurfaceForm::Literal {
                self.ia = *e;
            }
        }
        let (alpha, zeta) = match self.form {
            SurfaceForm::Recommended => (
                r.qd * g.lambda - e * g.lambda1 - self.ib * g.lambda2,
                r.qdd * g.lambda - ed * g.lambda1 - e.map(|x| sig(x, g.beta)) * g.lambda2,
            ),
            SurfaceForm::Literal => (
                r.qd * g.lambda - self.ia * g.lambda1 - self.ib * g.lambda2,
                r.qdd * g.lambda - ed * g.lambda1 - ed.map(|x| sig(x, g.beta)) * g.lambda2,
            ),
        };
        Terms { alpha, zeta, eta: v * g.lambda - alpha }
    }

    /// Advances the integrators by `dt` (forward Euler).
    pub fn advance(&mut self, e: &Vector<N>, ed: &Vector<N>, dt: f64) {
        match self.form {
            SurfaceForm::Recommended => self.ib += e.map(|x| sig(x, self.g.beta)) * dt,
            SurfaceForm::Literal => {
                self.ia += ed * dt;
                self.ib += ed.map(|x| sig(x, self.g.beta)) * dt;
            }
        }
    }
}
