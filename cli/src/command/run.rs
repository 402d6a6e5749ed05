//! `cosim run`: run a scenario into its run directory.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use bus::Role;
use clap::ValueEnum;
use graph::distributed::{Attach, Options, Placement, run_distributed};
use graph::sched::Policy;
use graph::transport::Wake;
use supervisor::engine::Status;
use supervisor::realtime::Overrun;
use supervisor::run::{Summary, default_dir, prepare_dir, run_in_process_counted};

use crate::input::{OUTPUT_FAILED, bad, failed, read_opt};
use crate::progress::Watch;

/// Exit code of a run that ran to its end `unstable`: its command or
/// error blew up ([`Status::Unstable`]).
pub const UNSTABLE: u8 = 4;

/// The exit codes, for `--help`.
const EXIT_CODES: &str = "Exit codes: 0 the run ended ok; 1 aborted or diverged, or the graph did not start; \
2 bad input (nothing started, nothing written); 3 the output could not be completely written (a full disk); \
4 unstable: the run ran to its end but a joint's command or error went past 100 × its scale \
(summary.json's reason names the joint and the instant).";

/// `cosim run` arguments.
#[derive(clap::Args)]
#[command(after_help = EXIT_CODES)]
pub struct Args {
    /// Scenario file (TOML) [default: the embedded default].
    scenario: Option<PathBuf>,
    /// Run every part in this process instead of the process graph.
    #[arg(long)]
    in_process: bool,
    /// Output directory [default: runs/<run id>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an existing, non-empty output directory.
    #[arg(long)]
    force: bool,
    /// Override a scenario key, e.g. --set run.duration=5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Run id [default: scenario name plus a unique suffix].
    #[arg(long)]
    name: Option<String>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Wake strategy of the graph: `block` (default) or `spin:N`
    /// (poll N times before blocking).
    #[arg(long, default_value = "block", value_parser = parse_wake)]
    wake: Wake,
    /// CPU placement of the graph.
    #[arg(long, value_enum, default_value_t = Cpus::One)]
    cpus: Cpus,
    /// Scheduling policy of the graph's processes [default: batch; normal
    /// with --realtime].
    #[arg(long, value_enum)]
    sched: Option<Sched>,
    /// Seconds one lockstep step may take before the graph is declared
    /// hung (declared within about 0.1 s after that).
    #[arg(long, default_value_t = 5.0)]
    step_deadline: f64,
    /// Pace the graph at the control period against the wall clock
    /// (absolute deadlines); latency statistics go to summary.json.
    #[arg(long, conflicts_with = "in_process")]
    realtime: bool,
    /// Real-time overrun policy.
    #[arg(long, value_enum, default_value_t = OverrunArg::CatchUp)]
    overrun: OverrunArg,
    /// Live telemetry on `cosim/<run>/telemetry`: samples per simulated
    /// second, `every` (every control step) or `off` [default: 100].
    #[arg(long, value_name = "HZ|every|off", value_parser = graph::telemetry::Rate::parse, conflicts_with = "in_process")]
    telemetry_rate: Option<graph::telemetry::Rate>,
    /// Do not start this node: wait for one started by hand (the command
    /// to start it is printed on stderr), up to --connect-timeout.
    #[arg(long, value_enum, conflicts_with = "in_process")]
    attach: Option<AttachRole>,
    /// Run a node on another host, e.g. --place controller=remote
    /// --place observer=remote (the scenario's [placement]; repeatable).
    #[arg(long = "place", value_name = "NODE=local|remote", conflicts_with = "in_process")]
    places: Vec<String>,
    /// Endpoint to listen on for remote nodes, e.g. quic/10.0.0.1:7447
    /// with --tls-dir (mutual TLS), or tcp/10.0.0.1:7447 with --insecure
    /// (only this address; no scouting).
    #[arg(long, value_name = "ENDPOINT", conflicts_with = "in_process")]
    listen: Option<String>,
    /// This host's keys (a directory `cosim keys` made): only hosts with a
    /// certificate of the same graph's CA get in.
    #[arg(long, value_name = "DIR", requires = "listen")]
    tls_dir: Option<PathBuf>,
    /// Plain TCP, neither authenticated nor encrypted: anyone who reaches
    /// --listen can join. Only on a network you trust.
    #[arg(long, requires = "listen")]
    insecure: bool,
    /// Seconds the supervisor waits for every node (an attached or remote
    /// one included) to connect, and then to get ready.
    #[arg(long, default_value_t = 10.0)]
    connect_timeout: f64,
}

/// A node that `--attach` waits for.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum AttachRole {
    /// The observer (built-in or `kind = "external"`).
    Observer,
    /// The controller (built-in or `kind = "external"`).
    Controller,
}

/// Where the graph's processes run.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Cpus {
    /// Every process on one core (lockstep runs one process at a time).
    One,
    /// Wherever the scheduler puts them.
    Free,
}

/// Scheduling policy of the graph.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Sched {
    /// A woken process does not preempt the one that woke it (the lockstep default).
    Batch,
    /// The kernel's default policy (the default with --realtime).
    Normal,
}

/// What a paced run does with a late step.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum OverrunArg {
    /// Run late steps back to back until the schedule is met again.
    CatchUp,
    /// Drop the missed release instants.
    Skip,
}

/// Runs `cosim run`.
pub fn run(a: Args) -> ExitCode {
    let mut sets = a.sets.clone();
    for p in &a.places {
        match p.split_once('=') {
            Some((node @ ("observer" | "controller"), host @ ("local" | "remote"))) => sets.push(format!("placement.{node}={host}")),
            _ => return bad(format!("--place {p}: use observer=local|remote or controller=local|remote")),
        }
    }
    if !(a.connect_timeout.is_finite() && (0.1..=86_400.0).contains(&a.connect_timeout)) {
        return bad(format!("--connect-timeout {}: a number of seconds from 0.1 to 86400", a.connect_timeout));
    }
    let loaded = match read_opt(a.scenario.as_ref(), &sets) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    // --tls-dir wins over the scenario's keys, and --insecure sets them aside.
    let tls = match (&a.tls_dir, &loaded.scenario.placement.tls) {
        (Some(d), _) => Some((d.as_path(), "--tls-dir")),
        (None, Some(d)) if !a.insecure => Some((d.as_path(), "placement.tls")),
        _ => None,
    };
    let link = match a.listen.as_deref().map(|ep| (ep, graph::remote::Link::keyed(ep, tls, a.insecure))) {
        None => None,
        Some((_, Ok(link))) => Some(link),
        Some((ep, Err(e))) => return bad(format!("--listen {ep:?}: {e}")),
    };
    // The checks Python's cosim.run makes too (graph::launch).
    let run_id = match graph::launch::run_id(a.name, "--name", &loaded) {
        Ok(id) => id,
        Err(e) => return bad(e),
    };
    let step_deadline = match graph::launch::seconds("--step-deadline", a.step_deadline, 0.001) {
        Ok(d) => d,
        Err(e) => return bad(e),
    };
    // A second graph under a live run id would collide on its services
    // (iceoryx2 refuses the extra ports): refuse before writing anything.
    if let Err(e) = graph::launch::check_engine(&loaded, &run_id, a.in_process) {
        return bad(e);
    }
    let placement = loaded.scenario.placement.clone();
    let remote: Vec<&str> =
        [bus::Role::Observer, bus::Role::Controller].into_iter().filter(|r| placement.remote(*r)).map(|r| r.as_str()).collect();
    if let Some(role) = a.attach.map(|r| match r {
        AttachRole::Observer => Role::Observer,
        AttachRole::Controller => Role::Controller,
    }) && placement.remote(role)
    {
        return bad(format!(
            "--attach {role}: the scenario's [placement] puts the {role} on another host, where it joins with `cosim node {role} --connect`; attach a node of this host"
        ));
    }
    if !remote.is_empty() && a.listen.is_none() {
        let keys = if placement.tls.is_some() { "" } else { " --tls-dir DIR" };
        return bad(format!(
            "the {} run on another host: give --listen quic/ADDRESS:PORT{keys} (or tcp/ADDRESS:PORT --insecure)",
            remote.join(" and ")
        ));
    }
    let dir = a.out.unwrap_or_else(|| default_dir(&run_id));
    let created = !dir.exists();
    if let Err(e) = prepare_dir(&dir, a.force) {
        return bad(e);
    }
    let result = if a.in_process {
        let reached = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let steps = supervisor::engine::step_count(&loaded.scenario) + 1;
        let counter = reached.clone();
        let bar =
            (!a.json).then(|| Watch::start("run", "steps", move || Some((counter.load(std::sync::atomic::Ordering::Relaxed) + 1, steps))));
        let result = run_in_process_counted(&loaded, &run_id, &dir, Some(&reached)).map_err(anyhow::Error::from);
        if let Some(b) = bar {
            b.finish();
        }
        result
    } else {
        graph::distributed::install_signal_handler();
        let sched = match a.sched {
            Some(Sched::Normal) => Policy::Normal,
            Some(Sched::Batch) => Policy::Batch,
            None if a.realtime => Policy::Normal,
            None => Policy::Batch,
        };
        let opts = Options {
            wake: a.wake,
            placement: match a.cpus {
                Cpus::One => Placement::OneCore,
                Cpus::Free => Placement::Free,
            },
            sched,
            step_deadline,
            realtime: a.realtime.then_some(match a.overrun {
                OverrunArg::CatchUp => Overrun::CatchUp,
                OverrunArg::Skip => Overrun::Skip,
            }),
            telemetry: a.telemetry_rate.unwrap_or_default(),
            connect_timeout: Duration::from_secs_f64(a.connect_timeout),
            attach: a.attach.map(|r| Attach {
                role: match r {
                    AttachRole::Observer => Role::Observer,
                    AttachRole::Controller => Role::Controller,
                },
                announce,
            }),
            node_program: None,
            listen: link.clone(),
        };
        if let Some(link) = link.as_ref().filter(|_| !remote.is_empty()) {
            let ep = &link.endpoint;
            let keys = match &link.security {
                graph::remote::Security::Tls(_) => " --tls-dir DIR".to_string(),
                graph::remote::Security::Insecure => {
                    eprintln!("{}", graph::remote::security::INSECURE_WARNING);
                    " --insecure".into()
                }
            };
            eprintln!(
                "run {run_id}: starting the {} here; waiting up to {} s at {ep} for the {} from another host \
                 (there: {})",
                local_nodes(&placement),
                a.connect_timeout,
                remote.join(" and "),
                remote.iter().map(|r| format!("cosim node {r} --connect {ep}{keys}")).collect::<Vec<_>>().join(" & ")
            );
        } else if !a.json && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            eprintln!("run {run_id}: starting plant, observer and controller nodes");
        }
        // The graph publishes its progress (graph::discovery::progress).
        let id = run_id.clone();
        let bar = (!a.json).then(|| Watch::start("run", "steps", move || graph::discovery::progress(&id).map(|p| (p.h.step + 1, p.steps))));
        let result = run_distributed(&loaded, &run_id, &dir, &opts).map_err(anyhow::Error::from);
        if let Some(b) = bar {
            b.finish();
        }
        result
    };
    match result {
        Ok(summary) => {
            analysis::report::write_after_run(&dir, &summary);
            report(&summary, &dir, a.json)
        }
        Err(e) => {
            // A directory this run created and left empty (a graph that did not start) goes.
            if created {
                let _ = std::fs::remove_dir(&dir);
            }
            // A disk too full for config.toml or the summary's fallback.
            let full = e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| supervisor::output::disk_full(io.kind())));
            let code = failed(format!("{e:#}"));
            if full { ExitCode::from(OUTPUT_FAILED) } else { code }
        }
    }
}

/// Tells the user how to start the node `--attach` waits for.
fn announce(role: Role, command: &str, timeout: Duration) {
    eprintln!("run waits up to {timeout:?} for the {role} node; start it with:\n  {command}");
}

fn parse_wake(s: &str) -> Result<Wake, String> {
    match s.split_once(':') {
        None if s == "block" => Ok(Wake::Block),
        Some(("spin", n)) => n.parse().map(Wake::SpinThenBlock).map_err(|_| format!("spin:N needs a count, got {n:?}")),
        _ => Err(format!("{s:?}: use `block` or `spin:N`")),
    }
}

/// The columns of the terminal summary table and their widths.
const TABLE_HEAD: [(&str, usize); 8] = [
    ("joint", 5),
    ("rmse (rad)", 12),
    ("max|e| (rad)", 12),
    ("settle (s)", 10),
    ("rms tau (N·m)", 13),
    ("max|tau| (N·m)", 14),
    ("chatter (N·m/s)", 15),
    ("max|tau_act| (N·m)", 18),
];

fn report(s: &Summary, dir: &std::path::Path, json: bool) -> ExitCode {
    for w in &s.warnings {
        eprintln!("warning: {w}");
    }
    if json {
        println!("{}", serde_json::to_string_pretty(s).unwrap_or_default());
    } else {
        println!(
            "{} [{}] {}: {} steps, {} s simulated in {:.3} s wall ({} engine)",
            s.run_id,
            s.controller,
            s.status.as_str(),
            s.steps,
            s.sim_time_s,
            s.wall_time_s,
            match s.engine {
                supervisor::run::Engine::InProcess => "in-process",
                supervisor::run::Engine::Distributed => "distributed",
            }
        );
        if let Some(r) = &s.reason {
            println!("  reason: {r}");
        }
        println!("  metrics over [{}, {}] s ({} samples):", s.window[0], s.window[1], s.metrics_window.samples);
        if let Some(why) = &s.metrics_window.null_reason {
            println!("  null metrics: {why}");
        }
        println!("  {}", TABLE_HEAD.map(|(name, w)| format!("{name:>w$}")).join(" "));
        for (i, m) in s.metrics.iter().enumerate() {
            let num = |v: f64| if v.is_finite() && v.abs() < 1e5 { format!("{v:.4}") } else { format!("{v:.4e}") };
            let cells = [
                (i + 1).to_string(),
                format!("{:.4e}", m.rmse),
                format!("{:.4e}", m.max_abs_error),
                m.settling_time.label(),
                num(m.rms_torque_cmd),
                num(m.max_abs_torque_cmd),
                num(m.chattering_cmd),
                num(m.max_abs_torque_act),
            ];
            println!("  {}", cells.iter().zip(TABLE_HEAD).map(|(c, (_, w))| format!("{c:>w$}")).collect::<Vec<_>>().join(" "));
        }
        if let Some(rt) = &s.realtime {
            println!(
                "  real time: {} steps at {} s, {} deadline misses ({:?} policy), wall {:.3} s ({:.3} s paused)",
                rt.steps, rt.period_s, rt.deadline_misses, rt.overrun, rt.wall_s, rt.paused_s
            );
            if s.network.is_some() {
                println!(
                    "    of the misses: {} by the network (its part alone over the period), {} others",
                    rt.misses_network, rt.misses_other
                );
            }
            for h in &rt.latency {
                println!(
                    "    {:<36} p50 {:>6} µs  p99 {:>6} µs  p99.9 {:>6} µs  max {:>6} µs",
                    h.hop, h.p50_us, h.p99_us, h.p999_us, h.max_us
                );
            }
        }
        if let Some(n) = &s.network {
            println!("  network ({} at {}, {} steps):", n.host, n.endpoint, n.steps);
            for (what, p) in [("round trip", &n.round_trip), ("remote nodes", &n.remote), ("network", &n.network)] {
                println!(
                    "    {what:<13} p50 {:>8.1} µs  p90 {:>8.1} µs  p99 {:>8.1} µs  max {:>8.1} µs",
                    p.p50_us, p.p90_us, p.p99_us, p.max_us
                );
            }
        }
        for note in &s.timing.notes {
            println!("  timing not exact: {note}");
        }
        println!("  run directory: {}", dir.display());
        if dir.join("report.html").is_file() {
            println!("  report: {}", dir.join("report.html").display());
        }
    }
    if let Some(o) = &s.output {
        let at = o.summary_written_to.clone().unwrap_or_else(|| dir.join("summary.json"));
        let trace = o.trace_error.clone().unwrap_or_else(|| match o.trace_last_step {
            Some(l) => format!("the trace is complete (steps 0..={l}, {} rows)", o.trace_rows),
            None => "the trace is complete".into(),
        });
        let what = match &o.summary_error {
            Some(e) if o.trace_error.is_none() => format!("{e}; {trace}"),
            Some(e) => format!("{trace}; {e}"),
            None => trace,
        };
        eprintln!("error: {what}; summary written to {}", at.display());
        return ExitCode::from(OUTPUT_FAILED);
    }
    match s.status {
        Status::Ok => ExitCode::SUCCESS,
        Status::Unstable => ExitCode::from(UNSTABLE),
        Status::Aborted | Status::Diverged => ExitCode::FAILURE,
    }
}

/// The nodes `cosim run` starts on this host under `placement`, in words.
fn local_nodes(placement: &supervisor::scenario::PlacementSpec) -> String {
    let here: Vec<&str> = Role::NODES.into_iter().filter(|r| !placement.remote(*r)).map(|r| r.as_str()).collect();
    format!("{} node{}", here.join(" and "), if here.len() == 1 { "" } else { "s" })
}
