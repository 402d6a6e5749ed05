//! `cosim clean`: remove what dead processes left behind.

use std::process::ExitCode;

/// `cosim clean` arguments.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cosim clean`.
pub fn run(_: Args) -> ExitCode {
    graph::transport::quiet_iceoryx();
    if let Err(e) = graph::root::config() {
        eprintln!("{e}");
        return ExitCode::FAILURE;
    }
    let n = graph::discovery::clean_dead();
    println!("removed the resources of {n} dead node(s)");
    ExitCode::SUCCESS
}
