//! `cosim bench`'s (g) rows, for a scenario with `[drive.fmu]`: what the
//! drive FMU's calls cost per control step when cosim makes them (the FMU
//! stepped through `plant::drive::Drive` on the drive's own grid, as the
//! plant steps it), and what FMPy's own master loop takes for the same
//! calls on the same FMU (tests the goal of docs/guide/fmi.md: cosim's
//! whole step ≥ 20× faster than FMPy's loop over the FMU alone).

use std::time::Instant;

use plant::drive::Drive;
use supervisor::scenario::Loaded;

use crate::StudyError;

/// FMPy's master loop over a drive FMU (the arguments: FMU, control steps,
/// segments per step, segment length, then the command, velocity and output
/// names, comma-separated); prints µs per control step as JSON.
const FMPY_LOOP: &str = include_str!("fmpy_loop.py");

/// The segments of one control step of `loaded`'s drive: its period over the drive's step.
pub fn segments(loaded: &Loaded) -> Option<u64> {
    let d = loaded.scenario.drive.as_ref().filter(|d| d.fmu.is_some())?;
    Some((loaded.scenario.timing.period.ns() / d.step_ns()).max(1) as u64)
}

/// µs per control step of the drive FMU's calls made by cosim, over `steps`
/// control steps under a constant command of 1 N·m at 0.1 rad/s.
pub fn cosim_us(loaded: &Loaded, steps: u64) -> Result<f64, StudyError> {
    let s = &loaded.scenario;
    let d = s.drive.as_ref().ok_or_else(|| StudyError::Failed("no [drive]".into()))?;
    let spec = d.fmu.as_ref().ok_or_else(|| StudyError::Failed("no [drive.fmu]".into()))?;
    let per = segments(loaded).unwrap_or(1);
    let integrator = plant::integrator::Integrator::new(s.timing.integrator, Default::default());
    supervisor::with_dof!(loaded.dof, N => {
        let motors = supervisor::fmu_drive::load::<N>(spec, Default::default(), integrator).map_err(|e| StudyError::Failed(e.to_string()))?;
        let mut drive = Drive::<N>::with_motors(d, Box::new(motors));
        let (tau, qd, h) = (plant::Vector::<N>::repeat(1.0), plant::Vector::<N>::repeat(0.1), d.step_ns());
        let (mut t, mut sink) = (0, 0.0);
        let t0 = Instant::now();
        for _ in 0..steps * per {
            drive.enter(t);
            drive.advance(t, h, &tau, &qd).map_err(StudyError::Failed)?;
            sink += drive.torque()[0];
            t += h;
        }
        let us = t0.elapsed().as_secs_f64() * 1e6 / steps as f64;
        std::hint::black_box(sink);
        Ok(us)
    })
}

/// µs per control step of FMPy's master loop making the same calls (two
/// sets, the step, three gets per segment) with `python`; `Err` says why it
/// could not run (FMPy not installed, …).
pub fn fmpy_us(python: &str, loaded: &Loaded, steps: u64) -> Result<f64, String> {
    let s = &loaded.scenario;
    let d = s.drive.as_ref().ok_or("no [drive]")?;
    let spec = d.fmu.as_ref().ok_or("no [drive.fmu]")?;
    let names = |given: &[String], prefix: &str| {
        if given.is_empty() { (1..=loaded.dof).map(|j| format!("{prefix}{j}")).collect::<Vec<_>>().join(",") } else { given.join(",") }
    };
    let outputs = [names(&spec.torques, "tau"), names(&spec.currents, "i"), names(&spec.voltages, "u")].join(";");
    let o = std::process::Command::new(python)
        .args(["-c", FMPY_LOOP])
        .arg(&spec.path)
        .arg(steps.to_string())
        .arg(segments(loaded).unwrap_or(1).to_string())
        .arg(bus::secs(d.step_ns()).to_string())
        .arg(names(&spec.commands, "tau_cmd"))
        .arg(names(&spec.velocities, "qd"))
        .arg(outputs)
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(format!("{python} with FMPy: {}", err.trim().lines().last().unwrap_or("failed")));
    }
    let out = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value =
        serde_json::from_str(out.trim().lines().last().unwrap_or("")).map_err(|e| format!("FMPy's loop printed {out:?}: {e}"))?;
    v["us_per_step"].as_f64().ok_or_else(|| format!("FMPy's loop printed {out:?}"))
}
