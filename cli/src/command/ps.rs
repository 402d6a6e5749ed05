//! `cosim ps`: the graphs running on this machine.

use std::process::ExitCode;

use graph::discovery::{NodeInfo, list_nodes, progress};
use serde::Serialize;

/// `cosim ps` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Print JSON for scripts.
    #[arg(long)]
    json: bool,
}

/// One node of a graph.
#[derive(Serialize)]
struct NodeRow {
    role: String,
    pid: i32,
    alive: bool,
}

/// One graph.
#[derive(Serialize)]
struct Row {
    run: String,
    scenario: Option<String>,
    nodes_alive: usize,
    nodes: Vec<NodeRow>,
    step: Option<u64>,
    steps: Option<u64>,
    sim_time_s: Option<f64>,
    steps_per_s: Option<f64>,
}

fn rows() -> Vec<Row> {
    let nodes = list_nodes();
    let mut runs: Vec<String> = nodes.iter().map(|n| n.run.clone()).collect();
    runs.dedup();
    runs.into_iter()
        .map(|run| {
            let mine: Vec<&NodeInfo> = nodes.iter().filter(|n| n.run == run).collect();
            let p = progress(&run);
            Row {
                scenario: p.map(|p| String::from_utf8_lossy(&p.scenario).trim_end_matches('\0').to_string()),
                nodes_alive: mine.iter().filter(|n| n.alive).count(),
                nodes: mine.iter().map(|n| NodeRow { role: n.role.clone(), pid: n.pid, alive: n.alive }).collect(),
                step: p.map(|p| p.h.step),
                steps: p.map(|p| p.steps),
                sim_time_s: p.map(|p| bus::secs(p.h.t)),
                steps_per_s: p.map(|p| p.rate),
                run,
            }
        })
        .collect()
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
    let rows = rows();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows).unwrap_or_default());
        return ExitCode::SUCCESS;
    }
    println!("{:<32} {:<24} {:>5} {:>10} {:>10} {:>10}", "RUN", "SCENARIO", "NODES", "STEP", "SIM_TIME", "STEPS/S");
    let dash = || "-".to_string();
    for r in rows {
        println!(
            "{:<32} {:<24} {:>5} {:>10} {:>10} {:>10}",
            r.run,
            r.scenario.as_deref().unwrap_or("-"),
            format!("{}/4", r.nodes_alive),
            r.step.map_or_else(dash, |v| v.to_string()),
            r.sim_time_s.map_or_else(dash, |v| format!("{v:.3}")),
            r.steps_per_s.map_or_else(dash, |v| format!("{v:.0}")),
        );
    }
    ExitCode::SUCCESS
}
