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
//! Live telemetry stays on iceoryx2's stock `ipc` service and default root,
//! so that `iox2` and other iceoryx2 programs read it without cosim.

use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::PathBuf;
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
            // A root given by COSIM_IOX2_ROOT is a "host" of its own (tests
            // run two on one machine): its shared-memory files get their own
            // prefix too, so that two roots share nothing.
            if std::env::var_os(ENV).is_some_and(|p| !p.is_empty()) {
                let prefix = format!("c{:08x}_", bus::names::run_hash(&text) as u32);
                c.global.prefix = iceoryx2_bb_system_types::file_name::FileName::new(prefix.as_bytes())
                    .map_err(|e| format!("iceoryx2 prefix {prefix}: {e:?}"))?;
            }
            Ok(c)
        })
        .as_ref()
        .map_err(Clone::clone)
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
