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
    /// started here (own iceoryx2 root) unless --remote-peer; then, without
    /// --tls-dir, both sides use keys made for this bench alone.
    #[arg(long, value_name = "ENDPOINT", num_args = 0..=1, default_missing_value = "quic/127.0.0.1:7447", conflicts_with = "peer")]
    two_host: Option<String>,
    /// This host's keys (`cosim keys`) for --two-host or --peer.
    #[arg(long, value_name = "DIR")]
    tls_dir: Option<PathBuf>,
    /// Host B's keys, for its side started here by --two-host.
    #[arg(long, value_name = "DIR", requires = "tls_dir", conflicts_with = "remote_peer")]
    peer_tls_dir: Option<PathBuf>,
    /// Plain TCP between the hosts (tcp/ADDRESS:PORT): neither
    /// authenticated nor encrypted. With --two-host quic/… and host B's side
    /// started here: plain TCP rows as well (on the port + 2), beside TLS,
    /// with the ratio.
    #[arg(long)]
    insecure: bool,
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

/// Keys `cosim bench --two-host` makes for itself (host A at the
/// endpoint's address, host B), removed when the bench ends.
struct OwnKeys(PathBuf);

impl OwnKeys {
    fn make(endpoint: &str) -> Result<OwnKeys, String> {
        use graph::remote::security::{HostSpec, make_keys};
        let dir = std::env::temp_dir().join(format!("cosim-bench-keys-{}", std::process::id()));
        let addr = endpoint.split_once('/').map_or(endpoint, |(_, a)| a);
        let addr = addr.rsplit_once(':').map_or(addr, |(h, _)| h).trim_matches(['[', ']']);
        let hosts =
            [HostSpec { name: "A".into(), addresses: vec![addr.into()] }, HostSpec { name: "B".into(), addresses: vec!["B".into()] }];
        let _ = std::fs::remove_dir_all(&dir);
        make_keys(&dir, "bench", &hosts, 1).map_err(|e| format!("the bench's own keys: {e}"))?;
        Ok(OwnKeys(dir))
    }
}

impl Drop for OwnKeys {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `cosim bench`.
pub fn run(a: Args) -> ExitCode {
    for (flag, ep) in [("--two-host", &a.two_host), ("--peer", &a.peer)] {
        if let Some(e) = ep.as_deref().and_then(|ep| graph::remote::check_endpoint(ep).err()) {
            return bad(format!("{flag} {}: {e}", ep.as_deref().unwrap_or_default()));
        }
    }
    // Keys made for this bench alone, when it starts host B's side itself.
    let own = match a.two_host.as_deref().filter(|ep| !a.remote_peer && a.tls_dir.is_none() && ep.starts_with("quic/")) {
        Some(ep) => match OwnKeys::make(ep) {
            Ok(k) => Some(k),
            Err(e) => return failed(e),
        },
        None => None,
    };
    let tls_dir = own.as_ref().map(|k| k.0.join("A")).or(a.tls_dir.clone());
    let peer_keys = own.as_ref().map(|k| k.0.join("B")).or(a.peer_tls_dir.clone());
    // quic/ takes the keys, tcp/ --insecure (for the bench, --insecure
    // beside quic/ means "plain TCP rows as well").
    let link_of = |flag: &str, ep: &str| {
        let tls = if ep.starts_with("quic/") { tls_dir.as_deref() } else { None };
        match graph::remote::Link::new(ep, tls, a.insecure && tls.is_none()) {
            Ok(l) if graph::remote::ping_link(&l).is_ok() => Ok(l),
            Ok(_) => Err(format!("{flag} {ep}: a port below 65535: the pings use the next one")),
            Err(e) => Err(format!("{flag} {ep}: {e}")),
        }
    };
    if let Some(ep) = &a.peer {
        let link = match link_of("--peer", ep) {
            Ok(l) => l,
            Err(e) => return bad(e),
        };
        return match analysis::bench::peer(&link, &a.host, Duration::from_secs(60)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => failed(format!("bench peer: {e:#}")),
        };
    }
    let mut links = Vec::new();
    if let Some(ep) = &a.two_host {
        match link_of("--two-host", ep) {
            Ok(l) => links.push(l),
            Err(e) => return bad(e),
        }
        if links[0].security != graph::remote::Security::Insecure && !a.remote_peer && peer_keys.is_none() {
            return bad("--two-host --tls-dir: give --peer-tls-dir DIR too (host B's keys, for its side started here)");
        }
        // TLS and plain TCP side by side, with host B's side started here.
        if a.insecure && !a.remote_peer && links[0].security != graph::remote::Security::Insecure {
            let (addr, port) = ep.trim_start_matches("quic/").rsplit_once(':').expect("checked above");
            let tcp = match port.parse::<u16>().ok().and_then(|p| p.checked_add(2)) {
                Some(p) => format!("tcp/{addr}:{p}"),
                None => return bad(format!("--two-host {ep} --insecure: the TCP rows take the port + 2")),
            };
            match link_of("--two-host", &tcp) {
                Ok(l) => links.push(l),
                Err(e) => return bad(e),
            }
        }
    }
    let loaded = match read_opt(a.scenario.as_ref(), &[]) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    let two_host: Vec<_> = links
        .into_iter()
        .map(|link| {
            let peer_keys = if link.security == graph::remote::Security::Insecure { None } else { peer_keys.clone() };
            analysis::bench::TwoHost { link, spawn_peer: !a.remote_peer, peer_keys }
        })
        .collect();
    let bar = crate::progress::Progress::new("bench", 0, "runs");
    let result = analysis::bench::bench(&loaded, a.steps, a.reps as usize, &two_host, &|at| {
        bar.set(at.done as u64, at.total as u64);
        bar.message(&format!("rep {}/{}: {}", at.rep, a.reps, at.row));
    });
    bar.finish();
    drop(own);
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
