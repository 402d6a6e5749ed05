//! The simulated plant: true dynamics, friction, disturbance, integrator and
//! the zero-order hold of the actuation (docs/ARCHITECTURE.md, the time model).
//!
//! The plant integrates on the fixed substep grid `n·h` and, in addition,
//! splits an integrator step exactly at every instant at which its input
//! changes: each actuation's `apply_at` and mid-period torque switches
//! (actuator fault onsets and ends, [`Actuation::switch_at`]), each model
//! switch, each disturbance step instant and the sampling instant it
//! integrates to. Within a segment the torque and the model are
//! constant, so the result depends on `h` only through the integrator's
//! error. An [`Actuation`] takes effect exactly at its `apply_at`; until then
//! the previous torque is held. Actuations are applied in order; a dropped
//! one is ignored (the last torque is held).
//!
//! With a [`Drive`] the actuation is the motors' torque command, and the
//! rigid body gets the torque the motors apply: the drive steps on its own
//! grid as well, and over each segment both parts start from the same
//! instant's state (the drive's torque and the joint velocity are held).

use bus::{Actuation, DriveState, Header, Sensors, Time, joints, secs, to_vector};

use crate::disturbance::Disturbance;
use crate::drive::{Drive, Rotor};
use crate::friction::Friction;
use crate::integrator::Integrator;
use crate::{Dynamics, Vector};

/// Capacity of the queue of actuations not yet due.
pub const QUEUE: usize = 64;

/// Room of the queue: the actuations plus their mid-period switches.
const RING: usize = QUEUE + 4 * bus::SWITCHES;

/// A model change at a given instant (e.g. docs/papers/002.md's payload step).
pub struct ModelSwitch<const N: usize> {
    /// Instant of the change (ns).
    pub at: Time,
    /// The model from then on.
    pub model: Box<dyn Dynamics<N>>,
}

/// What stands in for cosim's rigid body, friction, disturbance and
/// integrator: a model of the whole plant from elsewhere (an FMU), stepped
/// over each segment under its torque.
pub trait Body<const N: usize>: Send {
    /// From `t` by `dt` (ns) under `tau`, held: the state `(q, q̇)` at `t + dt`.
    fn step(&mut self, t: Time, dt: Time, tau: &Vector<N>) -> Result<(Vector<N>, Vector<N>), String>;
}

/// The plant of an `N`-joint robot.
pub struct Plant<const N: usize> {
    model: Box<dyn Dynamics<N>>,
    switches: Vec<ModelSwitch<N>>,
    next_switch: usize,
    friction: Friction<N>,
    disturbance: Disturbance<N>,
    /// The last `(t, D(t))`: an integrator step often ends at the instant
    /// the next one starts at (and RK4's middle stages share one). Cleared
    /// when a disturbance step switches.
    last_d: (f64, Vector<N>),
    /// The motors between the actuation and the rigid body; none: ideal.
    drive: Option<Drive<N>>,
    integrator: Integrator,
    /// Steps the state instead of `model` and `integrator`, if given.
    body: Option<Box<dyn Body<N>>>,
    /// Why the body could not step; the plant stays where it failed.
    failure: Option<String>,
    substep: Time,
    t: Time,
    q: Vector<N>,
    qd: Vector<N>,
    tau: Vector<N>,
    queue: [(Time, Vector<N>); RING],
    head: usize,
    len: usize,
    run: u64,
}

impl<const N: usize> Plant<N> {
    /// A plant at `t = 0` in state `(q0, qd0)` with zero torque.
    pub fn new(
        model: Box<dyn Dynamics<N>>,
        friction: Friction<N>,
        disturbance: Disturbance<N>,
        integrator: Integrator,
        substep: Time,
        q0: Vector<N>,
        qd0: Vector<N>,
    ) -> Self {
        assert!(substep > 0, "plant substep must be positive");
        Plant {
            model,
            switches: Vec::new(),
            next_switch: 0,
            friction,
            disturbance,
            last_d: (f64::NAN, Vector::zeros()),
            drive: None,
            integrator,
            body: None,
            failure: None,
            substep,
            t: 0,
            q: q0,
            qd: qd0,
            tau: Vector::zeros(),
            queue: [(0, Vector::zeros()); RING],
            head: 0,
            len: 0,
            run: 0,
        }
    }

    /// Adds model changes (sorted by time here, once).
    pub fn with_switches(mut self, mut switches: Vec<ModelSwitch<N>>) -> Self {
        switches.sort_by_key(|s| s.at);
        self.switches = switches;
        self
    }

    /// Puts `drive` between the actuation and the rigid body: the actuation
    /// is its torque command, and the rotors' reflected inertia adds to the
    /// model's (and to every model switch's) `M`.
    pub fn with_drive(self, drive: Drive<N>) -> Self {
        let inertia = drive.reflected_inertia();
        let rotor = |inner| Box::new(Rotor { inner, inertia }) as Box<dyn Dynamics<N>>;
        let switches = self.switches.into_iter().map(|s| ModelSwitch { at: s.at, model: rotor(s.model) }).collect();
        Plant { model: rotor(self.model), switches, drive: Some(drive), ..self }
    }

    /// Steps `body` from `(q0, q̇0)` instead of the model, friction,
    /// disturbance and integrator (which it then ignores), on the same
    /// segments.
    pub fn with_body(self, body: Box<dyn Body<N>>, q0: Vector<N>, qd0: Vector<N>) -> Self {
        Plant { body: Some(body), q: q0, qd: qd0, ..self }
    }

    /// Why the plant stopped, from the instant on: "at t = … s: …" (the
    /// body or an external drive failed to step there, and the plant stays
    /// at [`Plant::time`]).
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    /// Sets the run hash written into the sensor headers.
    pub fn with_run(mut self, run: u64) -> Self {
        self.run = run;
        self
    }

    /// Current simulated time.
    pub fn time(&self) -> Time {
        self.t
    }

    /// Current state `(q, q̇)`.
    pub fn state(&self) -> (Vector<N>, Vector<N>) {
        (self.q, self.qd)
    }

    /// The torque being applied now: the drive's, or the actuation's.
    pub fn applied(&self) -> Vector<N> {
        self.drive.as_ref().map_or(self.tau, Drive::torque)
    }

    /// The true state as a sensor message for step `k`.
    pub fn sense(&self, k: u64) -> Sensors {
        let finite = self.q.iter().chain(self.qd.iter()).all(|v| v.is_finite());
        let drive = self.drive.as_ref().map_or(DriveState::default(), |d| DriveState {
            current: joints(&d.current()),
            voltage: joints(&d.voltage()),
            tau: joints(&d.torque()),
        });
        Sensors {
            h: Header::new(self.run, k, self.t),
            dof: N as u32,
            diverged: (!finite) as u32,
            q: joints(&self.q),
            qd: joints(&self.qd),
            drive,
        }
    }

    /// Queues an actuation and its mid-period switches (a dropped one is
    /// ignored). It cancels what earlier actuations queued at or after its
    /// `apply_at` (their switches for a command it replaces).
    pub fn push(&mut self, act: &Actuation) {
        if act.dropped != 0 {
            return;
        }
        while self.len > 0 && self.queue[(self.head + self.len - 1) % RING].0 >= act.apply_at {
            self.len -= 1;
        }
        self.enqueue(act.apply_at, to_vector::<N>(&act.tau));
        for i in 0..(act.switches as usize).min(bus::SWITCHES) {
            self.enqueue(act.switch_at[i], to_vector::<N>(&act.switch_tau[i]));
        }
    }

    fn enqueue(&mut self, at: Time, tau: Vector<N>) {
        if at <= self.t {
            // Due now: it replaces everything queued before it.
            self.len = 0;
            self.tau = tau;
            return;
        }
        if self.len == RING {
            // Full: the oldest pending torque takes effect now.
            self.tau = self.queue[self.head].1;
            self.head = (self.head + 1) % RING;
            self.len -= 1;
        }
        self.queue[(self.head + self.len) % RING] = (at, tau);
        self.len += 1;
    }

    fn apply_due(&mut self) {
        while self.len > 0 && self.queue[self.head].0 <= self.t {
            self.tau = self.queue[self.head].1;
            self.head = (self.head + 1) % RING;
            self.len -= 1;
        }
        if self.disturbance.enter(self.t) {
            self.last_d.0 = f64::NAN;
        }
        if let Some(d) = &mut self.drive {
            d.enter(self.t);
        }
        while self.next_switch < self.switches.len() && self.switches[self.next_switch].at <= self.t {
            std::mem::swap(&mut self.model, &mut self.switches[self.next_switch].model);
            self.next_switch += 1;
        }
    }

    /// Joint acceleration `M⁻¹(τ − Cq̇ − G − F − D)` at `(t, q, q̇)` under
    /// torque `tau`; NaN when `M` is not positive definite.
    pub fn acceleration(&self, t: f64, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        forward_dynamics(&*self.model, &self.friction, &self.disturbance, t, q, qd, tau)
    }

    /// Integrates to `until`, applying due actuations and model switches at
    /// their exact instants: each integrator step ends at the next substep
    /// grid point `n·h`, the next pending `apply_at` or torque switch, the
    /// next model switch, the next disturbance step instant or `until`,
    /// whichever comes first.
    pub fn advance_to(&mut self, until: Time) {
        self.apply_due();
        while self.t < until && self.failure.is_none() {
            let grid = (self.t.div_euclid(self.substep) + 1) * self.substep;
            let mut end = until.min(grid);
            if self.len > 0 {
                end = end.min(self.queue[self.head].0);
            }
            if let Some(s) = self.switches.get(self.next_switch) {
                end = end.min(s.at);
            }
            if let Some(e) = self.disturbance.next_edge(self.t) {
                end = end.min(e);
            }
            if let Some(d) = &self.drive {
                end = end.min(d.next_step(self.t));
            }
            let dt = end - self.t;
            let tau = self.applied();
            let (q, qd) = match &mut self.body {
                Some(body) => match body.step(self.t, dt, &tau) {
                    Ok(state) => state,
                    Err(e) => {
                        self.failure = Some(format!("at t = {} s: {e}", secs(self.t)));
                        return;
                    }
                },
                None => {
                    let (model, friction, dist, d) = (&*self.model, &self.friction, &self.disturbance, &mut self.last_d);
                    self.integrator.step(secs(self.t), secs(dt), &self.q, &self.qd, |t, q, v| {
                        if t != d.0 {
                            *d = (t, dist.at(t));
                        }
                        dynamics_under(model, friction, &d.1, q, v, &tau)
                    })
                }
            };
            // The drive over the same segment, from the same instant's state.
            if let Some(d) = &mut self.drive
                && let Err(e) = d.advance(self.t, dt, &self.tau, &self.qd)
            {
                self.failure = Some(format!("at t = {} s: the drive: {e}", secs(self.t)));
                return;
            }
            self.q = q;
            self.qd = qd;
            self.t = end;
            self.apply_due();
        }
    }

    /// Queues `act`, integrates to `until` and senses step `k`.
    pub fn advance(&mut self, act: &Actuation, until: Time, k: u64) -> Sensors {
        self.push(act);
        self.advance_to(until);
        self.sense(k)
    }
}

/// `q̈ = M⁻¹(τ − C q̇ − G − F(q̇) − D(t))` by Cholesky.
#[inline]
pub fn forward_dynamics<const N: usize>(
    model: &dyn Dynamics<N>,
    friction: &Friction<N>,
    disturbance: &Disturbance<N>,
    t: f64,
    q: &Vector<N>,
    qd: &Vector<N>,
    tau: &Vector<N>,
) -> Vector<N> {
    dynamics_under(model, friction, &disturbance.at(t), q, qd, tau)
}

/// [`forward_dynamics`] under the disturbance torque `d` already evaluated.
#[inline]
fn dynamics_under<const N: usize>(
    model: &dyn Dynamics<N>,
    friction: &Friction<N>,
    d: &Vector<N>,
    q: &Vector<N>,
    qd: &Vector<N>,
    tau: &Vector<N>,
) -> Vector<N> {
    let terms = model.terms(q, qd);
    let rhs = tau - terms.cqd - terms.g - friction.torque(qd) - d;
    model.solve_mass(&terms.m, &rhs).unwrap_or_else(|| Vector::repeat(f64::NAN))
}
