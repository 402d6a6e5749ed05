//! Warnings from the scenario itself, evaluated after a run along samples
//! of the reference (never in the step loop): a reference that passes a
//! kinematic singularity, an observer whose gains do not suit the
//! reference or the control period.
//!
//! Criteria (docs/guide/run-directory.md, `warnings`):
//!
//! - **Singularity** (a Cartesian reference, `cartesian_helix`, the one
//!   reference mapped through inverse kinematics): the Jacobian `J(q_d)`
//!   of the tip (elbow3's [`plant::models::elbow3::Elbow3::jacobian`],
//!   any other robot's [`plant::tip::TipKinematics::jacobian`]) along the
//!   path, warned when `σmin/σmax <` [`SINGULAR_RATIO`] at its worst sample:
//!   there `q̇_d = J⁻¹ẋ_d` amplifies the Cartesian rate by up to `1/σmin`
//!   (exactly singular: elbow straight or folded, `sin q3 = 0`, or the
//!   wrist on the base axis). A joint-space reference through a singular
//!   configuration (docs/papers/002.md's `q2 = cos t` straightens planar2's
//!   elbow) is not warned about: a joint-space law has no singularity there.
//! - **finite_difference**: `v ← v + α(Δq/T − v)`, `α = T/(T + τ_f)`,
//!   `τ_f = 1/(2π·cutoff_hz)`, is a first-order low-pass with time constant
//!   exactly `τ_f` (its pole `1 − α` lies in (0, 1): stable and not
//!   oscillating for every cutoff and T). On a velocity changing at `q̈` it
//!   lags by `τ_f·q̈`: warned when `τ_f·max|q̈_d| > max|q̇_d|` on a joint
//!   (for a sine of ω: `2π·cutoff < ω`), the estimate being mostly lag.
//! - **levant**: `φ̇2 = −ι3 sign(·)`, `ι3 = 1.1ι`, so the estimate of `q̈`
//!   slews at most at ι3 and the differentiator is exact only while
//!   `ι ≥ sup|q⃛|` (Levant 2003; docs/papers/004.md A7): warned when the
//!   reference's own `|q⃛_d|` exceeds ι over the second half of the run (a
//!   start-up transient, as in 004, is recovered from). Its explicit Euler
//!   steps have no linear stability limit (the equations are homogeneous);
//!   the step shows as chattering: φ2 moves by ι3·h per Euler step, about
//!   ι3·T per period, which φ1 integrates into a velocity chatter of order
//!   `ι3·T²` (Levant's discrete accuracy `|φ1 − q̇| ≤ μ1·ι·T²`): warned when
//!   `ι3·T²` exceeds 1/[`CHATTER_FACTOR`] of the reference's velocity scale
//!   (max |q̇_d| over the joints, at least [`MIN_SPEED`]). The factor stands
//!   for μ1: measured on puma560-ctc at T = 1 ms in closed loop, max|q̂̇ − q̇|
//!   is 43 ι3·T² at ι = 10³ (0.047 rad/s, tracking fine) and 290 ι3·T² at
//!   ι = 10⁴ (3.1 rad/s, 0.4 rad errors).

use bus::Time;
use controller::reference::{RefPoint, Reference};
use plant::{Vec3, Vector};

use crate::scenario::Scenario;

/// Reference samples evaluated at most (evenly strided over the run).
pub const SAMPLES: u64 = 20_000;

/// `σmin/σmax` of the Jacobian below which a reference sample counts as at
/// a kinematic singularity (joint rates over 100 × the best-conditioned
/// direction's).
pub const SINGULAR_RATIO: f64 = 0.01;

/// How many times `ι3·T²` the Levant differentiator's velocity error is
/// taken to be (its μ1, measured; [module docs](self)).
pub const CHATTER_FACTOR: f64 = 100.0;

/// The velocity scale (rad/s) below which a reference counts as standing
/// still, for the Levant chattering check.
pub const MIN_SPEED: f64 = 0.1;

/// The warnings of scenario `s` over `dof` joints ([module docs](self)).
pub fn warnings(s: &Scenario, dof: usize) -> Vec<String> {
    crate::with_dof!(dof, N => check::<N>(s))
}

fn check<const N: usize>(s: &Scenario) -> Vec<String> {
    // A reference that cannot be built was refused by validation.
    let Ok(reference) = crate::engine::build_reference::<N>(s) else { return Vec::new() };
    let steps = crate::engine::step_count(s);
    let stride = steps.div_ceil(SAMPLES).max(1);
    let period = s.timing.period.ns();
    let points: Vec<(Time, RefPoint<N>)> = (0..=steps)
        .step_by(stride as usize)
        .map(|k| {
            let t = k as Time * period;
            (t, reference.at(bus::secs(t)))
        })
        .filter(|(_, p)| p.q.iter().chain(p.qd.iter()).chain(p.qdd.iter()).all(|v| v.is_finite()))
        .collect();
    let mut out: Vec<String> = singularity(&reference, &points).into_iter().collect();
    out.extend(observer(s, &points));
    out
}

/// `[a, b, …]` to three decimals.
fn list(v: impl Iterator<Item = f64>) -> String {
    format!("[{}]", v.map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "))
}

#[allow(clippy::type_complexity)] // one closure per robot kind, named where it is built
fn singularity<const N: usize>(r: &Reference<N>, points: &[(Time, RefPoint<N>)]) -> Option<String> {
    let (robot, sigmas): (&str, Box<dyn Fn(&Vector<N>) -> (f64, f64)>) = match r {
        Reference::Cartesian { arm, .. } => (
            "elbow3",
            Box::new(|q: &Vector<N>| {
                let sv = arm.jacobian(&Vec3::from_fn(|i, _| q[i])).singular_values();
                (sv.min(), sv.max())
            }),
        ),
        Reference::CartesianChain(path) => ("the robot's tip", Box::new(|q: &Vector<N>| path.singular_values(q))),
        _ => return None,
    };
    let ratio = |p: &RefPoint<N>| {
        let (smin, smax) = sigmas(&p.q);
        (smin / smax, smin)
    };
    let (t, p, (w, smin)) =
        points.iter().map(|(t, p)| (*t, p, ratio(p))).filter(|(_, _, (w, _))| w.is_finite()).min_by(|a, b| a.2.0.total_cmp(&b.2.0))?;
    (w < SINGULAR_RATIO).then(|| {
        format!(
            "reference: the Cartesian path passes a kinematic singularity of {robot} at t = {} s, q = {} rad \
             (σmin/σmax of the Jacobian {w:.2e} < {SINGULAR_RATIO}): the inverse kinematics multiplies \
             Cartesian rates by up to 1/σmin = {:.3e} rad/m there",
            bus::secs_shown(t),
            list(p.q.iter().copied()),
            1.0 / smin
        )
    })
}

fn observer<const N: usize>(s: &Scenario, points: &[(Time, RefPoint<N>)]) -> Vec<String> {
    let max_abs = |f: &dyn Fn(&RefPoint<N>) -> Vector<N>| {
        points.iter().fold(Vector::<N>::zeros(), |m, (_, p)| m.zip_map(&f(p), |a, b| a.max(b.abs())))
    };
    let speed = max_abs(&|p| p.qd);
    let accel = max_abs(&|p| p.qdd);
    let mut out = Vec::new();
    match &s.observer {
        observer::ObserverSpec::FiniteDifference { cutoff_hz } => {
            let tau = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
            if let Some(j) = (0..N).find(|&j| tau * accel[j] > speed[j]) {
                out.push(format!(
                    "observer.cutoff_hz = {cutoff_hz}: the filtered velocity lags by τ_f = 1/(2π·cutoff_hz) = {tau:.3e} s, \
                     and on joint {} τ_f·max|q̈_d| = {:.3e} rad/s exceeds max|q̇_d| = {:.3e} rad/s: the estimate is mostly lag \
                     (raise cutoff_hz above {:.3e} Hz)",
                    j + 1,
                    tau * accel[j],
                    speed[j],
                    accel[j] / speed[j].max(f64::MIN_POSITIVE) / (2.0 * std::f64::consts::PI)
                ));
            }
        }
        observer::ObserverSpec::Levant { iota, .. } => {
            // sup|q⃛_d| over the second half, from differences of q̈_d.
            let half = points.last().map_or(0, |(t, _)| t / 2);
            let jerk = points.windows(2).filter(|w| w[0].0 >= half).fold(Vector::<N>::zeros(), |m, w| {
                let d = (w[1].1.qdd - w[0].1.qdd).abs() / bus::secs(w[1].0 - w[0].0);
                m.zip_map(&d, f64::max)
            });
            if let Some(j) = (0..N).filter(|&j| jerk[j] > *iota).max_by(|&a, &b| jerk[a].total_cmp(&jerk[b])) {
                out.push(format!(
                    "observer.iota = {iota}: below sup|q⃛_d| = {:.3e} rad/s³ of joint {} over the second half of the run \
                     (t ≥ {} s): the differentiator is exact only while ι ≥ sup|q⃛| (its q̈ estimate slews at most at 1.1ι)",
                    jerk[j],
                    j + 1,
                    bus::secs_shown(half)
                ));
            }
            let t = s.timing.period.0;
            let chatter = 1.1 * iota * t * t;
            let scale = speed.max().max(MIN_SPEED);
            if CHATTER_FACTOR * chatter > scale {
                out.push(format!(
                    "observer.iota = {iota}: at the period T = {t} s the differentiator's velocity chatter, {CHATTER_FACTOR} × 1.1ι·T² = {:.3e} rad/s, \
                     exceeds the reference's velocity scale {scale:.3e} rad/s (max |q̇_d|, at least {MIN_SPEED}): lower iota or the period",
                    CHATTER_FACTOR * chatter
                ));
            }
        }
        _ => {}
    }
    out
}
