//! The control-law interface and the controller that owns a reference.

use bus::{AUX, Command, Estimate, Header, joints, secs, to_vector};
use plant::{Dynamics, Vector};

use crate::reference::{RefPoint, Reference};

/// What a law returns each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<const N: usize> {
    /// Commanded torque (N·m).
    pub tau: Vector<N>,
    /// Sliding variable (or the law's main error signal).
    pub s: Vector<N>,
    /// Law-specific diagnostics, named by [`Law::aux_names`].
    pub aux: [f64; AUX],
}

impl<const N: usize> Output<N> {
    /// An output with no sliding variable and no diagnostics.
    pub fn torque(tau: Vector<N>) -> Self {
        Output { tau, s: Vector::zeros(), aux: [0.0; AUX] }
    }
}

/// `τ = M(q) v + C(q, q̇) q̇ + G(q)` on `model`: the torque that gives the
/// virtual acceleration `v` if the model is exact.
#[inline]
pub fn computed_torque<const N: usize>(model: &dyn Dynamics<N>, q: &Vector<N>, qd: &Vector<N>, v: &Vector<N>) -> Vector<N> {
    let t = model.terms(q, qd);
    t.m * v + t.cqd + t.g
}

/// A control law: maps the estimated state and the reference to a torque,
/// advancing its adaptive states by one control period.
pub trait Law<const N: usize>: Send {
    /// One control step at time `t` (s) with estimate `(q, q̇)`.
    fn update(&mut self, t: f64, q: &Vector<N>, qd: &Vector<N>, r: &RefPoint<N>) -> Output<N>;
    /// Names of the diagnostics in [`Output::aux`].
    fn aux_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Why the law could not compute its last output, from the instant on
    /// ("at t = … s: …"); a law from elsewhere (an FMU) may fail.
    fn failure(&self) -> Option<&str> {
        None
    }
}

/// A law together with the reference it tracks.
pub struct Controller<const N: usize> {
    reference: Reference<N>,
    law: Box<dyn Law<N>>,
    run: u64,
}

impl<const N: usize> Controller<N> {
    /// A controller tracking `reference` with `law`.
    pub fn new(reference: Reference<N>, law: Box<dyn Law<N>>, run: u64) -> Self {
        Controller { reference, law, run }
    }

    /// The reference at `t`.
    pub fn reference(&self, t: f64) -> RefPoint<N> {
        self.reference.at(t)
    }

    /// Names of the law's diagnostics.
    pub fn aux_names(&self) -> &'static [&'static str] {
        self.law.aux_names()
    }

    /// Why the law stopped: see [`Law::failure`].
    pub fn failure(&self) -> Option<&str> {
        self.law.failure()
    }

    /// One step: the command for estimate `x`.
    pub fn update(&mut self, x: &Estimate) -> Command {
        let t = secs(x.h.t);
        let r = self.reference.at(t);
        let q = to_vector::<N>(&x.q);
        let qd = to_vector::<N>(&x.qd);
        let out = self.law.update(t, &q, &qd, &r);
        Command {
            h: Header::new(self.run, x.h.step, x.h.t),
            dof: N as u32,
            _pad: 0,
            tau: joints(&out.tau),
            qref: joints(&r.q),
            qdref: joints(&r.qd),
            s: joints(&out.s),
            aux: out.aux,
        }
    }
}
