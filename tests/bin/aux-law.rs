//! An external controller with diagnostics, for tests/external.rs: a PD law
//! (Kp 200, Kd 30) through `node::run_law` that reports `t_sq` = t²
//! and, per joint, `ehat_i` = q̂_i − q_ref,i: values the test recomputes from
//! the trace's own `t`, `qhat*` and `qref*` columns.

use node::{JoinedRun, Law, LawBuilder, Output, RefPoint, Vector, run_law};

/// `t_sq`, then `ehat_1` … `ehat_N`.
const NAMES: [&str; 8] = ["t_sq", "ehat_1", "ehat_2", "ehat_3", "ehat_4", "ehat_5", "ehat_6", "ehat_7"];

struct Pd<const N: usize>;

impl<const N: usize> Law<N> for Pd<N> {
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let (e, ed) = (q - r.q, qd - r.qd);
        let mut out = Output { s: ed + e, ..Output::torque(-200.0 * e - 30.0 * ed) };
        out.aux[0] = t * t;
        out.aux[1..=N].copy_from_slice(e.as_slice());
        out
    }

    fn aux_names(&self) -> &'static [&'static str] {
        &NAMES[..=N]
    }
}

struct Build;

impl LawBuilder for Build {
    fn build<const N: usize>(&self, _run: &JoinedRun) -> Result<Box<dyn Law<N>>, String> {
        Ok(Box::new(Pd::<N>))
    }
}

fn main() {
    if let Err(e) = run_law(&Build) {
        eprintln!("aux-law: {e}");
        std::process::exit(1);
    }
}
