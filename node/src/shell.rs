//! What every node shares: its membership of the graph, how it hears the
//! supervisor (control, status, liveness, locally or from another host),
//! and its step channels.

use std::time::Duration;

#[cfg(feature = "remote")]
use crate::remote::{Connect, Uplink};
use crate::transport::{Graph, Inbox, Outbox, RecvError, StepIn, StepOut, StopReason, Waiter, Wake};
use crate::{FOREVER, NodeError, SLICE};
use bus::names::{Channel, run_hash};
use bus::{Actuation, Command, Control, Estimate, Measurement, Role, Sensors, Status, StepMessage, control};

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
pub struct Shell {
    /// The node's membership of the run's graph.
    pub graph: Graph,
    /// The run's hash (every message header carries it).
    pub run: u64,
    link: Link,
    /// The node's wake-up.
    pub waiter: Waiter,
    hook: Hook,
    /// A remote node's deadline for its CONFIG (joined + its connect
    /// timeout), and that timeout: no supervisor keeps it waiting for ever.
    config_by: Option<(std::time::Instant, Duration)>,
}

/// How a node sees that its supervisor is gone.
#[derive(Clone, Copy, Debug)]
enum Watch {
    /// Started by the supervisor: the parent process changes.
    Parent(i32),
    /// Started by hand (`cosim run --attach`): the supervisor's process ends.
    Pid(i32),
}

impl Watch {
    /// Whether the supervisor process still lives.
    fn alive(self) -> bool {
        match self {
            // SAFETY: getppid has no preconditions.
            Watch::Parent(p) => (unsafe { libc::getppid() }) == p,
            Watch::Pid(pid) => crate::discovery::process_alive(pid),
        }
    }
}

/// How a node hears the supervisor.
enum Link {
    /// On the supervisor's host: control and status over iceoryx2.
    Local { control: Inbox<Control>, status: Outbox<Status>, supervisor: Watch },
    /// On another host: over Zenoh ([`crate::remote`]).
    #[cfg(feature = "remote")]
    Remote { up: Box<Uplink> },
}

impl Shell {
    /// Joins run `run_id` on this host as `role`: refused if the role is
    /// taken or no graph of that run will offer it.
    pub fn join(run_id: &str, role: Role, wake: Wake) -> Result<Self, RecvError> {
        let alive: Vec<_> =
            crate::discovery::list_nodes().map_err(RecvError::Transport)?.into_iter().filter(|n| n.alive && n.run == run_id).collect();
        if let Some(n) = alive.iter().find(|n| n.role == role.as_str()) {
            return Err(RecvError::RoleTaken { run: run_id.to_string(), role, pid: n.pid });
        }
        let pid = alive.iter().find(|n| n.role == "supervisor").map(|n| n.pid);
        // Started by a supervisor: its pid is in the environment (the
        // parent has already changed if it died during our start-up).
        let started_by = std::env::var(crate::SUPERVISOR_PID).ok().and_then(|p| p.parse::<i32>().ok());
        // Attached by hand (`--attach`, a user's node): no supervisor of that
        // run would ever offer one, so it would wait for ever.
        if started_by.is_none() && pid.is_none() {
            return Err(RecvError::Stopped(StopReason::NoGraph(run_id.to_string())));
        }
        let graph = Graph::join(run_id, role)?;
        let control = graph.inbox::<Control>(Channel::Control)?;
        let status = graph.outbox::<Status>(Channel::Status, &[Role::Supervisor])?;
        let waiter = graph.waiter(wake)?;
        // SAFETY: getppid has no preconditions.
        let parent = unsafe { libc::getppid() };
        let supervisor = match (started_by, pid) {
            (Some(s), _) if s == parent => Watch::Parent(parent),
            (Some(s), _) => Watch::Pid(s),
            (None, Some(pid)) if pid != parent => Watch::Pid(pid),
            _ => Watch::Parent(parent),
        };
        Ok(Shell {
            graph,
            run: run_hash(run_id),
            link: Link::Local { control, status, supervisor },
            waiter,
            hook: hook(role),
            config_by: None,
        })
    }

    #[cfg(feature = "remote")]
    /// Joins the graph offered at `to.endpoint` from another host: the run id
    /// comes with the offer; this host's own shared memory carries the
    /// estimate hop.
    pub fn join_remote(to: &Connect, role: Role, wake: Wake) -> Result<Self, NodeError> {
        let (mut up, run_id) = Uplink::connect(to, role)?;
        // Host A on this machine in this iceoryx2 root: the run's services
        // are here already, and this host's would collide with them.
        let here = crate::discovery::supervisor_pid(&run_id).unwrap_or_else(|e| {
            tracing::warn!("cannot check for host A's graph in this iceoryx2 root: {e}");
            None
        });
        if let Some(pid) = here {
            let e = NodeError::SameRoot { run: run_id.clone(), pid, root: crate::root::path().display().to_string() };
            if let Err(w) = up.say(Status::new(run_hash(&run_id), 0, bus::status::ERROR, role.index(), &e.to_string())) {
                tracing::warn!("cannot tell host A why this node leaves: {w}");
            }
            return Err(e);
        }
        let graph = Graph::join(&run_id, role)?;
        if role == up.split().relay() {
            // For `cosim ps` on this host: the graph's progress and hosts.
            up.relay_progress(&run_id);
            crate::discovery::write_hosts(&run_id, &up.split().hosts(up.supervisor_host(), up.host()));
        }
        let waiter = graph.waiter(wake)?;
        let link = Link::Remote { up: Box::new(up) };
        let config_by = Some((std::time::Instant::now() + to.timeout, to.timeout));
        Ok(Shell { graph, run: run_hash(&run_id), link, waiter, hook: hook(role), config_by })
    }

    #[cfg(feature = "remote")]
    /// The uplink to host A, for a node joined from another host.
    pub fn remote(&self) -> Option<&Uplink> {
        match &self.link {
            #[cfg(feature = "remote")]
            Link::Remote { up, .. } => Some(up),
            Link::Local { .. } => None,
        }
    }

    /// Sends the supervisor a status of `kind` at `step` (a failure to
    /// send is logged: the supervisor sees the node gone instead).
    pub fn say(&self, kind: u32, step: u64, text: &str) {
        let mut st = Status::new(self.run, step, kind, self.graph.role().index(), text);
        if let Hook::Version(v) = self.hook {
            st.version = v;
        }
        let sent = match &self.link {
            Link::Local { status, .. } => status.send(st, |m| &mut m.h).map(|_| ()),
            #[cfg(feature = "remote")]
            Link::Remote { up, .. } => up.say(st),
        };
        if let Err(e) = sent {
            tracing::warn!("{}: status {kind} at step {step} not sent to the supervisor: {e}", self.graph.role());
        }
    }

    /// The text of the supervisor's CONFIG (the resolved scenario, what
    /// `config.toml` holds), after the version check. The node parses and
    /// checks it once: a user's node as a [`crate::view::RunView`],
    /// cosim's own nodes as the whole scenario.
    pub fn config(&self) -> Result<String, NodeError> {
        let cfg = self.wait_control(control::CONFIG)?;
        if cfg.version != bus::PROTOCOL_VERSION {
            return Err(NodeError::Version { supervisor: cfg.version, node: bus::PROTOCOL_VERSION });
        }
        let text = std::str::from_utf8(&cfg.bytes[..cfg.len as usize]).map_err(|_| NodeError::NotUtf8)?;
        Ok(text.to_string())
    }

    /// Ok while the supervisor lives and has not said stop.
    pub fn alive(&self) -> Result<(), RecvError> {
        let (control, supervisor) = match &self.link {
            Link::Local { control, supervisor, .. } => (control, *supervisor),
            #[cfg(feature = "remote")]
            Link::Remote { up, .. } => return up.alive(),
        };
        if !supervisor.alive() {
            return Err(RecvError::Stopped(StopReason::SupervisorGone));
        }
        while let Some(c) = control.try_recv()? {
            if c.kind == control::STOP {
                return Err(RecvError::Stopped(StopReason::Requested));
            }
        }
        Ok(())
    }

    /// The next control message within one wait slice, if any.
    fn next_control(&self) -> Result<Option<Control>, RecvError> {
        match &self.link {
            Link::Local { control, supervisor, .. } => {
                if let Some(c) = control.try_recv()? {
                    return Ok(Some(c));
                }
                if !supervisor.alive() {
                    return Err(RecvError::Stopped(StopReason::SupervisorGone));
                }
                self.waiter.wait(SLICE)?;
                Ok(None)
            }
            #[cfg(feature = "remote")]
            Link::Remote { up, .. } => {
                if up.supervisor_gone() {
                    return Err(RecvError::Stopped(StopReason::SupervisorGone));
                }
                up.wait_control(SLICE)
            }
        }
    }

    /// Waits for the supervisor's control message of `kind` (a STOP, or
    /// another run's message, ends the wait with an error).
    pub fn wait_control(&self, kind: u32) -> Result<Control, RecvError> {
        loop {
            if let Some((by, timeout)) = self.config_by
                && kind == control::CONFIG
                && std::time::Instant::now() > by
            {
                return Err(RecvError::Link(format!(
                    "no configuration from the supervisor within {timeout:?} (--connect-timeout) of joining"
                )));
            }
            if let Some(c) = self.next_control()? {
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
        }
    }

    /// The step number to publish for step `k` (the test hook may lie).
    pub fn stamp(&self, k: u64) -> u64 {
        match self.hook {
            Hook::Skip(s) if s == k => k + 1,
            _ => k,
        }
    }

    /// Whether the test hook repeats step `k`.
    pub fn repeats(&self, k: u64) -> bool {
        self.hook == Hook::Repeat(k)
    }
}

/// A node's step channels. `None`: that hop crosses to the other host over
/// Zenoh (the node's [`Link::Remote`]).
pub enum Ports {
    /// Actuation in, Sensors out.
    Plant(StepIn<Actuation>, StepOut<Sensors>),
    /// Measurement in, Estimate out.
    Observer(Option<StepIn<Measurement>>, Option<StepOut<Estimate>>),
    /// Estimate in, Command out.
    Controller(Option<StepIn<Estimate>>, Option<StepOut<Command>>),
}

impl Ports {
    /// The channels of `role` on its host under `placement` (the plant and
    /// the supervisor are always on host A).
    pub fn open(g: &Graph, role: Role, placement: &bus::PlacementSpec) -> Result<Self, RecvError> {
        let remote = |r| placement.remote(r);
        Ok(match role {
            Role::Plant => Ports::Plant(g.step_in(Channel::Actuation)?, g.step_out(Channel::Sensors, &[Role::Supervisor])?),
            Role::Observer => {
                let input = if remote(Role::Observer) { None } else { Some(g.step_in(Channel::Measurement)?) };
                // The estimate wakes the controller beside it; on host A
                // without it, the supervisor, which relays it.
                let output = match (remote(Role::Observer), remote(Role::Controller)) {
                    (o, c) if o == c => Some(g.step_out(Channel::Estimate, &[Role::Controller])?),
                    (false, true) => Some(g.step_out(Channel::Estimate, &[Role::Supervisor])?),
                    _ => None,
                };
                Ports::Observer(input, output)
            }
            Role::Controller => {
                // On host A the estimate is here (the supervisor relays a remote observer's).
                let beside = !remote(Role::Controller) || remote(Role::Observer);
                let input = if beside { Some(g.step_in(Channel::Estimate)?) } else { None };
                let output = if remote(Role::Controller) { None } else { Some(g.step_out(Channel::Command, &[Role::Supervisor])?) };
                Ports::Controller(input, output)
            }
            Role::Supervisor => unreachable!("the supervisor is not a node"),
        })
    }
}

/// Receives step `k` of message `what` (sent by `from`) on `inbox`, or
/// `None` when told to stop.
pub fn next<T: StepMessage>(
    shell: &Shell,
    inbox: &StepIn<T>,
    what: &'static str,
    from: &'static str,
    k: u64,
) -> Result<Option<T>, NodeError> {
    match shell.waiter.recv(inbox, shell.run, k, FOREVER, SLICE, || shell.alive()) {
        Ok(m) => {
            if k < 2 {
                tracing::debug!(step = k, "{what} received on this host's channel");
            }
            Ok(Some(m))
        }
        Err(RecvError::Stopped(StopReason::Requested)) => Ok(None),
        Err(source) => Err(NodeError::Receive { what, step: k, from, source }),
    }
}

#[cfg(feature = "remote")]
/// Receives step `k` of the input `what` that crosses from the supervisor
/// on another host (`recv` on the uplink), or `None` when told to stop.
pub fn next_remote<T>(
    shell: &Shell,
    k: u64,
    what: &'static str,
    recv: impl Fn(&Uplink, u64, u64, Duration) -> Result<T, RecvError>,
) -> Result<Option<T>, NodeError> {
    let up = shell.remote().expect("an input crosses only to a remote node");
    match recv(up, shell.run, k, SLICE) {
        Ok(m) => Ok(Some(m)),
        Err(RecvError::Stopped(StopReason::Requested)) => Ok(None),
        Err(source) => Err(NodeError::Receive { what, step: k, from: "supervisor", source }),
    }
}

#[cfg(feature = "remote")]
/// Sends Command(k) with the estimate it answers: over the local channel,
/// or to the supervisor on another host.
pub fn publish_command(shell: &Shell, out: Option<&StepOut<Command>>, e: &Estimate, mut cmd: Command, k: u64) -> Result<(), NodeError> {
    let Some(up) = shell.remote() else { return publish(shell, out.expect("a local controller has a channel"), cmd, k) };
    cmd.h.step = shell.stamp(k);
    up.send_reply(e, cmd)?;
    if shell.repeats(k) {
        up.send_reply(e, cmd)?;
    }
    Ok(())
}

#[cfg(feature = "remote")]
/// Sends Estimate(k): over the local channel, or to the supervisor on
/// another host (an observer whose controller is there).
pub fn publish_estimate(shell: &Shell, out: Option<&StepOut<Estimate>>, mut e: Estimate, k: u64) -> Result<(), NodeError> {
    if let Some(out) = out {
        return publish(shell, out, e, k);
    }
    let up = shell.remote().expect("an observer without a local estimate channel is remote");
    e.h.step = shell.stamp(k);
    up.send_estimate(e)?;
    if shell.repeats(k) {
        up.send_estimate(e)?;
    }
    Ok(())
}

/// Publishes `msg` as step `k` (the test hook may renumber or repeat it).
pub fn publish<T: StepMessage>(shell: &Shell, out: &StepOut<T>, mut msg: T, k: u64) -> Result<(), NodeError> {
    msg.header_mut().step = shell.stamp(k);
    out.send(msg)?;
    if k < 2 {
        tracing::debug!(step = k, "published on this host's channel");
    }
    if shell.repeats(k) {
        out.send(msg)?;
    }
    Ok(())
}
