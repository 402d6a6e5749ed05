//! `cosim ps`: the graphs running on this machine (the caller's own unless
//! `--all`), and for a graph split over two hosts where each node runs
//! (on either host).

use std::os::unix::fs::MetadataExt;
use std::process::ExitCode;

use graph::discovery::{NodeInfo, hosts, list_nodes, progress};
use serde::Serialize;

/// `cosim ps` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Print JSON for scripts.
    #[arg(long)]
    json: bool,
    /// Every user's graphs, and graphs with no live process (stale: `cosim
    /// clean` removes them) [default: the graphs whose supervisor runs as
    /// the caller's user].
    #[arg(long)]
    all: bool,
}

/// One node of a graph.
#[derive(Serialize)]
struct NodeRow {
    role: String,
    pid: i32,
    alive: bool,
    /// The host it runs on, for a graph split over two hosts.
    host: Option<String>,
}

/// Where one node of a graph split over two hosts runs.
#[derive(Serialize)]
struct Placed {
    role: String,
    host: String,
    /// On this machine (in its node registry).
    here: bool,
}

/// One graph.
#[derive(Serialize)]
struct Row {
    run: String,
    scenario: Option<String>,
    /// User id of the supervisor's process (of a live node when there is
    /// no supervisor); none when no process lives.
    uid: Option<u32>,
    nodes_alive: usize,
    nodes: Vec<NodeRow>,
    step: Option<u64>,
    steps: Option<u64>,
    sim_time_s: Option<f64>,
    steps_per_s: Option<f64>,
    /// Stopped at a step boundary (`cosim fault RUN --pause`).
    paused: Option<bool>,
    /// The first step at which a joint's command or error blew up: the
    /// run will end `unstable` (STATE `unstable`); none while none has.
    unstable_since_step: Option<u64>,
    /// The step's share of the run's last step (%).
    percent: Option<f64>,
    /// Wall time left at the current rate (s); none while paused.
    eta_s: Option<f64>,
    /// Every node's host, for a graph split over two hosts (empty otherwise).
    hosts: Vec<Placed>,
}

/// The user id owning process `pid`, if it lives.
fn owner(pid: i32) -> Option<u32> {
    std::fs::metadata(format!("/proc/{pid}")).ok().map(|m| m.uid())
}

/// The owner of a graph: its supervisor's process, else its first live node's.
fn graph_owner(nodes: &[&NodeInfo], owner: impl Fn(i32) -> Option<u32>) -> Option<u32> {
    let live = || nodes.iter().filter(|n| n.alive);
    live().find(|n| n.role == "supervisor").or_else(|| live().next()).and_then(|n| owner(n.pid))
}

/// Whether `cosim ps` shows a graph owned by `uid` to user `me`.
fn visible(uid: Option<u32>, me: u32, all: bool) -> bool {
    all || uid == Some(me)
}

fn rows(all: bool) -> Result<(Vec<Row>, usize), String> {
    // SAFETY: getuid has no preconditions.
    let me = unsafe { libc::getuid() };
    let nodes = list_nodes()?;
    let mut runs: Vec<String> = nodes.iter().map(|n| n.run.clone()).collect();
    runs.dedup();
    let mut hidden = 0;
    let rows = runs
        .into_iter()
        .filter_map(|run| {
            let mine: Vec<&NodeInfo> = nodes.iter().filter(|n| n.run == run).collect();
            let uid = graph_owner(&mine, owner);
            if !visible(uid, me, all) {
                hidden += 1;
                return None;
            }
            let p = progress(&run);
            let paused = p.map(|p| p.paused != 0);
            let placed = hosts(&run).unwrap_or_default();
            let host_of = |role: &str| placed.iter().find(|(r, _)| r == role).map(|(_, h)| h.clone());
            Some(Row {
                scenario: p.map(|p| String::from_utf8_lossy(&p.scenario).trim_end_matches('\0').to_string()),
                uid,
                nodes_alive: mine.iter().filter(|n| n.alive).count(),
                nodes: mine.iter().map(|n| NodeRow { role: n.role.clone(), pid: n.pid, alive: n.alive, host: host_of(&n.role) }).collect(),
                hosts: placed
                    .iter()
                    .map(|(role, host)| Placed { role: role.clone(), host: host.clone(), here: mine.iter().any(|n| &n.role == role) })
                    .collect(),
                step: p.map(|p| p.h.step),
                steps: p.map(|p| p.steps),
                sim_time_s: p.map(|p| bus::secs_shown(p.h.t)),
                steps_per_s: p.map(|p| p.rate),
                paused,
                unstable_since_step: p.and_then(|p| p.unstable_since.checked_sub(1)),
                percent: p.filter(|p| p.steps > 1).map(|p| 100.0 * p.h.step.min(p.steps - 1) as f64 / (p.steps - 1) as f64),
                eta_s: p.filter(|p| p.paused == 0 && p.rate > 0.0).map(|p| (p.steps - 1).saturating_sub(p.h.step) as f64 / p.rate),
                run,
            })
        })
        .collect();
    Ok((rows, hidden))
}

/// `1h02m`, `3m05s`, `12s`.
fn duration(s: f64) -> String {
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}

/// Runs `cosim ps`.
pub fn run(a: Args) -> ExitCode {
    graph::transport::quiet_iceoryx();
    // Which registry this looks at (stderr: the table and --json stay as they are).
    if let Err(e) = graph::root::config() {
        eprintln!("{e}");
        return ExitCode::FAILURE;
    }
    eprintln!("graphs under the iceoryx2 root {} (yours; {} sets another)", graph::root::path().display(), graph::root::ENV);
    let (rows, hidden) = match rows(a.all) {
        Ok(r) => r,
        Err(e) => return crate::input::failed(e),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows).unwrap_or_default());
        return ExitCode::SUCCESS;
    }
    println!(
        "{:<32} {:<24} {:>5} {:<8} {:>10} {:>6} {:>11} {:>9} {:>7}",
        "RUN", "SCENARIO", "NODES", "STATE", "STEP", "DONE", "SIM_TIME", "STEPS/S", "ETA"
    );
    let dash = || "-".to_string();
    for r in rows {
        let state = match (r.paused, r.nodes_alive) {
            (_, 0) => "stale",
            _ if r.unstable_since_step.is_some() => "unstable",
            (Some(true), _) => "paused",
            (Some(false), _) => "running",
            (None, _) => "-",
        };
        println!(
            "{:<32} {:<24} {:>5} {:<8} {:>10} {:>6} {:>11} {:>9} {:>7}",
            r.run,
            r.scenario.as_deref().unwrap_or("-"),
            format!("{}/4", r.nodes_alive),
            state,
            r.step.map_or_else(dash, |v| v.to_string()),
            r.percent.map_or_else(dash, |v| format!("{v:.1}%")),
            r.sim_time_s.map_or_else(dash, |v| format!("{v:.3} s")),
            r.steps_per_s.map_or_else(dash, |v| format!("{v:.0}")),
            r.eta_s.map_or_else(dash, duration),
        );
        if !r.hosts.is_empty() {
            let each: Vec<String> =
                r.hosts.iter().map(|p| format!("{} on {}{}", p.role, p.host, if p.here { " (here)" } else { "" })).collect();
            println!("  hosts: {}", each.join(", "));
        }
    }
    if hidden > 0 {
        println!("({hidden} graph(s) of other users or without a live process not shown: cosim ps --all)");
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(role: &str, pid: i32, alive: bool) -> NodeInfo {
        NodeInfo { run: "r".into(), role: role.into(), alive, pid }
    }

    #[test]
    fn a_graph_belongs_to_its_supervisors_user_and_is_shown_to_that_user_only() {
        let uid_of = |pid: i32| Some(1000 + pid as u32);
        let (sup, plant) = (node("supervisor", 7, true), node("plant", 8, true));
        assert_eq!(graph_owner(&[&plant, &sup], uid_of), Some(1007));
        assert_eq!(graph_owner(&[&plant], uid_of), Some(1008), "no supervisor: a live node's user");
        let dead = node("supervisor", 9, false);
        assert_eq!(graph_owner(&[&dead], uid_of), None, "no live process: no owner");
        assert!(visible(Some(1007), 1007, false));
        assert!(!visible(Some(1008), 1007, false));
        assert!(!visible(None, 1007, false), "stale graphs only with --all");
        assert!(visible(Some(1008), 1007, true) && visible(None, 1007, true));
    }

    #[test]
    fn eta_reads_as_a_duration() {
        assert_eq!((duration(12.4), duration(185.0), duration(3720.0)), ("12s".into(), "3m05s".into(), "1h02m".into()));
    }
}
