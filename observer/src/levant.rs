//! Second-order Levant robust exact differentiator, per joint (docs/papers/004.md §4,
//! Eq. 37), integrated by forward Euler:
//!
//! ```text
//! v0 = −ι1 sig^{2/3}(φ0 − q) + φ1
//! v1 = −ι2 sig^{1/2}(φ1 − v0) + φ2
//! φ̇0 = v0,  φ̇1 = v1,  φ̇2 = −ι3 sign(φ2 − v1)
//! ```
//!
//! Gains `ι1 = 3 ι^{1/3}`, `ι3 = 1.1 ι` and `ι2 = 1.5 ι^{1/3}` as printed
//! (twice) in the paper; Levant's standard `ι2 = 1.5 ι^{1/2}` is
//! [`GainForm::Standard`] (docs/papers/004.md A6). Initial state `φ0 = q(0)`, `φ1 = φ2 = 0`.

use nalgebra::SVector;
use plant::math::{sig, sign};
use serde::{Deserialize, Serialize};

/// Which ι2 the differentiator uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum GainForm {
    /// ι2 = 1.5 ι^(1/3), as printed in docs/papers/004.md.
    #[default]
    Printed,
    /// ι2 = 1.5 ι^(1/2), Levant (2003).
    Standard,
}

/// The differentiator state of `N` joints.
#[derive(Clone, Debug)]
pub struct Levant<const N: usize> {
    /// Gains ι1, ι2, ι3.
    pub gains: [f64; 3],
    dt: f64,
    substeps: u32,
    phi: [SVector<f64, N>; 3],
    started: bool,
}

impl<const N: usize> Levant<N> {
    /// A differentiator with Lipschitz constant `iota`, run with `substeps`
    /// Euler steps per control period `dt`.
    pub fn new(iota: f64, form: GainForm, dt: f64, substeps: u32) -> Self {
        let i2 = match form {
            GainForm::Printed => 1.5 * iota.cbrt(),
            GainForm::Standard => 1.5 * iota.sqrt(),
        };
        Levant { gains: [3.0 * iota.cbrt(), i2, 1.1 * iota], dt, substeps: substeps.max(1), phi: [SVector::zeros(); 3], started: false }
    }

    /// Estimates `(q̂, q̂̇, q̂̈)`.
    pub fn state(&self) -> &[SVector<f64, N>; 3] {
        &self.phi
    }

    /// Feeds the measured position; returns the velocity estimate `φ1` used
    /// by the controller at this step (before the state is advanced).
    pub fn update(&mut self, q: &SVector<f64, N>) -> SVector<f64, N> {
        if !self.started {
            self.phi[0] = *q;
            self.started = true;
        }
        let out = self.phi[1];
        let h = self.dt / self.substeps as f64;
        let [l1, l2, l3] = self.gains;
        for _ in 0..self.substeps {
            for i in 0..N {
                let (p0, p1, p2) = (self.phi[0][i], self.phi[1][i], self.phi[2][i]);
                let v0 = -l1 * sig(p0 - q[i], 2.0 / 3.0) + p1;
                let v1 = -l2 * sig(p1 - v0, 0.5) + p2;
                let d2 = -l3 * sign(p2 - v1);
                self.phi[0][i] = p0 + h * v0;
                self.phi[1][i] = p1 + h * v1;
                self.phi[2][i] = p2 + h * d2;
            }
        }
        out
    }
}
