//! What a run is checked for before it writes anything, shared by
//! `cosim run` and Python's `cosim.run` so that both refuse the same input
//! with the same words: the run id, a time limit, a graph of that id that
//! is already running, an engine the scenario cannot run on.

use std::time::Duration;

use bus::Role;
use supervisor::scenario::Loaded;

/// The run's id: `name` when it is a valid one (the error names the
/// argument `arg`), otherwise a fresh id from the scenario's `run.name`.
pub fn run_id(name: Option<String>, arg: &str, loaded: &Loaded) -> Result<String, String> {
    match name {
        Some(n) if bus::names::valid_run_id(&n) => Ok(n),
        Some(n) => Err(format!("{arg} {n:?}: use 1–64 characters of A-Z a-z 0-9 - _ .")),
        None => Ok(supervisor::run::new_run_id(&loaded.scenario.run.name)),
    }
}

/// `secs` as a duration when it is a number of seconds in `[min, 86400]`
/// (the error names the argument `arg`).
pub fn seconds(arg: &str, secs: f64, min: f64) -> Result<Duration, String> {
    if secs.is_finite() && (min..=86_400.0).contains(&secs) {
        Ok(Duration::from_secs_f64(secs))
    } else {
        Err(format!("{arg} {secs}: a number of seconds from {min} to 86400"))
    }
}

/// The pid of a live graph named `run_id` (its supervisor's, else any of
/// its nodes'), if one runs on this machine; an error when the node
/// registry cannot be read.
pub fn running_pid(run_id: &str) -> Result<Option<i32>, String> {
    crate::transport::quiet_iceoryx();
    let live: Vec<_> = crate::discovery::list_nodes()?.into_iter().filter(|n| n.alive && n.run == run_id).collect();
    Ok(live.iter().find(|n| n.role == "supervisor").or(live.first()).map(|n| n.pid))
}

pub use crate::discovery::supervisor_pid;

/// Refuses, before anything is written, a run the engine cannot start: a
/// graph of the same id is running (its services would collide), a
/// scenario too large for the configuration message of a graph, or the
/// in-process engine (`in_process`) for a scenario with an external node
/// or a node on another host.
pub fn check_engine(loaded: &Loaded, run_id: &str, in_process: bool) -> Result<(), String> {
    match running_pid(run_id) {
        Ok(Some(pid)) => return Err(format!("a graph named {run_id} is already running (pid {pid})")),
        Ok(None) => {}
        // An in-process run needs no registry; a graph does.
        Err(e) if in_process => tracing::warn!("cannot check for a graph named {run_id}: {e}"),
        Err(e) => return Err(format!("cannot check for a graph named {run_id}: {e}")),
    }
    if !in_process {
        return supervisor::run::check_config_size(&loaded.scenario);
    }
    let s = &loaded.scenario;
    if let Some(role) = [Role::Observer, Role::Controller].into_iter().find(|r| s.external(*r).is_some()) {
        return Err(format!("{role}.kind = \"external\" runs in its own process: run the scenario without --in-process"));
    }
    if [Role::Observer, Role::Controller].into_iter().any(|r| s.placement.remote(r)) {
        return Err("--in-process runs every node here: the scenario's [placement] puts nodes on another host".into());
    }
    Ok(())
}
