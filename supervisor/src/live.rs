//! Live commands to a running graph (`cosim fault RUN …`): their bincode
//! encoding, the decoder and validator, and the supervisor's handling at a
//! step boundary (inject, clear, pause, resume, status).

use bincode::{Decode, Encode};
use serde::{Deserialize, Serialize};

use crate::boundary::Boundary;
use crate::faults::{FaultSpec, Target, contradiction};

/// A command (in `summary.json` as an object tagged by `kind`, e.g.
/// `{"kind": "inject", "target": "actuator", "joint": 2, "loss": 0.4}`).
#[derive(Clone, Debug, PartialEq, Encode, Decode, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // sent a few times a run, never stored in bulk
pub enum LiveCommand {
    /// Add a fault: the scenario's fault type, its `start` (absent: the
    /// next step) no earlier than the step it reaches.
    Inject(FaultSpec),
    /// End the faults on `target` (all if none) acting on `joint` (1-based;
    /// all if none): see [`Boundary::clear`].
    Clear {
        /// Target.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        target: Option<Target>,
        /// Joint.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        joint: Option<usize>,
    },
    /// Stop stepping at the next step boundary.
    Pause,
    /// Go on.
    Resume,
    /// Report the step, the time and the active faults.
    Status,
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<{ bus::live::COMMAND_MAX }>()
}

/// Encodes a command.
pub fn encode(c: &LiveCommand) -> Vec<u8> {
    bincode::encode_to_vec(c, config()).expect("a command always encodes")
}

/// Decodes a command; trailing bytes are an error.
pub fn decode(bytes: &[u8]) -> Result<LiveCommand, String> {
    let (c, used): (LiveCommand, usize) = bincode::decode_from_slice(bytes, config()).map_err(|e| format!("malformed command: {e}"))?;
    if used != bytes.len() {
        return Err(format!("malformed command: {} trailing bytes", bytes.len() - used));
    }
    Ok(c)
}

/// One live command in the summary.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct LiveEvent {
    /// What was asked; null when the request could not be decoded or named
    /// another run (`message` says which).
    pub command: Option<LiveCommand>,
    /// Step at which it was received.
    pub requested_step: u64,
    /// Whether it was applied.
    pub accepted: bool,
    /// Step at which it takes effect (if accepted).
    pub applied_step: Option<u64>,
    /// Simulated time of that step (s).
    pub applied_t: Option<f64>,
    /// The answer sent.
    pub message: String,
}

/// The supervisor's live-command state.
#[derive(Debug, Default)]
pub struct Live {
    /// Paused at a step boundary.
    pub paused: bool,
    /// Every command received that acts on the run: a status query
    /// (`cosim fault --status`, `cosim watch`'s polls) changes nothing and
    /// is answered without a record.
    pub events: Vec<LiveEvent>,
}

/// The outcome of one command.
pub struct Answer {
    /// Applied.
    pub accepted: bool,
    /// Step of effect.
    pub step: u64,
    /// Time of effect (ns).
    pub t: bus::Time,
    /// Message.
    pub text: String,
}

/// Where a running graph stands when a live command reaches it.
#[derive(Clone, Copy, Debug)]
pub struct At {
    /// Hash of the graph's run id.
    pub run: u64,
    /// The step boundary the command is served at.
    pub step: u64,
    /// Simulated time of that step (ns).
    pub t: bus::Time,
    /// Control period (ns).
    pub period: bus::Time,
    /// Joint count.
    pub dof: usize,
    /// Simulated time of the run's last step (ns): a fault cannot start later.
    pub end: bus::Time,
}

impl Live {
    /// Handles a request for run `req_run` (its encoded command `bytes`) at
    /// `at`, against `boundary`.
    pub fn handle(&mut self, at: At, req_run: u64, bytes: &[u8], boundary: &mut Boundary) -> Answer {
        let At { run: run_hash, step: k, t, period, dof, end } = at;
        let refuse = |why: String| Answer { accepted: false, step: k, t, text: why };
        let (cmd, ans) = if req_run != run_hash {
            (None, refuse("the command names another run".into()))
        } else {
            match decode(bytes) {
                Err(e) => (None, refuse(e)),
                Ok(cmd) => {
                    let ans = self.apply(&cmd, At { step: k, t, period, dof, end, run: run_hash }, boundary);
                    (Some(cmd), ans)
                }
            }
        };
        if cmd == Some(LiveCommand::Status) {
            return ans;
        }
        self.events.push(LiveEvent {
            command: cmd,
            requested_step: k,
            accepted: ans.accepted,
            applied_step: ans.accepted.then_some(ans.step),
            applied_t: ans.accepted.then_some(bus::secs_shown(ans.t)),
            message: ans.text.clone(),
        });
        ans
    }

    fn apply(&mut self, cmd: &LiveCommand, at: At, b: &mut Boundary) -> Answer {
        let At { step: k, t, period, dof, end, .. } = at;
        let now = bus::secs_shown(t);
        let ok = |step: u64, ts: bus::Time, text: String| Answer { accepted: true, step, t: ts, text };
        let no = |text: String| Answer { accepted: false, step: k, t, text };
        match cmd {
            LiveCommand::Pause => {
                self.paused = true;
                ok(k, t, format!("paused before step {k} (t = {now} s)"))
            }
            LiveCommand::Resume => {
                self.paused = false;
                ok(k, t, format!("resumed at step {k} (t = {now} s)"))
            }
            LiveCommand::Status => {
                let active: Vec<String> = (0..b.faults().len())
                    .filter(|&i| !b.removed(i) && b.faults()[i].active(now))
                    .map(|i| {
                        let f = &b.faults()[i];
                        let until = f.end.map_or("no end".into(), |e| format!("until {e} s"));
                        format!("{} ({}, from {} s, {until})", i + 1, f.describe(), f.onset())
                    })
                    .collect();
                let faults = if active.is_empty() { "no active fault".into() } else { format!("active faults: {}", active.join("; ")) };
                ok(k, t, format!("{} at step {k} (t = {now} s); {faults}", if self.paused { "paused" } else { "running" }))
            }
            LiveCommand::Clear { target: tg, joint } => {
                if let Some(j) = joint
                    && (*j == 0 || *j > dof)
                {
                    return no(format!("joint {j} does not exist (the robot has joints 1..={dof})"));
                }
                let done = b.clear(*tg, *joint, now);
                let what = if done.is_empty() { String::new() } else { format!(": {}", done.join("; ")) };
                ok(k, t, format!("cleared {} fault(s) at step {k} (t = {now} s){what}", done.len()))
            }
            LiveCommand::Inject(f) => {
                let start = match f.start {
                    None => now,
                    Some(a) if !a.is_finite() => return no(format!("start {a} is not a finite time")),
                    Some(a) if a < now => return no(format!("start {a} s is in the past (the run is at {now} s)")),
                    Some(a) if a > bus::secs_shown(end) => {
                        return no(format!("start {a} s is after the run's end ({} s)", bus::secs_shown(end)));
                    }
                    Some(a) => a,
                };
                let spec = FaultSpec { start: Some(start), ..f.clone() };
                if let Err(e) = spec.validate(dof) {
                    return no(e.to_string());
                }
                if spec.target == Target::Drive {
                    return no("a drive fault acts in the plant's drive, which takes its faults from the scenario: schedule it as a \
                         [[fault]] with target = \"drive\" (a running graph cannot take one yet)"
                        .into());
                }
                // As validate's timing check: the plant queues at most
                // QUEUE pending actuations.
                let extra = spec.latency.map_or(0, |l| l.ns()) + spec.jitter.map_or(0, |j| j.ns());
                let room = (crate::timing::QUEUE as i64 - 2) * period;
                if extra > 0 && b.max_delay() + extra > room {
                    let field = if spec.latency.is_some() { "latency" } else { "jitter" };
                    return no(format!(
                        "{field}: the longest delay from sampling to actuation would be {} s, beyond {} periods ({} s): the plant \
                         holds at most {} pending actuations",
                        bus::secs_shown(b.max_delay() + extra),
                        crate::timing::QUEUE - 2,
                        bus::secs_shown(room),
                        crate::timing::QUEUE
                    ));
                }
                if let Some(i) = b.faults().iter().position(|g| contradiction(g, &spec)) {
                    return no(format!("contradicts fault {} (both fix the torque of the same joint)", i + 1));
                }
                let step = ((bus::from_secs(start) + period - 1) / period).max(k as i64) as u64;
                let index = b.add(spec);
                ok(
                    step,
                    step as i64 * period,
                    format!("fault {} takes effect at step {step} (t = {} s)", index + 1, bus::secs_shown(step as i64 * period)),
                )
            }
        }
    }
}
