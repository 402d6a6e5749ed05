//! Import against FMPy: four of the Modelica Reference FMUs
//! (tests/fmus/reference/, BSD-2-Clause), compiled here from their C
//! sources for FMI 2.0 and 3.0, stepped on one grid by cosim's FMI host
//! (crate cosim-fmi) and by FMPy as masters: the same outputs at every
//! step (allowed 1e-12; they are equal to the bit), and the same for both
//! versions. Dahlquist also against its closed form.
//!
//! Model exchange: Dahlquist and Van der Pol integrated by cosim's
//! integrators (`supervisor::fmu_exchange`, as `[plant.fmu]` integrates
//! one) and by FMPy's: explicit Euler against FMPy's Euler on the same grid
//! (1e-12), Dormand–Prince against FMPy's CVode, both to rtol 1e-10 (the
//! bound below), and RK4 against its closed form on ẋ = −k x. State
//! events: BouncingBall's impacts against the closed form and FMPy's CVode.

use std::path::{Path, PathBuf};
use std::process::Command;

use cosim_tests::*;
use plant::integrator::{Integrator, Method, Tolerance};
use supervisor::fmu_exchange::Exchange;

mod pyenv;

fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/reference")
}

/// The FMI versions the Reference FMUs are built for.
const VERSIONS: [u8; 2] = [2, 3];

/// Compiles the Reference FMU `model` for FMI `version` (2 or 3) into
/// `dir/fmi<version>/<model>.fmu`.
fn build(dir: &Path, model: &str, version: u8) -> PathBuf {
    framework_fmu(&dir.join(format!("fmi{version}")), &reference().join(model), model, version, &[])
}

/// cosim's host on the grid `k · step` up to `stop`: the outputs after
/// initialisation and after each step, with `input` following sin(t_k)
/// held over step k, and `start` set before initialisation. With
/// `integrating`, cosim integrates the model-exchange interface by that
/// method; else the FMU steps its co-simulation interface.
fn cosim_host(
    fmu: &Path,
    integrating: Option<Method>,
    step: f64,
    stop: f64,
    outputs: &[&str],
    input: Option<&str>,
    start: Option<(&str, f64)>,
) -> Vec<Vec<f64>> {
    let interface = if integrating.is_some() { fmi::Interface::ModelExchange } else { fmi::Interface::CoSimulation };
    let mut f = fmi::Fmu::load_with(fmu, Some(interface)).unwrap();
    let refs: Vec<u32> = outputs.iter().map(|n| f.reference(n).unwrap()).collect();
    if let Some((name, value)) = start {
        let r = f.reference(name).unwrap();
        f.set(&[r], &[value]).unwrap();
    }
    let input = input.map(|n| f.reference(n).unwrap());
    if let Some(r) = input {
        f.set(&[r], &[0.0f64.sin()]).unwrap();
    }
    f.initialize(0.0).unwrap();
    let mut me = integrating.map(|m| Exchange::new(&mut f, Integrator::new(m, Tolerance::default())).unwrap());
    let mut values = vec![0.0; refs.len()];
    let mut rows = Vec::new();
    let n = (stop / step).round() as usize;
    for k in 0..=n {
        f.get(&refs, &mut values).unwrap();
        rows.push(values.clone());
        if k == n {
            break;
        }
        // FMPy's grid: t_k = k · step, each step to the next grid point.
        let (t, next) = (k as f64 * step, (k + 1) as f64 * step);
        if let Some(r) = input {
            f.set(&[r], &[t.sin()]).unwrap();
        }
        match &mut me {
            Some(me) => me.advance(&mut f, t, next - t).unwrap(),
            None => f.do_step(t, next - t).unwrap(),
        }
    }
    rows
}

fn fmpy_master(fmu: &Path, step: f64, stop: f64, outputs: &[&str], input: Option<&str>, start: Option<(&str, f64)>) -> Vec<Vec<f64>> {
    fmpy(fmu, step, stop, outputs, input, start, &[])
}

fn fmpy(
    fmu: &Path,
    step: f64,
    stop: f64,
    outputs: &[&str],
    input: Option<&str>,
    start: Option<(&str, f64)>,
    extra: &[&str],
) -> Vec<Vec<f64>> {
    fmpy_timed(fmu, step, stop, outputs, input, start, extra).1
}

/// FMPy's rows with their times (at an event, FMPy records a row before
/// and one after it at the same time).
fn fmpy_timed(
    fmu: &Path,
    step: f64,
    stop: f64,
    outputs: &[&str],
    input: Option<&str>,
    start: Option<(&str, f64)>,
    extra: &[&str],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut c = Command::new(pyenv::python());
    c.arg(pyenv::script("fmu_simulate.py")).arg(fmu).arg(step.to_string()).arg(stop.to_string()).args(outputs).args(extra);
    if let Some(i) = input {
        c.args(["--input", i]);
    }
    if let Some((name, value)) = start {
        c.arg("--start").arg(format!("{name}={value}"));
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "fmu_simulate.py: {}", String::from_utf8_lossy(&o.stderr));
    // FMPy prints its warnings (inputs not given) on stdout: the JSON is the last line.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let r: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or_default()).unwrap();
    let column = |n: &str| r[n].as_array().unwrap().iter().map(|v| v.as_str().unwrap().parse().unwrap()).collect::<Vec<f64>>();
    let cols: Vec<Vec<f64>> = outputs.iter().map(|n| column(n)).collect();
    (column("time"), (0..cols[0].len()).map(|k| cols.iter().map(|c| c[k]).collect()).collect())
}

/// Both masters over the same grid, for FMI 2.0 and 3.0; returns cosim's
/// rows, which are the same for both versions (the same model code).
fn agree(model: &str, step: f64, stop: f64, outputs: &[&str], input: Option<&str>, start: Option<(&str, f64)>) -> Vec<Vec<f64>> {
    let dir = scratch(&format!("reference-{model}"));
    let rows = VERSIONS.map(|version| {
        let fmu = build(&dir, model, version);
        let ours = cosim_host(&fmu, None, step, stop, outputs, input, start);
        let theirs = fmpy_master(&fmu, step, stop, outputs, input, start);
        assert_eq!(ours.len(), (stop / step).round() as usize + 1);
        assert_eq!(ours.len(), theirs.len(), "{model}: rows");
        for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
            for (j, name) in outputs.iter().enumerate() {
                assert!((a[j] - b[j]).abs() <= 1e-12, "{model} (FMI {version}), step {k}: {name} {} (cosim) against {} (FMPy)", a[j], b[j]);
            }
        }
        ours
    });
    assert!(rows[0] == rows[1], "{model}: FMI 2.0 and 3.0 differ");
    rows.into_iter().next_back().unwrap_or_default()
}

#[test]
fn dahlquist_under_cosim_and_fmpy_agree_and_follow_the_explicit_euler_solution() {
    // k = 0.5 set before initialisation; the FMU integrates with explicit
    // Euler at its fixed step 0.1: x_k = (1 − 0.1 k)^(t/0.1) · x0.
    let rows = agree("Dahlquist", 0.1, 10.0, &["x"], None, Some(("k", 0.5)));
    for (k, r) in rows.iter().enumerate() {
        let euler = (1.0f64 - 0.1 * 0.5).powi(k as i32);
        assert!((r[0] - euler).abs() <= 1e-12, "step {k}: x {} against Euler's {euler}", r[0]);
    }
    assert!(rows[100][0] < 0.01, "x decays: {}", rows[100][0]);
}

#[test]
fn van_der_pol_under_cosim_and_fmpy_agree() {
    let rows = agree("VanDerPol", 0.01, 20.0, &["x0", "x1"], None, None);
    // The limit cycle: |x0| comes back near 2 and is never far beyond it.
    let late = &rows[rows.len() / 2..];
    let peak = late.iter().map(|r| r[0].abs()).fold(0.0, f64::max);
    assert!((1.9..2.1).contains(&peak), "Van der Pol's cycle peaks at {peak}");
}

#[test]
fn feedthrough_under_cosim_and_fmpy_agree_and_passes_its_input() {
    let rows = agree("Feedthrough", 0.1, 5.0, &["Float64_continuous_output"], Some("Float64_continuous_input"), None);
    for (k, r) in rows.iter().enumerate().skip(1) {
        let held = ((k - 1) as f64 * 0.1).sin();
        assert_eq!(r[0], held, "step {k}: the output is the input held over the step");
    }
}

/// cosim's integrator `method` on the model-exchange interface.
fn cosim_integrating(fmu: &Path, method: Method, step: f64, stop: f64, outputs: &[&str], start: Option<(&str, f64)>) -> Vec<Vec<f64>> {
    cosim_host(fmu, Some(method), step, stop, outputs, None, start)
}

fn worst(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "rows");
    a.iter().zip(b).flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max)
}

#[test]
fn dahlquist_integrated_by_cosim_follows_each_methods_closed_form_and_fmpys_euler() {
    let dir = scratch("reference-me-Dahlquist");
    for version in VERSIONS {
        dahlquist_integrated(&build(&dir, "Dahlquist", version), version);
    }
}

fn dahlquist_integrated(fmu: &Path, version: u8) {
    let (k, h) = (0.5, 0.1);
    let euler = cosim_integrating(fmu, Method::Euler, h, 10.0, &["x"], Some(("k", k)));
    let theirs = fmpy(fmu, h, 10.0, &["x"], None, Some(("k", k)), &["--model-exchange", "Euler"]);
    assert!(worst(&euler, &theirs) <= 1e-12, "FMI {version}, Euler: cosim against FMPy, {:e}", worst(&euler, &theirs));
    let rk4 = cosim_integrating(fmu, Method::Rk4, h, 10.0, &["x"], Some(("k", k)));
    let z: f64 = -k * h;
    for (n, (e, r)) in euler.iter().zip(&rk4).enumerate() {
        let (e_form, r_form) = ((1.0 + z).powi(n as i32), (1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0).powi(n as i32));
        assert!((e[0] - e_form).abs() <= 1e-14, "FMI {version}, step {n}: Euler {} against (1 − kh)^n = {e_form}", e[0]);
        assert!((r[0] - r_form).abs() <= 1e-14, "step {n}: RK4 {} against its polynomial^n = {r_form}", r[0]);
        assert!((r[0] - (-k * h * n as f64).exp()).abs() <= 1e-6, "step {n}: RK4 {} far from e^(−kt)", r[0]);
    }
}

#[test]
fn van_der_pol_integrated_by_cosim_agrees_with_fmpys_euler_and_cvode() {
    let dir = scratch("reference-me-VanDerPol");
    for version in VERSIONS {
        van_der_pol_integrated(&build(&dir, "VanDerPol", version), version);
    }
}

fn van_der_pol_integrated(fmu: &Path, version: u8) {
    let outputs = ["x0", "x1"];
    let euler = cosim_integrating(fmu, Method::Euler, 1e-3, 20.0, &outputs, None);
    let theirs = fmpy(fmu, 1e-3, 20.0, &outputs, None, None, &["--model-exchange", "Euler"]);
    assert!(worst(&euler, &theirs) <= 1e-12, "FMI {version}, Euler: cosim against FMPy, {:e}", worst(&euler, &theirs));
    let dopri = cosim_integrating(fmu, Method::Dopri5, 0.01, 20.0, &outputs, None);
    let cvode = fmpy(fmu, 0.01, 20.0, &outputs, None, None, &["--model-exchange", "CVode", "--rtol", "1e-10"]);
    let (gap, euler_gap) = (worst(&dopri, &cvode), worst(&euler.iter().step_by(10).cloned().collect::<Vec<_>>(), &cvode));
    println!(
        "Van der Pol (FMI {version}), 20 s: Dormand–Prince against CVode (both rtol 1e-10) {gap:e}; Euler at 1 ms against CVode {euler_gap:e}"
    );
    assert!(gap <= 1e-6, "FMI {version}, Dormand–Prince against CVode: {gap:e}");
    // The test can tell: Euler at 1 ms is far off on the same grid.
    assert!(euler_gap > 1e-3, "FMI {version}: Euler at 1 ms within {euler_gap:e} of CVode");
}

/// BouncingBall's height and velocity at `t` in closed form: from h = 1 at
/// rest under g = 9.81, each impact reverses the velocity times e = 0.7,
/// and one that leaves less than v_min = 0.1 m/s ends at rest on the
/// floor (BouncingBall/model.c); also the impacts' instants.
fn ball(t: f64) -> ([f64; 2], Vec<f64>) {
    let (g, e) = (9.81f64, 0.7);
    let (mut t0, mut h0, mut v0, mut impacts) = (0.0, 1.0f64, 0.0f64, Vec::new());
    loop {
        let flight = (v0 + (v0 * v0 + 2.0 * g * h0).sqrt()) / g;
        if t < t0 + flight {
            let s = t - t0;
            return ([h0 + v0 * s - 0.5 * g * s * s, v0 - g * s], impacts);
        }
        t0 += flight;
        impacts.push(t0);
        (h0, v0) = (0.0, -e * (v0 - g * flight));
        if v0 < 0.1 {
            return ([0.0, 0.0], impacts);
        }
    }
}

/// State events: the Reference FMU BouncingBall (an event indicator h, a
/// state reset at each impact) integrated by cosim's RK4 and Dormand–Prince
/// on a 1 ms grid, each impact located by bisection, follows the closed
/// form through all of its eleven impacts to rest (RK4 and Dormand–Prince
/// are exact on each parabola; the gap is the impacts' location), within
/// 1e-9; and FMPy's CVode with its own root finding agrees within 1e-6.
#[test]
fn bouncing_ball_integrated_by_cosim_locates_every_impact() {
    let dir = scratch("reference-me-BouncingBall");
    let outputs = ["h", "v"];
    let (_, impacts) = ball(3.0);
    assert_eq!(impacts.len(), 11, "{impacts:?}");
    let closed: Vec<Vec<f64>> = (0..=3000).map(|k| ball(k as f64 * 1e-3).0.to_vec()).collect();
    for version in VERSIONS {
        let fmu = build(&dir, "BouncingBall", version);
        for method in [Method::Rk4, Method::Dopri5] {
            let ours = cosim_integrating(&fmu, method, 1e-3, 3.0, &outputs, None);
            let gap = worst(&ours, &closed);
            println!("BouncingBall (FMI {version}), {method:?} at 1 ms: {gap:e} off the closed form");
            assert!(gap <= 1e-9, "FMI {version}, {method:?}: {gap:e} off the closed form");
        }
        let (times, cvode) = fmpy_timed(&fmu, 1e-3, 3.0, &outputs, None, None, &["--model-exchange", "CVode", "--rtol", "1e-10"]);
        let rk4 = cosim_integrating(&fmu, Method::Rk4, 1e-3, 3.0, &outputs, None);
        // FMPy's last row at each grid time; rows within a grid step of an
        // impact differ by where each side places it, so only the rest.
        let at = |t: f64| times.iter().rposition(|s| (s - t).abs() < 1e-9).unwrap_or_else(|| panic!("FMPy has no row at {t}"));
        let far = |k: usize| impacts.iter().all(|ti| (k as f64 * 1e-3 - ti).abs() > 2e-3);
        let (a, b): (Vec<_>, Vec<_>) =
            (0..rk4.len()).filter(|k| far(*k)).map(|k| (rk4[k].clone(), cvode[at(k as f64 * 1e-3)].clone())).unzip();
        let gap = worst(&a, &b);
        println!("BouncingBall (FMI {version}): RK4 against FMPy's CVode {gap:e} ({} of {} rows)", a.len(), rk4.len());
        assert!(gap <= 1e-6, "FMI {version}: RK4 against CVode {gap:e}");
    }
}

#[test]
fn a_failing_call_is_named_with_its_fmi_versions_function_status_and_message() {
    let dir = scratch("reference-failing");
    for version in VERSIONS {
        let mut f = fmi::Fmu::load(&build(&dir, "Dahlquist", version)).unwrap();
        f.initialize(0.0).unwrap();
        // The framework expects the step from t = 0, where the last one ended.
        let e = f.do_step(5.0, 0.1).unwrap_err().to_string();
        let expected = format!("fmi{version}DoStep returned fmi{version}Error: Expected currentCommunicationPoint = 0 but was 5");
        assert!(e.contains(&expected), "FMI {version}: {e}");
        let e = f.set_time(1.0).unwrap_err().to_string();
        assert!(e.contains("fmi3SetTime is not a function of the interface"), "FMI {version}: {e}");
    }
}
