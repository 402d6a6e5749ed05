//! What graphs run on this machine, from iceoryx2's own node registry:
//! `cosim ps` and `cosim clean`.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

use crate::transport::Svc;
use bus::Progress;
use bus::names::{Channel, PREFIX};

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
