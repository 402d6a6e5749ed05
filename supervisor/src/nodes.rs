//! The node shells: `cosim node plant|observer|controller --run ID`. Each is
//! a short loop around its library object: join the graph, say hello, take
//! the scenario from the supervisor, then receive, step, publish.

use std::time::Duration;

use bus::graph::{Graph, Inbox, Outbox, RecvError, Role, Waiter, Wake};
use bus::names::{Channel, run_hash};
use bus::{Actuation, Command, Control, Estimate, Measurement, Sensors, Status, control, status};

use crate::engine::{build_controller, build_observer, build_plant, step_count};
use crate::scenario::{Scenario, load};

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
}

fn hook(role: Role) -> Hook {
    let Ok(v) = std::env::var("COSIM_TEST_HOOK") else { return Hook::None };
    let parts: Vec<&str> = v.split(':').collect();
    match parts.as_slice() {
        [r, "skip", k] if *r == role.as_str() => k.parse().map_or(Hook::None, Hook::Skip),
        [r, "repeat", k] if *r == role.as_str() => k.parse().map_or(Hook::None, Hook::Repeat),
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
        let _ = self.status.send(Status::new(self.run, step, kind, self.graph.role().index(), text), |m| &mut m.h);
    }

    /// Ok while the supervisor lives and has not said stop.
    fn alive(&self) -> Result<(), String> {
        // SAFETY: getppid has no preconditions.
        if unsafe { libc::getppid() } != self.parent {
            return Err("the supervisor is gone".into());
        }
        while let Some(c) = self.control.try_recv().map_err(|e| e.to_string())? {
            if c.kind == control::STOP {
                return Err("stop".into());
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
                    return Err(RecvError::Stopped("stop".into()));
                }
            }
            // SAFETY: getppid has no preconditions.
            if unsafe { libc::getppid() } != self.parent {
                return Err(RecvError::Stopped("the supervisor is gone".into()));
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
pub fn run_node(role: Role, run_id: &str, wake: Wake) -> anyhow::Result<()> {
    // Ctrl-C reaches the whole process group: the supervisor decides.
    // SAFETY: setting a signal disposition to SIG_IGN is always sound.
    unsafe { libc::signal(libc::SIGINT, libc::SIG_IGN) };
    bus::graph::quiet_iceoryx();
    let shell = Shell::join(run_id, role, wake)?;
    let result = node_body(&shell, role);
    match &result {
        Ok(()) => shell.say(status::BYE, 0, ""),
        Err(e) => {
            tracing::error!("{} node: {e:#}", role.as_str());
            shell.say(status::ERROR, 0, &format!("{e:#}"));
        }
    }
    result
}

fn node_body(shell: &Shell, role: Role) -> anyhow::Result<()> {
    // Ports first, then hello: once the supervisor hears hello, every port exists.
    let ports = Ports::open(&shell.graph, role)?;
    shell.say(status::HELLO, 0, "");
    let cfg = shell.wait_control(control::CONFIG)?;
    let text = std::str::from_utf8(&cfg.bytes[..cfg.len as usize])?;
    let loaded = load("<scenario from the supervisor>", text, &[]).map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::with_dof!(loaded.dof, N => node_loop::<N>(shell, &loaded.scenario, ports))
}

enum Ports {
    Plant(Inbox<Actuation>, Outbox<Sensors>),
    Observer(Inbox<Measurement>, Outbox<Estimate>),
    Controller(Inbox<Estimate>, Outbox<Command>),
}

impl Ports {
    fn open(g: &Graph, role: Role) -> Result<Self, RecvError> {
        Ok(match role {
            Role::Plant => Ports::Plant(g.inbox(Channel::Actuation)?, g.outbox(Channel::Sensors, &[Role::Supervisor])?),
            Role::Observer => Ports::Observer(g.inbox(Channel::Measurement)?, g.outbox(Channel::Estimate, &[Role::Controller])?),
            Role::Controller => Ports::Controller(g.inbox(Channel::Estimate)?, g.outbox(Channel::Command, &[Role::Supervisor])?),
            Role::Supervisor => return Err(RecvError::Stopped("the supervisor is not a node".into())),
        })
    }
}

/// Receives step `k` of message `what` (sent by `from`) on `inbox`, or
/// `None` when told to stop.
fn next<T: bus::graph::ZeroCopy>(
    shell: &Shell,
    inbox: &Inbox<T>,
    what: &str,
    from: &str,
    h: impl Fn(&T) -> bus::Header,
    k: u64,
) -> anyhow::Result<Option<T>> {
    match shell.waiter.recv(inbox, h, shell.run, k, FOREVER, SLICE, || shell.alive()) {
        Ok(m) => Ok(Some(m)),
        Err(RecvError::Stopped(why)) if why == "stop" => Ok(None),
        Err(e) => Err(anyhow::anyhow!("{what}({k}) from the {from}: {e}")),
    }
}

/// Publishes `msg` as step `k` (the test hook may renumber or repeat it).
fn publish<T: bus::graph::ZeroCopy>(shell: &Shell, out: &Outbox<T>, mut msg: T, k: u64, h: impl Fn(&mut T) -> &mut bus::Header) -> anyhow::Result<()> {
    h(&mut msg).step = shell.stamp(k);
    out.send(msg, &h)?;
    if shell.repeats(k) {
        out.send(msg, &h)?;
    }
    Ok(())
}

fn node_loop<const N: usize>(shell: &Shell, s: &Scenario, ports: Ports) -> anyhow::Result<()> {
    let steps = step_count(s);
    let run = shell.run;
    match ports {
        Ports::Plant(input, output) => {
            let mut plant = build_plant::<N>(s, run)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            publish(shell, &output, plant.sense(0), 0, |m: &mut Sensors| &mut m.h)?;
            for k in 0..steps {
                let Some(a) = next(shell, &input, "Actuation", "supervisor", |m: &Actuation| m.h, k)? else { return Ok(()) };
                plant.push(&a);
                plant.advance_to(a.next_sample);
                publish(shell, &output, plant.sense(k + 1), k + 1, |m: &mut Sensors| &mut m.h)?;
            }
        }
        Ports::Observer(input, output) => {
            let mut obs = build_observer::<N>(s);
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let Some(m) = next(shell, &input, "Measurement", "supervisor", |m: &Measurement| m.h, k)? else { return Ok(()) };
                publish(shell, &output, obs.update(&m), k, |m: &mut Estimate| &mut m.h)?;
            }
        }
        Ports::Controller(input, output) => {
            let mut ctl = build_controller::<N>(s, run)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let Some(e) = next(shell, &input, "Estimate", "observer", |m: &Estimate| m.h, k)? else { return Ok(()) };
                publish(shell, &output, ctl.update(&e), k, |m: &mut Command| &mut m.h)?;
            }
        }
    }
    // The run is over: wait for the supervisor's stop.
    match shell.wait_control(u32::MAX) {
        Err(RecvError::Stopped(_)) | Ok(_) => Ok(()),
        Err(e) => Err(e.into()),
    }
}
