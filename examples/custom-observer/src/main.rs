//! `custom-fd --cutoff-hz F`: a user's own velocity observer, the backward
//! difference of the measured position through a first-order low-pass of
//! cut-off `F` Hz, as an external cosim observer. cosim starts it for a
//! scenario with `[observer] kind = "external"` (see
//! configs/examples/custom-fd.toml); it joins the run named by `COSIM_RUN`
//! and answers every measurement with q̂ = q and the filtered q̂̇.
//!
//! With the cut-off of a built-in `kind = "finite_difference"` it writes the
//! same trace, byte for byte (tests/external.rs).

use std::process::ExitCode;

use graph::nodes::ObserverNode;

fn cutoff(args: &[String]) -> Result<f64, String> {
    let usage = "usage: custom-fd --cutoff-hz F";
    let v = args.iter().position(|a| a == "--cutoff-hz").and_then(|i| args.get(i + 1)).ok_or(usage)?;
    match v.parse::<f64>() {
        Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
        _ => Err(format!("--cutoff-hz {v:?}: a frequency > 0 (Hz)")),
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
    let mut node = match ObserverNode::from_env() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("custom-fd: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (n, dt) = (node.dof(), node.period());
    // v ← v + α (Δq/dt − v), α = dt / (dt + τ_f), τ_f = 1 / (2π f).
    let alpha = dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * fc));
    // Fixed-size buffers: no allocation per step.
    let (mut last, mut v) = ([0.0; 7], [0.0; 7]);
    let mut first = true;
    loop {
        let step = match node.next() {
            Some(Ok(step)) => step,
            None => return ExitCode::SUCCESS,
            Some(Err(e)) => {
                eprintln!("custom-fd: {e}");
                return ExitCode::FAILURE;
            }
        };
        let q = step.q();
        for i in 0..n {
            if !first {
                let raw = (q[i] - last[i]) / dt;
                v[i] += (raw - v[i]) * alpha;
            }
            last[i] = q[i];
        }
        first = false;
        if let Err(e) = node.reply(q, &v[..n]) {
            eprintln!("custom-fd: {e}");
            return ExitCode::FAILURE;
        }
    }
}
