//! A user's node, in Rust (and, through the Python package, in Python):
//! [`ControllerNode`] and [`ObserverNode`] answer each step by hand;
//! [`run_law`] and [`run_observer`] run a [`Law`] or an [`Observer`] as
//! the built-in nodes run theirs.

use crate::NodeError;
use crate::shell::{Ports, Shell, next, publish};
use crate::transport::{RecvError, StepIn, StepOut, Wake};
use crate::view::RunView;
use bus::{Command, Estimate, Measurement, Role, StepMessage, control, status};

/// One control step as an external controller sees it: the estimate and
/// the reference at `t` (slices of `dof` entries; fixed-size, no heap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Control step `k`.
    pub k: u64,
    /// The sampling instant of step `k` (s): `k · period`, plus the
    /// step's draw of `timing.jitter` when the scenario sets one.
    pub t: f64,
    t_ns: bus::Time,
    dof: usize,
    q: bus::Joints,
    qd: bus::Joints,
    q_ref: bus::Joints,
    qd_ref: bus::Joints,
    qdd_ref: bus::Joints,
}

impl Step {
    /// Joint count.
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Estimated positions q̂ (rad).
    pub fn q(&self) -> &[f64] {
        &self.q[..self.dof]
    }
    /// Estimated velocities q̂̇ (rad/s).
    pub fn qd(&self) -> &[f64] {
        &self.qd[..self.dof]
    }
    /// Reference positions q_ref(t) (rad).
    pub fn q_ref(&self) -> &[f64] {
        &self.q_ref[..self.dof]
    }
    /// Reference velocities q̇_ref(t) (rad/s).
    pub fn qd_ref(&self) -> &[f64] {
        &self.qd_ref[..self.dof]
    }
    /// Reference accelerations q̈_ref(t) (rad/s²).
    pub fn qdd_ref(&self) -> &[f64] {
        &self.qdd_ref[..self.dof]
    }
}

/// The nominal model's terms at one state (`UncertaintySpec::nominal_model`:
/// what a model-based built-in law uses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelTerms {
    /// Joint count: `m[i][j]`, `cqd[i]`, `g[i]` for `i, j < dof`.
    pub dof: usize,
    /// Inertia matrix M(q), row-major.
    pub m: [[f64; bus::MAX_DOF]; bus::MAX_DOF],
    /// Coriolis and centripetal torque C(q, q̇) q̇.
    pub cqd: bus::Joints,
    /// Gravity torque G(q).
    pub g: bus::Joints,
}

/// The reference and nominal model of a scenario with the joint count erased.
trait Plan: Send {
    fn reference(&self, t: f64, step: &mut Step);
    fn terms(&self, q: &[f64], qd: &[f64]) -> ModelTerms;
}

struct Typed<const N: usize> {
    reference: controller::reference::Reference<N>,
    nominal: Box<dyn plant::Dynamics<N>>,
}

impl<const N: usize> Plan for Typed<N> {
    fn reference(&self, t: f64, step: &mut Step) {
        let r = self.reference.at(t);
        step.q_ref = bus::joints(&r.q);
        step.qd_ref = bus::joints(&r.qd);
        step.qdd_ref = bus::joints(&r.qdd);
    }

    fn terms(&self, q: &[f64], qd: &[f64]) -> ModelTerms {
        let q = plant::Vector::<N>::from_fn(|i, _| q[i]);
        let qd = plant::Vector::<N>::from_fn(|i, _| qd[i]);
        let t = self.nominal.terms(&q, &qd);
        let mut m = [[0.0; bus::MAX_DOF]; bus::MAX_DOF];
        for i in 0..N {
            for j in 0..N {
                m[i][j] = t.m[(i, j)];
            }
        }
        ModelTerms { dof: N, m, cqd: bus::joints(&t.cqd), g: bus::joints(&t.g) }
    }
}

/// The run a user's node joined, as the supervisor sent it: what
/// [`ControllerNode`] and [`ObserverNode`] both deref to.
pub struct JoinedRun {
    view: RunView,
    toml: String,
}

impl JoinedRun {
    /// What this node reads of the run: joint count, period, steps,
    /// placement, robot, nominal model and reference.
    pub fn view(&self) -> &RunView {
        &self.view
    }

    /// The scenario as resolved TOML text (what `config.toml` holds): a
    /// node's own keys are read from it (or passed in its `command`).
    pub fn scenario_toml(&self) -> &str {
        &self.toml
    }

    /// Joint count of the robot.
    pub fn dof(&self) -> usize {
        self.view.dof
    }

    /// Control period (s): the step of every node.
    pub fn period(&self) -> f64 {
        self.view.period
    }
}

/// The run named by `COSIM_RUN` (set by `cosim run`) for a node of `table`.
fn run_from_env(table: &'static str) -> Result<String, UserNodeError> {
    std::env::var("COSIM_RUN").map_err(|_| UserNodeError::NoRun { table })
}

/// A user's node after the handshake: the step channels of its role and
/// the step it is at (what [`ControllerNode`] and [`ObserverNode`] share).
struct Member<I: StepMessage, O: StepMessage> {
    shell: Shell,
    input: StepIn<I>,
    output: StepOut<O>,
    run: JoinedRun,
    steps: u64,
    k: u64,
    done: bool,
}

impl<I: StepMessage, O: StepMessage> Member<I, O> {
    /// Joins run `run_id` as `role`: HELLO, CONFIG, `prepare` (what the
    /// node needs of the scenario, and the text of its READY), READY,
    /// START. A failure is reported to the supervisor and returned.
    fn join<X>(
        run_id: &str,
        role: Role,
        ports: fn(Ports) -> (StepIn<I>, StepOut<O>),
        prepare: impl FnOnce(&JoinedRun) -> Result<(X, String), NodeError>,
    ) -> Result<(Self, X), NodeError> {
        crate::transport::quiet_iceoryx();
        let shell = Shell::join(run_id, role, Wake::Block)?;
        let handshake = || -> Result<_, NodeError> {
            shell.say(status::HELLO, 0, "");
            let toml = shell.config()?;
            let view = RunView::parse(&toml)?;
            let (input, output) = ports(Ports::open(&shell.graph, role, &view.placement)?);
            let run = JoinedRun { toml, view };
            let (x, ready) = prepare(&run)?;
            let steps = run.view.steps;
            shell.say(status::READY, 0, &ready);
            shell.wait_control(control::START)?;
            Ok((input, output, run, steps, x))
        };
        match handshake() {
            Ok((input, output, run, steps, x)) => Ok((Member { shell, input, output, run, steps, k: 0, done: false }, x)),
            Err(e) => {
                shell.say(status::ERROR, 0, &e.to_string());
                Err(e)
            }
        }
    }

    /// The next step's message (`what`, sent by `from`), or `None` once the
    /// run is over (the node has then said BYE).
    fn next(&mut self, what: &'static str, from: &'static str) -> Result<Option<I>, NodeError> {
        if self.done {
            return Ok(None);
        }
        if self.k > self.steps {
            return self.finish(None);
        }
        match next(&self.shell, &self.input, what, from, self.k) {
            Ok(Some(m)) => Ok(Some(m)),
            Ok(None) => self.finish(None),
            Err(e) => self.finish(Some(e)),
        }
    }

    /// Publishes the reply to step `k` and moves on to the next step.
    fn send(&mut self, msg: O, k: u64) -> Result<(), NodeError> {
        publish(&self.shell, &self.output, msg, k).map_err(|e| self.fail(e))?;
        self.k += 1;
        Ok(())
    }

    fn fail(&mut self, why: impl std::fmt::Display) -> NodeError {
        let text = format!("step {}: {why}", self.k);
        self.shell.say(status::ERROR, self.k, &text);
        self.done = true;
        NodeError::User(text)
    }

    fn finish(&mut self, err: Option<NodeError>) -> Result<Option<I>, NodeError> {
        self.done = true;
        if let Some(e) = err {
            self.shell.say(status::ERROR, self.k, &e.to_string());
            return Err(e);
        }
        // The run is over: wait for the supervisor's stop, then leave.
        match self.shell.wait_control(u32::MAX) {
            Err(RecvError::Stopped(_)) | Ok(_) => {}
            Err(e) => return Err(e.into()),
        }
        self.shell.say(status::BYE, self.k, "");
        Ok(None)
    }
}

/// Why a user's node (controller or observer) could not take part in the run.
#[derive(Debug, thiserror::Error)]
pub enum UserNodeError {
    /// The protocol or the scenario failed.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// `COSIM_RUN` is not set: the program was not started by `cosim run`.
    #[error("COSIM_RUN is not set: start this program through a scenario with [{table}] kind = \"external\"")]
    NoRun {
        /// The scenario table that names the program.
        table: &'static str,
    },
    /// A reply had more values than a message carries.
    #[error("{what} has {got} values, at most {max}")]
    TooLong {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The most a message carries.
        max: usize,
    },
    /// `reply` came without a step to answer.
    #[error("reply without a step: take one with next() first")]
    NoStep,
}

/// The error of a [`ControllerNode`].
pub type ControllerError = UserNodeError;
/// The error of an [`ObserverNode`].
pub type ObserverError = UserNodeError;

/// A user's controller node (issue 16): joins a run started by `cosim run`
/// with `[controller] kind = "external"`, then answers each step.
///
/// ```no_run
/// let mut node = node::ControllerNode::from_env()?;
/// while let Some(step) = node.next() {
///     let step = step?;
///     let tau: Vec<f64> = (0..step.dof()).map(|i| -100.0 * (step.q()[i] - step.q_ref()[i])).collect();
///     node.reply(&tau)?;
/// }
/// # Ok::<(), node::ControllerError>(())
/// ```
///
/// Every call maps one-to-one onto a later Python binding: plain slices in
/// and out, the scenario as TOML text.
pub struct ControllerNode {
    member: Member<Estimate, Command>,
    plan: Box<dyn Plan>,
    pending: Option<Step>,
    /// How many diagnostics the READY named (the most a reply may carry).
    aux: usize,
    /// The steps are over (the run ended, or a step failed).
    ended: bool,
}

impl std::ops::Deref for ControllerNode {
    type Target = JoinedRun;
    fn deref(&self) -> &JoinedRun {
        &self.member.run
    }
}

/// `Iterator` for a user's node type `$node` of steps `$step`: the steps
/// to answer, until the run is over (the node has then said BYE). A
/// protocol failure is reported to the supervisor, yielded once, and ends
/// the steps.
macro_rules! steps {
    ($node:ty, $step:ty) => {
        impl Iterator for $node {
            type Item = Result<$step, UserNodeError>;

            fn next(&mut self) -> Option<Self::Item> {
                if self.ended {
                    return None;
                }
                let r = self.step().transpose();
                self.ended = !matches!(r, Some(Ok(_)));
                r
            }
        }

        impl std::iter::FusedIterator for $node {}
    };
}

steps!(ControllerNode, Step);

impl ControllerNode {
    /// Joins the run named by `COSIM_RUN` (set by `cosim run`).
    pub fn from_env() -> Result<Self, ControllerError> {
        Self::from_env_with_aux(&[])
    }

    /// [`ControllerNode::from_env`] for a law that reports diagnostics
    /// named `aux_names` ([`ControllerNode::join_with_aux`]).
    pub fn from_env_with_aux(aux_names: &[&str]) -> Result<Self, ControllerError> {
        Self::join_with_aux(&run_from_env("controller")?, aux_names)
    }

    /// Joins run `run_id` as its controller: HELLO, CONFIG, READY, START.
    /// Returns once the first step may be asked for.
    pub fn join(run_id: &str) -> Result<Self, ControllerError> {
        Self::join_with_aux(run_id, &[])
    }

    /// [`ControllerNode::join`] for a law whose replies
    /// ([`ControllerNode::reply_with_aux`]) carry diagnostics named
    /// `aux_names`: the READY names them and the trace records them as
    /// columns of those names (the rules: [`bus::check_aux_names`]).
    pub fn join_with_aux(run_id: &str, aux_names: &[&str]) -> Result<Self, ControllerError> {
        // Bad names end the run from the handshake, reported to the supervisor.
        Ok(Self::join_preparing(run_id, |_| Ok(((), bus::aux_names_text(aux_names).map_err(NodeError::User)?)))?.0)
    }

    /// Joins run `run_id`, with `prepare` giving what the node needs of the
    /// run and its diagnostic names before READY.
    fn join_preparing<X>(
        run_id: &str,
        prepare: impl FnOnce(&JoinedRun) -> Result<(X, String), NodeError>,
    ) -> Result<(Self, X), ControllerError> {
        let take = |p: Ports| match p {
            Ports::Controller(Some(i), Some(o)) => (i, o),
            _ => unreachable!("a controller's ports"),
        };
        let (member, (plan, x, aux)) = Member::join(run_id, Role::Controller, take, |run| {
            let v = run.view();
            let plan: Box<dyn Plan> =
                bus::with_dof!(v.dof, N => Box::new(Typed::<N> { reference: v.reference::<N>()?, nominal: v.nominal::<N>()? }));
            let (x, ready) = prepare(run)?;
            let aux = bus::aux_names_of(&ready).map_err(NodeError::User)?.len();
            Ok(((plan, x, aux), ready))
        })?;
        Ok((ControllerNode { member, plan, pending: None, aux, ended: false }, x))
    }

    /// The next step to answer, or `None` once the run is over (the node
    /// has then said BYE). A protocol failure is reported to the
    /// supervisor and returned.
    fn step(&mut self) -> Result<Option<Step>, ControllerError> {
        let Some(e) = self.member.next("Estimate", "observer")? else { return Ok(None) };
        let t = bus::secs(e.h.t);
        let mut step = Step {
            k: self.member.k,
            t,
            t_ns: e.h.t,
            dof: self.member.run.dof(),
            q: e.q,
            qd: e.qd,
            q_ref: [0.0; bus::MAX_DOF],
            qd_ref: [0.0; bus::MAX_DOF],
            qdd_ref: [0.0; bus::MAX_DOF],
        };
        self.plan.reference(t, &mut step);
        self.pending = Some(step);
        Ok(Some(step))
    }

    /// Answers the current step with torque `tau` (N·m, one per joint).
    pub fn reply(&mut self, tau: &[f64]) -> Result<(), ControllerError> {
        self.reply_with(tau, &[])
    }

    /// Answers the current step with torque `tau` and the law's sliding
    /// variable (or main error signal) `s`, recorded as the trace's `s*`
    /// (zero where `s` is shorter). A `tau` of another length than the
    /// robot's is sent as it is: the supervisor ends the run naming the step.
    pub fn reply_with(&mut self, tau: &[f64], s: &[f64]) -> Result<(), ControllerError> {
        self.reply_with_aux(tau, s, &[])
    }

    /// [`ControllerNode::reply_with`] with the law's diagnostics `aux`, one
    /// value per name given to [`ControllerNode::join_with_aux`] (zero
    /// where `aux` is shorter), recorded in the trace's columns of those names.
    pub fn reply_with_aux(&mut self, tau: &[f64], s: &[f64], aux: &[f64]) -> Result<(), ControllerError> {
        for (what, v, max) in [("tau", tau, bus::MAX_DOF), ("s", s, bus::MAX_DOF), ("aux", aux, self.aux)] {
            if v.len() > max {
                return Err(ControllerError::TooLong { what, got: v.len(), max });
            }
        }
        self.answer(tau, s, aux)
    }

    /// Writes Command(k) for the pending step; the lengths are checked by the caller.
    fn answer(&mut self, tau: &[f64], s: &[f64], aux: &[f64]) -> Result<(), ControllerError> {
        let step = self.pending.take().ok_or(ControllerError::NoStep)?;
        let run = self.member.shell.run;
        let mut c = Command { h: bus::Header::new(run, step.k, step.t_ns), dof: tau.len() as u32, _pad: 0, ..Command::default() };
        c.tau[..tau.len()].copy_from_slice(tau);
        c.s[..s.len()].copy_from_slice(s);
        c.aux[..aux.len()].copy_from_slice(aux);
        c.qref = step.q_ref;
        c.qdref = step.qd_ref;
        Ok(self.member.send(c, step.k)?)
    }

    /// The nominal model's M(q), C(q, q̇) q̇ and G(q) (`q`, `qd` of `dof` entries).
    pub fn model(&self, q: &[f64], qd: &[f64]) -> ModelTerms {
        self.plan.terms(q, qd)
    }

    /// Reports `why` to the supervisor (the run ends naming this node and
    /// the current step) and stops answering.
    pub fn fail(&mut self, why: impl std::fmt::Display) -> ControllerError {
        ControllerError::Node(self.member.fail(why))
    }
}

/// One control step as an external observer sees it: the measurement
/// after the sensor boundary (noise, faults, timing), slices of `dof`
/// entries (fixed-size, no heap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverStep {
    /// Control step `k`.
    pub k: u64,
    /// The sampling instant of step `k` (s): `k · period`, plus the
    /// step's draw of `timing.jitter` when the scenario sets one.
    pub t: f64,
    t_ns: bus::Time,
    dof: usize,
    held: u32,
    q: bus::Joints,
    qd: bus::Joints,
    tau: bus::Joints,
}

impl ObserverStep {
    /// Joint count.
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Measured positions q (rad).
    pub fn q(&self) -> &[f64] {
        &self.q[..self.dof]
    }
    /// Measured velocities q̇ (rad/s): what `kind = "pass_through"` passes on.
    pub fn qd(&self) -> &[f64] {
        &self.qd[..self.dof]
    }
    /// Torque applied over the previous period (N·m), for model-based observers.
    pub fn tau(&self) -> &[f64] {
        &self.tau[..self.dof]
    }
    /// Bit `i` set: joint `i`'s sample is held from a sensor dropout.
    pub fn held(&self) -> u32 {
        self.held
    }
}

pub use controller::law::{Law, Output};
pub use controller::reference::RefPoint;
pub use observer::Observer;
pub use plant::Vector;

/// Builds a user's [`Law`] for the joint count of the run it joined
/// (what [`run_law`] runs as the controller node).
pub trait LawBuilder {
    /// The law on `N` joints for `run` (its scenario, period); an error
    /// ends the run naming this node.
    fn build<const N: usize>(&self, run: &JoinedRun) -> Result<Box<dyn Law<N>>, String>;
}

/// Runs a user's [`Law`] as the controller node of the run named by
/// `COSIM_RUN`: joins it, builds the law for the robot's joint count, and
/// answers each step with the law's torque, sliding variable and
/// diagnostics, as the built-in controller node does for a built-in law.
///
/// ```no_run
/// use node::{JoinedRun, Law, LawBuilder, Output, RefPoint, Vector, run_law};
///
/// struct Pd<const N: usize> { kp: f64, kd: f64 }
///
/// impl<const N: usize> Law<N> for Pd<N> {
///     fn update(&mut self, _t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N> {
///         Output::torque(-self.kp * (q - r.q) - self.kd * (qd - r.qd))
///     }
/// }
///
/// struct Gains;
/// impl LawBuilder for Gains {
///     fn build<const N: usize>(&self, _run: &JoinedRun) -> Result<Box<dyn Law<N>>, String> {
///         Ok(Box::new(Pd::<N> { kp: 200.0, kd: 30.0 }))
///     }
/// }
///
/// run_law(&Gains)?;
/// # Ok::<(), node::ControllerError>(())
/// ```
///
/// The law is built before READY, so that the READY names its
/// diagnostics ([`Law::aux_names`]): the trace records them as columns.
pub fn run_law(builder: &impl LawBuilder) -> Result<(), ControllerError> {
    let id = run_from_env("controller")?;
    let (mut node, mut law) = ControllerNode::join_preparing(&id, |run| {
        let law: Box<dyn AnyLaw> = bus::with_dof!(run.dof(), N => Box::new(LawOf::<N>(builder.build::<N>(run).map_err(NodeError::User)?)));
        let names = bus::aux_names_text(law.aux_names()).map_err(NodeError::User)?;
        Ok((law, names))
    })?;
    while let Some(step) = node.next() {
        law.answer(&mut node, &step?)?;
    }
    Ok(())
}

/// A user's [`Law`] for the run's joint count, behind one type.
trait AnyLaw {
    fn aux_names(&self) -> &'static [&'static str];
    /// Answers `step` with the law's output.
    fn answer(&mut self, node: &mut ControllerNode, step: &Step) -> Result<(), ControllerError>;
}

struct LawOf<const N: usize>(Box<dyn Law<N>>);

impl<const N: usize> AnyLaw for LawOf<N> {
    fn aux_names(&self) -> &'static [&'static str] {
        self.0.aux_names()
    }

    fn answer(&mut self, node: &mut ControllerNode, step: &Step) -> Result<(), ControllerError> {
        let v = |x: &[f64]| Vector::<N>::from_column_slice(x);
        let r = RefPoint { q: v(step.q_ref()), qd: v(step.qd_ref()), qdd: v(step.qdd_ref()) };
        let out = self.0.update(step.t, &v(step.q()), &v(step.qd()), &r);
        node.answer(out.tau.as_slice(), out.s.as_slice(), &out.aux[..self.aux_names().len().min(bus::AUX)])
    }
}

/// Builds a user's [`Observer`] for the joint count of the run it joined
/// (what [`run_observer`] runs as the observer node).
pub trait ObserverBuilder {
    /// The observer on `N` joints for `run` (its scenario, period); an
    /// error ends the run naming this node.
    fn build<const N: usize>(&self, run: &JoinedRun) -> Result<Box<dyn Observer<N>>, String>;
}

/// Runs a user's [`Observer`] as the observer node of the run named by
/// `COSIM_RUN`: joins it, builds the observer for the robot's joint count,
/// and answers each measurement with its estimate, as the built-in observer
/// node does for a built-in observer (the same struct runs in-process
/// through `observer::Estimator::with`).
///
/// ```no_run
/// use node::{JoinedRun, Observer, ObserverBuilder, Vector, run_observer};
///
/// struct Measured;
/// impl<const N: usize> Observer<N> for Measured {
///     fn update(&mut self, q: &Vector<N>, qd: &Vector<N>, _tau: &Vector<N>) -> (Vector<N>, Vector<N>) {
///         (*q, *qd)
///     }
/// }
///
/// struct Build;
/// impl ObserverBuilder for Build {
///     fn build<const N: usize>(&self, _run: &JoinedRun) -> Result<Box<dyn Observer<N>>, String> {
///         Ok(Box::new(Measured))
///     }
/// }
///
/// run_observer(&Build)?;
/// # Ok::<(), node::ObserverError>(())
/// ```
pub fn run_observer(builder: &impl ObserverBuilder) -> Result<(), ObserverError> {
    let mut node = ObserverNode::from_env()?;
    let built = bus::with_dof!(node.dof(), N => builder.build::<N>(&node).map(|o| Box::new(ObserverOf::<N>(o)) as Box<dyn AnyObserver>));
    let mut observer = built.map_err(|e| node.fail(format_args!("{e}")))?;
    while let Some(step) = node.next() {
        observer.answer(&mut node, &step?)?;
    }
    Ok(())
}

/// A user's [`Observer`] for the run's joint count, behind one type.
trait AnyObserver {
    /// Answers `step` with the observer's estimate.
    fn answer(&mut self, node: &mut ObserverNode, step: &ObserverStep) -> Result<(), ObserverError>;
}

struct ObserverOf<const N: usize>(Box<dyn Observer<N>>);

impl<const N: usize> AnyObserver for ObserverOf<N> {
    fn answer(&mut self, node: &mut ObserverNode, step: &ObserverStep) -> Result<(), ObserverError> {
        let v = |x: &[f64]| Vector::<N>::from_column_slice(x);
        let (q, qd) = self.0.update(&v(step.q()), &v(step.qd()), &v(step.tau()));
        node.reply(q.as_slice(), qd.as_slice())
    }
}

/// A user's observer node (issue 16): joins a run started by `cosim run`
/// with `[observer] kind = "external"`, then answers each step's
/// measurement with the estimate q̂, q̂̇ that the controller gets.
///
/// ```no_run
/// let mut node = node::ObserverNode::from_env()?;
/// while let Some(step) = node.next() {
///     let step = step?;
///     let (q, qd) = (step.q().to_vec(), step.qd().to_vec());
///     node.reply(&q, &qd)?; // a pass-through observer
/// }
/// # Ok::<(), node::ObserverError>(())
/// ```
///
/// Like [`ControllerNode`], plain slices in and out for a Python binding.
pub struct ObserverNode {
    member: Member<Measurement, Estimate>,
    pending: Option<ObserverStep>,
    /// The measurements are over (the run ended, or a step failed).
    ended: bool,
}

impl std::ops::Deref for ObserverNode {
    type Target = JoinedRun;
    fn deref(&self) -> &JoinedRun {
        &self.member.run
    }
}

steps!(ObserverNode, ObserverStep);

impl ObserverNode {
    /// Joins the run named by `COSIM_RUN` (set by `cosim run`).
    pub fn from_env() -> Result<Self, ObserverError> {
        Self::join(&run_from_env("observer")?)
    }

    /// Joins run `run_id` as its observer: HELLO, CONFIG, READY, START.
    /// Returns once the first step may be asked for.
    pub fn join(run_id: &str) -> Result<Self, ObserverError> {
        let take = |p: Ports| match p {
            Ports::Observer(Some(i), Some(o)) => (i, o),
            _ => unreachable!("a local observer's ports"),
        };
        let (member, ()) = Member::join(run_id, Role::Observer, take, |_| Ok(((), String::new())))?;
        Ok(ObserverNode { member, pending: None, ended: false })
    }

    /// The next measurement to answer, or `None` once the run is over (the
    /// node has then said BYE). A protocol failure is reported to the
    /// supervisor and returned.
    fn step(&mut self) -> Result<Option<ObserverStep>, ObserverError> {
        let Some(m) = self.member.next("Measurement", "supervisor")? else { return Ok(None) };
        let step = ObserverStep {
            k: self.member.k,
            t: bus::secs(m.h.t),
            t_ns: m.h.t,
            dof: self.member.run.dof(),
            held: m.held,
            q: m.q,
            qd: m.qd,
            tau: m.tau,
        };
        self.pending = Some(step);
        Ok(Some(step))
    }

    /// Answers the current step with the estimate `q` (q̂, rad) and `qd`
    /// (q̂̇, rad/s), one value per joint each. An estimate of another length
    /// than the robot's, or with a non-finite value, is sent as it is: the
    /// supervisor ends the run naming this node and the step. `q` and `qd`
    /// of different lengths end it from here (reported the same way).
    pub fn reply(&mut self, q: &[f64], qd: &[f64]) -> Result<(), ObserverError> {
        for (what, v) in [("q", q), ("qd", qd)] {
            if v.len() > bus::MAX_DOF {
                return Err(ObserverError::TooLong { what, got: v.len(), max: bus::MAX_DOF });
            }
        }
        if q.len() != qd.len() {
            return Err(self.fail(format_args!("Estimate q has {} values, qd {}", q.len(), qd.len())));
        }
        let step = self.pending.take().ok_or(ObserverError::NoStep)?;
        let run = self.member.shell.run;
        let mut e = Estimate { h: bus::Header::new(run, step.k, step.t_ns), dof: q.len() as u32, ..Estimate::default() };
        e.q[..q.len()].copy_from_slice(q);
        e.qd[..qd.len()].copy_from_slice(qd);
        Ok(self.member.send(e, step.k)?)
    }

    /// Reports `why` to the supervisor (the run ends naming this node and
    /// the current step) and stops answering.
    pub fn fail(&mut self, why: impl std::fmt::Display) -> ObserverError {
        ObserverError::Node(self.member.fail(why))
    }
}
