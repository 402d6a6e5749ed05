//! `cosim bench`: the lockstep step against the in-process step and rings,
//! and (`--two-host`) against plain Zenoh round trips to another host.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use crate::input::{bad, failed, read_opt};

/// `cosim bench` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario [default: the embedded default].
    scenario: Option<PathBuf>,
    /// Steps (ring cycles) per repetition.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// Interleaved repetitions.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..))]
    reps: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Add the two-host rows (f): the step with the observer and controller
    /// on another host, listening on ENDPOINT, against plain Zenoh round
    /// trips of the same payloads on ENDPOINT's port + 1. Host B's side is
    /// started here (own iceoryx2 root) unless --remote-peer.
    #[arg(long, value_name = "ENDPOINT", num_args = 0..=1, default_missing_value = "tcp/127.0.0.1:7447", conflicts_with = "peer")]
    two_host: Option<String>,
    /// Host B's side of --two-host was started by hand there (cosim bench
    /// --peer ENDPOINT).
    #[arg(long, requires = "two_host")]
    remote_peer: bool,
    /// Be host B's side of `cosim bench --two-host ENDPOINT` on host A:
    /// answer its pings and start its remote nodes until it ends.
    #[arg(long, value_name = "ENDPOINT")]
    peer: Option<String>,
    /// This host's name in the supervisor's messages (with --peer).
    #[arg(long, default_value = "B", requires = "peer")]
    host: String,
}

/// Runs `cosim bench`.
pub fn run(a: Args) -> ExitCode {
    for (flag, ep) in [("--two-host", &a.two_host), ("--peer", &a.peer)] {
        if let Some(ep) = ep.as_deref().filter(|ep| graph::remote::ping_endpoint(ep).is_err()) {
            return bad(format!("{flag} {ep}: expected tcp/ADDRESS:PORT (a port below 65535: the pings use the next one)"));
        }
    }
    if let Some(ep) = &a.peer {
        return match analysis::bench::peer(ep, &a.host, Duration::from_secs(60)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => failed(format!("bench peer: {e:#}")),
        };
    }
    let loaded = match read_opt(a.scenario.as_ref(), &[]) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    let two_host = a.two_host.map(|endpoint| analysis::bench::TwoHost { endpoint, spawn_peer: !a.remote_peer });
    let bar = crate::progress::Progress::new("bench", 0, "runs");
    let result = analysis::bench::bench(&loaded, a.steps, a.reps as usize, two_host.as_ref(), &|at| {
        bar.set(at.done as u64, at.total as u64);
        bar.message(&format!("rep {}/{}: {}", at.rep, a.reps, at.row));
    });
    bar.finish();
    match result {
        Ok(r) => {
            if a.json {
                println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
            } else {
                analysis::bench::print(&r);
            }
            ExitCode::SUCCESS
        }
        Err(e) => failed(format!("{e:#}")),
    }
}
