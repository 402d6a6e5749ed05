//! What graphs run on this machine, from iceoryx2's own node registry:
//! `cosim ps` and `cosim clean`.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

use crate::transport::Svc;
use bus::names::{Channel, PREFIX};
use bus::{Progress, Role};

/// One cosim node seen in the registry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeInfo {
    /// Run id.
    pub run: String,
    /// Role name.
    pub role: String,
    /// Whether its process lives.
    pub alive: bool,
    /// Process id.
    pub pid: i32,
}

/// Every cosim node registered on this machine (alive or dead).
pub fn list_nodes() -> Vec<NodeInfo> {
    let mut out = Vec::new();
    let Ok(cfg) = crate::root::config() else { return out };
    let _ = Node::<Svc>::list(cfg, |state| {
        let (alive, details) = match &state {
            NodeState::Alive(v) => (true, v.details().clone()),
            NodeState::Dead(v) => (false, v.details().clone()),
            _ => (false, None),
        };
        if let Some(d) = details {
            let name = d.name().as_str().to_string();
            let mut parts = name.splitn(3, '/');
            if let (Some(PREFIX), Some(run), Some(role)) = (parts.next(), parts.next(), parts.next()) {
                out.push(NodeInfo { run: run.into(), role: role.into(), alive, pid: d.process_id().value() });
            }
        }
        CallbackProgression::Continue
    });
    out.sort_by(|a, b| (&a.run, &a.role).cmp(&(&b.run, &b.role)));
    out
}

/// The latest progress report of run `run`, if its supervisor publishes one.
pub fn progress(run: &str) -> Option<Progress> {
    let node =
        NodeBuilder::new().config(crate::root::config().ok()?).signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>().ok()?;
    let svc = crate::transport::pubsub_builder::<Progress>(&node, run, Channel::Progress).ok()?.open().ok()?;
    let sub = svc.subscriber_builder().buffer_size(8).create().ok()?;
    // The publisher hands its history to a new subscriber at its next send
    // (every 256 steps, a few ms): wait up to 1 s for it, enough for a graph
    // slowed down by a loaded machine (300 ms was not, in a loaded test run).
    let start = std::time::Instant::now();
    let mut last = None;
    while last.is_none() && start.elapsed() < std::time::Duration::from_secs(1) {
        while let Ok(Some(s)) = sub.receive() {
            last = Some(*s);
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    last
}

/// A publisher on run `run`'s `progress` service from a nameless node
/// (not a node of the graph): host B's copy of the supervisor's reports.
pub struct ProgressRelay {
    publisher: iceoryx2::port::publisher::Publisher<Svc, Progress, ()>,
    _service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, Progress, ()>,
    _node: Node<Svc>,
}

impl ProgressRelay {
    /// Opens (or creates) the service and a publisher on it.
    pub fn open(run: &str) -> Result<Self, String> {
        let node = NodeBuilder::new()
            .config(crate::root::config()?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| format!("{e:?}"))?;
        let service = crate::transport::pubsub_builder::<Progress>(&node, run, Channel::Progress)
            .map_err(|e| e.to_string())?
            .open_or_create()
            .map_err(|e| format!("{e:?}"))?;
        let publisher = service.publisher_builder().create().map_err(|e| format!("{e:?}"))?;
        Ok(ProgressRelay { publisher, _service: service, _node: node })
    }

    /// Publishes one report.
    pub fn send(&self, p: Progress) {
        let _ = self.publisher.send_copy(p);
    }
}

/// Where each node of a run runs: `(role, host)` pairs, written by the
/// supervisor once its remote nodes said HELLO and by a remote observer
/// when it joins (a file per run under the iceoryx2 root).
fn hosts_file(run: &str) -> std::path::PathBuf {
    crate::root::path().join("hosts").join(run)
}

/// Records where each node of `run` runs.
pub fn write_hosts(run: &str, hosts: &[(Role, String)]) {
    let f = hosts_file(run);
    let text: String = hosts.iter().map(|(r, h)| format!("{} {h}\n", r.as_str())).collect();
    let written = f.parent().map_or(Ok(()), std::fs::create_dir_all).and_then(|_| std::fs::write(&f, text));
    if let Err(e) = written {
        tracing::warn!("{}: {e} (cosim ps will not show the hosts)", f.display());
    }
}

/// Forgets where the nodes of `run` run.
pub fn remove_hosts(run: &str) {
    let _ = std::fs::remove_file(hosts_file(run));
}

/// Where each node of `run` runs, if recorded on this machine.
pub fn hosts(run: &str) -> Option<Vec<(String, String)>> {
    let text = std::fs::read_to_string(hosts_file(run)).ok()?;
    Some(text.lines().filter_map(|l| l.split_once(' ')).map(|(r, h)| (r.to_string(), h.to_string())).collect())
}

/// Removes the resources of every dead iceoryx2 node (cosim's and others');
/// returns how many nodes were cleaned.
pub fn clean_dead() -> usize {
    let mut dead = Vec::new();
    let Ok(cfg) = crate::root::config() else { return 0 };
    let _ = Node::<Svc>::list(cfg, |state| {
        if let NodeState::Dead(v) = state {
            dead.push(v);
        }
        CallbackProgression::Continue
    });
    dead.into_iter().filter(|v| v.clone().try_remove_stale_resources().is_ok()).count()
}

/// Whether any service of run `run` still exists.
pub fn run_has_services(run: &str) -> bool {
    let prefix = format!("{PREFIX}/{run}/");
    let mut found = false;
    let Ok(cfg) = crate::root::config() else { return false };
    let _ = Svc::list(cfg, |s| {
        if s.static_details.name().as_str().starts_with(&prefix) {
            found = true;
        }
        CallbackProgression::Continue
    });
    found
}

/// Whether process `pid` lives (exists and is not a zombie).
pub fn process_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    let exists = unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
    // The state follows the command name's closing parenthesis.
    let zombie = || {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|st| st.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')))
    };
    exists && !zombie()
}
