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

/// Every cosim node registered on this machine (alive or dead); an error
/// when the registry cannot be read (a refused root, crate::root), never an
/// empty list that would pass for "nothing runs".
pub fn list_nodes() -> Result<Vec<NodeInfo>, String> {
    let mut out = Vec::new();
    let cfg = crate::root::config()?;
    Node::<Svc>::list(cfg, |state| {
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
    })
    .map_err(|e| format!("listing the iceoryx2 nodes under {}: {e:?}", crate::root::path().display()))?;
    out.sort_by(|a, b| (&a.run, &a.role).cmp(&(&b.run, &b.role)));
    Ok(out)
}

/// The latest progress report of run `run`, if its supervisor publishes
/// one. Only looks: the node it reads with removes no dead node's
/// resources ([`crate::root::observer_config`]).
pub fn progress(run: &str) -> Option<Progress> {
    let cfg = crate::root::observer_config().ok()?;
    let node = NodeBuilder::new().config(cfg).signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>().ok()?;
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
    // Removing a dead node's resources opens its services' segments and
    // static files.
    remove_stillborn_segments(cfg);
    remove_stillborn_services(cfg);
    let _ = Node::<Svc>::list(cfg, |state| {
        if let NodeState::Dead(v) = state {
            dead.push(v);
        }
        CallbackProgression::Continue
    });
    dead.into_iter().filter(|v| v.clone().try_remove_stale_resources().is_ok()).count()
}

/// What `cosim clean` removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cleaned {
    /// Dead nodes whose resources iceoryx2 removed.
    pub dead: usize,
    /// Half-created or half-removed nodes: files under the root's node
    /// directory that iceoryx2 lists as neither alive nor dead.
    pub broken: usize,
    /// Services left without a live node.
    pub services: usize,
    /// Shared-memory segments of the root's prefix left without any node
    /// or service.
    pub segments: usize,
    /// Corrupted management segments removed (no node could be created).
    pub corrupted: usize,
    /// `hosts/<run>` files of runs with no live node.
    pub hosts: usize,
}

/// How long a node's files may lack their monitor token before they count
/// as left over: a node being created writes its details, then its token,
/// within microseconds.
pub const GRACE: std::time::Duration = std::time::Duration::from_secs(1);

/// Removes every leftover of a dead graph under the root: the resources
/// of dead nodes ([`clean_dead`]), the files of nodes killed while being
/// created or removed (a node iceoryx2 still lists as dead or undefined
/// after that, or node files without a monitor token unchanged for
/// [`GRACE`]), then every `cosim/<run>/` service of
/// which no node of that run lives, every bench ring service
/// (`cosim-bench/<pid>-…`) whose bench process is gone, the empty static
/// files of services whose creator died ([`remove_stillborn_services`]), and the segments
/// of a private root left with nothing ([`clean_segments`]).
pub fn clean() -> Cleaned {
    let dead = clean_dead();
    let Ok(cfg) = crate::root::config() else { return Cleaned { dead, ..Cleaned::default() } };
    let broken = clean_broken_nodes(cfg);
    let services = clean_orphan_services(cfg) + remove_stillborn_services(cfg);
    Cleaned { dead, broken, services, segments: clean_segments(cfg), corrupted: clean_corrupted(cfg), hosts: clean_hosts() }
}

/// Removes the `hosts/<run>` files (where a two-host run's nodes run) of
/// runs with no live node on this machine.
fn clean_hosts() -> usize {
    let Ok(nodes) = list_nodes() else { return 0 };
    let Ok(entries) = std::fs::read_dir(crate::root::path().join("hosts")) else { return 0 };
    entries
        .flatten()
        .filter(|e| {
            let run = e.file_name().to_string_lossy().into_owned();
            !nodes.iter().any(|n| n.alive && n.run == run)
        })
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

/// Removes the root's management segment when no node can be created with
/// it (iceoryx2's `UnableToGenerateUniqueNodeId`: its content was
/// overwritten); the next node makes a new one.
fn clean_corrupted(cfg: &iceoryx2::config::Config) -> usize {
    let mut c = cfg.clone();
    c.global.node.cleanup_dead_nodes_on_creation = false;
    c.global.node.cleanup_dead_nodes_on_destruction = false;
    match NodeBuilder::new().config(&c).signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>() {
        Err(iceoryx2::node::NodeCreationFailure::UnableToGenerateUniqueNodeId) => {
            let prefix = String::from_utf8_lossy(cfg.global.prefix.as_bytes()).to_string();
            crate::root::management_segments(&prefix).iter().filter(|f| owned(f) && std::fs::remove_file(f).is_ok()).count()
        }
        _ => 0,
    }
}

/// With no node and no service left under the root, removes the
/// shared-memory segments of its prefix (crate::root: each root has its
/// own) but the management segment: nothing can use them.
fn clean_segments(cfg: &iceoryx2::config::Config) -> usize {
    let mut anything = false;
    let _ = Node::<Svc>::list(cfg, |_| {
        anything = true;
        CallbackProgression::Stop
    });
    list_services(cfg, |_| {
        anything = true;
        CallbackProgression::Stop
    });
    if anything {
        return 0;
    }
    let prefix = String::from_utf8_lossy(cfg.global.prefix.as_bytes()).to_string();
    let Ok(entries) = std::fs::read_dir("/dev/shm") else { return 0 };
    entries
        .flatten()
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name.starts_with(&prefix) && !name.ends_with("global_mgmt")
        })
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

/// An iceoryx2 path as a std one.
fn std_path(p: &iceoryx2_bb_system_types::path::Path) -> std::path::PathBuf {
    use std::os::unix::ffi::OsStrExt;
    std::path::PathBuf::from(std::ffi::OsStr::from_bytes(p.as_bytes()))
}

/// Whether `path` belongs to this user.
fn owned(path: &std::path::Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    // SAFETY: geteuid has no preconditions.
    std::fs::symlink_metadata(path).is_ok_and(|m| m.uid() == unsafe { libc::geteuid() })
}

/// Whether `path` has not changed for [`GRACE`].
fn settled(path: &std::path::Path) -> bool {
    std::fs::symlink_metadata(path).and_then(|m| m.modified()).is_ok_and(|t| t.elapsed().is_ok_and(|d| d >= GRACE))
}

/// Removes node files that no live or dead node owns; how many nodes.
fn clean_broken_nodes(cfg: &iceoryx2::config::Config) -> usize {
    let dir = std_path(&cfg.global.node_dir());
    let prefix = String::from_utf8_lossy(cfg.global.prefix.as_bytes()).to_string();
    let token = format!(".{}", String::from_utf8_lossy(cfg.global.node.monitor_suffix.as_bytes()).trim_start_matches('.'));
    // Nodes iceoryx2 lists as alive (or cannot tell) are left alone; a
    // node still listed dead after clean_dead is one whose details were
    // never written or already removed (iceoryx2 cannot clean it).
    let mut known = std::collections::HashSet::new();
    let mut broken = std::collections::HashSet::new();
    let _ = Node::<Svc>::list(cfg, |state| {
        let id = state.node_id().value().to_string();
        match state {
            NodeState::Undefined(_) | NodeState::Dead(_) => broken.insert(id),
            NodeState::Alive(_) | NodeState::Inaccessible(_) => known.insert(id),
        };
        CallbackProgression::Continue
    });
    let Ok(entries) = std::fs::read_dir(&dir) else { return 0 };
    let mut ids: std::collections::BTreeMap<String, Vec<std::path::PathBuf>> = Default::default();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        // `<id>/` (details and tags) or `<prefix><id><token suffix>[_context|_owner_lock]`.
        let id = match name.strip_prefix(&prefix).and_then(|r| r.split_once(&token)) {
            Some((id, _)) => id.to_string(),
            None if name.bytes().all(|b| b.is_ascii_digit()) => name.clone(),
            None => continue,
        };
        ids.entry(id).or_default().push(e.path());
    }
    let mut n = 0;
    for (id, paths) in ids {
        // A token still write-only was never finished: its creator died
        // (iceoryx2 gives it read permission once it holds the lock).
        let finished = |p: &std::path::PathBuf| {
            use std::os::unix::fs::PermissionsExt;
            std::fs::symlink_metadata(p).is_ok_and(|m| m.permissions().mode() & 0o444 != 0)
        };
        let has_token = paths.iter().any(|p| p.file_name().is_some_and(|f| f.to_string_lossy().ends_with(&token)) && finished(p));
        // A node iceoryx2 found dead (its owner's lock is free) goes now;
        // files without a finished token only once settled.
        let unfinished = !has_token && (!known.contains(&id) || paths.iter().all(|p| owned(p)));
        let orphan = broken.contains(&id) || (unfinished && paths.iter().all(|p| settled(p)));
        if !orphan {
            continue;
        }
        for p in &paths {
            let _ = if p.is_dir() { std::fs::remove_dir_all(p) } else { std::fs::remove_file(p) };
        }
        tracing::debug!(node = id, "removed the files of a half-created or half-removed node");
        n += 1;
    }
    n
}

/// Force-removes the services of cosim runs and bench rings that no live
/// node uses; how many.
fn clean_orphan_services(cfg: &iceoryx2::config::Config) -> usize {
    // Without the node list every run would look dead: remove nothing.
    let nodes = match list_nodes() {
        Ok(n) => n,
        Err(e) => {
            tracing::warn!("{e}; no service removed");
            return 0;
        }
    };
    let live: std::collections::HashSet<String> = nodes.into_iter().filter(|n| n.alive).map(|n| n.run).collect();
    let mut orphans = Vec::new();
    list_services(cfg, |s| {
        let name = s.static_details.name().as_str().to_string();
        let orphan = match name.split('/').collect::<Vec<_>>()[..] {
            [PREFIX, run, _, ..] => !live.contains(run),
            // A ring's tag starts with the bench's pid.
            ["cosim-bench", tag, ..] => tag.split('-').next().and_then(|p| p.parse().ok()).is_none_or(|pid| !process_alive(pid)),
            _ => false,
        };
        if orphan {
            let pattern = match s.static_details.messaging_pattern() {
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::PublishSubscribe(_) => {
                    MessagingPattern::PublishSubscribe
                }
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::Event(_) => MessagingPattern::Event,
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::RequestResponse(_) => {
                    MessagingPattern::RequestResponse
                }
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::Blackboard(_) => MessagingPattern::Blackboard,
                _ => return CallbackProgression::Continue,
            };
            orphans.push((*s.static_details.name(), pattern));
        }
        CallbackProgression::Continue
    });
    if orphans.is_empty() {
        return 0;
    }
    let Ok(node) = NodeBuilder::new().config(cfg).signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>() else { return 0 };
    orphans
        .into_iter()
        // SAFETY: no live process uses these services (the run has no live
        // node; the bench that made a ring service is gone).
        .filter(|(name, pattern)| unsafe { node.force_remove_service(name, *pattern) }.is_ok_and(|removed| removed))
        .count()
}

/// Removes the shared-memory segments of services whose creator died
/// between creating the segment and sizing it: an empty, write-only
/// `*.dynamic` file of ours under the root's prefix, unchanged for
/// [`GRACE`]. iceoryx2 0.10 waits on such a segment for ever (its open
/// retries a zero-sized mapping without a timeout), so every listing of
/// services here goes through [`list_services`], which removes them first,
/// and so does [`clean_dead`].
fn remove_stillborn_segments(cfg: &iceoryx2::config::Config) -> usize {
    use std::os::unix::fs::MetadataExt;
    remove_stillborn(std::path::Path::new("/dev/shm"), cfg, ".dynamic", "segment", |m| m.len() == 0 && m.mode() & 0o444 == 0)
}

/// Removes the static configuration files of services whose creator died
/// before finishing them: a `*.service` file of ours under the root's
/// service directory still writable (iceoryx2 makes it read-only once
/// written), unchanged for [`GRACE`]. iceoryx2 lists no service for such a
/// file and never removes it (a bench ring member killed while opening its
/// ring leaves one).
fn remove_stillborn_services(cfg: &iceoryx2::config::Config) -> usize {
    use std::os::unix::fs::MetadataExt;
    let suffix = String::from_utf8_lossy(cfg.global.service.static_config_storage_suffix.as_bytes()).to_string();
    remove_stillborn(&std_path(&cfg.global.service_dir()), cfg, &suffix, "service file", |m| m.is_file() && m.mode() & 0o200 != 0)
}

/// Removes the files in `dir` named `<root prefix>…<suffix>`, owned by this
/// user, unchanged for [`GRACE`] and `unfinished` by their metadata; how many.
fn remove_stillborn(
    dir: &std::path::Path,
    cfg: &iceoryx2::config::Config,
    suffix: &str,
    what: &str,
    unfinished: impl Fn(&std::fs::Metadata) -> bool,
) -> usize {
    use std::os::unix::fs::MetadataExt;
    let prefix = String::from_utf8_lossy(cfg.global.prefix.as_bytes()).to_string();
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    entries
        .flatten()
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name.starts_with(&prefix)
                && name.ends_with(suffix)
                && e.metadata().is_ok_and(|m| m.uid() == uid && unfinished(&m))
                && settled(&e.path())
        })
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .inspect(|e| tracing::debug!("removed the stillborn {what} {}", e.path().display()))
        .count()
}

/// `Service::list` after [`remove_stillborn_segments`].
fn list_services(cfg: &iceoryx2::config::Config, f: impl FnMut(iceoryx2::service::ServiceDetails<Svc>) -> CallbackProgression) {
    remove_stillborn_segments(cfg);
    let _ = Svc::list(cfg, f);
}

/// Whether any service of run `run` still exists.
pub fn run_has_services(run: &str) -> bool {
    let prefix = format!("{PREFIX}/{run}/");
    let mut found = false;
    let Ok(cfg) = crate::root::config() else { return false };
    list_services(cfg, |s| {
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

/// The pid of the supervisor of graph `run_id` in this iceoryx2 root, if
/// one runs: host A's, seen from a host B node (host B's own nodes of the
/// run are no supervisor).
pub fn supervisor_pid(run_id: &str) -> Result<Option<i32>, String> {
    crate::transport::quiet_iceoryx();
    Ok(list_nodes()?.into_iter().find(|n| n.alive && n.run == run_id && n.role == "supervisor").map(|n| n.pid))
}
