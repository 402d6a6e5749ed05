//! The distributed engine: the supervisor as clock master of a graph of
//! three node processes over iceoryx2 (docs/ARCHITECTURE.md, the lockstep protocol).
//!
//! One control step k: plant → Sensors(k) → supervisor (sensor boundary) →
//! Measurement(k) → observer → Estimate(k) → controller → Command(k) →
//! supervisor (actuator boundary, recording) → Actuation(k) → plant. The
//! supervisor runs the same [`Core`] as the in-process engine, so both write
//! the same trace.

use std::fs;
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::{Duration, Instant};

use crate::transport::{Graph, Inbox, Outbox, RecvError, StepIn, StepOut, Waiter, Wake};
use bus::Role;
use bus::names::{Channel, run_hash};
use bus::{Actuation, Command, Control, Estimate, Header, Measurement, Progress, Sensors, Status, control, status};

mod lockstep;

use crate::live::LiveServer;
use crate::remote::{Hub, Split};
use lockstep::Lockstep;
use supervisor::engine::BuildError;
use supervisor::engine::{Core, step_count};
use supervisor::live::Live;
use supervisor::output::{SummarySlot, TraceFile, write_summary};
use supervisor::record::TraceWriter;
use supervisor::run::{Engine, RunError, Summary, resolved_toml, write_atomic};
use supervisor::scenario::Loaded;

/// Options of a distributed run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Wake strategy of every process.
    pub wake: Wake,
    /// How long to wait for the nodes to connect.
    pub connect_timeout: Duration,
    /// How long one step may take before the graph is declared hung.
    pub step_deadline: Duration,
    /// CPU placement.
    pub placement: Placement,
    /// Scheduling policy of every process of the graph.
    pub sched: crate::sched::Policy,
    /// Pace against the wall clock with this overrun policy.
    pub realtime: Option<supervisor::realtime::Overrun>,
    /// Live telemetry on `cosim/<run>/telemetry` ([`crate::telemetry`]).
    pub telemetry: crate::telemetry::Rate,
    /// The program (and its first arguments) started as cosim's own nodes,
    /// followed by `ROLE --run ID`; `None`: this executable's `node` verb.
    /// The Python package runs them as `python -m cosim node`.
    pub node_program: Option<Vec<String>>,
    /// A node to wait for instead of starting it (`cosim run --attach`).
    pub attach: Option<Attach>,
    /// The link remote nodes connect to (`cosim run --listen`, with
    /// `--tls-dir` or `--insecure`); needed when the scenario places nodes
    /// on another host.
    pub listen: Option<crate::remote::Link>,
}

/// A node that the supervisor does not start: it waits (up to
/// [`Options::connect_timeout`]) for one started by hand.
#[derive(Clone, Copy, Debug)]
pub struct Attach {
    /// The node's role (observer or controller).
    pub role: Role,
    /// Told, once the run's services exist, the shell command that starts
    /// the node ([`attach_command`]) and how long the supervisor waits.
    pub announce: fn(Role, &str, Duration),
}

/// Where the graph's processes run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// Every process on one core (lockstep runs one process at a time).
    OneCore,
    /// Wherever the scheduler puts them.
    Free,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            wake: Wake::Block,
            connect_timeout: Duration::from_secs(10),
            step_deadline: Duration::from_secs(5),
            placement: Placement::OneCore,
            sched: crate::sched::Policy::Batch,
            realtime: None,
            telemetry: crate::telemetry::Rate::default(),
            node_program: None,
            attach: None,
            listen: None,
        }
    }
}

/// The signal (SIGINT, SIGTERM or SIGHUP) that asked the run to stop at
/// the next step boundary; 0 while none did.
static INTERRUPTED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    // The first signal names the interruption.
    let _ = INTERRUPTED.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
}

/// The name of the signal that interrupted the run, if any.
fn interrupted() -> Option<&'static str> {
    match INTERRUPTED.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGTERM => Some("SIGTERM"),
        libc::SIGHUP => Some("SIGHUP"),
        _ => Some("SIGINT"),
    }
}

/// Installs the SIGINT, SIGTERM and SIGHUP handler of `cosim run`: each
/// ends the run at the next step boundary with its summary written.
pub fn install_signal_handler() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGHUP, on_signal as *const () as libc::sighandler_t);
    }
}

/// Wait slice between liveness checks.
const SLICE: Duration = Duration::from_millis(20);

struct Ports {
    control: Outbox<Control>,
    status: Inbox<Status>,
    sensors: StepIn<Sensors>,
    measurement: StepOut<Measurement>,
    estimate: StepIn<Estimate>,
    command: StepIn<Command>,
    /// Host A's estimate channel, written by the supervisor for its
    /// controller when the observer runs on host B.
    relay: Option<StepOut<Estimate>>,
    actuation: StepOut<Actuation>,
    progress: Outbox<Progress>,
    waiter: Waiter,
}

struct Nodes {
    children: Vec<(Role, Child)>,
    /// The process groups of the external nodes (each leads its own):
    /// whatever they started is ended with the run.
    groups: Vec<i32>,
    attached: Option<Attached>,
}

/// The node started by hand (`--attach`).
struct Attached {
    role: Role,
    /// The command printed for it.
    command: String,
    /// Its process, from its HELLO.
    pid: Option<i32>,
}

impl Nodes {
    /// The first node that exited, with its status.
    fn dead(&mut self) -> Option<(Role, String)> {
        for (role, child) in &mut self.children {
            if let Ok(Some(st)) = child.try_wait() {
                return Some((*role, describe_exit(st)));
            }
        }
        match &self.attached {
            Some(Attached { role, pid: Some(pid), .. }) if !crate::discovery::process_alive(*pid) => {
                Some((*role, format!("exited (attached, pid {pid})")))
            }
            _ => None,
        }
    }

    /// Notes the process of an attached node from its HELLO.
    fn hello(&mut self, role: Role, pid: u32) {
        if let Some(a) = self.attached.as_mut().filter(|a| a.role == role && a.pid.is_none()) {
            a.pid = Some(pid as i32);
        }
    }

    fn stop(&mut self, grace: Duration) {
        let start = Instant::now();
        // An attached node leaves on STOP like the others; one that does
        // not is ended too, so that nothing of the run is left.
        if let Some(Attached { pid: Some(pid), .. }) = self.attached {
            while start.elapsed() < grace && crate::discovery::process_alive(pid) {
                std::thread::sleep(Duration::from_millis(2));
            }
            if crate::discovery::process_alive(pid) {
                // SAFETY: kill has no memory preconditions.
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
        for (_, child) in &mut self.children {
            while start.elapsed() < grace {
                if let Ok(Some(_)) = child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            if child.try_wait().ok().flatten().is_none() {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        // A Python node's subprocess, a shell script's background job: no
        // process of the run outlives it.
        for g in self.groups.drain(..) {
            // SAFETY: killpg has no memory preconditions; the group's
            // leader was our child, so the id is still this group's while
            // any member lives.
            unsafe { libc::killpg(g, libc::SIGKILL) };
        }
    }
}

/// The supervisor's standard error, for a node's standard output: the
/// supervisor's own standard output carries only its report (`--json`).
fn stderr_stdio() -> std::io::Result<Stdio> {
    use std::os::fd::AsFd;
    Ok(Stdio::from(std::io::stderr().as_fd().try_clone_to_owned()?))
}

fn describe_exit(st: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (st.code(), st.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (_, Some(9)) => "was killed (SIGKILL)".into(),
        (_, Some(s)) => format!("was killed by signal {s}"),
        _ => "exited".into(),
    }
}

fn open_ports(g: &Graph, wake: Wake, split: Option<Split>) -> Result<Ports, RecvError> {
    // Every service exists before a node starts; nodes open them.
    Ok(Ports {
        relay: if split == Some(Split::Observer) { Some(g.step_out(Channel::Estimate, &[Role::Controller])?) } else { None },
        control: g.outbox(Channel::Control, &Role::NODES)?,
        status: g.inbox(Channel::Status)?,
        sensors: g.step_in(Channel::Sensors)?,
        measurement: g.step_out(Channel::Measurement, &[Role::Observer])?,
        estimate: g.step_in(Channel::Estimate)?,
        command: g.step_in(Channel::Command)?,
        actuation: g.step_out(Channel::Actuation, &[Role::Plant])?,
        progress: g.outbox(Channel::Progress, &[])?,
        waiter: g.waiter(wake)?,
    })
}

/// The shell command that starts node `role` of run `run_id` by hand:
/// `cosim node ROLE --run RUN` (this executable), or the scenario's
/// external command with `COSIM_RUN` and `COSIM_ROLE` set.
pub fn attach_command(s: &supervisor::scenario::Scenario, role: Role, run_id: &str, wake: Wake) -> String {
    let words: Vec<String> = match s.external(role) {
        Some(cmd) => {
            [format!("COSIM_RUN={run_id}"), format!("COSIM_ROLE={role}")].into_iter().chain(cmd.iter().map(|a| quote(a))).collect()
        }
        None => {
            let exe = std::env::current_exe().map_or_else(|_| "cosim".into(), |p| p.display().to_string());
            let mut w = vec![quote(&exe), "node".into(), role.to_string(), "--run".into(), run_id.into()];
            if let Wake::SpinThenBlock(n) = wake {
                w.extend(["--spin".into(), n.to_string()]);
            }
            w
        }
    };
    words.join(" ")
}

/// `word` quoted for a POSIX shell where it needs it.
fn quote(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./,:=+@%".contains(c);
    if !word.is_empty() && word.chars().all(plain) { word.to_string() } else { format!("'{}'", word.replace('\'', "'\\''")) }
}

/// The environment variable with the supervisor's pid, set for the nodes
/// it starts: a node whose supervisor died before the node looked at its
/// parent still sees it gone.
pub use node::SUPERVISOR_PID;

/// Starts node `role`: `cosim node ROLE`, or the scenario's `external`
/// program (with `COSIM_RUN` and `COSIM_ROLE` in its environment).
fn spawn(role: Role, run_id: &str, opts: &Options, external: Option<&[String]>) -> std::io::Result<Child> {
    use std::os::unix::process::CommandExt;
    if let Some([prog, args @ ..]) = external {
        let mut cmd = std::process::Command::new(prog);
        cmd.args(args)
            .env("COSIM_RUN", run_id)
            .env("COSIM_ROLE", role.as_str())
            .env(SUPERVISOR_PID, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(stderr_stdio()?)
            // A group of its own, which `Nodes::stop` ends whole. Ctrl-C
            // reaches the supervisor only, as the built-in nodes ignore it.
            .process_group(0);
        return cmd.spawn().map_err(|e| std::io::Error::new(e.kind(), format!("{prog}: {e}")));
    }
    let mut cmd = match opts.node_program.as_deref() {
        Some([prog, args @ ..]) => {
            let mut c = std::process::Command::new(prog);
            c.args(args);
            c
        }
        _ => {
            let mut c = std::process::Command::new(std::env::current_exe()?);
            c.arg("node");
            c
        }
    };
    cmd.args([role.as_str(), "--run", run_id])
        .env(SUPERVISOR_PID, std::process::id().to_string())
        .stdin(Stdio::null())
        .stdout(stderr_stdio()?);
    if let Wake::SpinThenBlock(n) = opts.wake {
        cmd.args(["--spin", &n.to_string()]);
    }
    cmd.spawn()
}

fn send_control(p: &Ports, hub: Option<&Hub>, run: u64, kind: u32, text: &str) -> Result<(), RecvError> {
    let mut c = Control { h: Header::new(run, 0, 0), kind, len: 0, version: bus::PROTOCOL_VERSION, _pad: 0, bytes: [0; bus::CONFIG_MAX] };
    let b = text.as_bytes();
    if b.len() > bus::CONFIG_MAX {
        return Err(RecvError::TooLarge { what: "the resolved scenario", bytes: b.len(), max: bus::CONFIG_MAX });
    }
    c.bytes[..b.len()].copy_from_slice(b);
    c.len = b.len() as u32;
    if let Some(h) = hub {
        h.control(&c)?;
    }
    p.control.send(c, |m| &mut m.h).map(|_| ())
}

/// Waits until every node has sent `kind`; fails on an ERROR or a dead node.
/// Returns the texts of those messages by role index.
fn gather(
    p: &Ports,
    hub: Option<&Hub>,
    nodes: &mut Nodes,
    run: u64,
    kind: u32,
    timeout: Duration,
    what: &str,
) -> Result<[String; 4], String> {
    let mut seen = [false; 4];
    let mut texts: [String; 4] = Default::default();
    let start = Instant::now();
    loop {
        loop {
            let st = match p.status.try_recv().map_err(|e| e.to_string())? {
                Some(st) => st,
                None => match hub.map(|h| h.status()).transpose().map_err(|e| e.to_string())?.flatten() {
                    Some(st) => st,
                    None => break,
                },
            };
            if st.h.run != run {
                continue;
            }
            let role = Role::from_index(st.role).map_or("?", |r| r.as_str());
            if st.kind == status::ERROR {
                return Err(format!("{role} node failed: {}", st.text()));
            }
            if st.kind == status::HELLO
                && let Some(r) = Role::from_index(st.role)
            {
                nodes.hello(r, st.pid);
            }
            if st.kind == status::HELLO && st.version != bus::PROTOCOL_VERSION {
                return Err(format!(
                    "{role} node speaks node protocol version {}, this supervisor version {} (docs/protocol.md)",
                    st.version,
                    bus::PROTOCOL_VERSION
                ));
            }
            if st.kind == kind
                && let Some(r) = Role::from_index(st.role)
            {
                seen[r.index() as usize] = true;
                texts[r.index() as usize] = st.text();
            }
        }
        if Role::NODES.iter().all(|r| seen[r.index() as usize]) {
            return Ok(texts);
        }
        if let Some((role, how)) = nodes.dead().or_else(|| hub.and_then(|h| h.lost())) {
            return Err(format!("{} node {how} before it was {what}", role.as_str()));
        }
        if interrupted().is_some() {
            return Err("interrupted".into());
        }
        if start.elapsed() > timeout {
            if let Some(a) = nodes.attached.as_ref().filter(|a| !seen[a.role.index() as usize] && a.pid.is_none()) {
                return Err(format!("nothing attached as the {} node within {timeout:?} (start it with: {})", a.role, a.command));
            }
            let missing: Vec<String> = Role::NODES
                .iter()
                .filter(|r| !seen[r.index() as usize])
                .map(|r| match hub {
                    Some(h) if h.roles().contains(r) => format!("{} (remote, expected at {})", r.as_str(), h.endpoint()),
                    _ => r.as_str().to_string(),
                })
                .collect();
            return Err(format!("{} not {what} within {:?}", missing.join(", "), timeout));
        }
        let _ = p.waiter.wait(SLICE);
    }
}

/// Why a graph could not be run (a run that started and then failed ends
/// with a summary instead).
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// This process could not join the graph.
    #[error("cannot join the graph: {0}")]
    Join(RecvError),
    /// The run's services could not be created.
    #[error("cannot create the run's services: {0}")]
    Services(RecvError),
    /// A node process could not be started.
    #[error("cannot start the {role} node: {source}")]
    Spawn {
        /// The node.
        role: Role,
        /// Why.
        source: std::io::Error,
    },
    /// The nodes did not connect or get ready.
    #[error("the graph did not start: {0}")]
    NotStarted(String),
    /// A control message could not be sent.
    #[error("control channel: {0}")]
    Control(RecvError),
    /// The scenario places nodes on another host and no endpoint was given.
    #[error(
        "the scenario places the {0} on another host: give the endpoint to listen on (cosim run --listen quic/ADDRESS:PORT --tls-dir DIR)"
    )]
    NoListen(String),
    /// The resolved scenario does not fit the configuration message.
    #[error("{0}")]
    TooLarge(String),
    /// The Zenoh endpoint could not be opened.
    #[error("cannot open the link to the remote nodes: {0}")]
    Listen(RecvError),
    /// A part could not be built, or the run directory not written.
    #[error(transparent)]
    Run(#[from] RunError),
}

impl From<BuildError> for GraphError {
    fn from(e: BuildError) -> Self {
        GraphError::Run(RunError::Build(e))
    }
}

/// Runs a loaded scenario on the process graph into `dir`.
pub fn run_distributed(loaded: &Loaded, run_id: &str, dir: &Path, opts: &Options) -> Result<Summary, GraphError> {
    let s = &loaded.scenario;
    // Refused before anything starts (it would fail once the nodes are up).
    supervisor::run::check_config_size(s).map_err(GraphError::TooLarge)?;
    if let Some(link) = &opts.listen {
        let ep = &link.endpoint;
        crate::remote::check_endpoint(ep).map_err(|e| GraphError::Listen(RecvError::Link(format!("{ep}: {e}"))))?;
    }
    let run = run_hash(run_id);
    crate::transport::quiet_iceoryx();
    // Resources left by dead processes of earlier runs go first.
    let stale = crate::discovery::clean_dead();
    if stale > 0 {
        tracing::info!("removed the stale resources of {stale} dead iceoryx2 node(s)");
    }
    if opts.placement == Placement::OneCore {
        pin_to_one_core();
    }
    // Inherited by the nodes spawned below and by the trace writer thread.
    let _sched = crate::sched::Scoped::new(opts.sched);
    let graph = Graph::join(run_id, Role::Supervisor).map_err(GraphError::Join)?;
    let remote: Vec<Role> = Role::NODES.into_iter().filter(|r| s.placement.remote(*r)).collect();
    // Validated: only the observer and the controller can be remote.
    let split = Split::of(&remote);
    let ports = open_ports(&graph, opts.wake, split).map_err(GraphError::Services)?;
    let server = LiveServer::new(&graph.node, run_id).map_err(GraphError::Services)?;
    let mut live = Live::default();
    let telemetry = match opts.telemetry.every(s.timing.period.0) {
        // Telemetry lives on iceoryx2's shared default root (for outside
        // readers): where another user owns it (mode 750), the run goes on
        // without it rather than fail.
        Some(every) => match crate::telemetry::TelemetryPublisher::new(run_id, every) {
            Ok(t) => Some(t),
            Err(e) => {
                tracing::warn!(run = run_id, "live telemetry off: cannot publish it under iceoryx2's default root: {e}");
                None
            }
        },
        None => None,
    };
    // The link opens before config.toml is written: a run that cannot
    // listen leaves no run directory behind.
    let hub = match (&opts.listen, split) {
        (_, None) => None,
        (None, Some(_)) => {
            let names: Vec<&str> = remote.iter().map(|r| r.as_str()).collect();
            return Err(GraphError::NoListen(names.join(" and ")));
        }
        (Some(ep), Some(split)) => Some(Hub::open(ep, run_id, &crate::remote::hostname(), split).map_err(GraphError::Listen)?),
    };
    let text = resolved_toml(s);
    let config = dir.join("config.toml");
    write_atomic(&config, text.as_bytes()).map_err(RunError::file(&config))?;
    let hub = hub.as_ref();
    let attached = opts.attach.map(|a| Attached { role: a.role, command: attach_command(s, a.role, run_id, opts.wake), pid: None });
    if let (Some(a), Some(at)) = (&attached, &opts.attach) {
        (at.announce)(a.role, &a.command, opts.connect_timeout);
    }
    let mut nodes = Nodes { children: Vec::new(), groups: Vec::new(), attached };
    for role in Role::NODES.into_iter().filter(|r| !remote.contains(r)) {
        if opts.attach.is_some_and(|a| a.role == role) {
            continue;
        }
        match spawn(role, run_id, opts, s.external(role)) {
            Ok(c) => {
                if s.external(role).is_some() {
                    nodes.groups.push(c.id() as i32);
                }
                nodes.children.push((role, c));
            }
            Err(source) => {
                nodes.stop(Duration::ZERO);
                let _ = graph.node.blocking_cleanup_dead_nodes(CLEANUP_WAIT);
                let _ = fs::remove_file(&config);
                return Err(GraphError::Spawn { role, source });
            }
        }
    }
    tracing::info!(run = run_id, "graph started: {} node processes spawned", Role::NODES.len());
    let started = Instant::now();
    let setup = gather(&ports, hub, &mut nodes, run, status::HELLO, opts.connect_timeout, "connected")
        .and_then(|_| send_control(&ports, hub, run, control::CONFIG, &text).map_err(|e| e.to_string()))
        .and_then(|_| gather(&ports, hub, &mut nodes, run, status::READY, opts.connect_timeout, "ready"))
        .and_then(|ready| match hub {
            Some(h) => h.wait_matched(opts.connect_timeout).map(|_| ready).map_err(|e| e.to_string()),
            None => Ok(ready),
        })
        // The controller's READY names its law's diagnostics: the trace's aux columns.
        .and_then(|ready| bus::aux_names_of(&ready[Role::Controller.index() as usize]).map_err(|e| format!("controller node: {e}")));
    let aux_names = match setup {
        Ok(names) => names,
        Err(why) => {
            let _ = send_control(&ports, hub, run, control::STOP, "");
            nodes.stop(Duration::from_millis(500));
            let _ = graph.node.blocking_cleanup_dead_nodes(CLEANUP_WAIT);
            // A run that never started leaves nothing: its config.toml goes too.
            let _ = fs::remove_file(&config);
            return Err(GraphError::NotStarted(why));
        }
    };
    tracing::info!(run = run_id, "nodes ready after {:.3} s", started.elapsed().as_secs_f64());
    if let Some(h) = hub {
        let hosts = h.split().hosts(&crate::remote::hostname(), &h.host_name(h.split().relay()));
        crate::discovery::write_hosts(run_id, &hosts);
    }
    for (i, f) in s.fault.iter().enumerate() {
        tracing::info!(run = run_id, "fault {} scheduled: {} from t = {} s", i + 1, f.describe(), f.onset());
    }
    let slot = SummarySlot::reserve(dir);
    let trace = dir.join("trace.csv");
    let steps = step_count(s);
    // Per-step network timing of a remote graph, written as the run goes.
    let network_csv = dir.join("network.csv");
    let mut net = match hub {
        Some(_) => Some(supervisor::network::NetworkLog::create(dir).map_err(RunError::file(&network_csv))?),
        None => None,
    };
    // Whatever ends the stepping (a full disk included), the nodes are
    // stopped in order below before this returns.
    let stepped = (|| -> Result<_, GraphError> {
        let (file, kept) = TraceFile::create(&trace).map_err(RunError::file(&trace))?;
        let finished = supervisor::with_dof!(loaded.dof, N => {
            let aux: Vec<&str> = aux_names.iter().map(String::as_str).collect();
            // On one core a writer thread only takes turns with the graph (and
            // cost more than formatting inline: 110 against 77 µs/step, loaded).
            let writer = if opts.placement == Placement::OneCore { TraceWriter::Inline } else { s.recording.writer };
            let mut core = Core::with_writer(s, N, &aux, run, file, writer).map_err(RunError::file(&trace))?;
            send_control(&ports, hub, run, control::START, "").map_err(GraphError::Control)?;
            let t0 = Instant::now();
            let step = Lockstep {
                p: &ports,
                hub,
                net: net.as_mut(),
                nodes: &mut nodes,
                s,
                run,
                steps,
                opts,
                server: &server,
                live: &mut live,
                dof: loaded.dof,
                telemetry: telemetry.as_ref(),
            };
            let (outcome, realtime) = step.run(&mut core);
            let mut finished = core.finish(outcome, t0.elapsed().as_secs_f64());
            finished.realtime = realtime;
            finished
        });
        Ok((finished, kept))
    })();
    let _ = send_control(&ports, hub, run, control::STOP, "");
    nodes.stop(Duration::from_secs(2));
    if let Some(h) = hub {
        await_bye(h, run, Duration::from_secs(2));
        crate::discovery::remove_hosts(run_id);
    }
    // A node that was killed leaves its resources behind: remove them. The
    // blocking form waits for another process (a `cosim run` starting
    // elsewhere cleans dead nodes too) that is cleaning the same node, so
    // that nothing of the run is left once this process exits.
    let _ = graph.node.blocking_cleanup_dead_nodes(CLEANUP_WAIT);
    let (finished, kept) = stepped?;
    let mut summary = Summary::of(run_id, loaded, Engine::Distributed, &finished, started.elapsed().as_secs_f64());
    summary.live_commands = live.events;
    tracing::info!(
        run = run_id,
        "run finished: {} after {} steps ({} s simulated, {:.3} s wall)",
        summary.status.as_str(),
        summary.steps,
        summary.sim_time_s,
        summary.wall_time_s
    );
    if let (Some(h), Some(net)) = (hub, net) {
        let host = h.host(h.roles()[0]);
        let stalls = stalls(h);
        summary.network = Some(net.finish(h.endpoint(), h.transport(), &host, stalls).map_err(RunError::file(&network_csv))?);
    }
    supervisor::run::write_faults_or_warn(dir, &finished, &mut summary);
    write_summary(slot, &mut summary, &kept, s.recording.every, s.timing.period.ns(), steps)?;
    drop(ports);
    drop(graph);
    Ok(summary)
}

/// The step sends a peer held up, each said on stderr naming the peers
/// whose link host A closed meanwhile.
fn stalls(h: &Hub) -> Vec<supervisor::network::Stall> {
    let stalls: Vec<supervisor::network::Stall> = h
        .stalls()
        .into_iter()
        .map(|s| supervisor::network::Stall { step: s.step, held_ms: s.held.as_secs_f64() * 1e3, peers: s.peers })
        .collect();
    for s in &stalls {
        let who = if s.peers.is_empty() {
            "no peer lost its link".to_string()
        } else {
            format!("host A closed the link of {}", s.peers.join(", "))
        };
        tracing::warn!("step {}: its input to host B was held {:.0} ms by a peer that stopped reading; {who}", s.step, s.held_ms);
    }
    stalls
}

/// Waits up to `grace` for the BYE of every remote node (or its session's end).
fn await_bye(h: &Hub, run: u64, grace: Duration) {
    let start = Instant::now();
    let mut left: Vec<Role> = h.roles().to_vec();
    while !left.is_empty() && start.elapsed() < grace {
        match h.status() {
            Ok(Some(st)) if st.h.run == run && matches!(st.kind, status::BYE | status::ERROR) => left.retain(|r| r.index() != st.role),
            Ok(Some(_)) => {}
            Ok(None) => std::thread::sleep(Duration::from_millis(2)),
            Err(_) => return,
        }
        if let Some((role, _)) = h.lost() {
            left.retain(|r| *r != role);
        }
    }
}

/// How long the supervisor waits for another process cleaning a dead node
/// of its graph.
const CLEANUP_WAIT: Duration = Duration::from_millis(500);

/// Pins this process (and so the nodes and the trace writer it starts) to
/// the allowed CPU that was least busy over the last [`PLACEMENT_WINDOW`].
/// The whole graph stays on that core: a thread of the graph elsewhere
/// (the trace writer used to move off it) spreads the session's autogroup
/// over two CPUs, and then a CPU-bound task pinned to the graph's core got
/// almost none of it (BENCHMARKS.md, contention).
fn pin_to_one_core() {
    let Some(set) = crate::affinity::current() else { return };
    let cpus = crate::affinity::members(&set);
    if cpus.len() < 2 {
        return;
    }
    let cpu = crate::affinity::least_loaded(&cpus, PLACEMENT_WINDOW);
    tracing::info!("placing the graph on CPU {cpu} (least busy of {cpus:?})");
    crate::affinity::set(&crate::affinity::of([cpu]));
}

/// How long the CPUs' load is sampled before the graph is placed.
const PLACEMENT_WINDOW: Duration = Duration::from_millis(50);
