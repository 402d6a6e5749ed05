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
    let c = graph::discovery::clean();
    println!(
        "removed the resources of {} dead node(s), the files of {} half-created or half-removed node(s), {} service(s) without a live node, {} orphaned segment(s) and {} hosts file(s) of ended runs",
        c.dead, c.broken, c.services, c.segments, c.hosts
    );
    if c.corrupted > 0 {
        println!("removed {} corrupted iceoryx2 management segment(s): no node could be created with it", c.corrupted);
    }
    ExitCode::SUCCESS
}
