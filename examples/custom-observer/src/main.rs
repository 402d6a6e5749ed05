//! `custom-fd --cutoff-hz F`: a user's own velocity observer, the backward
//! difference of the measured position through a first-order low-pass of
//! cut-off `F` Hz, as an external cosim observer. cosim starts it for a
//! scenario with `[observer] kind = "external"` (see
//! configs/examples/custom-fd.toml); it joins the run named by `COSIM_RUN`
//! and answers every measurement with q̂ = q and the filtered q̂̇.
//!
//! The observer is a plain struct implementing `Observer` (as a built-in
//! one is), run as the graph's observer node by `run_observer`; the same
//! struct runs in-process through `observer::Estimator::with` (the test
//! below). With the cut-off of a built-in `kind = "finite_difference"` it
//! writes the same trace, byte for byte (tests/external.rs).

use std::process::ExitCode;

use node::{JoinedRun, Observer, ObserverBuilder, Vector, run_observer};

fn cutoff(args: &[String]) -> Result<f64, String> {
    let usage = "usage: custom-fd --cutoff-hz F";
    let v = args.iter().position(|a| a == "--cutoff-hz").and_then(|i| args.get(i + 1)).ok_or(usage)?;
    match v.parse::<f64>() {
        Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
        _ => Err(format!("--cutoff-hz {v:?}: a frequency > 0 (Hz)")),
    }
}

/// `v ← v + α (Δq/dt − v)`, `α = dt / (dt + τ_f)`, `τ_f = 1 / (2π f)`;
/// zero until the second sample.
struct FilteredDifference<const N: usize> {
    alpha: f64,
    dt: f64,
    last: Option<Vector<N>>,
    v: Vector<N>,
}

impl<const N: usize> Observer<N> for FilteredDifference<N> {
    fn update(&mut self, q: &Vector<N>, _qd: &Vector<N>, _tau: &Vector<N>) -> (Vector<N>, Vector<N>) {
        if let Some(last) = self.last {
            for i in 0..N {
                let raw = (q[i] - last[i]) / self.dt;
                self.v[i] += (raw - self.v[i]) * self.alpha;
            }
        }
        self.last = Some(*q);
        (*q, self.v)
    }
}

/// The cut-off (Hz).
struct Cutoff(f64);

impl Cutoff {
    fn observer<const N: usize>(&self, dt: f64) -> FilteredDifference<N> {
        let alpha = dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * self.0));
        FilteredDifference { alpha, dt, last: None, v: Vector::zeros() }
    }
}

impl ObserverBuilder for Cutoff {
    fn build<const N: usize>(&self, run: &JoinedRun) -> Result<Box<dyn Observer<N>>, String> {
        Ok(Box::new(self.observer::<N>(run.period())))
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fc = match cutoff(&args) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("custom-fd: {e}");
            return ExitCode::from(2);
        }
    };
    match run_observer(&Cutoff(fc)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("custom-fd: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In-process, through the engine's own `Estimator`, the struct gives
    /// the built-in `finite_difference` estimate bit for bit.
    #[test]
    fn in_process_it_is_the_built_in_finite_difference() {
        let dt = 1e-3;
        let mut mine = observer::Estimator::<3>::with(Box::new(Cutoff(50.0).observer::<3>(dt)));
        let mut builtin = observer::Estimator::<3>::new(&observer::ObserverSpec::FiniteDifference { cutoff_hz: 50.0 }, dt);
        let mut m = bus::Measurement { dof: 3, ..Default::default() };
        for k in 0..500 {
            let t = k as f64 * dt;
            m.h = bus::Header::new(1, k, k as i64 * 1_000_000);
            m.q[..3].copy_from_slice(&[t.sin(), (2.0 * t).cos(), t * t]);
            let (a, b) = (mine.update(&m), builtin.update(&m));
            assert_eq!(a, b, "step {k}");
        }
        assert!(builtin.update(&m).qd[0] != 0.0, "the estimate moves: the comparison proves something");
    }
}
