//! `cosim`: run, check and inspect co-simulations of robot manipulators.
//!
//! `main` parses the command line and dispatches to one module per verb
//! under [`command`]; each verb has its own `Args` struct and `run`.

mod command;
mod input;
mod progress;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Co-simulation of robot manipulators under robust, NN-augmented
/// sliding-mode control.
#[derive(Parser)]
#[command(name = "cosim", version)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario and write its run directory (config.toml, trace.csv,
    /// summary.json). With no SCENARIO, runs the embedded default
    /// (docs/papers/000.md: FNN-PPCM on elbow3). Distributed over four
    /// processes unless --in-process.
    Run(command::run::Args),
    /// Run one node of a graph: started by `cosim run`, or joined from
    /// another host with `cosim node observer|controller --connect ENDPOINT`
    /// (the graph of a `cosim run --place … --listen ENDPOINT`).
    Node(command::node::Args),
    /// Inject, clear, pause or resume faults in a running graph, e.g.
    /// `cosim fault RUN --joint 2 --loss 0.4 --ramp 5 --end 12`,
    /// `cosim fault RUN --clear`, `cosim fault RUN --pause`.
    Fault(command::fault::Args),
    /// Validate a scenario without running it.
    Check(command::check::Args),
    /// Write a complete, commented scenario to start from, e.g.
    /// `cosim init --robot ur5 --controller ctc --out my.toml` (robots:
    /// planar2, elbow3, puma560, srs4, exo3, chain, and the URDF robots
    /// ur5, panda, elbow3-urdf, puma560-urdf of robots/).
    Init(command::init::Args),
    /// Print the JSON Schema of a scenario file (for taplo / Even Better
    /// TOML); with --markdown, the scenario reference (docs/scenario.md).
    Schema(command::schema::Args),
    /// List the graphs running on this machine (from iceoryx2's node registry).
    Ps(command::ps::Args),
    /// Remove the iceoryx2 resources of dead processes (stale runs).
    Clean(command::clean::Args),
    /// Watch a running graph live in the terminal: per joint the tracking
    /// error and the torques of the last 10 s, the step, rates, faults and
    /// safety flags; keys p (pause/resume), c (clear faults), q (quit).
    /// Prints one line per second when stdout is not a terminal.
    Watch(command::watch::Args),
    /// Run a grid of in-process cases of a scenario in parallel, e.g.
    /// `cosim sweep S --vary timing.latency=0ms..5ms:11 --vary controller.kind=fnn_ppcm,smc`;
    /// writes results.csv and one SVG figure per metric.
    Sweep(command::sweep::Args),
    /// (Re)build report.html of a run directory; with several, an overlay
    /// comparison written to --out.
    Report(command::report::Args),
    /// Write a run directory, or a sweep directory with its kept traces,
    /// as an MCAP recording (Foxglove) with one channel per signal group,
    /// the faults and live commands as events and the scenario as metadata.
    Export(command::export::Args),
    /// Write a scenario's plant as an FMI 3.0 co-simulation FMU, e.g.
    /// `cosim export-fmu configs/examples/elbow3-ctc.toml --out robot.fmu`:
    /// torques in, q and q̇ out, for FMPy, OMSimulator or Simulink.
    ExportFmu(command::export_fmu::Args),
    /// Run a paper's experiments (000 … 004, or all), compare with the
    /// paper and check its claims.
    Reproduce(command::reproduce::Args),
    /// Time the lockstep step of the four-process graph next to the
    /// in-process step and pipe / iceoryx2 rings with the same hand-offs.
    Bench(command::bench::Args),
    /// Make the keys of a two-host graph: a CA and, per host, a
    /// certificate and key for the link's mutual TLS, e.g.
    /// `cosim keys lab-keys --graph lab --host a=10.0.0.1 --host b`.
    Keys(command::keys::Args),
    /// Print a shell completion script, e.g.
    /// `cosim completions bash > ~/.local/share/bash-completion/completions/cosim`.
    Completions(command::completions::Args),
    /// Print the man page cosim.1 (roff); with --dir, write it and one page
    /// per verb, e.g. `cosim man --dir ~/.local/share/man/man1`.
    Man(command::completions::ManArgs),
}

fn main() -> ExitCode {
    // A closed stdout (e.g. `cosim ps | head`) ends the process quietly.
    // SAFETY: restoring the default disposition of SIGPIPE is always sound.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    // Zenoh's own warnings (a refused TLS handshake, retried ten times a
    // second, with its source paths) only when RUST_LOG asks for them.
    let quiet = "warn,zenoh=error,zenoh_link_commons=error,zenoh_transport=error";
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| quiet.into()))
        .with_writer(std::io::stderr)
        // Colours only on a terminal: a log file or a pipe gets plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Run(a) => command::run::run(a),
        Cmd::Node(a) => command::node::run(a),
        Cmd::Fault(a) => command::fault::run(a),
        Cmd::Init(a) => command::init::run(a),
        Cmd::Check(a) => command::check::run(a),
        Cmd::Schema(a) => command::schema::run(a),
        Cmd::Ps(a) => command::ps::run(a),
        Cmd::Clean(a) => command::clean::run(a),
        Cmd::Watch(a) => command::watch::run(a),
        Cmd::Sweep(a) => command::sweep::run(a),
        Cmd::Report(a) => command::report::run(a),
        Cmd::Export(a) => command::export::run(a),
        Cmd::ExportFmu(a) => command::export_fmu::run(a),
        Cmd::Reproduce(a) => command::reproduce::run(a),
        Cmd::Bench(a) => command::bench::run(a),
        Cmd::Keys(a) => command::keys::run(a),
        Cmd::Completions(a) => command::completions::run(a, Cli::command()),
        Cmd::Man(a) => command::completions::man(a, Cli::command()),
    }
}
