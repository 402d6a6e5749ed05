//! `cosim node`: one node of a graph, started by `cosim run`, or joined
//! from another host with `--connect`.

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
    /// Run id of the graph to join (a node started by `cosim run`).
    #[arg(long, required_unless_present = "connect", conflicts_with = "connect")]
    run: Option<String>,
    /// Join the graph of the `cosim run --listen ENDPOINT` on another host,
    /// e.g. quic/10.0.0.1:7447 with --tls-dir, or tcp/10.0.0.1:7447 with
    /// --insecure (observer or controller).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Option<String>,
    /// This host's keys (its directory from `cosim keys`).
    #[arg(long, value_name = "DIR", requires = "connect")]
    tls_dir: Option<std::path::PathBuf>,
    /// Plain TCP, neither authenticated nor encrypted (as the supervisor's
    /// `cosim run --insecure`).
    #[arg(long, requires = "connect")]
    insecure: bool,
    /// This host's name in the supervisor's messages [default: the hostname].
    #[arg(long, requires = "connect")]
    host: Option<String>,
    /// Seconds to keep trying to reach the supervisor.
    #[arg(long, default_value_t = 10.0, requires = "connect")]
    connect_timeout: f64,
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
    let result = match (&a.connect, &a.run) {
        (Some(endpoint), _) => {
            if !(a.connect_timeout.is_finite() && (0.1..=86_400.0).contains(&a.connect_timeout)) {
                return crate::input::bad(format!("--connect-timeout {}: a number of seconds from 0.1 to 86400", a.connect_timeout));
            }
            let link = match graph::remote::Link::new(endpoint, a.tls_dir.as_deref(), a.insecure) {
                Ok(link) => link,
                Err(e) => return crate::input::bad(format!("--connect {endpoint:?}: {e}")),
            };
            if link.security == graph::remote::Security::Insecure {
                eprintln!("{}", graph::remote::security::INSECURE_WARNING);
            }
            let host = a.host.clone().unwrap_or_else(graph::remote::hostname);
            let to = graph::remote::Connect { link, host, timeout: std::time::Duration::from_secs_f64(a.connect_timeout) };
            graph::nodes::run_remote_node(role, &to, wake)
        }
        (None, Some(run)) => graph::nodes::run_node(role, run, wake),
        (None, None) => unreachable!("clap requires --run or --connect"),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {role} node: {e:#}");
            ExitCode::FAILURE
        }
    }
}
