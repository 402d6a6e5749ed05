//! `cosim keys`: a certificate authority for one graph and a certificate
//! and key for each of its hosts, for the two-host link's mutual TLS.

use std::path::PathBuf;
use std::process::ExitCode;

use graph::remote::security::{HostSpec, make_keys};

/// `cosim keys` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Directory to create: ca.pem and ca.key (keep this one on one
    /// machine), and DIR/HOST/ for each host, to copy to that host and give
    /// as its --tls-dir.
    dir: PathBuf,
    /// The graph these keys are for: a host of another graph is refused.
    #[arg(long)]
    graph: String,
    /// A host, as NAME or NAME=ADDRESS[,ADDRESS…]: the addresses or DNS
    /// names the other host dials it by, e.g. --host lab-a=10.0.0.1
    /// --host lab-b (give at least two).
    #[arg(long = "host", value_name = "NAME[=ADDRESS,…]", required = true)]
    hosts: Vec<String>,
    /// Days the certificates are valid.
    #[arg(long, default_value_t = 365, value_parser = clap::value_parser!(u32).range(1..=36_500))]
    days: u32,
}

/// Runs `cosim keys`.
pub fn run(a: Args) -> ExitCode {
    let graph_ok =
        !a.graph.is_empty() && a.graph.len() <= 63 && a.graph.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if !graph_ok {
        return crate::input::bad(format!("--graph {:?}: letters, digits, '-' and '_', at most 63", a.graph));
    }
    let hosts: Result<Vec<HostSpec>, String> =
        a.hosts.iter().map(|h| HostSpec::parse(h).map_err(|e| format!("--host {h:?}: {e}"))).collect();
    let hosts = match hosts {
        Ok(h) => h,
        Err(e) => return crate::input::bad(e),
    };
    match make_keys(&a.dir, &a.graph, &hosts, a.days) {
        Ok(()) => {
            let d = a.dir.display();
            println!("keys of graph {} in {d}: the CA (ca.pem, ca.key: keep ca.key on this machine)", a.graph);
            for h in &hosts {
                println!("  {d}/{}/ for host {} (reached as {}): copy it there and give --tls-dir", h.name, h.name, h.addresses.join(", "));
            }
            ExitCode::SUCCESS
        }
        Err(e @ graph::remote::security::KeysError::Write(..)) => crate::input::failed(format!("{e}")),
        Err(e) => crate::input::bad(format!("{e}")),
    }
}
