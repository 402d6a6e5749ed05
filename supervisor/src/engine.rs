//! Building the graph's parts from a scenario, the supervisor's per-step
//! core shared by both engines, and the in-process engine.

use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};

use bus::{Actuation, Command, Estimate, Measurement, Sensors};
use controller::Controller;
use controller::reference::Reference;
use controller::spec::Context;
use observer::Estimator;
use plant::Plant;
use plant::disturbance::Disturbance;
use plant::friction::Friction;
use plant::integrator::{Integrator, Tolerance};

use crate::blowup::Blowup;
use crate::boundary::FaultFlags;
use crate::boundary::{Boundary, Sampler};
use crate::fault_log::FaultLog;
use crate::fmu_plant::State;
use crate::record::{JointMetrics, Metrics, Trace, WindowReport};
use crate::safety::Safety;
use crate::scenario::Scenario;
use crate::validate::{initial_state, vector};

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Ran to the end.
    Ok,
    /// Stopped early by a failure (node lost, protocol error, signal).
    Aborted,
    /// The plant state stopped being finite.
    Diverged,
    /// Ran to the end, but a joint's commanded torque or tracking error
    /// went past 100 × its scale (its torque limit; the reference's range,
    /// at least 1 rad) with every number finite: `reason` names the first
    /// joint and instant ([`crate::blowup`]).
    Unstable,
}

impl Status {
    /// Its name in `summary.json`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Aborted => "aborted",
            Status::Diverged => "diverged",
            Status::Unstable => "unstable",
        }
    }
}

/// The end of a run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Status.
    pub status: Status,
    /// Why, when not ok.
    pub reason: Option<String>,
    /// Control steps recorded.
    pub steps: u64,
    /// Monotonic clock (ns) when a failure was detected.
    pub detected_at: Option<u64>,
}

impl Outcome {
    /// A run that ended normally after `steps` steps.
    pub fn ok(steps: u64) -> Self {
        Outcome { status: Status::Ok, reason: None, steps, detected_at: None }
    }

    /// A run that stopped early, detected now.
    pub fn stopped(status: Status, why: String, steps: u64) -> Self {
        Outcome { status, reason: Some(why), steps, detected_at: Some(bus::monotonic_ns()) }
    }
}

/// Number of control steps after step 0: `round(duration / period)`.
pub fn step_count(s: &Scenario) -> u64 {
    bus::step_count(s.run.duration.0, s.timing.period.0)
}

/// Why a part of the graph could not be built from a scenario.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The robot model.
    #[error(transparent)]
    Robot(#[from] plant::config::RobotError),
    /// The disturbance.
    #[error("disturbance: {0}")]
    Disturbance(#[from] plant::disturbance::DisturbanceError),
    /// A scenario field.
    #[error(transparent)]
    Field(#[from] crate::scenario::FieldError),
    /// The trace file.
    #[error("writing the trace: {0}")]
    Io(#[from] std::io::Error),
}

/// The plant of a scenario.
pub fn build_plant<const N: usize>(s: &Scenario, run: u64) -> Result<Plant<N>, BuildError> {
    let (q0, qd0) = initial_state(s, N)?;
    let integ = Integrator::new(s.timing.integrator, Tolerance::default());
    if let Some(f) = &s.plant.fmu {
        // The FMU is the true plant: `[robot]` gives the (unused) model,
        // and the friction and disturbance it replaces are refused by
        // `check_alone`, so none is built.
        let (body, fmu_q0, fmu_qd0) = f.load::<N>(integ)?;
        if s.initial != Default::default() {
            State::of(&fmu_q0, &fmu_qd0).check_initial(&State { q: q0, qd: qd0 })?;
        }
        let model = s.robot.build::<N>()?;
        let plant =
            Plant::new(model, Friction::new(&Default::default()), Disturbance::none(), integ, s.timing.substep().ns(), fmu_q0, fmu_qd0);
        return Ok(plant.with_body(Box::new(body), fmu_q0, fmu_qd0).with_run(run));
    }
    let (model, switches) = s.uncertainty.true_model::<N>(&s.robot)?;
    let dist = Disturbance::<N>::new(&s.disturbance, s.run.seed)?;
    let plant = Plant::new(model, Friction::new(&s.friction), dist, integ, s.timing.substep().ns(), vector(&q0), vector(&qd0))
        .with_switches(switches)
        .with_run(run);
    Ok(match &s.drive {
        Some(d) => {
            let limit = plant::Vector::<N>::from_fn(|j, _| s.safety.torque_limit.get(j).unwrap_or(f64::INFINITY));
            let faults = s
                .fault
                .iter()
                .filter(|f| f.target == crate::faults::Target::Drive)
                .map(|f| plant::drive::DriveFault {
                    start: bus::from_secs(f.onset()),
                    end: f.end.map(bus::from_secs),
                    ramp: f.ramp,
                    joint: f.joint.map(|j| j - 1),
                    current_bias: f.current_bias.unwrap_or(0.0),
                    open_phase: f.open_phase.unwrap_or(0.0),
                    bus_sag: f.bus_sag.unwrap_or(0.0),
                })
                .collect::<Vec<_>>();
            let drive = match &d.fmu {
                None => plant::drive::Drive::new(d),
                Some(f) => {
                    let needs = crate::fmu_drive::FaultInputs {
                        current_bias: faults.iter().any(|f: &plant::drive::DriveFault| f.current_bias != 0.0),
                        bus_sag: faults.iter().any(|f| f.bus_sag != 0.0),
                    };
                    plant::drive::Drive::with_motors(d, Box::new(crate::fmu_drive::load::<N>(f, needs, integ)?))
                }
            };
            plant.with_drive(drive.with_torque_limit(limit).with_faults(faults))
        }
        None => plant,
    })
}

/// The observer of a scenario.
pub fn build_observer<const N: usize>(s: &Scenario) -> Result<Estimator<N>, BuildError> {
    if s.observer.external().is_some() {
        return Err(BuildError::Field(crate::scenario::FieldError::new(
            "observer.kind",
            "an external observer runs in its own process: run the scenario without --in-process",
        )));
    }
    Ok(Estimator::new(&s.observer, s.timing.period.0))
}

/// The controller (law + reference) of a scenario.
pub fn build_controller<const N: usize>(s: &Scenario, run: u64) -> Result<Controller<N>, BuildError> {
    if s.controller.external().is_some() {
        return Err(BuildError::Field(crate::scenario::FieldError::new(
            "controller.kind",
            "an external controller runs in its own process: run the scenario without --in-process",
        )));
    }
    let law: Box<dyn controller::Law<N>> = match &s.controller {
        controller::ControllerSpec::Fmu(f) => Box::new(crate::fmu_controller::load::<N>(f, &s.timing)?),
        spec => {
            let nominal = s.uncertainty.nominal_model::<N>(&s.robot)?;
            spec.build(Context { nominal, dt: s.timing.period.0, seed: s.run.seed })
        }
    };
    Ok(Controller::new(build_reference::<N>(s)?, law, run))
}

/// The reference of a scenario on its robot; a Cartesian path's inverse
/// kinematics starts from `initial.q` when the reference gives no seed.
pub fn build_reference<const N: usize>(s: &Scenario) -> Result<Reference<N>, crate::scenario::FieldError> {
    Reference::of_run(&s.reference, &s.robot, s.initial.q.as_ref())
}

/// Builds the plant and the controller of a scenario of `dof` joints and
/// drops them: what a run would refuse while building its parts (a robot
/// model, a nominal model, a payload change, a disturbance) is found here,
/// before any run directory is written. An external controller's nominal
/// model is built; its law runs elsewhere.
pub fn dry_build(s: &Scenario, dof: usize) -> Result<(), crate::scenario::FieldError> {
    let field = |e: BuildError| match e {
        BuildError::Robot(e) => crate::validate::robot_err(e),
        BuildError::Disturbance(e) => crate::scenario::FieldError::new("disturbance", e.0),
        BuildError::Field(f) => f,
        BuildError::Io(e) => crate::scenario::FieldError::new("", e.to_string()),
    };
    crate::with_dof!(dof.clamp(1, bus::MAX_DOF), N => {
        build_plant::<N>(s, 0).map_err(field)?;
        if s.controller.external().is_some() {
            s.uncertainty.nominal_model::<N>(&s.robot).map_err(|e| field(e.into()))?;
        } else {
            build_controller::<N>(s, 0).map_err(field)?;
        }
    });
    Ok(())
}

/// How the reason of a run stopped by a failed trace write begins.
pub const TRACE_FAILED: &str = "writing the trace";

/// Why a step could not complete.
#[derive(Debug)]
pub enum Stop {
    /// The plant state is not finite.
    Diverged(String),
    /// The safety policy (or a failure) ended the run.
    Aborted(String),
    /// Writing the trace failed.
    Io(std::io::Error),
}

impl From<std::io::Error> for Stop {
    fn from(e: std::io::Error) -> Self {
        Stop::Io(e)
    }
}

impl Stop {
    /// The outcome after `steps` recorded steps.
    pub fn outcome(self, steps: u64) -> Outcome {
        match self {
            Stop::Diverged(why) => Outcome::stopped(Status::Diverged, why, steps),
            Stop::Aborted(why) => Outcome::stopped(Status::Aborted, why, steps),
            Stop::Io(e) => Outcome::stopped(Status::Aborted, format!("{TRACE_FAILED}: {e}"), steps),
        }
    }
}

/// The supervisor's work in one step, identical in both engines: the two
/// boundaries, the safety policy, recording, metrics and the divergence check.
pub struct Core<W: Write + Send + 'static> {
    /// The boundaries.
    pub boundary: Boundary,
    /// The safety policy.
    pub safety: Safety,
    trace: Trace<W>,
    /// The metrics.
    pub metrics: Metrics,
    blowup: Blowup,
    steps: u64,
    period: f64,
    last_flags: (FaultFlags, u32),
    fault_log: FaultLog,
}

/// What a finished run leaves: how it ended, its trace writer, metrics,
/// boundary (with every fault, live ones included) and safety record.
pub struct Finished<W> {
    /// How the run ended.
    pub outcome: Outcome,
    /// The trace's writer, flushed.
    pub trace: W,
    /// Per-joint metrics over the window.
    pub metrics: Vec<JointMetrics>,
    /// What the window held (samples, NaN samples, why metrics are null).
    pub window: WindowReport,
    /// The boundary at the end.
    pub boundary: Boundary,
    /// The safety policy's record.
    pub safety: Safety,
    /// Wall time of the stepping loop alone (s).
    pub loop_wall_s: f64,
    /// Latency statistics of a paced run.
    pub realtime: Option<crate::realtime::RealtimeReport>,
    /// Extremes and blow-ups over the whole run.
    pub blowup: Blowup,
    /// When each fault was active (`faults.csv`).
    pub fault_log: FaultLog,
}

impl<W: Write + Send + 'static> Core<W> {
    /// A core writing its trace to `out` as `[recording]` says.
    pub fn new(s: &Scenario, dof: usize, aux: &[&str], run: u64, out: W) -> std::io::Result<Self> {
        Core::with_writer(s, dof, aux, run, out, s.recording.writer)
    }

    /// A core whose trace rows are formatted where `writer` says (the same
    /// bytes either way).
    pub fn with_writer(
        s: &Scenario,
        dof: usize,
        aux: &[&str],
        run: u64,
        out: W,
        writer: crate::record::TraceWriter,
    ) -> std::io::Result<Self> {
        let trace = Trace::new(out, dof, aux, s.drive.is_some(), s.recording.every, writer)?.with_period(s.timing.period.ns());
        Ok(Core::with_trace(s, dof, run, trace))
    }

    fn with_trace(s: &Scenario, dof: usize, run: u64, trace: Trace<W>) -> Self {
        let end = s.metrics.window_end.unwrap_or(s.run.duration.0);
        Core {
            boundary: Boundary::new(
                s.fault.clone(),
                s.timing.latency.ns(),
                Sampler::new(s.timing.period.ns(), s.timing.jitter.ns(), s.run.seed),
                s.run.seed,
                dof,
                run,
            )
            .with_links(crate::timing::links(&s.timing, s.run.seed))
            .with_encoder(std::array::from_fn(|j| s.drive.as_ref().map_or(0.0, |d| d.encoder_resolution(j)))),
            safety: Safety::new(&s.safety, dof),
            trace,
            metrics: Metrics::new(dof, s.metrics.window_start, end, s.metrics.settling_band),
            blowup: Blowup::new(s, dof),
            steps: 0,
            period: s.timing.period.0,
            last_flags: (0, 0),
            fault_log: FaultLog::new(s.fault.len()),
        }
    }

    /// Sensor boundary; stops when the plant diverged.
    pub fn on_sensors(&mut self, s: &Sensors) -> Result<Measurement, Stop> {
        if s.diverged != 0 {
            return Err(Stop::Diverged(format!("plant state not finite at step {} (t = {} s)", s.h.step, bus::secs_shown(s.h.t))));
        }
        Ok(self.boundary.sensor(s))
    }

    /// The actuator boundary and recording of the step, in the order
    /// command (non-finite check) → link (when the torque reaches the drive,
    /// `t_actuate`) → actuator faults at `t_actuate` → drive limit (the
    /// safety policy) → plant, with the mid-period switches at every
    /// actuator fault onset or end after `t_actuate` (the same command
    /// through the faults at that instant).
    pub fn on_command(&mut self, s: &Sensors, e: &Estimate, c: &Command) -> Result<Actuation, Stop> {
        // A non-finite reference (a Cartesian path past the arm's reach)
        // ends the run when it appears: every metric after it would be NaN.
        let n = (c.dof as usize).min(c.qref.len());
        if let Some(j) = (0..n).find(|j| !(c.qref[*j].is_finite() && c.qdref[*j].is_finite())) {
            let which = if c.qref[j].is_finite() { "qdref" } else { "qref" };
            return Err(Stop::Diverged(format!(
                "reference not finite at step {} (t = {} s): {which}{} = {}",
                c.h.step,
                bus::secs(c.h.t),
                j + 1,
                if which == "qref" { c.qref[j] } else { c.qdref[j] }
            )));
        }
        // Only the torques are copied: a whole Command is 12 joints wide.
        let mut tau = c.tau;
        let bits = self.safety.command(&mut tau, c.h.step).map_err(Stop::Aborted)?;
        let bits = self.safety.state(&s.q, &s.qd, c.h.step, bits).map_err(Stop::Aborted)?;
        let (apply_at, dropped) = self.boundary.link(c);
        let mut driven = tau;
        self.boundary.drive(apply_at, &mut driven);
        let bits = self.safety.limit(&mut driven, c.h.step, bits).map_err(Stop::Aborted)?;
        let mut a = self.boundary.actuator(c, &driven, apply_at, dropped);
        if dropped == 0 {
            // The same command through the faults at each fault onset or
            // end after t_actuate: the plant switches there exactly.
            let n = self.boundary.edges(apply_at, &mut a.switch_at);
            for i in 0..n {
                let mut tau = tau;
                self.boundary.drive(a.switch_at[i], &mut tau);
                self.safety.deliver(&mut tau);
                a.switch_tau[i] = tau;
            }
            a.switches = n as u32;
        }
        let flags = self.fault_log.observe(&self.boundary, s.h.step, bus::secs(s.h.t));
        self.trace.row(s, e, c, &a, flags, bits)?;
        self.last_flags = (flags, bits);
        self.metrics.add(s, c, &a);
        self.blowup.add(s, c);
        self.steps += 1;
        Ok(a)
    }

    /// The fault mask and safety flags of the last recorded step (as in
    /// the trace's `fault` and `safety` columns).
    pub fn last_flags(&self) -> (FaultFlags, u32) {
        self.last_flags
    }

    /// 1 + the first step at which a joint's command or error blew up
    /// ([`Blowup::first_step`]), 0 while none has (`Progress::unstable_since`).
    pub fn unstable_since(&self) -> u64 {
        self.blowup.first_step().map_or(0, |k| k + 1)
    }

    /// Steps recorded.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Flushes the trace and computes the metrics of a run that ended with
    /// `outcome` after `loop_wall_s` seconds of stepping; a run that ended
    /// ok and whose trace could not be flushed ends aborted, one whose
    /// command or error blew up ends unstable.
    pub fn finish(self, outcome: Outcome, loop_wall_s: f64) -> Finished<W> {
        let (metrics, window) = self.metrics.finish(self.period);
        let (trace, flushed) = self.trace.finish();
        let outcome = match (flushed, self.blowup.reason()) {
            (Err(e), _) if outcome.status == Status::Ok => Stop::Io(e).outcome(outcome.steps),
            (_, Some(why)) if outcome.status == Status::Ok => Outcome { status: Status::Unstable, reason: Some(why), ..outcome },
            _ => outcome,
        };
        Finished {
            outcome,
            trace,
            metrics,
            window,
            boundary: self.boundary,
            safety: self.safety,
            loop_wall_s,
            realtime: None,
            blowup: self.blowup,
            fault_log: self.fault_log,
        }
    }
}

/// The in-process engine: plant → sensor boundary → observer → controller
/// → actuator boundary → plant, each step, with the same messages as the
/// distributed engine.
pub struct InProcess<const N: usize> {
    /// Plant.
    pub plant: Plant<N>,
    /// Observer.
    pub observer: Estimator<N>,
    /// Controller.
    pub controller: Controller<N>,
}

impl<const N: usize> InProcess<N> {
    /// Builds every part of `s`.
    pub fn new(s: &Scenario, run: u64) -> Result<Self, BuildError> {
        Ok(InProcess { plant: build_plant(s, run)?, observer: build_observer(s)?, controller: build_controller(s, run)? })
    }

    /// Runs steps `0..=steps` through `core`, storing the step reached in
    /// `progress` every [`PROGRESS_STRIDE`] steps (for a progress bar read
    /// from another thread; one relaxed store, no allocation).
    pub fn run<W: Write + Send + 'static>(&mut self, core: &mut Core<W>, steps: u64, progress: Option<&AtomicU64>) -> Outcome {
        for k in 0..=steps {
            if k % PROGRESS_STRIDE == 0
                && let Some(p) = progress
            {
                p.store(k, Ordering::Relaxed);
            }
            let s = self.plant.sense(k);
            let m = match core.on_sensors(&s) {
                Ok(m) => m,
                Err(stop) => return stop.outcome(core.steps()),
            };
            let e = self.observer.update(&m);
            let c = self.controller.update(&e);
            if let Some(why) = self.controller.failure() {
                return Outcome::stopped(Status::Aborted, format!("the controller {why}"), core.steps());
            }
            let a = match core.on_command(&s, &e, &c) {
                Ok(a) => a,
                Err(stop) => return stop.outcome(core.steps()),
            };
            if k < steps {
                self.plant.push(&a);
                self.plant.advance_to(a.next_sample);
                if let Some(e) = self.plant.failure() {
                    let why = format!("the plant {e}");
                    return Outcome::stopped(Status::Aborted, why, core.steps());
                }
            }
        }
        Outcome::ok(core.steps())
    }
}

/// How often (in steps) [`InProcess::run`] publishes its progress.
pub const PROGRESS_STRIDE: u64 = 1024;

/// Runs `loaded` in this process from start to end: builds its parts, a
/// [`Core`] recording into `out` (or only the metrics, when `trace` is
/// false) and steps it, publishing the step reached in `progress`. The one
/// assembly behind `cosim run --in-process`, sweeps, the bench and the tests.
pub fn run_in_process<W: Write + Send + 'static>(
    loaded: &crate::scenario::Loaded,
    run: u64,
    out: W,
    trace: bool,
    progress: Option<&AtomicU64>,
) -> Result<Finished<W>, BuildError> {
    let s = &loaded.scenario;
    let steps = step_count(s);
    crate::with_dof!(loaded.dof, N => {
        let mut engine = InProcess::<N>::new(s, run)?;
        let mut core = if trace {
            Core::new(s, N, engine.controller.aux_names(), run, out)?
        } else {
            Core::with_trace(s, N, run, Trace::discard(out))
        };
        let t0 = std::time::Instant::now();
        let outcome = engine.run(&mut core, steps, progress);
        let wall = t0.elapsed().as_secs_f64();
        Ok(core.finish(outcome, wall))
    })
}
