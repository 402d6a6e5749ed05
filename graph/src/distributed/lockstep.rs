//! The supervisor's side of the lockstep (docs/ARCHITECTURE.md): one loop
//! over the steps, and one [`Exchange`] per placement of the observer and
//! the controller (both here, both on host B, or one of them on host B).

use std::time::{Duration, Instant};

use crate::pacing::Pacer;
use bus::Role;
use bus::{Command, Estimate, Header, Measurement, Progress, status};
use supervisor::engine::{Core, Outcome, Status as RunStatus};
use supervisor::live::{At, Live};
use supervisor::network::NetworkLog;
use supervisor::realtime::RealtimeReport;

use super::{Nodes, Options, Ports, SLICE, interrupted};
use crate::live::LiveServer;
use crate::remote::{Hub, Split, StepWait};
use crate::transport::{RecvError, StepIn, StopReason};

/// A step's liveness check while it waits: Ctrl-C, a node's ERROR, a node
/// gone.
type Alive<'a> = dyn FnMut() -> Result<(), RecvError> + 'a;

/// What came back for Measurement(k).
struct Reply {
    e: Estimate,
    cmd: Command,
    /// When Measurement(k) left (monotonic ns).
    sent: u64,
    /// When Command(k) arrived (monotonic ns; 0 on one host unless paced).
    got_cmd: u64,
    /// The step's network time: its round trip less host B's part (ns; 0
    /// on one host).
    network: u64,
}

/// How Measurement(k) reaches the observer and the controller, and their
/// Estimate(k) and Command(k) come back. One implementation per placement;
/// an error is the reason the run stops.
trait Exchange {
    /// Sends `m` (of step `w.k`) and waits for the step's estimate and command.
    fn exchange(&mut self, m: Measurement, w: StepWait, alive: &mut Alive) -> Result<Reply, String>;
}

/// Observer and controller on this host, over iceoryx2.
struct Local<'a> {
    p: &'a Ports,
    paced: bool,
    /// The newest estimate read (the controller's input channel is read
    /// only to tell which node is stuck).
    est: Option<Estimate>,
}

impl Exchange for Local<'_> {
    fn exchange(&mut self, m: Measurement, w: StepWait, alive: &mut Alive) -> Result<Reply, String> {
        let (p, k) = (self.p, w.k);
        let sent = p.measurement.send(m).map_err(|e| format!("sending Measurement({k}): {e}"))?;
        let cmd = p.waiter.recv(&p.command, w.run, k, w.deadline, w.slice, alive).map_err(|e| {
            let stuck = if latest(&p.estimate, &mut self.est, k) { "controller" } else { "observer" };
            fail(stuck, "Command", k, e)
        })?;
        let got_cmd = if self.paced { bus::monotonic_ns() } else { 0 };
        if !latest(&p.estimate, &mut self.est, k) {
            return Err(format!("observer: Estimate({k}) missing when Command({k}) arrived"));
        }
        Ok(Reply { e: self.est.expect("checked"), cmd, sent, got_cmd, network: 0 })
    }
}

/// Observer and controller on host B: Estimate(k) comes with Command(k).
struct BothRemote<'a> {
    h: &'a Hub,
    net: Option<&'a mut NetworkLog>,
}

impl Exchange for BothRemote<'_> {
    fn exchange(&mut self, m: Measurement, w: StepWait, alive: &mut Alive) -> Result<Reply, String> {
        let (h, k) = (self.h, w.k);
        let sent = h.send_measurement(m).map_err(|e| format!("sending Measurement({k}): {e}"))?;
        let (e, cmd, held) = h.recv_reply(w, alive).map_err(|e| {
            let who = format!("observer or controller (on {})", h.host(Role::Controller));
            fail(&who, "Command", k, e)
        })?;
        let got_cmd = bus::monotonic_ns();
        let network = timed(self.net.as_deref_mut(), k, got_cmd - sent, held);
        Ok(Reply { e, cmd, sent, got_cmd, network })
    }
}

/// The controller on host B: this host's observer, then its estimate
/// across to the controller.
struct ControllerRemote<'a> {
    p: &'a Ports,
    h: &'a Hub,
    net: Option<&'a mut NetworkLog>,
}

impl Exchange for ControllerRemote<'_> {
    fn exchange(&mut self, m: Measurement, w: StepWait, alive: &mut Alive) -> Result<Reply, String> {
        let (p, h, k) = (self.p, self.h, w.k);
        let sent = p.measurement.send(m).map_err(|e| format!("sending Measurement({k}): {e}"))?;
        let e = p.waiter.recv(&p.estimate, w.run, k, w.deadline, w.slice, &mut *alive).map_err(|e| fail("observer", "Estimate", k, e))?;
        let out = h.send_estimate(&e).map_err(|e| format!("sending Estimate({k}): {e}"))?;
        let (_, cmd, held) = h.recv_reply(w, alive).map_err(|err| fail(&on_b(h, Role::Controller), "Command", k, err))?;
        let got_cmd = bus::monotonic_ns();
        let network = timed(self.net.as_deref_mut(), k, got_cmd - out, held);
        Ok(Reply { e, cmd, sent, got_cmd, network })
    }
}

/// The observer on host B: its estimate, relayed into this host's channel
/// for the controller.
struct ObserverRemote<'a> {
    p: &'a Ports,
    h: &'a Hub,
    net: Option<&'a mut NetworkLog>,
}

impl Exchange for ObserverRemote<'_> {
    fn exchange(&mut self, m: Measurement, w: StepWait, alive: &mut Alive) -> Result<Reply, String> {
        let (p, h, k) = (self.p, self.h, w.k);
        let sent = h.send_measurement(m).map_err(|e| format!("sending Measurement({k}): {e}"))?;
        let (e, held) = h.recv_estimate(w, &mut *alive).map_err(|err| fail(&on_b(h, Role::Observer), "Estimate", k, err))?;
        let back = bus::monotonic_ns();
        let network = timed(self.net.as_deref_mut(), k, back - sent, held);
        let relay = p.relay.as_ref().expect("opened for a remote observer");
        relay.send(e).map_err(|err| format!("relaying Estimate({k}) to the controller: {err}"))?;
        let cmd = p.waiter.recv(&p.command, w.run, k, w.deadline, w.slice, alive).map_err(|err| fail("controller", "Command", k, err))?;
        Ok(Reply { e, cmd, sent, got_cmd: bus::monotonic_ns(), network })
    }
}

/// `role` named with the host it runs on.
fn on_b(h: &Hub, role: Role) -> String {
    format!("{role} (on {})", h.host(role))
}

/// The supervisor's side of the lockstep: its ports, nodes and live state.
pub(super) struct Lockstep<'a> {
    pub p: &'a Ports,
    /// The link to the observer and controller on another host.
    pub hub: Option<&'a Hub>,
    /// Each step's network timing, with a hub.
    pub net: Option<&'a mut NetworkLog>,
    pub nodes: &'a mut Nodes,
    pub s: &'a supervisor::scenario::Scenario,
    pub run: u64,
    pub steps: u64,
    pub opts: &'a Options,
    pub server: &'a LiveServer,
    pub live: &'a mut Live,
    pub dof: usize,
    pub telemetry: Option<&'a crate::telemetry::TelemetryPublisher>,
}

impl Lockstep<'_> {
    /// Steps `0..=steps` through `core`; how it ended and, when paced, the
    /// latency statistics.
    pub fn run<W: std::io::Write + Send + 'static>(self, core: &mut Core<W>) -> (Outcome, Option<RealtimeReport>) {
        let Lockstep { p, hub, net, nodes, s, run, steps, opts, server, live, dof, telemetry } = self;
        let period = s.timing.period.ns();
        let started = Instant::now();
        let external_observer = s.observer.external().is_some();
        let abort = |core: &Core<W>, why: String| Outcome::stopped(RunStatus::Aborted, why, core.steps());
        let mut pacer = opts.realtime.map(|o| Pacer::new(period as u64, steps, o));
        let mut exchange: Box<dyn Exchange + '_> = match hub.map(|h| (h, h.split())) {
            None => Box::new(Local { p, paced: pacer.is_some(), est: None }),
            Some((h, Split::Both)) => Box::new(BothRemote { h, net }),
            Some((h, Split::Controller)) => Box::new(ControllerRemote { p, h, net }),
            Some((h, Split::Observer)) => Box::new(ObserverRemote { p, h, net }),
        };
        let progress = Progression { p, hub, steps, name: name_bytes(&s.run.name) };
        for k in 0..=steps {
            let mut alive = || check_alive(p, nodes, hub, run);
            // Ctrl-C is seen at every step boundary, not only when a wait is
            // interrupted (the signal may land while this process computes).
            if let Err(why) = sigint() {
                return (abort(core, format!("{why} at step {k}")), None);
            }
            let at = At { run, step: k, t: k as i64 * period, period, dof, end: steps as i64 * period };
            let held_since = match serve_live(p, server, live, at, core, &progress, &mut alive) {
                Ok(since) => since,
                Err(why) => return (abort(core, format!("{why} while paused at step {k}")), None),
            };
            if let (Some(pc), Some(since)) = (pacer.as_mut(), held_since) {
                pc.shift(bus::monotonic_ns().saturating_sub(since));
            }
            let release = pacer.as_mut().map_or(0, |pc| pc.release());
            let sensors = match p.waiter.recv(&p.sensors, run, k, opts.step_deadline, SLICE, &mut alive) {
                Ok(m) => m,
                Err(e) => return (abort(core, fail("plant", "Sensors", k, e)), None),
            };
            let m = match core.on_sensors(&sensors) {
                Ok(m) => m,
                Err(stop) => return (stop.outcome(core.steps()), None),
            };
            let got_sensors = if pacer.is_some() { bus::monotonic_ns() } else { 0 };
            let wait = StepWait { run, k, deadline: opts.step_deadline, slice: SLICE };
            let Reply { e, cmd, sent, got_cmd, network } = match exchange.exchange(m, wait, &mut alive) {
                Ok(r) => r,
                Err(why) => return (abort(core, why), None),
            };
            if let Some(why) = bad_estimate(&e, dof, external_observer) {
                return (abort(core, format!("observer node: Estimate({k}) {why}")), None);
            }
            if cmd.dof as usize != dof {
                let why = format!("controller node: Command({k}) has {} joint torques, the robot has {dof} joints", cmd.dof);
                return (abort(core, why), None);
            }
            let a = match core.on_command(&sensors, &e, &cmd) {
                Ok(a) => a,
                Err(stop) => return (stop.outcome(core.steps()), None),
            };
            if k < steps
                && let Err(e) = p.actuation.send(a)
            {
                return (abort(core, format!("sending Actuation({k}): {e}")), None);
            }
            if let Some(pc) = pacer.as_mut() {
                // The sensor sample of a paced step is the one waiting at its release.
                let sensed = sensors.h.stamp.max(release);
                pc.record(release, sensed, got_sensors, sent, e.h.stamp, cmd.h.stamp, got_cmd, bus::monotonic_ns(), network);
            }
            if let Some(tx) = telemetry
                && tx.due(k)
            {
                crate::telemetry::publish_step(tx, core.last_flags(), &sensors, &e, &cmd, &a, started);
            }
            if k % 256 == 0 || k == steps {
                let rate = k as f64 / started.elapsed().as_secs_f64().max(1e-9);
                progress.publish(Header::new(run, k, sensors.h.t), rate, false, core.unstable_since());
            }
        }
        (Outcome::ok(core.steps()), pacer.map(|pc| pc.finish()))
    }
}

/// Ok while every node runs: a node's ERROR (on this host or host B), a
/// node that exited and Ctrl-C each stop the wait.
fn check_alive(p: &Ports, nodes: &mut Nodes, hub: Option<&Hub>, run: u64) -> Result<(), RecvError> {
    sigint()?;
    while let Some(st) = p.status.try_recv()? {
        if st.kind == status::ERROR
            && st.h.run == run
            && let Some(role) = Role::from_index(st.role)
        {
            return Err(RecvError::Stopped(StopReason::NodeFailed { role, message: st.text() }));
        }
    }
    if let Some((role, how)) = nodes.dead() {
        return Err(RecvError::Stopped(StopReason::NodeExited { role, how }));
    }
    if let Some(h) = hub {
        while let Some(st) = h.status()? {
            if st.kind == status::ERROR
                && st.h.run == run
                && let Some(role) = Role::from_index(st.role)
            {
                let message = format!("on {}: {}", h.host(role), st.text());
                return Err(RecvError::Stopped(StopReason::NodeFailed { role, message }));
            }
        }
        if let Some((role, how)) = h.lost() {
            return Err(RecvError::Stopped(StopReason::NodeExited { role, how }));
        }
    }
    Ok(())
}

/// Live commands take effect at the step boundary `at`; a pause holds here.
/// The fault service is served after a client's nudge, while paused, and
/// every [`LIVE_POLL`] steps (a poll costs ~1,100 instructions). When the
/// run was held, when the hold began (the real-time base shifts by its
/// length); Err when a node failed while paused.
fn serve_live<W: std::io::Write + Send + 'static>(
    p: &Ports,
    server: &LiveServer,
    live: &mut Live,
    at: At,
    core: &mut Core<W>,
    progress: &Progression,
    alive: &mut Alive,
) -> Result<Option<u64>, RecvError> {
    let mut held_since: Option<u64> = None;
    loop {
        if !(live.paused || at.step.is_multiple_of(LIVE_POLL) || p.waiter.take_live_request()) {
            return Ok(held_since);
        }
        let served = server.serve(|req| {
            let n = (req.len as usize).min(bus::live::COMMAND_MAX);
            let a = live.handle(at, req.run, &req.bytes[..n], &mut core.boundary);
            tracing::info!("live command at step {}: {}", at.step, a.text);
            bus::live::Ack::new(a.accepted, live.paused, a.step, a.t, &a.text)
        });
        if let Err(e) = served {
            tracing::warn!("fault service: {e}");
        }
        if !live.paused {
            return Ok(held_since);
        }
        held_since.get_or_insert_with(bus::monotonic_ns);
        alive()?;
        progress.publish(Header::new(at.run, at.step, at.t), 0.0, true, core.unstable_since());
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The run's progress messages, to this host's watchers and host B's.
struct Progression<'a> {
    p: &'a Ports,
    hub: Option<&'a Hub>,
    steps: u64,
    name: [u8; 64],
}

impl Progression<'_> {
    /// Publishes the progress at `h` (steps per second `rate`).
    fn publish(&self, h: Header, rate: f64, paused: bool, unstable_since: u64) {
        let prog = Progress { h, steps: self.steps + 1, rate, alive: 3, paused: u32::from(paused), scenario: self.name, unstable_since };
        let _ = self.p.progress.send(prog, |m| &mut m.h);
        if let Some(h) = self.hub {
            h.progress(&prog);
        }
    }
}

/// The first 64 bytes of the run's name.
fn name_bytes(name: &str) -> [u8; 64] {
    let mut out = [0u8; 64];
    let n = name.len().min(64);
    out[..n].copy_from_slice(&name.as_bytes()[..n]);
    out
}

/// Records step `k`'s timing across the network (ns: the round trip seen
/// here and the part host B held it); its network part.
fn timed(net: Option<&mut NetworkLog>, k: u64, round_trip: u64, remote: u64) -> u64 {
    let t = supervisor::network::StepTiming { k, round_trip, remote };
    if let Some(log) = net {
        log.record(t);
    }
    t.network()
}

/// Steps between polls of the fault service without a client's nudge.
const LIVE_POLL: u64 = 64;

/// Err once Ctrl-C reached the supervisor.
fn sigint() -> Result<(), RecvError> {
    match interrupted() {
        Some(sig) => Err(RecvError::Stopped(StopReason::Interrupted(sig))),
        None => Ok(()),
    }
}

/// What is wrong with an estimate: another joint count than the robot's,
/// or (from an external observer) a non-finite value.
fn bad_estimate(e: &Estimate, dof: usize, external: bool) -> Option<String> {
    if e.dof as usize != dof {
        return Some(format!("has {} joints, the robot has {dof} joints", e.dof));
    }
    if !external {
        return None;
    }
    let (q, qd) = (&e.q[..dof], &e.qd[..dof]);
    let bad = |v: &[f64]| v.iter().position(|x| !x.is_finite());
    if let Some(i) = bad(q) {
        return Some(format!("has a non-finite q̂ of joint {}: {}", i + 1, q[i]));
    }
    bad(qd).map(|i| format!("has a non-finite q̂̇ of joint {}: {}", i + 1, qd[i]))
}

/// Reads the estimate channel; true when Estimate(k) is in `slot`.
fn latest(inbox: &StepIn<Estimate>, slot: &mut Option<Estimate>, k: u64) -> bool {
    if !slot.is_some_and(|e| e.h.step >= k)
        && let Ok(Some(e)) = inbox.try_recv()
    {
        *slot = Some(e);
    }
    slot.is_some_and(|e| e.h.step == k)
}

/// Why the run stops when `node`'s `msg`(k) did not come.
fn fail(node: &str, msg: &str, k: u64, e: RecvError) -> String {
    match e {
        RecvError::Step { .. } | RecvError::Run(_) | RecvError::Overwritten { .. } => {
            format!("{node} node: protocol error in {msg}({k}): {e}")
        }
        RecvError::Timeout(d) => format!("{node} node: no {msg}({k}) within the step deadline {d:?} (hung?)"),
        // A node's own message names the step it failed at.
        RecvError::Stopped(why @ StopReason::NodeFailed { .. }) => why.to_string(),
        RecvError::Stopped(why) => format!("{why} at step {k}"),
        RecvError::TooLarge { .. } | RecvError::Busy(_) | RecvError::RoleTaken { .. } => format!("{e} at step {k}"),
        RecvError::Transport(t) => format!("{node} node: transport error at step {k}: {t}"),
        RecvError::Link(t) => format!("{node} node: network link error at step {k}: {t}"),
    }
}
