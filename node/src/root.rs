//! Where cosim's iceoryx2 graphs live: one root directory per user, the
//! same whatever the working directory.
//!
//! iceoryx2 keeps its node and service files under a root directory
//! (`/tmp/iceoryx2/` by default, shared by every user, and moved by a
//! `./config/iceoryx2.toml` in the working directory). cosim uses
//! iceoryx2's built-in defaults, never a config file, with the root moved to
//! [`path`]: `$COSIM_IOX2_ROOT` if set, else `cosim-<uid>` in `/dev/shm` (a
//! tmpfs: the `fsync` iceoryx2 does on each node and service file costs no
//! disk I/O, so a node's start-up never waits on another run's trace
//! writes), else in the temporary directory. The directory is created with
//! mode 700 and refused if it belongs to another user or is open to others.
//!
//! iceoryx2's shared memory lives in `/dev/shm` itself, named by a prefix:
//! each root has a random one of its own ([`PREFIX_FILE`]), so that no two
//! users (or roots) share a segment. iceoryx2 makes its management segment
//! (`<prefix>…_node.….global_mgmt`) writable by everyone; cosim makes it
//! its owner's alone (mode 600) when it is created, and changes prefix when
//! a file of that name belongs to someone else.
//! Live telemetry stays on iceoryx2's stock `ipc` service and default root,
//! so that `iox2` and other iceoryx2 programs read it without cosim.

use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use iceoryx2::config::Config;
use iceoryx2::prelude::SemanticString;

/// The environment variable that sets the root directory (an absolute path).
pub const ENV: &str = "COSIM_IOX2_ROOT";

/// The root directory this process uses (not checked; see [`config`]).
pub fn path() -> PathBuf {
    if let Some(p) = std::env::var_os(ENV).filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    let shm = std::path::Path::new("/dev/shm");
    let base = if shm.is_dir() { shm.to_path_buf() } else { std::env::temp_dir() };
    base.join(format!("cosim-{uid}"))
}

/// Creates the root (mode 700) or checks that it is this user's and closed
/// to others.
fn prepare(dir: &std::path::Path) -> Result<(), String> {
    let at = |e: std::io::Error| format!("iceoryx2 root {}: {e}", dir.display());
    if !dir.is_absolute() {
        return Err(format!("iceoryx2 root {}: {ENV} must be an absolute path", dir.display()));
    }
    match std::fs::DirBuilder::new().mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(at(e)),
    }
    let m = std::fs::symlink_metadata(dir).map_err(at)?;
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    if !m.is_dir() {
        return Err(format!("iceoryx2 root {}: not a directory", dir.display()));
    }
    if m.uid() != uid {
        return Err(format!("iceoryx2 root {}: owned by uid {}, not by you (uid {uid}); refusing it", dir.display(), m.uid()));
    }
    let mode = m.permissions().mode() & 0o777;
    if mode & 0o077 != 0 {
        return Err(format!("iceoryx2 root {}: mode {mode:o} lets other users in (needs 700); refusing it", dir.display()));
    }
    Ok(())
}

/// The iceoryx2 configuration of every cosim graph: iceoryx2's defaults
/// with the root at [`path`], created or checked on first use.
pub fn config() -> Result<&'static Config, String> {
    static CONFIG: OnceLock<Result<Config, String>> = OnceLock::new();
    CONFIG
        .get_or_init(|| {
            let dir = path();
            prepare(&dir)?;
            let text = format!("{}/", dir.display().to_string().trim_end_matches('/'));
            let root = iceoryx2_bb_system_types::path::Path::new(text.as_bytes())
                .map_err(|e| format!("iceoryx2 root {}: not usable as a path ({e:?})", dir.display()))?;
            let mut c = Config::default();
            c.global.set_root_path(&root);
            secure(&mut c, &dir)?;
            Ok(c)
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// The file in a root that holds its shared-memory prefix.
pub const PREFIX_FILE: &str = "prefix";

/// The shared-memory prefix of root `dir`, if it has one yet.
pub fn prefix_of(dir: &Path) -> Option<String> {
    std::fs::read_to_string(dir.join(PREFIX_FILE)).ok().map(|p| p.trim().to_string()).filter(|p| valid_prefix(p))
}

fn valid_prefix(p: &str) -> bool {
    p.len() == 18 && p.starts_with('c') && p.ends_with('_') && p[1..17].bytes().all(|b| b.is_ascii_hexdigit())
}

/// Root `dir`'s prefix: read, or made (random) on first use. With `renew`,
/// a new one replaces it.
fn prefix(dir: &Path, renew: bool) -> Result<String, String> {
    let at = |e: std::io::Error| format!("iceoryx2 root {}: {PREFIX_FILE}: {e}", dir.display());
    if !renew && let Some(p) = prefix_of(dir) {
        return Ok(p);
    }
    let mut bytes = [0u8; 8];
    // SAFETY: getrandom writes at most `bytes.len()` bytes into `bytes`.
    if unsafe { libc::getrandom(bytes.as_mut_ptr().cast(), bytes.len(), 0) } != bytes.len() as isize {
        return Err(at(std::io::Error::last_os_error()));
    }
    let fresh = format!("c{:016x}_", u64::from_le_bytes(bytes));
    // One name per process and call (threads of one process may race too).
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!("{PREFIX_FILE}.{}.{call}", std::process::id()));
    // Left by a process of this pid that died here.
    let _ = std::fs::remove_file(&tmp);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&tmp)
        .and_then(|mut f| {
            use std::io::Write;
            f.write_all(fresh.as_bytes())
        })
        .map_err(at)?;
    // A first prefix is linked: when another process made one since we
    // looked (host B's two nodes start at once in a fresh root), every
    // process uses that first one. Only a renewed or an unreadable prefix
    // is replaced. (Replacing a valid one here gave two racing processes
    // two prefixes, so two disjoint sets of shared memory: the observer's
    // estimates never reached the controller beside it.)
    let done = if renew {
        std::fs::rename(&tmp, dir.join(PREFIX_FILE))
    } else {
        match std::fs::hard_link(&tmp, dir.join(PREFIX_FILE)) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && prefix_of(dir).is_none() => {
                std::fs::rename(&tmp, dir.join(PREFIX_FILE))
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
            r => r,
        }
    };
    let _ = std::fs::remove_file(&tmp);
    done.map_err(at)?;
    prefix_of(dir).ok_or_else(|| format!("iceoryx2 root {}: {PREFIX_FILE} unreadable after writing it", dir.display()))
}

/// The management segments of prefix `prefix` in /dev/shm.
pub fn management_segments(prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir("/dev/shm") else { return Vec::new() };
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(prefix) && n.ends_with(".global_mgmt")))
        .collect()
}

/// Sets `c`'s prefix to root `dir`'s and makes its management segment this
/// user's alone: created now (by a node) if missing, mode 600. A segment of
/// that name owned by another user means the prefix is known to them: a new
/// one is made.
fn secure(c: &mut Config, dir: &Path) -> Result<(), String> {
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    let mut renew = false;
    for _ in 0..3 {
        let p = prefix(dir, renew)?;
        c.global.prefix =
            iceoryx2_bb_system_types::file_name::FileName::new(p.as_bytes()).map_err(|e| format!("iceoryx2 prefix {p}: {e:?}"))?;
        let owned_by = |f: &PathBuf| std::fs::symlink_metadata(f).map(|m| m.uid()).ok();
        if let Some(f) = management_segments(&p).iter().find(|f| owned_by(f).is_some_and(|u| u != uid)) {
            tracing::warn!(
                "{} belongs to uid {:?}, not to you: a new shared-memory prefix for {}",
                f.display(),
                owned_by(f),
                dir.display()
            );
            renew = true;
            continue;
        }
        if management_segments(&p).is_empty() {
            // iceoryx2 creates the segment with its first node (this one
            // only looks: `cosim ps` must not clean).
            let mut looking = c.clone();
            looking.global.node.cleanup_dead_nodes_on_creation = false;
            looking.global.node.cleanup_dead_nodes_on_destruction = false;
            iceoryx2::node::NodeBuilder::new()
                .config(&looking)
                .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
                .create::<crate::transport::Svc>()
                .map_err(|e| format!("iceoryx2 root {}: cannot create a node ({e:?})", dir.display()))?;
        }
        for f in management_segments(&p) {
            std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).map_err(|e| format!("{}: {e}", f.display()))?;
        }
        return Ok(());
    }
    Err(format!("iceoryx2 root {}: another user owns the management segment of every prefix tried", dir.display()))
}

/// [`config`] for a process that only looks (`cosim ps`, progress bars):
/// its nodes and service opens leave dead nodes' resources alone, which
/// iceoryx2 otherwise removes whenever a node is created or dropped or a
/// service opened. Listing stale graphs must not remove them; only `cosim
/// clean` (and a new run) does.
pub fn observer_config() -> Result<&'static Config, String> {
    static OBSERVER: OnceLock<Result<Config, String>> = OnceLock::new();
    OBSERVER
        .get_or_init(|| {
            let mut c = config()?.clone();
            c.global.node.cleanup_dead_nodes_on_creation = false;
            c.global.node.cleanup_dead_nodes_on_destruction = false;
            c.global.service.cleanup_dead_nodes_on_open = false;
            Ok(c)
        })
        .as_ref()
        .map_err(Clone::clone)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Processes (here threads) that make a fresh root's prefix at once all
    /// get the one on disk, which never changes after the first is written.
    #[test]
    fn racing_first_uses_of_a_root_agree_on_one_prefix() {
        let base = std::env::temp_dir().join(format!("cosim-prefix-race-{}", std::process::id()));
        for round in 0..200 {
            let dir = base.join(round.to_string());
            std::fs::create_dir_all(&dir).unwrap();
            let start = std::sync::Barrier::new(4);
            let got: Vec<String> = std::thread::scope(|s| {
                let racers: Vec<_> = (0..4)
                    .map(|_| {
                        s.spawn(|| {
                            start.wait();
                            prefix(&dir, false).unwrap()
                        })
                    })
                    .collect();
                racers.into_iter().map(|r| r.join().unwrap()).collect()
            });
            let on_disk = prefix_of(&dir).expect("a prefix was written");
            assert!(got.iter().all(|p| *p == on_disk), "round {round}: {got:?}, on disk {on_disk}");
            let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
            assert_eq!(left, [PREFIX_FILE], "round {round}: temporary files left");
        }
        let _ = std::fs::remove_dir_all(&base);
    }
}
