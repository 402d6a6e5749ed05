//! Every semantic check of a scenario, each naming its field.

use plant::{FieldError, PerJoint, Vector};

use crate::faults::contradiction;
use crate::scenario::Scenario;

type Check = Result<(), FieldError>;

fn bad(field: &str, msg: impl Into<String>) -> Check {
    Err(FieldError::new(field, msg))
}

fn len(field: &str, v: &PerJoint, dof: usize) -> Check {
    if let PerJoint::Each(v) = v
        && !v.is_empty()
        && v.len() != dof
    {
        return bad(
            field,
            format!("has {} values but the robot has {dof} joints: give one number (the same on every joint) or {dof} values", v.len()),
        );
    }
    if let Some(x) = v.values().iter().find(|x| !x.is_finite()) {
        return bad(field, format!("{x} is not a finite number"));
    }
    Ok(())
}

/// Validates the scenario; returns the joint count.
pub fn validate(s: &Scenario) -> Result<usize, FieldError> {
    if s.run.name.trim().is_empty() {
        bad("run.name", "must not be empty")?;
    }
    let d = s.run.duration.0;
    if !(d.is_finite() && d > 0.0) {
        bad("run.duration", format!("must be > 0 s, got {d}"))?;
    }
    let t = &s.timing;
    let period = t.period.0;
    if !(period.is_finite() && period > 0.0) {
        bad("timing.period", format!("must be > 0 s, got {period}"))?;
    }
    if t.period.ns() < 1_000 {
        bad("timing.period", "must be at least 1 µs")?;
    }
    let h = t.substep();
    if !(h.0.is_finite() && h.0 > 0.0) {
        bad("timing.substep", format!("must be > 0 s, got {}", h.0))?;
    }
    if h.ns() > t.period.ns() {
        bad("timing.substep", format!("{} s is longer than the control period {} s", h.0, period))?;
    }
    if h.ns() == 0 || t.period.ns() % h.ns() != 0 {
        bad("timing.substep", format!("{} s does not divide the control period {} s", h.0, period))?;
    }
    if !(t.latency.0.is_finite() && t.latency.0 >= 0.0) {
        bad("timing.latency", "must be ≥ 0")?;
    }
    if !(t.jitter.0.is_finite() && t.jitter.0 >= 0.0) {
        bad("timing.jitter", "must be ≥ 0")?;
    }
    if t.jitter.ns() >= t.period.ns() {
        bad("timing.jitter", format!("{} s must be shorter than the control period {} s", t.jitter.0, period))?;
    }
    for (name, l) in t.link.all() {
        if !(l.latency.0.is_finite() && l.latency.0 >= 0.0) {
            bad(&format!("timing.link.{name}.latency"), "must be ≥ 0")?;
        }
        if !(l.jitter.0.is_finite() && l.jitter.0 >= 0.0) {
            bad(&format!("timing.link.{name}.jitter"), "must be ≥ 0")?;
        }
    }
    d_queue(s)?;
    if d / period > 1e9 {
        bad("run.duration", "more than 10⁹ control steps")?;
    }
    s.robot.validate().map_err(robot_err)?;
    let dof = s.robot.dof().map_err(robot_err)?;
    s.uncertainty.validate(&s.robot).map_err(robot_err)?;
    len("friction.viscous", &s.friction.viscous, dof)?;
    len("friction.coulomb", &s.friction.coulomb, dof)?;
    if !(s.friction.tanh_width.is_finite() && s.friction.tanh_width >= 0.0) {
        bad("friction.tanh_width", "must be ≥ 0")?;
    }
    if let Some(d) = &s.drive {
        d.validate(dof)?;
    }
    // An FMU plant is loaded, and its start checked, where the plant is built.
    crate::fmu_plant::check_alone(s)?;
    for (i, x) in s.disturbance.sine.iter().enumerate() {
        len(&format!("disturbance.sine.{}.amplitude", i + 1), &x.amplitude, dof)?;
    }
    for (i, x) in s.disturbance.step.iter().enumerate() {
        len(&format!("disturbance.step.{}.value", i + 1), &x.value, dof)?;
    }
    if let Some(n) = &s.disturbance.noise {
        len("disturbance.noise.std", &n.std, dof)?;
    }
    plant::disturbance::Disturbance::<7>::new(&s.disturbance, 0).map_err(|e| FieldError::new("disturbance", e.0))?;
    s.reference.validate(dof)?;
    let q0 = initial_state(s, dof)?;
    reference_reach(s, dof)?;
    s.observer.validate()?;
    let e0 = q0.0.iter().zip(reference_q0(s, dof)?).map(|(a, b)| a - b).collect::<Vec<_>>();
    s.controller.validate(dof, &e0)?;
    integer_exponents(s)?;
    for (i, f) in s.fault.iter().enumerate() {
        f.validate(dof).map_err(|e| e.under(&format!("fault.{}", i + 1)))?;
        if f.target == crate::faults::Target::Drive && s.drive.is_none() {
            bad(&format!("fault.{}.target", i + 1), "a drive fault needs a [drive] (the ideal drive has no motor to fail)")?;
        }
        if f.encoder_loss.is_some_and(|c| c.fract() != 0.0) {
            bad(&format!("fault.{}.encoder_loss", i + 1), "must be a whole number of counts")?;
        }
        if f.encoder_loss.is_some()
            && let Some(d) = &s.drive
            && (0..dof).any(|j| f.on_joint(j) && d.encoder_resolution(j) == 0.0)
        {
            bad(&format!("fault.{}.encoder_loss", i + 1), "the drive's encoder is ideal on that joint: give drive.encoder_counts")?;
        }
    }
    for (i, a) in s.fault.iter().enumerate() {
        for (j, b) in s.fault.iter().enumerate().skip(i + 1) {
            if contradiction(a, b) {
                let key = if b.total { "total" } else { "stuck" };
                bad(
                    &format!("fault.{}.{key}", j + 1),
                    format!("contradicts fault {} (both fix the torque of the same joint at overlapping times)", i + 1),
                )?;
            }
        }
    }
    // `inf` is allowed: no limit on that joint (a URDF joint without effort).
    let limits = &s.safety.torque_limit;
    let finite_limits: Vec<f64> = limits.values().iter().map(|v| if *v == f64::INFINITY { 1.0 } else { *v }).collect();
    let finite_limits = if matches!(limits, PerJoint::All(_)) { PerJoint::All(finite_limits[0]) } else { PerJoint::Each(finite_limits) };
    len("safety.torque_limit", &finite_limits, dof)?;
    if limits.values().iter().any(|v| *v <= 0.0) {
        bad("safety.torque_limit", "limits must be > 0")?;
    }
    let p = &s.safety.position_limit;
    if !p.is_empty() && p.len() != dof {
        bad("safety.position_limit", format!("has {} pairs but the robot has {dof} joints", p.len()))?;
    }
    if let Some([lo, hi]) = p.iter().find(|[lo, hi]| lo.is_nan() || hi.is_nan() || lo >= hi) {
        bad("safety.position_limit", format!("[{lo}, {hi}] is not a range lower < upper"))?;
    }
    let finite_limits: Vec<f64> = s.safety.velocity_limit.iter().map(|v| if *v == f64::INFINITY { 1.0 } else { *v }).collect();
    len("safety.velocity_limit", &PerJoint::Each(finite_limits), dof)?;
    if s.safety.velocity_limit.iter().any(|v| *v <= 0.0) {
        bad("safety.velocity_limit", "limits must be > 0")?;
    }
    if s.recording.every == 0 {
        bad("recording.every", "must be ≥ 1")?;
    }
    let m = &s.metrics;
    let end = m.window_end.unwrap_or(d);
    if !(m.window_start.is_finite() && m.window_start >= 0.0 && end > m.window_start) {
        bad("metrics.window_start", format!("the window [{}, {end}] is empty", m.window_start))?;
    }
    if !(m.settling_band.is_finite() && m.settling_band > 0.0) {
        bad("metrics.settling_band", "must be > 0")?;
    }
    let pl = &s.placement;
    if pl.controller == crate::scenario::Host::Remote && s.controller.external().is_some() {
        bad("placement.controller", "an external controller is started by cosim run on this host: it cannot be remote")?;
    }
    if pl.observer == crate::scenario::Host::Remote && s.observer.external().is_some() {
        bad("placement.observer", "an external observer is started by cosim run on this host: it cannot be remote")?;
    }
    Ok(dof)
}

/// CAFNTSMFTC's exponents p/q and a/b are ratios of integers
/// (docs/papers/003.md §5.1): a non-integer p, q, a or b is refused.
fn integer_exponents(s: &Scenario) -> Check {
    if let controller::ControllerSpec::CafntsmFtc(g) = &s.controller {
        for (key, v) in [("p", g.p), ("q", g.q), ("a", g.a), ("b", g.b)] {
            if v.fract() != 0.0 {
                bad(
                    &format!("controller.{key}"),
                    format!(
                        "{v} is not an integer: the exponents p/q > 1 and a/b < 1 are ratios of integers \
                         (docs/papers/003.md); write e.g. 2.5/1.5 as p = 5, q = 3"
                    ),
                )?;
            }
        }
    }
    Ok(())
}

/// The plant queues at most [`crate::timing::QUEUE`] pending actuations: a
/// longer delay could not be honoured exactly.
fn d_queue(s: &Scenario) -> Check {
    let t = &s.timing;
    let room = (crate::timing::QUEUE as i64 - 2) * t.period.ns();
    let delay = crate::timing::max_delay(s) + t.jitter.ns();
    if delay > room {
        let field = if t.link.is_none() { "timing.latency" } else { "timing.link" };
        bad(
            field,
            format!(
                "the longest delay from sampling to actuation, {} s (latencies, jitters and link faults), exceeds {} periods ({} s): \
                 the plant holds at most {} pending actuations",
                bus::secs_shown(delay),
                crate::timing::QUEUE - 2,
                bus::secs_shown(room),
                crate::timing::QUEUE
            ),
        )?;
    }
    Ok(())
}

/// A robot error as the field it names.
pub fn robot_err(e: plant::config::RobotError) -> FieldError {
    match e {
        plant::config::RobotError::Field(f) => f,
        plant::config::RobotError::Chain(plant::chain::ChainError::Bad { link, key, what }) => {
            let path = if key.is_empty() { format!("robot.chain.link.{link}") } else { format!("robot.chain.link.{link}.{key}") };
            FieldError::new(path, what)
        }
        other => FieldError::new("robot.chain", other.to_string()),
    }
}

fn reference_q0(s: &Scenario, dof: usize) -> Result<Vec<f64>, FieldError> {
    crate::with_dof!(dof.clamp(1, bus::MAX_DOF), N => Ok(crate::engine::build_reference::<N>(s)?.at(0.0).q.iter().copied().collect()))
}

/// A Cartesian path must stay in the robot's reach: sampled every control
/// period over the run.
fn reference_reach(s: &Scenario, dof: usize) -> Check {
    let end = s.run.duration.0;
    let left =
        crate::with_dof!(dof.clamp(1, bus::MAX_DOF), N => crate::engine::build_reference::<N>(s)?.leaves_workspace(s.timing.period.0, end));
    if let Some((t, x)) = left {
        bad(
            "reference",
            format!(
                "the Cartesian path leaves the robot's workspace at t = {} s: x_d = [{:.4}, {:.4}, {:.4}] m is out of reach \
                 (the run lasts {end} s); move or shrink the path (x0, y0, z0, ay, az, vx)",
                bus::secs_shown(bus::from_secs(t)),
                x.x,
                x.y,
                x.z
            ),
        )?;
    }
    Ok(())
}

/// The initial state `(q0, q̇0)` of the scenario.
pub fn initial_state(s: &Scenario, dof: usize) -> Result<(Vec<f64>, Vec<f64>), FieldError> {
    let i = &s.initial;
    if i.q.is_some() && i.q_offset.is_some() {
        bad("initial.q_offset", "give initial.q or initial.q_offset, not both")?;
    }
    let r0 = reference_q0(s, dof)?;
    if r0.iter().any(|v| !v.is_finite()) {
        bad("reference", "the reference is not defined at t = 0 (out of the robot's reach?)")?;
    }
    let q = match (&i.q, &i.q_offset) {
        (Some(q), _) => {
            len("initial.q", q, dof)?;
            if q.is_empty() { r0.clone() } else { q.expand(dof) }
        }
        (None, Some(o)) => {
            len("initial.q_offset", o, dof)?;
            r0.iter().enumerate().map(|(j, a)| a + o.get(j).unwrap_or(0.0)).collect()
        }
        (None, None) => r0.clone(),
    };
    let qd = match &i.qd {
        Some(v) => {
            len("initial.qd", v, dof)?;
            if v.is_empty() { vec![0.0; dof] } else { v.expand(dof) }
        }
        None => vec![0.0; dof],
    };
    Ok((q, qd))
}

/// `v` as a vector of `N` joints.
pub fn vector<const N: usize>(v: &[f64]) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| v[i])
}
