//! A model-exchange FMU integrated by cosim's integrators: its continuous
//! states advanced by `timing.integrator` over each segment the caller
//! gives (the plant's or the drive's, split at every instant at which an
//! input changes; the controller's substeps of each period), with the derivatives the FMU computes at the time,
//! states and inputs set (docs/guide/fmi.md).
//!
//! Events end the piece of a segment they fall in: a time event at the
//! time the FMU asks for; a state event where an event indicator changes
//! sign (`z > 0` to `z ≤ 0` or back), located by bisection to 1e-13 s
//! (relative to t beyond 1 s) on states integrated again from the piece's
//! start; a step event where the FMU asks for one after a step. At each,
//! the FMU updates its discrete states and cosim reads its states again.

use plant::FieldError;
use plant::integrator::{Integrator, Method, Stages};

/// The integrator of a model-exchange FMU's states.
pub struct Exchange {
    integrator: Integrator,
    x: Vec<f64>,
    stages: Stages,
    /// The states at the start of the piece being integrated.
    x0: Vec<f64>,
    /// The event indicators where the last piece ended, and scratch.
    z: Vec<f64>,
    z1: Vec<f64>,
}

/// The most pieces (events) in one segment before the FMU is declared stuck.
const MAX_PIECES: usize = 10_000;

/// Whether an indicator changed sign between `a` and `b`.
fn crossed(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).any(|(a, b)| (*a > 0.0) != (*b > 0.0))
}

impl Exchange {
    /// For `fmu`, opened for the scenario's table `table` (`plant.fmu`,
    /// `drive.fmu`, `controller`) and initialised: none if it steps itself (co-simulation),
    /// else its states' integrator. Semi-implicit Euler is refused under
    /// `timing.integrator`.
    pub fn for_fmu(fmu: &mut fmi::Fmu, integrator: Integrator, table: &str) -> Result<Option<Exchange>, FieldError> {
        if fmu.interface() == fmi::Interface::CoSimulation {
            return Ok(None);
        }
        if integrator.method == Method::SemiImplicitEuler {
            return Err(FieldError::new(
                "timing.integrator",
                format!(
                    "semi_implicit_euler needs cosim's own (q, q̇) split, which the model-exchange FMU {} does not give: use euler, rk4 or dopri5",
                    fmu.file()
                ),
            ));
        }
        Exchange::new(fmu, integrator).map(Some).map_err(|e| FieldError::new(format!("{table}.path"), e.to_string()))
    }

    /// For `fmu`, instantiated for model exchange and initialised: reads
    /// its states and event indicators. `integrator` must not be
    /// semi-implicit Euler (it needs the `(q, v)` split; the scenario refuses it).
    pub fn new(fmu: &mut fmi::Fmu, integrator: Integrator) -> Result<Exchange, fmi::FmuError> {
        debug_assert_ne!(integrator.method, Method::SemiImplicitEuler, "refused by the scenario");
        let (nx, nz) = fmu.sizes()?;
        let mut x = vec![0.0; nx];
        fmu.states(&mut x)?;
        let mut z = vec![0.0; nz];
        if nz > 0 {
            fmu.event_indicators(&mut z)?;
        }
        Ok(Exchange { integrator, x0: x.clone(), x, stages: Stages::new(nx), z1: z.clone(), z })
    }

    /// Integrates `fmu`'s states from `t` by `h` (s) under the inputs set,
    /// handling the events on the way, and leaves it at `t + h` with the
    /// states reached, so that its outputs are theirs.
    pub fn advance(&mut self, fmu: &mut fmi::Fmu, t: f64, h: f64) -> Result<(), fmi::FmuError> {
        let end = t + h;
        let mut from = t;
        for _ in 0..MAX_PIECES {
            // A time event ends the piece: at the end if it is that close.
            let close = 1e-13 * end.abs().max(1.0);
            let timed = fmu.next_time_event().filter(|te| *te <= end + close);
            let stop = timed.map_or(end, |te| if te >= end - close { end } else { te.max(from) });
            self.x0.copy_from_slice(&self.x);
            // The whole segment by `h` itself, so that no rounding of `end − t` enters.
            let dt = if from == t && stop == end { h } else { stop - from };
            self.integrate(fmu, from, dt)?;
            let mut event = timed.is_some();
            let mut reached = stop;
            if !self.z.is_empty() {
                self.indicators_at(fmu, stop)?;
                if crossed(&self.z, &self.z1) {
                    reached = self.locate(fmu, from, stop)?;
                    event = true;
                }
            }
            fmu.set_time(reached)?;
            fmu.set_states(&self.x)?;
            let event = fmu.completed_integrator_step()? || event;
            if event {
                fmu.event()?;
                fmu.states(&mut self.x)?;
            }
            // The indicators where the piece ends: read at `stop`, unless an event moved it or the states.
            if event && !self.z.is_empty() {
                fmu.event_indicators(&mut self.z)?;
            } else if !event {
                std::mem::swap(&mut self.z, &mut self.z1);
            }
            if reached >= end {
                return Ok(());
            }
            from = reached;
        }
        Err(fmi::FmuError {
            file: fmu.file().to_string(),
            kind: fmi::FmuErrorKind::Event(format!("more than {MAX_PIECES} events between t = {t} s and {end} s")),
        })
    }

    /// `x` from `x0` at `from`, by `dt`.
    fn integrate(&mut self, fmu: &mut fmi::Fmu, from: f64, dt: f64) -> Result<(), fmi::FmuError> {
        let Exchange { integrator, x, x0, stages, .. } = self;
        x.copy_from_slice(x0);
        integrator.step_states(from, dt, x, stages, |t, x, dx| {
            fmu.set_time(t)?;
            fmu.set_states(x)?;
            fmu.derivatives(dx)
        })
    }

    /// The indicators at `t` with the states `x` into `z1`.
    fn indicators_at(&mut self, fmu: &mut fmi::Fmu, t: f64) -> Result<(), fmi::FmuError> {
        fmu.set_time(t)?;
        fmu.set_states(&self.x)?;
        fmu.event_indicators(&mut self.z1)
    }

    /// The first instant after `from` at which an indicator has changed
    /// sign, knowing that one has by `to`: bisection, each trial integrated
    /// again from `x0`; leaves `x` there, just past the crossing.
    fn locate(&mut self, fmu: &mut fmi::Fmu, from: f64, to: f64) -> Result<f64, fmi::FmuError> {
        let (mut lo, mut hi) = (from, to);
        let width = 1e-13 * to.abs().max(1.0);
        while hi - lo > width {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            self.integrate(fmu, from, mid - from)?;
            self.indicators_at(fmu, mid)?;
            if crossed(&self.z, &self.z1) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.integrate(fmu, from, hi - from)?;
        Ok(hi)
    }

    /// Its continuous states.
    pub fn states(&self) -> &[f64] {
        &self.x
    }
}
