//! `cosim`: run, check and inspect co-simulations of robot manipulators.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use supervisor::run::{default_dir, new_run_id, prepare_dir, run_in_process, Summary};
use supervisor::scenario::{load, Loaded, ScenarioError, DEFAULT_SCENARIO};

/// Co-simulation of robot manipulators under robust, NN-augmented
/// sliding-mode control.
#[derive(Parser)]
#[command(name = "cosim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario and write its run directory (config.toml, trace.csv,
    /// summary.json). With no SCENARIO, runs the embedded default (spec/000
    /// FNN-PPCM on elbow3).
    Run {
        /// Scenario file (TOML).
        scenario: Option<PathBuf>,
        /// Run every part in this process instead of the process graph.
        #[arg(long)]
        in_process: bool,
        /// Output directory [default: runs/<run id>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite an existing, non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Override a scenario key, e.g. --set run.duration=5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Run id [default: scenario name plus a unique suffix].
        #[arg(long)]
        name: Option<String>,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario without running it.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Override a scenario key, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// Exit code for bad input (scenario, arguments).
const BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Run { scenario, in_process: _, out, force, sets, name, json } => {
            let loaded = match read(scenario.as_ref(), &sets) {
                Ok(l) => l,
                Err(e) => return bad(e),
            };
            let run_id = match name {
                Some(n) if bus::names::valid_run_id(&n) => n,
                Some(n) => {
                    eprintln!("error: --name {n:?}: use 1–64 characters of A-Z a-z 0-9 - _ .");
                    return ExitCode::from(BAD_INPUT);
                }
                None => new_run_id(&loaded.scenario.run.name),
            };
            let dir = out.unwrap_or_else(|| default_dir(&run_id));
            if let Err(e) = prepare_dir(&dir, force) {
                eprintln!("error: {e}");
                return ExitCode::from(BAD_INPUT);
            }
            match run_in_process(&loaded, &run_id, &dir) {
                Ok(summary) => report(&summary, &dir, json),
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Check { scenario, sets } => match read(Some(&scenario), &sets) {
            Ok(l) => {
                println!(
                    "{}: ok ({} joints, {} with {}, {} steps)",
                    scenario.display(),
                    l.dof,
                    l.scenario.controller.kind(),
                    l.scenario.observer.kind(),
                    supervisor::engine::step_count(&l.scenario) + 1
                );
                ExitCode::SUCCESS
            }
            Err(e) => bad(e),
        },
    }
}

fn read(path: Option<&PathBuf>, sets: &[String]) -> Result<Loaded, ScenarioError> {
    match path {
        None => load("<embedded default>", DEFAULT_SCENARIO, sets),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| ScenarioError {
                source: p.display().to_string(),
                line: None,
                field: None,
                msg: format!("cannot read: {e}"),
            })?;
            load(&p.display().to_string(), &text, sets)
        }
    }
}

fn bad(e: ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(BAD_INPUT)
}

fn report(s: &Summary, dir: &std::path::Path, json: bool) -> ExitCode {
    if json {
        println!("{}", serde_json::to_string_pretty(s).unwrap_or_default());
    } else {
        println!(
            "{} [{}] {:?}: {} steps, {:.3} s simulated in {:.3} s wall ({:?} engine)",
            s.run_id, s.controller, s.status, s.steps, s.sim_time_s, s.wall_time_s, s.engine
        );
        if let Some(r) = &s.reason {
            println!("  reason: {r}");
        }
        println!("  metrics over [{}, {}] s:", s.window[0], s.window[1]);
        println!("  {:>5} {:>12} {:>12} {:>10} {:>11} {:>11} {:>12}", "joint", "rmse", "max|e|", "settle", "rms tau", "max|tau|", "chattering");
        for (i, m) in s.metrics.iter().enumerate() {
            let settle = m.settling_time.map_or("never".to_string(), |t| format!("{t:.3}"));
            println!(
                "  {:>5} {:>12.4e} {:>12.4e} {:>10} {:>11.4} {:>11.4} {:>12.4}",
                i + 1,
                m.rmse,
                m.max_abs_error,
                settle,
                m.rms_torque,
                m.max_abs_torque,
                m.chattering
            );
        }
        println!("  run directory: {}", dir.display());
    }
    if s.status == supervisor::engine::Status::Ok { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
