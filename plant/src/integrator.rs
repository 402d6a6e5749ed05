//! Integrators of `q̇ = v, v̇ = a(t, q, v)` over one substep with the torque
//! held: explicit Euler (the papers' choice), semi-implicit Euler, classical
//! RK4 and an error-controlled Dormand–Prince 5(4) for reference runs. The
//! same methods (but semi-implicit Euler) integrate a first-order `ẋ = f(t, x)`
//! of a size known at run time ([`Integrator::step_states`]): a
//! model-exchange FMU's states.

use serde::{Deserialize, Serialize};

use crate::Vector;

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// `q ← q + h v`, `v ← v + h a(q, v)`.
    Euler,
    /// `v ← v + h a(q, v)`, `q ← q + h v_new`.
    SemiImplicitEuler,
    /// Classical 4th-order Runge–Kutta.
    #[default]
    Rk4,
    /// Dormand–Prince 5(4) with adaptive inner steps.
    Dopri5,
}

/// Tolerances of the adaptive method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { rtol: 1e-10, atol: 1e-12 }
    }
}

/// An integrator with its adaptive step memory.
#[derive(Clone, Copy, Debug)]
pub struct Integrator {
    /// The method.
    pub method: Method,
    /// Tolerances (Dormand–Prince only).
    pub tol: Tolerance,
    next_h: f64,
}

type State<const N: usize> = (Vector<N>, Vector<N>);

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const B5: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
const B4: [f64; 7] = [5179.0 / 57600.0, 0.0, 7571.0 / 16695.0, 393.0 / 640.0, -92097.0 / 339200.0, 187.0 / 2100.0, 1.0 / 40.0];

/// The stage vectors of [`Integrator::step_states`] for `n` states,
/// allocated once so that no step allocates.
#[derive(Clone, Debug)]
pub struct Stages {
    k: [Vec<f64>; 7],
    x: Vec<f64>,
    x5: Vec<f64>,
}

impl Stages {
    /// Stages for `n` states.
    pub fn new(n: usize) -> Self {
        Stages { k: std::array::from_fn(|_| vec![0.0; n]), x: vec![0.0; n], x5: vec![0.0; n] }
    }
}

impl Integrator {
    /// A new integrator.
    pub fn new(method: Method, tol: Tolerance) -> Self {
        Integrator { method, tol, next_h: 0.0 }
    }

    /// Advances `(q, v)` from `t` by `dt` with acceleration `a(t, q, v)`.
    #[inline]
    pub fn step<const N: usize>(
        &mut self,
        t: f64,
        dt: f64,
        q: &Vector<N>,
        v: &Vector<N>,
        mut a: impl FnMut(f64, &Vector<N>, &Vector<N>) -> Vector<N>,
    ) -> State<N> {
        match self.method {
            Method::Euler => {
                let acc = a(t, q, v);
                (q + v * dt, v + acc * dt)
            }
            Method::SemiImplicitEuler => {
                let v1 = v + a(t, q, v) * dt;
                (q + v1 * dt, v1)
            }
            Method::Rk4 => rk4(t, dt, q, v, &mut a),
            Method::Dopri5 => self.dopri5(t, dt, q, v, &mut a),
        }
    }

    /// Advances the first-order state `x` from `t` by `dt` with
    /// `f(t, x, ẋ)` writing the derivative, by the same arithmetic as
    /// [`Integrator::step`] on `(q, v)`. Semi-implicit Euler needs that
    /// split: its callers refuse it (here it would be explicit Euler).
    /// The first error of `f` stops the step.
    pub fn step_states<E>(
        &mut self,
        t: f64,
        dt: f64,
        x: &mut [f64],
        s: &mut Stages,
        mut f: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = x.len();
        let Stages { k, x: xs, x5 } = s;
        match self.method {
            Method::Euler | Method::SemiImplicitEuler => {
                f(t, x, &mut k[0])?;
                for i in 0..n {
                    x[i] += k[0][i] * dt;
                }
            }
            Method::Rk4 => {
                let h2 = dt * 0.5;
                f(t, x, &mut k[0])?;
                for (stage, (time, h)) in [(t + h2, h2), (t + h2, h2), (t + dt, dt)].into_iter().enumerate() {
                    for i in 0..n {
                        xs[i] = x[i] + k[stage][i] * h;
                    }
                    f(time, xs, &mut k[stage + 1])?;
                }
                let s6 = dt / 6.0;
                for i in 0..n {
                    x[i] += (k[0][i] + (k[1][i] + k[2][i]) * 2.0 + k[3][i]) * s6;
                }
            }
            Method::Dopri5 => {
                let (mut t, end) = (t, t + dt);
                let mut h = if self.next_h > 0.0 { self.next_h.min(dt) } else { dt };
                let mut guard = 0;
                while end - t > 1e-15 * dt.max(1.0) {
                    h = h.min(end - t);
                    for stage in 0..7 {
                        xs.copy_from_slice(x);
                        for j in 0..stage {
                            for i in 0..n {
                                xs[i] += k[j][i] * (h * A[stage][j]);
                            }
                        }
                        f(t + C[stage] * h, xs, &mut k[stage])?;
                    }
                    let mut err: f64 = 0.0;
                    for i in 0..n {
                        let (mut v5, mut e) = (x[i], 0.0);
                        for stage in 0..7 {
                            v5 += k[stage][i] * (h * B5[stage]);
                            e += k[stage][i] * (h * (B5[stage] - B4[stage]));
                        }
                        x5[i] = v5;
                        let scale = self.tol.atol + self.tol.rtol * x[i].abs().max(v5.abs());
                        err = err.max((e / scale).abs());
                    }
                    guard += 1;
                    if !err.is_finite() || guard > 100_000 {
                        x.copy_from_slice(x5);
                        return Ok(());
                    }
                    if err <= 1.0 {
                        t += h;
                        x.copy_from_slice(x5);
                    }
                    let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
                    h *= factor;
                }
                self.next_h = h;
            }
        }
        Ok(())
    }

    fn dopri5<const N: usize>(
        &mut self,
        t0: f64,
        dt: f64,
        q0: &Vector<N>,
        v0: &Vector<N>,
        a: &mut impl FnMut(f64, &Vector<N>, &Vector<N>) -> Vector<N>,
    ) -> State<N> {
        let (mut q, mut v) = (*q0, *v0);
        let mut t = t0;
        let end = t0 + dt;
        let mut h = if self.next_h > 0.0 { self.next_h.min(dt) } else { dt };
        let mut guard = 0;
        while end - t > 1e-15 * dt.max(1.0) {
            h = h.min(end - t);
            let mut kq = [Vector::<N>::zeros(); 7];
            let mut kv = [Vector::<N>::zeros(); 7];
            for s in 0..7 {
                let mut qs = q;
                let mut vs = v;
                for j in 0..s {
                    qs += kq[j] * (h * A[s][j]);
                    vs += kv[j] * (h * A[s][j]);
                }
                kq[s] = vs;
                kv[s] = a(t + C[s] * h, &qs, &vs);
            }
            let mut q5 = q;
            let mut v5 = v;
            let mut eq = Vector::<N>::zeros();
            let mut ev = Vector::<N>::zeros();
            for s in 0..7 {
                q5 += kq[s] * (h * B5[s]);
                v5 += kv[s] * (h * B5[s]);
                eq += kq[s] * (h * (B5[s] - B4[s]));
                ev += kv[s] * (h * (B5[s] - B4[s]));
            }
            let mut err: f64 = 0.0;
            for i in 0..N {
                let sq = self.tol.atol + self.tol.rtol * q[i].abs().max(q5[i].abs());
                let sv = self.tol.atol + self.tol.rtol * v[i].abs().max(v5[i].abs());
                err = err.max((eq[i] / sq).abs()).max((ev[i] / sv).abs());
            }
            guard += 1;
            if !err.is_finite() || guard > 100_000 {
                return (q5, v5);
            }
            if err <= 1.0 {
                t += h;
                q = q5;
                v = v5;
            }
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
            h *= factor;
        }
        self.next_h = h;
        (q, v)
    }
}

#[inline]
fn rk4<const N: usize>(
    t: f64,
    dt: f64,
    q: &Vector<N>,
    v: &Vector<N>,
    a: &mut impl FnMut(f64, &Vector<N>, &Vector<N>) -> Vector<N>,
) -> State<N> {
    let h2 = dt * 0.5;
    let k1q = *v;
    let k1v = a(t, q, v);
    let q2 = q + k1q * h2;
    let v2 = v + k1v * h2;
    let k2q = v2;
    let k2v = a(t + h2, &q2, &v2);
    let q3 = q + k2q * h2;
    let v3 = v + k2v * h2;
    let k3q = v3;
    let k3v = a(t + h2, &q3, &v3);
    let q4 = q + k3q * dt;
    let v4 = v + k3v * dt;
    let k4q = v4;
    let k4v = a(t + dt, &q4, &v4);
    let s = dt / 6.0;
    (q + (k1q + (k2q + k3q) * 2.0 + k4q) * s, v + (k1v + (k2v + k3v) * 2.0 + k4v) * s)
}
