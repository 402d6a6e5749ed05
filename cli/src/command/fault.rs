//! `cosim fault`: live commands to a running graph.

use std::process::ExitCode;
use std::time::Duration;

use supervisor::faults::{EFFECTS, FaultSpec, Target};
use supervisor::live::LiveCommand;

use crate::input::bad;

/// `cosim fault` arguments: a fault of the scenario's kind
/// ([`FaultSpec`], its keys as flags), or one of the other commands.
#[derive(clap::Args)]
pub struct Args {
    /// Run id (see `cosim ps`).
    run: String,
    #[command(flatten)]
    fault: FaultSpec,
    /// End the matching faults now: those on TARGET (every target if
    /// omitted) acting on --joint (every joint if omitted).
    #[arg(long, value_name = "TARGET", num_args = 0..=1, require_equals = true, conflicts_with_all = ["target", "pause", "resume", "status"])]
    clear: Option<Option<Target>>,
    /// Pause the run at the next step boundary.
    #[arg(long, conflicts_with_all = ["resume", "status"])]
    pause: bool,
    /// Resume a paused run.
    #[arg(long, conflicts_with = "status")]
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

/// The effect flags, for messages: `--loss, --bias, …`.
fn effect_flags() -> String {
    EFFECTS.iter().filter(|e| !e.parameter).map(|e| format!("--{}", e.key.replace('_', "-"))).collect::<Vec<_>>().join(", ")
}

fn command(a: &Args) -> Result<LiveCommand, String> {
    let f = &a.fault;
    let addressed_only = *f == FaultSpec { target: f.target, joint: f.joint, ..FaultSpec::default() };
    let other = if a.status {
        Some(("--status", LiveCommand::Status))
    } else if a.pause {
        Some(("--pause", LiveCommand::Pause))
    } else if a.resume {
        Some(("--resume", LiveCommand::Resume))
    } else {
        a.clear.map(|target| ("--clear", LiveCommand::Clear { target, joint: f.joint }))
    };
    if let Some((flag, cmd)) = other {
        let takes_joint = flag == "--clear";
        if !addressed_only || (f.joint.is_some() && !takes_joint) {
            let what = if takes_joint { "only --joint" } else { "no fault values" };
            return Err(format!("{flag} takes {what}: give a fault in a command of its own"));
        }
        return Ok(cmd);
    }
    if f.kind() == "none" {
        return Err(format!("give a fault ({}), or --clear, --pause, --resume, --status", effect_flags()));
    }
    Ok(LiveCommand::Inject(f.clone()))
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

    fn parse(argv: &[&str]) -> Result<LiveCommand, String> {
        let a = Cli::try_parse_from(std::iter::once("fault").chain(argv.iter().copied())).map_err(|e| e.to_string())?.args;
        command(&a)
    }

    fn inject(argv: &[&str]) -> Result<FaultSpec, String> {
        match parse(argv)? {
            LiveCommand::Inject(f) => Ok(f),
            other => Err(format!("not an injection: {other:?}")),
        }
    }

    #[test]
    fn start_and_end_take_a_unit_as_latency_does() {
        let f = inject(&["run-x", "--target", "link", "--start", "5s", "--end", "5500ms", "--latency", "2ms"]).unwrap();
        assert_eq!((f.start, f.end, f.latency.map(|l| l.0)), (Some(5.0), Some(5.5), Some(2e-3)));
        assert_eq!(inject(&["run-x", "--bias", "1", "--at", "1e-1"]).unwrap().start, Some(0.1));
        assert_eq!(inject(&["run-x", "--bias", "1"]).unwrap().start, None, "no --start: the next step");
        let e = inject(&["run-x", "--bias", "1", "--start", "5h"]).unwrap_err();
        assert!(e.contains("--start") && e.contains("min"), "{e}");
    }

    #[test]
    fn every_effect_is_a_flag_and_reaches_the_wire_as_the_scenario_key() {
        for e in EFFECTS {
            let flag = format!("--{}", e.key.replace('_', "-"));
            let target = e.targets[0].name();
            let mut argv = vec!["run-x", "--target", target, &flag];
            if e.key != "total" {
                argv.push("0.5");
            }
            if e.parameter {
                argv.extend(["--bias-amplitude", "1"]);
            }
            let f = inject(&argv).unwrap_or_else(|err| panic!("{flag}: {err}"));
            let json = serde_json::to_value(&f).unwrap();
            let want = if e.key == "total" { serde_json::json!(true) } else { serde_json::json!(0.5) };
            assert_eq!(json[e.key], want, "{flag} did not set `{}`: {json}", e.key);
        }
    }

    #[test]
    fn clear_takes_a_target_and_a_joint_and_nothing_else() {
        assert_eq!(parse(&["run-x", "--clear"]).unwrap(), LiveCommand::Clear { target: None, joint: None });
        assert_eq!(
            parse(&["run-x", "--clear=sensor", "--joint", "2"]).unwrap(),
            LiveCommand::Clear { target: Some(Target::Sensor), joint: Some(2) }
        );
        assert!(parse(&["run-x", "--clear", "--loss", "0.3"]).unwrap_err().contains("only --joint"));
        assert!(parse(&["run-x", "--clear", "--target", "sensor"]).is_err(), "--target with --clear would be ignored");
        assert!(parse(&["run-x", "--pause", "--joint", "1"]).unwrap_err().contains("no fault values"));
        assert!(parse(&["run-x", "--joint", "1"]).unwrap_err().contains("--deadband"), "the list of effects names every one");
    }
}
