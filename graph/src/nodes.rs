//! The node shells: `cosim node plant|observer|controller --run ID`. Each is
//! a short loop around its library object: join the graph, say hello, take
//! the scenario from the supervisor, then receive, step, publish.

use std::time::Duration;

use crate::transport::{Graph, Inbox, Outbox, RecvError, StepIn, StepOut, StopReason, Waiter, Wake};
use bus::Role;
use bus::names::{Channel, run_hash};
use bus::{Actuation, Command, Control, Estimate, Measurement, Sensors, Status, StepMessage, control, status};

use supervisor::engine::{build_controller, build_observer, build_plant, step_count};
use supervisor::scenario::{Scenario, load};

/// Wait slice between liveness checks of a node.
const SLICE: Duration = Duration::from_millis(100);
/// How long a node waits for its next message before giving up.
const FOREVER: Duration = Duration::from_secs(24 * 3600);

/// A deliberate protocol error for tests: `COSIM_TEST_HOOK=role:skip:K` or
/// `role:repeat:K` makes `role` publish step K+1 instead of K, or step K twice.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hook {
    None,
    Skip(u64),
    Repeat(u64),
    /// Announce this protocol version instead of [`bus::PROTOCOL_VERSION`].
    Version(u32),
}

fn hook(role: Role) -> Hook {
    let Ok(v) = std::env::var("COSIM_TEST_HOOK") else { return Hook::None };
    let parts: Vec<&str> = v.split(':').collect();
    match parts.as_slice() {
        [r, "skip", k] if *r == role.as_str() => k.parse().map_or(Hook::None, Hook::Skip),
        [r, "repeat", k] if *r == role.as_str() => k.parse().map_or(Hook::None, Hook::Repeat),
        [r, "version", v] if *r == role.as_str() => v.parse().map_or(Hook::None, Hook::Version),
        _ => Hook::None,
    }
}

/// The common part of every node: graph membership, control and status.
struct Shell {
    graph: Graph,
    run: u64,
    control: Inbox<Control>,
    status: Outbox<Status>,
    waiter: Waiter,
    parent: i32,
    hook: Hook,
}

impl Shell {
    fn join(run_id: &str, role: Role, wake: Wake) -> Result<Self, RecvError> {
        let graph = Graph::join(run_id, role)?;
        let control = graph.inbox::<Control>(Channel::Control)?;
        let status = graph.outbox::<Status>(Channel::Status, &[Role::Supervisor])?;
        let waiter = graph.waiter(wake)?;
        // SAFETY: getppid has no preconditions.
        let parent = unsafe { libc::getppid() };
        Ok(Shell { graph, run: run_hash(run_id), control, status, waiter, parent, hook: hook(role) })
    }

    fn say(&self, kind: u32, step: u64, text: &str) {
        let mut st = Status::new(self.run, step, kind, self.graph.role().index(), text);
        if let Hook::Version(v) = self.hook {
            st.version = v;
        }
        let _ = self.status.send(st, |m| &mut m.h);
    }

    /// The scenario of the supervisor's CONFIG, after the version check.
    fn config(&self) -> Result<supervisor::scenario::Loaded, NodeError> {
        let cfg = self.wait_control(control::CONFIG)?;
        if cfg.version != bus::PROTOCOL_VERSION {
            return Err(NodeError::Version { supervisor: cfg.version, node: bus::PROTOCOL_VERSION });
        }
        let text = std::str::from_utf8(&cfg.bytes[..cfg.len as usize]).map_err(|_| NodeError::NotUtf8)?;
        Ok(load("<scenario from the supervisor>", text, &[])?)
    }

    /// Ok while the supervisor lives and has not said stop.
    fn alive(&self) -> Result<(), RecvError> {
        // SAFETY: getppid has no preconditions.
        if unsafe { libc::getppid() } != self.parent {
            return Err(RecvError::Stopped(StopReason::SupervisorGone));
        }
        while let Some(c) = self.control.try_recv()? {
            if c.kind == control::STOP {
                return Err(RecvError::Stopped(StopReason::Requested));
            }
        }
        Ok(())
    }

    fn wait_control(&self, kind: u32) -> Result<Control, RecvError> {
        loop {
            while let Some(c) = self.control.try_recv()? {
                if c.h.run != self.run {
                    return Err(RecvError::Run(c.h.run));
                }
                if c.kind == kind {
                    return Ok(c);
                }
                if c.kind == control::STOP {
                    return Err(RecvError::Stopped(StopReason::Requested));
                }
            }
            // SAFETY: getppid has no preconditions.
            if unsafe { libc::getppid() } != self.parent {
                return Err(RecvError::Stopped(StopReason::SupervisorGone));
            }
            self.waiter.wait(SLICE)?;
        }
    }

    /// The step number to publish for step `k` (the test hook may lie).
    fn stamp(&self, k: u64) -> u64 {
        match self.hook {
            Hook::Skip(s) if s == k => k + 1,
            _ => k,
        }
    }

    fn repeats(&self, k: u64) -> bool {
        self.hook == Hook::Repeat(k)
    }
}

/// Runs node `role` of run `run_id` until the supervisor says stop.
/// Why a node stopped before the end of its run.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] RecvError),
    /// A step message did not come as expected.
    #[error("{what}({step}) from the {from}: {source}")]
    Receive {
        /// The message.
        what: &'static str,
        /// The step expected.
        step: u64,
        /// Its sender.
        from: &'static str,
        /// What happened.
        source: RecvError,
    },
    /// The scenario sent by the supervisor is not valid.
    #[error("the scenario from the supervisor: {0}")]
    Scenario(#[from] supervisor::scenario::ScenarioError),
    /// The supervisor speaks another version of the node protocol.
    #[error("the supervisor speaks node protocol version {supervisor}, this node version {node} (docs/protocol.md)")]
    Version {
        /// The supervisor's version.
        supervisor: u32,
        /// This node's version.
        node: u32,
    },
    /// The scenario sent by the supervisor is not UTF-8.
    #[error("the scenario from the supervisor is not UTF-8")]
    NotUtf8,
    /// A part could not be built.
    #[error(transparent)]
    Build(#[from] supervisor::engine::BuildError),
}

/// Runs the node `role` of run `run_id` until the supervisor stops it.
pub fn run_node(role: Role, run_id: &str, wake: Wake) -> Result<(), NodeError> {
    // Ctrl-C reaches the whole process group: the supervisor decides.
    // SAFETY: setting a signal disposition to SIG_IGN is always sound.
    // A terminal's hang-up too: the supervisor ends the run and stops us.
    // SAFETY: setting signal dispositions to SIG_IGN is always sound.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_IGN);
        libc::signal(libc::SIGHUP, libc::SIG_IGN);
    }
    crate::transport::quiet_iceoryx();
    let shell = Shell::join(run_id, role, wake)?;
    let result = node_body(&shell, role);
    match &result {
        Ok(()) => shell.say(status::BYE, 0, ""),
        Err(e) => {
            tracing::error!("{role} node: {e}");
            shell.say(status::ERROR, 0, &e.to_string());
        }
    }
    result
}

fn node_body(shell: &Shell, role: Role) -> Result<(), NodeError> {
    // Ports first, then hello: once the supervisor hears hello, every port exists.
    let ports = Ports::open(&shell.graph, role)?;
    shell.say(status::HELLO, 0, "");
    let loaded = shell.config()?;
    supervisor::with_dof!(loaded.dof, N => node_loop::<N>(shell, &loaded.scenario, ports))
}

enum Ports {
    Plant(StepIn<Actuation>, StepOut<Sensors>),
    Observer(StepIn<Measurement>, StepOut<Estimate>),
    Controller(StepIn<Estimate>, StepOut<Command>),
}

impl Ports {
    fn open(g: &Graph, role: Role) -> Result<Self, RecvError> {
        Ok(match role {
            Role::Plant => Ports::Plant(g.step_in(Channel::Actuation)?, g.step_out(Channel::Sensors, &[Role::Supervisor])?),
            Role::Observer => Ports::Observer(g.step_in(Channel::Measurement)?, g.step_out(Channel::Estimate, &[Role::Controller])?),
            Role::Controller => Ports::Controller(g.step_in(Channel::Estimate)?, g.step_out(Channel::Command, &[Role::Supervisor])?),
            Role::Supervisor => unreachable!("the supervisor is not a node"),
        })
    }
}

/// Receives step `k` of message `what` (sent by `from`) on `inbox`, or
/// `None` when told to stop.
fn next<T: StepMessage>(shell: &Shell, inbox: &StepIn<T>, what: &'static str, from: &'static str, k: u64) -> Result<Option<T>, NodeError> {
    match shell.waiter.recv(inbox, shell.run, k, FOREVER, SLICE, || shell.alive()) {
        Ok(m) => Ok(Some(m)),
        Err(RecvError::Stopped(StopReason::Requested)) => Ok(None),
        Err(source) => Err(NodeError::Receive { what, step: k, from, source }),
    }
}

/// Publishes `msg` as step `k` (the test hook may renumber or repeat it).
fn publish<T: StepMessage>(shell: &Shell, out: &StepOut<T>, mut msg: T, k: u64) -> Result<(), NodeError> {
    msg.header_mut().step = shell.stamp(k);
    out.send(msg)?;
    if shell.repeats(k) {
        out.send(msg)?;
    }
    Ok(())
}

fn node_loop<const N: usize>(shell: &Shell, s: &Scenario, ports: Ports) -> Result<(), NodeError> {
    let steps = step_count(s);
    let run = shell.run;
    match ports {
        Ports::Plant(input, output) => {
            let mut plant = build_plant::<N>(s, run)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            publish(shell, &output, plant.sense(0), 0)?;
            for k in 0..steps {
                let Some(a) = next(shell, &input, "Actuation", "supervisor", k)? else { return Ok(()) };
                plant.push(&a);
                plant.advance_to(a.next_sample);
                publish(shell, &output, plant.sense(k + 1), k + 1)?;
            }
        }
        Ports::Observer(input, output) => {
            let mut obs = build_observer::<N>(s);
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let Some(m) = next(shell, &input, "Measurement", "supervisor", k)? else { return Ok(()) };
                publish(shell, &output, obs.update(&m), k)?;
            }
        }
        Ports::Controller(input, output) => {
            let mut ctl = build_controller::<N>(s, run)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let Some(e) = next(shell, &input, "Estimate", "observer", k)? else { return Ok(()) };
                publish(shell, &output, ctl.update(&e), k)?;
            }
        }
    }
    // The run is over: wait for the supervisor's stop.
    match shell.wait_control(u32::MAX) {
        Err(RecvError::Stopped(_)) | Ok(_) => Ok(()),
        Err(e) => Err(e.into()),
    }
}
