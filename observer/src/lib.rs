//! Velocity observers: what the controller believes about the state.
//!
//! An observer is a plain struct implementing [`Observer`], as a control
//! law implements `controller::law::Law`:
//! - [`Levant`]: the second-order Levant robust exact differentiator of
//!   docs/papers/004.md §4 (the paper's "higher-order sliding-mode observer").
//! - [`FiniteDifference`]: backward difference with a first-order
//!   low-pass filter.
//! - [`PassThrough`]: the measured (true) velocity.
//!
//! [`Estimator`] runs one on the graph's messages. `kind = "external"`
//! ([`ExternalSpec`]) is a user's observer in its own process
//! (docs/protocol.md; `node::run_observer` runs an [`Observer`] there).

pub mod levant;

use bus::{Estimate, Header, Measurement, joints, to_vector};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

pub use levant::{GainForm, Levant};
pub use plant::external::ExternalSpec;

/// `[observer]` of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObserverSpec {
    /// Position and velocity as measured.
    #[default]
    PassThrough,
    /// Backward difference of the position, low-pass filtered.
    FiniteDifference {
        /// Filter cut-off (Hz).
        #[serde(default = "default_cutoff")]
        cutoff_hz: f64,
    },
    /// Levant's second-order differentiator (docs/papers/004.md Eq. 37).
    Levant {
        /// Lipschitz constant ι of q̈ (docs/papers/004.md: 4.2).
        #[serde(default = "default_iota")]
        iota: f64,
        /// ι2 = 1.5 ι^(1/3) as printed, or 1.5 ι^(1/2) as in Levant (2003).
        #[serde(default)]
        gains: GainForm,
        /// Euler substeps per control period (the observer's own rate).
        #[serde(default = "one")]
        substeps: u32,
    },
    /// A user's observer in its own process (docs/protocol.md, "Node
    /// protocol"): cosim starts `command` as the observer node.
    External(ExternalSpec),
}

fn default_cutoff() -> f64 {
    50.0
}
fn default_iota() -> f64 {
    4.2
}
fn one() -> u32 {
    1
}

impl ObserverSpec {
    /// The observer's `kind` name.
    pub fn kind(&self) -> &'static str {
        match self {
            ObserverSpec::PassThrough => "pass_through",
            ObserverSpec::FiniteDifference { .. } => "finite_difference",
            ObserverSpec::Levant { .. } => "levant",
            ObserverSpec::External(_) => "external",
        }
    }

    /// The command of an external observer, if this is one.
    pub fn external(&self) -> Option<&[String]> {
        match self {
            ObserverSpec::External(e) => Some(&e.command),
            _ => None,
        }
    }

    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), plant::FieldError> {
        match self {
            ObserverSpec::PassThrough => Ok(()),
            ObserverSpec::FiniteDifference { cutoff_hz } => {
                if cutoff_hz.is_finite() && *cutoff_hz > 0.0 {
                    Ok(())
                } else {
                    Err(plant::FieldError::new("observer.cutoff_hz", format!("must be > 0, got {cutoff_hz}")))
                }
            }
            ObserverSpec::Levant { iota, substeps, .. } => {
                if !(iota.is_finite() && *iota > 0.0) {
                    Err(plant::FieldError::new("observer.iota", format!("must be > 0, got {iota}")))
                } else if *substeps == 0 || *substeps > 1000 {
                    Err(plant::FieldError::new("observer.substeps", format!("must be in 1..=1000, got {substeps}")))
                } else {
                    Ok(())
                }
            }
            ObserverSpec::External(e) => match e.command.first() {
                Some(p) if !p.is_empty() => Ok(()),
                _ => Err(plant::FieldError::new("observer.command", "needs the program to start, e.g. [\"target/release/custom-fd\"]")),
            },
        }
    }
}

/// A velocity observer of `N` joints: the estimate (q̂, q̂̇) from each
/// measurement, advancing its own state by one control period.
pub trait Observer<const N: usize>: Send {
    /// One update with the measured positions `q` and velocities `qd`
    /// (after the sensor boundary) and the torque last applied, `tau` (for
    /// model-based observers; the built-in ones do not use it).
    fn update(&mut self, q: &SVector<f64, N>, qd: &SVector<f64, N>, tau: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>);
}

/// The measured velocity, as it is.
#[derive(Clone, Copy, Debug, Default)]
pub struct PassThrough;

impl<const N: usize> Observer<N> for PassThrough {
    fn update(&mut self, q: &SVector<f64, N>, qd: &SVector<f64, N>, _tau: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        (*q, *qd)
    }
}

/// Backward difference of the position through a first-order low-pass
/// filter: `v ← v + α ((q − q_prev)/T − v)`, `α = T/(T + τ_f)`,
/// `τ_f = 1/(2π f_c)`; zero until the second sample.
#[derive(Clone, Copy, Debug)]
pub struct FiniteDifference<const N: usize> {
    alpha: f64,
    dt: f64,
    last: Option<SVector<f64, N>>,
    v: SVector<f64, N>,
}

impl<const N: usize> FiniteDifference<N> {
    /// The filter of cut-off `cutoff_hz` at control period `dt` (s).
    pub fn new(cutoff_hz: f64, dt: f64) -> Self {
        let tf = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
        FiniteDifference { alpha: dt / (dt + tf), dt, last: None, v: SVector::zeros() }
    }
}

impl<const N: usize> Observer<N> for FiniteDifference<N> {
    fn update(&mut self, q: &SVector<f64, N>, _qd: &SVector<f64, N>, _tau: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        if let Some(prev) = self.last {
            let raw = (q - prev) / self.dt;
            self.v += (raw - self.v) * self.alpha;
        }
        self.last = Some(*q);
        (*q, self.v)
    }
}

impl<const N: usize> Observer<N> for Levant<N> {
    fn update(&mut self, q: &SVector<f64, N>, _qd: &SVector<f64, N>, _tau: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        (*q, Levant::update(self, q))
    }
}

/// An observer on the graph's messages: a [`Measurement`] in, an
/// [`Estimate`] out.
pub struct Estimator<const N: usize> {
    observer: Box<dyn Observer<N>>,
}

impl<const N: usize> Estimator<N> {
    /// The built-in observer of `spec` for control period `dt` (s). An
    /// external observer has none in this process: check
    /// [`ObserverSpec::external`] first (it panics).
    pub fn new(spec: &ObserverSpec, dt: f64) -> Self {
        Estimator::with(match spec {
            ObserverSpec::PassThrough => Box::new(PassThrough),
            ObserverSpec::FiniteDifference { cutoff_hz } => Box::new(FiniteDifference::<N>::new(*cutoff_hz, dt)),
            ObserverSpec::Levant { iota, gains, substeps } => Box::new(Levant::<N>::new(*iota, *gains, dt, *substeps)),
            ObserverSpec::External(_) => unreachable!("an external observer runs in its own process"),
        })
    }

    /// Runs `observer` (a user's, or a built-in one).
    pub fn with(observer: Box<dyn Observer<N>>) -> Self {
        Estimator { observer }
    }

    /// One update with measurement `y`.
    pub fn update(&mut self, y: &Measurement) -> Estimate {
        let (q, qd) = self.observer.update(&to_vector::<N>(&y.q), &to_vector::<N>(&y.qd), &to_vector::<N>(&y.tau));
        Estimate { h: Header::new(y.h.run, y.h.step, y.h.t), dof: N as u32, _pad: 0, q: joints(&q), qd: joints(&qd) }
    }
}
