//! `cosim node`: one node of a graph, started by `cosim run`.

use std::process::ExitCode;

use bus::Role;
use clap::ValueEnum;
use graph::transport::Wake;

/// `cosim node` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Which node.
    #[arg(value_enum)]
    role: NodeRole,
    /// Run id of the graph to join.
    #[arg(long)]
    run: String,
    /// Poll this many times before blocking on a wake-up.
    #[arg(long)]
    spin: Option<u32>,
}

/// A node role.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum NodeRole {
    /// The plant.
    Plant,
    /// The velocity observer.
    Observer,
    /// The controller.
    Controller,
}

/// Runs `cosim node`.
pub fn run(a: Args) -> ExitCode {
    let role = match a.role {
        NodeRole::Plant => Role::Plant,
        NodeRole::Observer => Role::Observer,
        NodeRole::Controller => Role::Controller,
    };
    let wake = a.spin.map_or(Wake::Block, Wake::SpinThenBlock);
    match graph::nodes::run_node(role, &a.run, wake) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {role} node: {e:#}");
            ExitCode::FAILURE
        }
    }
}
