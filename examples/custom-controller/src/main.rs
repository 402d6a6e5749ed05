//! `custom-pd --kp KP --kd KD`: a user's own PD law, `τ = −Kp e − Kd ė`
//! with `e = q̂ − q_ref`, as an external cosim controller. cosim starts it
//! for a scenario with `[controller] kind = "external"` (see
//! configs/examples/custom-pd.toml); it joins the run named by `COSIM_RUN`
//! and answers every step. `KP` and `KD` are one value for every joint or a
//! comma-separated list, one per joint.
//!
//! With the gains of a built-in `kind = "pd"` it writes the same trace,
//! byte for byte (tests/external.rs).

use std::process::ExitCode;

use graph::nodes::ControllerNode;

/// Gains of one joint count: one value for all, or one per joint.
fn gains(list: &str, dof: usize, name: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = list
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|_| format!("{name} {list:?}: not a number list")))
        .collect::<Result<_, _>>()?;
    match v.len() {
        1 => Ok(vec![v[0]; dof]),
        n if n == dof => Ok(v),
        n => Err(format!("{name} has {n} values, the robot has {dof} joints")),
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
    let (kp, kd) = match (arg(&args, "--kp"), arg(&args, "--kd")) {
        (Ok(p), Ok(d)) => (p, d),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("custom-pd: {e}");
            return ExitCode::from(2);
        }
    };
    let mut node = match ControllerNode::from_env() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("custom-pd: {e}");
            return ExitCode::FAILURE;
        }
    };
    let n = node.dof();
    let (kp, kd) = match (gains(&kp, n, "--kp"), gains(&kd, n, "--kd")) {
        (Ok(p), Ok(d)) => (p, d),
        (Err(e), _) | (_, Err(e)) => {
            let e = node.fail(e);
            eprintln!("custom-pd: {e}");
            return ExitCode::FAILURE;
        }
    };
    // Fixed-size buffers: no allocation per step.
    let (mut tau, mut s) = ([0.0; 7], [0.0; 7]);
    loop {
        let step = match node.next() {
            Ok(Some(step)) => step,
            Ok(None) => return ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("custom-pd: {e}");
                return ExitCode::FAILURE;
            }
        };
        let (q, qd, qr, qdr) = (step.q(), step.qd(), step.q_ref(), step.qd_ref());
        for i in 0..n {
            let e = q[i] - qr[i];
            let ed = qd[i] - qdr[i];
            tau[i] = -kp[i] * e - kd[i] * ed;
            s[i] = ed + e;
        }
        if let Err(e) = node.reply_with(&tau[..n], &s[..n]) {
            eprintln!("custom-pd: {e}");
            return ExitCode::FAILURE;
        }
    }
}
