//! `cosim`: run, check and inspect co-simulations of robot manipulators.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use std::time::Duration;

use bus::graph::{Role, Wake};
use supervisor::distributed::{run_distributed, Options, Placement};
use supervisor::sched::Policy;
use supervisor::run::{default_dir, new_run_id, prepare_dir, run_in_process, Summary};
use supervisor::scenario::{load, Loaded, ScenarioError, DEFAULT_SCENARIO};

/// Co-simulation of robot manipulators under robust, NN-augmented
/// sliding-mode control.
#[derive(Parser)]
#[command(name = "cosim", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario and write its run directory (config.toml, trace.csv,
    /// summary.json). With no SCENARIO, runs the embedded default (spec/000
    /// FNN-PPCM on elbow3). Distributed over four processes unless
    /// --in-process.
    Run {
        /// Scenario file (TOML).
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
        /// CPU placement of the graph: `one` core (default) or `free`.
        #[arg(long, default_value = "one", value_parser = ["one", "free"])]
        cpus: String,
        /// Scheduling policy of the graph's processes: `batch` (a woken
        /// process does not preempt the one that woke it; the lockstep
        /// default) or `normal` (the default with --realtime).
        #[arg(long, value_parser = ["batch", "normal"])]
        sched: Option<String>,
        /// Seconds one lockstep step may take before the graph is declared
        /// hung (declared within about 0.1 s after that).
        #[arg(long, default_value_t = 5.0)]
        step_deadline: f64,
        /// Pace the graph at the control period against the wall clock
        /// (absolute deadlines); latency statistics go to summary.json.
        #[arg(long, conflicts_with = "in_process")]
        realtime: bool,
        /// Real-time overrun policy: `catch-up` (run late steps back to back)
        /// or `skip` (drop missed release instants).
        #[arg(long, default_value = "catch-up", value_parser = ["catch-up", "skip"])]
        overrun: String,
    },
    /// Run one node of a graph (started by `cosim run`; can be started by
    /// hand on another terminal with the run id it prints).
    Node {
        /// Which node.
        #[arg(value_parser = ["plant", "observer", "controller"])]
        role: String,
        /// Run id of the graph to join.
        #[arg(long)]
        run: String,
        /// Poll this many times before blocking on a wake-up.
        #[arg(long)]
        spin: Option<u32>,
    },
    /// Inject, clear, pause or resume faults in a running graph, e.g.
    /// `cosim fault RUN --joint 2 --loss 0.4 --ramp 5 --until 12`,
    /// `cosim fault RUN --clear`, `cosim fault RUN --pause`.
    Fault(FaultArgs),
    /// Run a grid of in-process cases of a scenario in parallel, e.g.
    /// `cosim sweep S --vary timing.latency=0ms..5ms:11 --vary controller.kind=fnn_ppcm,smc`;
    /// writes results.csv and one SVG figure per metric.
    Sweep {
        /// Scenario file (not with --merge).
        scenario: Option<PathBuf>,
        /// KEY=a,b,c or KEY=lo..hi:n (repeatable).
        #[arg(long, value_name = "KEY=VALUES")]
        vary: Vec<String>,
        /// Fixed overrides for every case.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Worker threads [default: the CPUs].
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only the slice I of N of the grid (1-based), e.g. 2/8.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Output directory.
        #[arg(long, default_value = "runs/sweep")]
        out: PathBuf,
        /// Join the results.csv of these shard directories into --out.
        #[arg(long, num_args = 1.., value_name = "DIR")]
        merge: Vec<PathBuf>,
    },
    /// (Re)build report.html of a run directory; with several, an overlay
    /// comparison written to --out.
    Report {
        /// Run directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output file for a comparison [default: comparison.html].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a paper's experiments (000 … 004, or all), compare with the
    /// paper and check its claims; `all` also writes ./REPRODUCTION.md.
    Reproduce {
        /// 000, 001, 002, 003, 004 or all.
        paper: String,
        /// Output directory.
        #[arg(long, default_value = "runs/reproduce")]
        out: PathBuf,
        /// Use the process graph instead of the in-process engine.
        #[arg(long)]
        distributed: bool,
        /// Shortened experiments (for CI): claims are evaluated, numbers differ.
        #[arg(long)]
        quick: bool,
        /// Print the results as JSON.
        #[arg(long)]
        json: bool,
    },
    /// List the graphs running on this machine (from iceoryx2's node registry).
    Ps {
        /// Print JSON for scripts.
        #[arg(long)]
        json: bool,
    },
    /// Remove the iceoryx2 resources of dead processes (stale runs).
    Clean,
    /// Time the lockstep step of the four-process graph next to the
    /// in-process step and pipe / iceoryx2 rings with the same hand-offs.
    Bench {
        /// Scenario [default: the embedded default].
        scenario: Option<PathBuf>,
        /// Steps (ring cycles) per repetition.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Interleaved repetitions.
        #[arg(long, default_value_t = 5)]
        reps: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario without running it.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Override a scenario key, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// `cosim fault` arguments.
#[derive(clap::Args)]
struct FaultArgs {
    /// Run id (see `cosim ps`).
    run: String,
    /// Where the fault acts.
    #[arg(long, default_value = "actuator", value_parser = ["actuator", "sensor", "link"])]
    target: String,
    /// Joint (1-based); every joint if omitted.
    #[arg(long)]
    joint: Option<u32>,
    /// Actuator: lost fraction of effectiveness ρ ∈ [0, 1].
    #[arg(long)]
    loss: Option<f64>,
    /// Actuator (N·m) or sensor (rad): additive bias.
    #[arg(long)]
    bias: Option<f64>,
    /// Actuator: torque stuck at this value (N·m).
    #[arg(long)]
    stuck: Option<f64>,
    /// Actuator: symmetric saturation limit (N·m).
    #[arg(long)]
    saturation: Option<f64>,
    /// Actuator: total loss.
    #[arg(long)]
    total: bool,
    /// Sensor: Gaussian noise σ (rad).
    #[arg(long)]
    noise: Option<f64>,
    /// Sensor: dropout probability.
    #[arg(long)]
    dropout: Option<f64>,
    /// Sensor: encoder resolution (rad).
    #[arg(long)]
    quantization: Option<f64>,
    /// Link: extra latency (s, or e.g. 2ms).
    #[arg(long, value_parser = supervisor::units::parse_secs)]
    latency: Option<f64>,
    /// Link: extra latency drawn uniformly in [0, jitter) each step (s, or e.g. 1ms).
    #[arg(long, value_parser = supervisor::units::parse_secs)]
    jitter: Option<f64>,
    /// Link: drop probability.
    #[arg(long)]
    drop: Option<f64>,
    /// Onset time (s); `now` (the default) is the next step.
    #[arg(long)]
    at: Option<String>,
    /// Exponential onset rate κ: β = 1 − exp(−κ(t − T0)).
    #[arg(long)]
    ramp: Option<f64>,
    /// End time (s).
    #[arg(long)]
    until: Option<f64>,
    /// End the matching faults (target and joint, if given) now.
    #[arg(long, conflicts_with_all = ["loss", "bias", "stuck", "saturation", "total", "noise", "dropout", "quantization", "latency", "jitter", "drop", "pause", "resume"])]
    clear: bool,
    /// Pause the run at the next step boundary.
    #[arg(long, conflicts_with = "resume")]
    pause: bool,
    /// Resume a paused run.
    #[arg(long)]
    resume: bool,
    /// Only report the run's step and time.
    #[arg(long)]
    status: bool,
}

fn fault_command(a: &FaultArgs) -> Result<supervisor::live::LiveCommand, String> {
    use supervisor::live::{LiveCommand, LiveFault};
    let target = match a.target.as_str() {
        "actuator" => 0,
        "sensor" => 1,
        _ => 2,
    };
    if a.status {
        return Ok(LiveCommand::Status);
    }
    if a.pause {
        return Ok(LiveCommand::Pause);
    }
    if a.resume {
        return Ok(LiveCommand::Resume);
    }
    if a.clear {
        let explicit = std::env::args().any(|x| x == "--target" || x.starts_with("--target="));
        return Ok(LiveCommand::Clear { target: explicit.then_some(target), joint: a.joint });
    }
    let at = match a.at.as_deref() {
        None | Some("now") => None,
        Some(v) => Some(v.parse::<f64>().map_err(|_| format!("--at {v:?}: a time in seconds or `now`"))?),
    };
    let f = LiveFault {
        target,
        joint: a.joint,
        at,
        until: a.until,
        ramp: a.ramp,
        loss: a.loss,
        bias: a.bias,
        stuck: a.stuck,
        saturation: a.saturation,
        total: a.total,
        noise_std: a.noise,
        dropout: a.dropout,
        quantization: a.quantization,
        latency: a.latency,
        jitter: a.jitter,
        drop: a.drop,
    };
    if f == (LiveFault { target, joint: a.joint, at, until: a.until, ramp: a.ramp, ..LiveFault::default() }) {
        return Err("give a fault (--loss, --bias, --stuck, --saturation, --total, --noise, --dropout, --quantization, --latency, --jitter, --drop), or --clear, --pause, --resume, --status".into());
    }
    Ok(LiveCommand::Inject(f))
}

/// Exit code for bad input (scenario, arguments).
const BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    // A closed stdout (e.g. `cosim ps | head`) ends the process quietly.
    // SAFETY: restoring the default disposition of SIGPIPE is always sound.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Node { role, run, spin } => {
            let role = match role.as_str() {
                "plant" => Role::Plant,
                "observer" => Role::Observer,
                _ => Role::Controller,
            };
            let wake = spin.map_or(Wake::Block, Wake::SpinThenBlock);
            match supervisor::nodes::run_node(role, &run, wake) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {} node: {e:#}", role.as_str());
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Run { scenario, in_process, out, force, sets, name, json, wake, cpus, sched, step_deadline, realtime, overrun } => {
            let loaded = match read(scenario.as_ref(), &sets) {
                Ok(l) => l,
                Err(e) => return bad(e),
            };
            let run_id = match name {
                Some(n) if bus::names::valid_run_id(&n) => n,
                Some(n) => {
                    eprintln!("error: --name {n:?}: use 1–64 characters of A-Z a-z 0-9 - _ .");
                    return ExitCode::from(BAD_INPUT);
                }
                None => new_run_id(&loaded.scenario.run.name),
            };
            let dir = out.unwrap_or_else(|| default_dir(&run_id));
            if let Err(e) = prepare_dir(&dir, force) {
                eprintln!("error: {e}");
                return ExitCode::from(BAD_INPUT);
            }
            let result = if in_process {
                run_in_process(&loaded, &run_id, &dir)
            } else {
                supervisor::distributed::install_signal_handler();
                let opts = Options {
                    wake,
                    placement: if cpus == "free" { Placement::Free } else { Placement::OneCore },
                    sched: match sched.as_deref() {
                        Some("normal") => Policy::Normal,
                        Some(_) => Policy::Batch,
                        None if realtime => Policy::Normal,
                        None => Policy::Batch,
                    },
                    step_deadline: Duration::from_secs_f64(step_deadline.max(0.001)),
                    realtime: realtime.then_some(if overrun == "skip" {
                        supervisor::realtime::Overrun::Skip
                    } else {
                        supervisor::realtime::Overrun::CatchUp
                    }),
                    ..Options::default()
                };
                if !json && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                    eprintln!("run {run_id}: starting plant, observer and controller nodes");
                }
                run_distributed(&loaded, &run_id, &dir, &opts)
            };
            match result {
                Ok(summary) => report(&summary, &dir, json),
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Fault(a) => {
            bus::graph::quiet_iceoryx();
            let cmd = match fault_command(&a) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(BAD_INPUT);
                }
            };
            match bus::live::request(&a.run, &supervisor::live::encode(&cmd), Duration::from_secs(5)) {
                Ok(ack) if ack.accepted != 0 => {
                    println!("{}: {}", a.run, ack.text());
                    ExitCode::SUCCESS
                }
                Ok(ack) => {
                    eprintln!("error: {}: refused: {}", a.run, ack.text());
                    ExitCode::from(BAD_INPUT)
                }
                Err(e) => {
                    eprintln!("error: {}: {e}", a.run);
                    ExitCode::from(BAD_INPUT)
                }
            }
        }
        Cmd::Sweep { scenario, vary, sets, jobs, shard, out, merge } => sweep(scenario, vary, sets, jobs, shard, out, merge),
        Cmd::Report { dirs, out } => {
            let runs: Result<Vec<_>, _> = dirs.iter().map(|d| supervisor::report::RunData::read(d).map_err(|e| format!("{}: {e}", d.display()))).collect();
            let runs = match runs {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(BAD_INPUT);
                }
            };
            let (path, html) = if runs.len() == 1 {
                (dirs[0].join("report.html"), supervisor::report::single(&runs[0]))
            } else {
                let refs: Vec<&supervisor::report::RunData> = runs.iter().collect();
                (out.unwrap_or_else(|| PathBuf::from("comparison.html")), supervisor::report::comparison("cosim comparison", &refs, ""))
            };
            match supervisor::run::write_atomic(&path, html.as_bytes()) {
                Ok(()) => {
                    println!("{}", path.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {}: {e}", path.display());
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Reproduce { paper, out, distributed, quick, json } => {
            use supervisor::reproduce;
            let ids: Vec<String> = if paper == "all" { reproduce::ids().into_iter().map(String::from).collect() } else { vec![paper.clone()] };
            if !ids.iter().all(|i| reproduce::ids().contains(&i.as_str())) {
                eprintln!("error: unknown paper {paper:?}: use one of {:?} or all", reproduce::ids());
                return ExitCode::from(BAD_INPUT);
            }
            let t0 = std::time::Instant::now();
            let mut results = Vec::new();
            for id in &ids {
                match reproduce::run_paper(id, &out, quick, distributed) {
                    Ok(r) => results.push(r),
                    Err(e) => {
                        eprintln!("error: spec/{id}: {e:#}");
                        return ExitCode::FAILURE;
                    }
                }
            }
            let mut cmd = format!("cosim reproduce {paper}");
            if quick {
                cmd += " --quick";
            }
            if distributed {
                cmd += " --distributed";
            }
            let md = reproduce::markdown(&results, &cmd, &out);
            let _ = supervisor::run::write_atomic(&out.join("REPRODUCTION.md"), md.as_bytes());
            if paper == "all" && !quick {
                let _ = supervisor::run::write_atomic(std::path::Path::new("REPRODUCTION.md"), md.as_bytes());
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&results).unwrap_or_default());
            } else {
                for r in &results {
                    let pass = r.claims.iter().filter(|c| c.pass).count();
                    println!("spec/{}: {pass}/{} claims hold — {}", r.id, r.claims.len(), r.title);
                    for c in &r.claims {
                        println!("  {} {} ({})", if c.pass { "PASS" } else { "FAIL" }, c.text, c.measured);
                    }
                }
                println!("{:.1} s; report: {}", t0.elapsed().as_secs_f64(), out.join("REPRODUCTION.md").display());
            }
            ExitCode::SUCCESS
        }
        Cmd::Ps { json } => {
            bus::graph::quiet_iceoryx();
            ps(json);
            ExitCode::SUCCESS
        }
        Cmd::Bench { scenario, steps, reps, json } => {
            let loaded = match read(scenario.as_ref(), &[]) {
                Ok(l) => l,
                Err(e) => return bad(e),
            };
            if steps == 0 || reps == 0 {
                eprintln!("error: --steps and --reps must be ≥ 1");
                return ExitCode::from(BAD_INPUT);
            }
            match supervisor::bench::bench(&loaded, steps, reps) {
                Ok(r) => {
                    if json {
                        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
                    } else {
                        supervisor::bench::print(&r);
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::FAILURE
                }
            }
        }
        Cmd::Clean => {
            bus::graph::quiet_iceoryx();
            let n = bus::discovery::clean_dead();
            println!("removed the resources of {n} dead node(s)");
            ExitCode::SUCCESS
        }
        Cmd::Check { scenario, sets } => match read(Some(&scenario), &sets) {
            Ok(l) => {
                println!(
                    "{}: ok ({} joints, {} with {}, {} steps)",
                    scenario.display(),
                    l.dof,
                    l.scenario.controller.kind(),
                    l.scenario.observer.kind(),
                    supervisor::engine::step_count(&l.scenario) + 1
                );
                ExitCode::SUCCESS
            }
            Err(e) => bad(e),
        },
    }
}

fn sweep(
    scenario: Option<PathBuf>,
    vary: Vec<String>,
    sets: Vec<String>,
    jobs: Option<usize>,
    shard: Option<String>,
    out: PathBuf,
    merge: Vec<PathBuf>,
) -> ExitCode {
    use supervisor::sweep;
    let fail = |m: String| {
        eprintln!("error: {m}");
        ExitCode::from(BAD_INPUT)
    };
    if !merge.is_empty() {
        let tables: Result<Vec<String>, String> =
            merge.iter().map(|d| std::fs::read_to_string(d.join("results.csv")).map_err(|e| format!("{}: {e}", d.display()))).collect();
        return match tables.and_then(|t| sweep::merge(&t)) {
            Ok((table, n)) => match sweep::write(&out, &table, n) {
                Ok(()) => {
                    println!("merged {} shard(s) into {}", merge.len(), out.join("results.csv").display());
                    ExitCode::SUCCESS
                }
                Err(e) => fail(e.to_string()),
            },
            Err(e) => fail(e),
        };
    }
    let Some(path) = scenario else { return fail("cosim sweep needs a SCENARIO (or --merge DIR...)".into()) };
    let axes: Result<Vec<_>, _> = vary.iter().map(|v| sweep::parse_axis(v)).collect();
    let axes = match axes {
        Ok(a) if !a.is_empty() => a,
        Ok(_) => return fail("give at least one --vary KEY=VALUES".into()),
        Err(e) => return fail(e),
    };
    let shard = match shard.as_deref().map(|s| s.split_once('/').and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)))) {
        None => (1, 1),
        Some(Some((i, n))) if i >= 1 && i <= n => (i, n),
        _ => return fail("--shard I/N needs 1 ≤ I ≤ N".into()),
    };
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => return fail(format!("{}: {e}", path.display())),
    };
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let t0 = std::time::Instant::now();
    match sweep::run(&text, &path.display().to_string(), &sets, &axes, jobs, shard) {
        Ok(rows) => {
            let table = sweep::csv(&axes, &rows);
            if let Err(e) = sweep::write(&out, &table, axes.len()) {
                return fail(e.to_string());
            }
            let bad = rows.iter().filter(|r| r.status != "ok").count();
            println!(
                "{} case(s) in {:.2} s with {jobs} job(s) ({bad} not ok): {}",
                rows.len(),
                t0.elapsed().as_secs_f64(),
                out.join("results.csv").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => bad(e),
    }
}

fn ps(json: bool) {
    let nodes = bus::discovery::list_nodes();
    let mut runs: Vec<String> = nodes.iter().map(|n| n.run.clone()).collect();
    runs.dedup();
    let rows: Vec<serde_json::Value> = runs
        .iter()
        .map(|run| {
            let mine: Vec<&bus::discovery::NodeInfo> = nodes.iter().filter(|n| &n.run == run).collect();
            let p = bus::discovery::progress(run);
            let scenario = p.map(|p| String::from_utf8_lossy(&p.scenario).trim_end_matches('\0').to_string());
            serde_json::json!({
                "run": run,
                "scenario": scenario,
                "nodes_alive": mine.iter().filter(|n| n.alive).count(),
                "nodes": mine.iter().map(|n| serde_json::json!({"role": n.role, "pid": n.pid, "alive": n.alive})).collect::<Vec<_>>(),
                "step": p.map(|p| p.h.step),
                "steps": p.map(|p| p.steps),
                "sim_time_s": p.map(|p| bus::secs(p.h.t)),
                "steps_per_s": p.map(|p| p.rate),
            })
        })
        .collect();
    if json {
        println!("{}", serde_json::to_string_pretty(&rows).unwrap_or_default());
        return;
    }
    println!("{:<32} {:<24} {:>5} {:>10} {:>10} {:>10}", "RUN", "SCENARIO", "NODES", "STEP", "SIM_TIME", "STEPS/S");
    for r in rows {
        let opt = |k: &str| r[k].as_f64().map_or("-".to_string(), |v| format!("{v:.0}"));
        println!(
            "{:<32} {:<24} {:>5} {:>10} {:>10} {:>10}",
            r["run"].as_str().unwrap_or(""),
            r["scenario"].as_str().unwrap_or("-"),
            format!("{}/4", r["nodes_alive"]),
            opt("step"),
            r["sim_time_s"].as_f64().map_or("-".to_string(), |v| format!("{v:.3}")),
            opt("steps_per_s"),
        );
    }
}

fn parse_wake(s: &str) -> Result<Wake, String> {
    match s.split_once(':') {
        None if s == "block" => Ok(Wake::Block),
        Some(("spin", n)) => n.parse().map(Wake::SpinThenBlock).map_err(|_| format!("spin:N needs a count, got {n:?}")),
        _ => Err(format!("{s:?}: use `block` or `spin:N`")),
    }
}

fn read(path: Option<&PathBuf>, sets: &[String]) -> Result<Loaded, ScenarioError> {
    match path {
        None => load("<embedded default>", DEFAULT_SCENARIO, sets),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| ScenarioError {
                source: p.display().to_string(),
                line: None,
                field: None,
                msg: format!("cannot read: {e}"),
            })?;
            load(&p.display().to_string(), &text, sets)
        }
    }
}

fn bad(e: ScenarioError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(BAD_INPUT)
}

fn report(s: &Summary, dir: &std::path::Path, json: bool) -> ExitCode {
    if json {
        println!("{}", serde_json::to_string_pretty(s).unwrap_or_default());
    } else {
        println!(
            "{} [{}] {:?}: {} steps, {:.3} s simulated in {:.3} s wall ({:?} engine)",
            s.run_id, s.controller, s.status, s.steps, s.sim_time_s, s.wall_time_s, s.engine
        );
        if let Some(r) = &s.reason {
            println!("  reason: {r}");
        }
        println!("  metrics over [{}, {}] s:", s.window[0], s.window[1]);
        println!("  {:>5} {:>12} {:>12} {:>10} {:>11} {:>11} {:>12}", "joint", "rmse", "max|e|", "settle", "rms tau", "max|tau|", "chattering");
        for (i, m) in s.metrics.iter().enumerate() {
            let settle = m.settling_time.map_or("never".to_string(), |t| format!("{t:.3}"));
            let num = |v: f64| if v.is_finite() && v.abs() < 1e5 { format!("{v:.4}") } else { format!("{v:.4e}") };
            println!(
                "  {:>5} {:>12.4e} {:>12.4e} {:>10} {:>11} {:>11} {:>12}",
                i + 1,
                m.rmse,
                m.max_abs_error,
                settle,
                num(m.rms_torque),
                num(m.max_abs_torque),
                num(m.chattering)
            );
        }
        if let Some(rt) = &s.realtime {
            println!("  real time: {} steps at {} s, {} deadline misses ({:?} policy), wall {:.3} s", rt.steps, rt.period_s, rt.deadline_misses, rt.overrun, rt.wall_s);
            for h in &rt.latency {
                println!("    {:<36} p50 {:>6} µs  p99 {:>6} µs  p99.9 {:>6} µs  max {:>6} µs", h.hop, h.p50_us, h.p99_us, h.p999_us, h.max_us);
            }
        }
        println!("  run directory: {}", dir.display());
    }
    if s.status == supervisor::engine::Status::Ok { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}
