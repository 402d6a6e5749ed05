//! `cosim fault`: live commands to a running graph.

use std::process::ExitCode;
use std::time::Duration;

use clap::ValueEnum;
use supervisor::live::{LiveCommand, LiveFault};

use crate::input::bad;

/// `cosim fault` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Run id (see `cosim ps`).
    run: String,
    /// Where the fault acts [default: actuator; with --clear: every target].
    #[arg(long, value_enum)]
    target: Option<Target>,
    /// Joint (1-based); every joint if omitted.
    #[arg(long)]
    joint: Option<u32>,
    /// Actuator: lost fraction of effectiveness, loss ∈ [0, 1] (the remaining effectiveness is ρ = 1 − loss).
    #[arg(long)]
    loss: Option<f64>,
    /// Actuator (N·m) or sensor (rad): additive bias.
    #[arg(long)]
    bias: Option<f64>,
    /// Actuator: amplitude of a sinusoidal bias, f = bias + A·sin(ω t) (N·m).
    #[arg(long = "bias-amplitude")]
    bias_amplitude: Option<f64>,
    /// Actuator: angular frequency ω of that bias (rad/s).
    #[arg(long = "bias-omega")]
    bias_omega: Option<f64>,
    /// Actuator: torque stuck at this value (N·m).
    #[arg(long)]
    stuck: Option<f64>,
    /// Actuator: symmetric saturation limit (N·m).
    #[arg(long)]
    saturation: Option<f64>,
    /// Actuator: total loss.
    #[arg(long)]
    total: bool,
    /// Sensor: Gaussian noise standard deviation σ (rad) (TOML `noise_std`).
    #[arg(long = "noise-std", alias = "noise")]
    noise_std: Option<f64>,
    /// Sensor: dropout probability.
    #[arg(long)]
    dropout: Option<f64>,
    /// Sensor: encoder resolution (rad).
    #[arg(long)]
    quantization: Option<f64>,
    /// Link: extra latency (s, or e.g. 2ms).
    #[arg(long, value_parser = supervisor::units::parse_secs)]
    latency: Option<f64>,
    /// Link: extra latency drawn uniformly in [0, jitter) each step (s, or e.g. 1ms).
    #[arg(long, value_parser = supervisor::units::parse_secs)]
    jitter: Option<f64>,
    /// Link: drop probability.
    #[arg(long)]
    drop: Option<f64>,
    /// Onset time (s, or e.g. 5s, 1500ms) (TOML `start`); `now` (the default) is the next step.
    #[arg(long = "start", alias = "at", value_name = "T|now")]
    start: Option<String>,
    /// Exponential onset rate κ: β = 1 − exp(−κ(t − T0)).
    #[arg(long)]
    ramp: Option<f64>,
    /// End time (s, or e.g. 8s) (TOML `end`); never if omitted.
    #[arg(long = "end", alias = "until", value_name = "T", value_parser = supervisor::units::parse_secs)]
    end: Option<f64>,
    /// End the matching faults (target and joint, if given) now.
    #[arg(long, conflicts_with_all = ["loss", "bias", "bias_amplitude", "bias_omega", "stuck", "saturation", "total", "noise_std", "dropout", "quantization", "latency", "jitter", "drop", "pause", "resume"])]
    clear: bool,
    /// Pause the run at the next step boundary.
    #[arg(long, conflicts_with = "resume")]
    pause: bool,
    /// Resume a paused run.
    #[arg(long)]
    resume: bool,
    /// Only report the run's step, time and active faults.
    #[arg(long)]
    status: bool,
    /// How long to wait for the supervisor's answer (s): it answers at a
    /// step boundary, later on a loaded machine.
    #[arg(long, default_value_t = 15.0, value_parser = timeout)]
    timeout: f64,
}

/// A `--timeout`: finite, in (0, 3600] s.
fn timeout(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v > 0.0 && v <= 3600.0 { Ok(v) } else { Err(format!("{v} is not in (0, 3600] s")) }
}

/// Where a live fault acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Target {
    /// The torque the drive applies.
    Actuator,
    /// The measured joint positions.
    Sensor,
    /// The link between the graph's processes (timing, drops).
    Link,
}

impl Target {
    fn code(self) -> u8 {
        match self {
            Target::Actuator => 0,
            Target::Sensor => 1,
            Target::Link => 2,
        }
    }
}

fn command(a: &Args) -> Result<LiveCommand, String> {
    if a.status {
        return Ok(LiveCommand::Status);
    }
    if a.pause {
        return Ok(LiveCommand::Pause);
    }
    if a.resume {
        return Ok(LiveCommand::Resume);
    }
    if a.clear {
        return Ok(LiveCommand::Clear { target: a.target.map(Target::code), joint: a.joint });
    }
    let target = a.target.unwrap_or(Target::Actuator).code();
    let at = match a.start.as_deref() {
        None | Some("now") => None,
        Some(v) => Some(supervisor::units::parse_secs(v).map_err(|e| format!("--start: {e}; or `now`"))?),
    };
    let f = LiveFault {
        target,
        joint: a.joint,
        at,
        until: a.end,
        ramp: a.ramp,
        loss: a.loss,
        bias: a.bias,
        bias_amplitude: a.bias_amplitude,
        bias_omega: a.bias_omega,
        stuck: a.stuck,
        saturation: a.saturation,
        total: a.total,
        noise_std: a.noise_std,
        dropout: a.dropout,
        quantization: a.quantization,
        latency: a.latency,
        jitter: a.jitter,
        drop: a.drop,
    };
    if f == (LiveFault { target, joint: a.joint, at, until: a.end, ramp: a.ramp, ..LiveFault::default() }) {
        return Err("give a fault (--loss, --bias, --bias-amplitude with --bias-omega, --stuck, --saturation, --total, --noise-std, --dropout, --quantization, --latency, --jitter, --drop), or --clear, --pause, --resume, --status".into());
    }
    Ok(LiveCommand::Inject(f))
}

/// Runs `cosim fault`.
pub fn run(a: Args) -> ExitCode {
    graph::transport::quiet_iceoryx();
    let cmd = match command(&a) {
        Ok(c) => c,
        Err(e) => return bad(e),
    };
    match graph::live::request(&a.run, &supervisor::live::encode(&cmd), Duration::from_secs_f64(a.timeout)) {
        Ok(ack) if ack.accepted != 0 => {
            println!("{}: {}", a.run, ack.text());
            ExitCode::SUCCESS
        }
        Ok(ack) => bad(format!("{}: refused: {}", a.run, ack.text())),
        Err(e) => bad(format!("{}: {e}", a.run)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn inject(argv: &[&str]) -> Result<LiveFault, String> {
        let a = Cli::try_parse_from(std::iter::once("fault").chain(argv.iter().copied())).map_err(|e| e.to_string())?.args;
        match command(&a)? {
            LiveCommand::Inject(f) => Ok(f),
            other => Err(format!("not an injection: {other:?}")),
        }
    }

    #[test]
    fn start_and_end_take_a_unit_as_latency_does() {
        let f = inject(&["run-x", "--bias", "1", "--start", "5s", "--end", "5500ms", "--latency", "2ms"]).unwrap();
        assert_eq!((f.at, f.until, f.latency), (Some(5.0), Some(5.5), Some(2e-3)));
        assert_eq!(inject(&["run-x", "--bias", "1", "--start", "1e-1"]).unwrap().at, Some(0.1));
        assert_eq!(inject(&["run-x", "--bias", "1", "--start", "now"]).unwrap().at, None);
        let e = inject(&["run-x", "--bias", "1", "--start", "5h"]).unwrap_err();
        assert!(e.contains("--start") && e.contains("min") && e.contains("now"), "{e}");
    }
}
