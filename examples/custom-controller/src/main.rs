//! `custom-pd --kp KP --kd KD`: a user's own PD law, `τ = −Kp e − Kd ė`
//! with `e = q̂ − q_ref`, as an external cosim controller. The law is a
//! plain struct implementing [`Law`], the trait every built-in law of the
//! `controller` crate implements, for any joint count; [`run_law`] runs it
//! as the graph's controller node. cosim starts it for a scenario with
//! `[controller] kind = "external"` (see configs/examples/custom-pd.toml);
//! it joins the run named by `COSIM_RUN` and answers every step. `KP` and
//! `KD` are one value for every joint or a comma-separated list, one per
//! joint.
//!
//! With the gains of a built-in `kind = "pd"` it writes the same trace,
//! byte for byte (tests/external.rs).

use std::process::ExitCode;

use node::{JoinedRun, Law, LawBuilder, Output, RefPoint, Vector, run_law};

/// The PD law on `N` joints.
struct Pd<const N: usize> {
    kp: Vector<N>,
    kd: Vector<N>,
}

impl<const N: usize> Law<N> for Pd<N> {
    fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
        let (e, ed) = (q - r.q, qd - r.qd);
        let tau = -self.kp.component_mul(&e) - self.kd.component_mul(&ed);
        Output { s: ed + e, ..Output::torque(tau) }
    }
}

/// The gains as given on the command line, resolved once the joint count is known.
struct Gains {
    kp: String,
    kd: String,
}

/// One value for all `n` joints, or one per joint.
fn per_joint<const N: usize>(list: &str, name: &str) -> Result<Vector<N>, String> {
    let v: Vec<f64> = list
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|_| format!("{name} {list:?}: not a number list")))
        .collect::<Result<_, _>>()?;
    match v.len() {
        1 => Ok(Vector::repeat(v[0])),
        n if n == N => Ok(Vector::from_column_slice(&v)),
        n => Err(format!("{name} has {n} values, the robot has {N} joints")),
    }
}

impl LawBuilder for Gains {
    fn build<const N: usize>(&self, _run: &JoinedRun) -> Result<Box<dyn Law<N>>, String> {
        Ok(Box::new(Pd::<N> { kp: per_joint(&self.kp, "--kp")?, kd: per_joint(&self.kd, "--kd")? }))
    }
}

fn arg(args: &[String], name: &str) -> Result<String, String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .cloned()
        .ok_or_else(|| format!("usage: custom-pd --kp KP --kd KD (missing {name})"))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let gains = match (arg(&args, "--kp"), arg(&args, "--kd")) {
        (Ok(kp), Ok(kd)) => Gains { kp, kd },
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("custom-pd: {e}");
            return ExitCode::from(2);
        }
    };
    match run_law(&gains) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("custom-pd: {e}");
            ExitCode::FAILURE
        }
    }
}
