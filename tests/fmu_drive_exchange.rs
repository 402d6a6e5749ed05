//! A model-exchange FMU as `[drive.fmu]`: its states integrated by cosim's
//! integrators over each of the drive's segments. The FMU is one joint's
//! DC motor and PI current loop in continuous time (tests/fmus/motor),
//! written on the Reference FMUs' framework (tests/fmus/reference,
//! BSD-2-Clause) with both interfaces. Below the bus limit it is the
//! built-in drive's linear system, which the built-in drive integrates
//! exactly (docs/drive.md).

use std::path::{Path, PathBuf};

use cosim_tests::*;

/// The drive's rate and mechanics, shared by both drives, and an open
/// phase from 0.30025 s (off the control grid, on the drive's), which acts
/// on either.
const DRIVE: &str = "\n[drive]\nrate = 20000\ngear_ratio = 100\nrotor_inertia = 1.0e-5\n";
const OPEN_PHASE: &str = "\n[[fault]]\ntarget = \"drive\"\njoint = 1\nstart = 0.30025\nopen_phase = 0.5\n";

/// Compiles tests/fmus/motor into `dir/motor.fmu`.
fn motor(dir: &Path) -> PathBuf {
    framework_fmu(dir, &Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/motor"), "motor", 3, &[])
}

/// `scenario` with the built-in drive (`fmu` empty) or `[drive.fmu]` on
/// `dir/motor.fmu` with `fmu` in its table, in `dir/name.toml`.
fn with_drive(dir: &Path, scenario: &str, name: &str, fmu: Option<&str>) -> PathBuf {
    let drive = match fmu {
        None => format!("{DRIVE}{DCMOTOR_BUILT_IN}"),
        Some(keys) => format!("{DRIVE}\n[drive.fmu]\npath = \"motor.fmu\"\n{keys}"),
    };
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{scenario}{OPEN_PHASE}{drive}")).unwrap();
    p
}

fn gap(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// configs/examples/rotor-timing.toml (a rotor under PD, with latency and
/// jitter on every link, so the drive's segments split at each actuation
/// instant) under `integrator`.
fn rotor_timing(integrator: &str) -> String {
    let text = std::fs::read_to_string(configs().join("examples/rotor-timing.toml")).unwrap();
    text.replace("integrator = \"rk4\"", &format!("integrator = \"{integrator}\""))
}

/// Under Dormand–Prince (rtol 1e-10), the model-exchange motor integrated
/// by cosim gives the built-in drive's trace, which integrates the same
/// linear system exactly: q, q̇, the applied torque and the current agree
/// within 1e-9 (measured: 7.5e-11 at most, in the torque), distributed and in-process, through an open phase. RK4 at
/// the drive's 50 µs step is measurably further off, so the bound tells the
/// methods apart.
#[test]
fn a_model_exchange_drive_integrated_by_dopri5_gives_the_built_in_drive() {
    let dir = scratch("fmu-drive-exchange");
    motor(&dir);
    let mut gaps = Vec::new();
    for integrator in ["dopri5", "rk4"] {
        let scenario = rotor_timing(integrator);
        let built_in = with_drive(&dir, &scenario, &format!("built-in-{integrator}"), None);
        let o = run(&built_in, &dir.join(format!("built-in-{integrator}")), &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let theirs = trace_table(&dir.join(format!("built-in-{integrator}")));
        let me = with_drive(&dir, &scenario, &format!("me-{integrator}"), Some("interface = \"model_exchange\"\n"));
        for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
            let out = dir.join(format!("me-{integrator}-{name}"));
            let o = run(&me, &out, &extra.into_iter().collect::<Vec<_>>());
            assert!(o.status.success(), "{integrator}, {name}: {}", String::from_utf8_lossy(&o.stderr));
            assert_eq!(summary(&out)["engine"], name);
        }
        let (a, b) = (dir.join(format!("me-{integrator}-distributed")), dir.join(format!("me-{integrator}-in-process")));
        assert!(trace(&a) == trace(&b), "{integrator}: the two engines differ");
        let ours = trace_table(&a);
        assert_eq!(ours.0, theirs.0, "the columns");
        assert_eq!(ours.1.len(), 501);
        let worst = ["q1", "qd1", "tau_act1", "i1"].map(|c| gap(&column(&ours, c), &column(&theirs, c)));
        eprintln!("{integrator}: q1, qd1, tau_act1, i1 off the built-in drive by {worst:?}");
        gaps.push(worst);
        // The loop and the drive did something: the current moved.
        let i = column(&ours, "i1");
        assert!(i.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.01, "no current");
    }
    let [dopri5, rk4] = [gaps[0], gaps[1]];
    for (c, name) in ["q1", "qd1", "tau_act1", "i1"].iter().enumerate() {
        assert!(dopri5[c] <= 1e-9, "dopri5: {name} off the built-in drive by {:e}", dopri5[c]);
    }
    assert!(rk4[3] > 10.0 * dopri5[3], "RK4 ({:e}) is not told from Dormand–Prince ({:e})", rk4[3], dopri5[3]);
}

/// On segments of the drive's own 50 µs grid (no timing effects), the
/// motor's own co-simulation interface, which steps itself by explicit
/// Euler at 50 µs (the framework's code), and cosim integrating its
/// model-exchange interface by `euler` give the same trace, byte for byte.
#[test]
fn cosim_integrating_the_motor_by_euler_equals_the_motor_stepping_itself_to_the_bit() {
    let dir = scratch("fmu-drive-exchange-euler");
    motor(&dir);
    let text = rotor_timing("euler");
    let (timing, robot) = (text.find("[timing]").unwrap(), text.find("[robot]").unwrap());
    let scenario =
        format!("{}[timing]\nperiod = \"1ms\"\nsubstep = \"50us\"\nintegrator = \"euler\"\n\n{}", &text[..timing], &text[robot..]);
    for interface in ["co_simulation", "model_exchange"] {
        let p = with_drive(&dir, &scenario, interface, Some(&format!("interface = \"{interface}\"\n")));
        let o = run(&p, &dir.join(interface), &[]);
        assert!(o.status.success(), "{interface}: {}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(trace(&dir.join("co_simulation")) == trace(&dir.join("model_exchange")), "the motor's Euler and cosim's differ");
    let i = column(&trace_table(&dir.join("model_exchange")), "i1");
    assert!(i.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.01, "no current");
}

/// A drive FMU without the interface asked for, and semi-implicit Euler
/// for a model-exchange drive, are refused before a graph starts, naming
/// the key and the file.
#[test]
fn what_a_model_exchange_drive_cannot_run_is_refused_naming_the_key() {
    let dir = scratch("fmu-drive-exchange-refused");
    motor(&dir);
    // The motor with its co-simulation interface taken out of its description.
    let me_only = dir.join("me-only");
    let model = me_only.join("model");
    std::fs::create_dir_all(&model).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/motor");
    for f in ["config.h", "model.c"] {
        std::fs::copy(src.join(f), model.join(f)).unwrap();
    }
    let xml = std::fs::read_to_string(src.join("FMI3.xml")).unwrap();
    let (a, b) = (xml.find("  <CoSimulation").unwrap(), xml.find("  <UnitDefinitions>").unwrap());
    std::fs::write(model.join("FMI3.xml"), format!("{}{}", &xml[..a], &xml[b..])).unwrap();
    framework_fmu(&me_only, &model, "motor", 3, &[]);
    let scenario = rotor_timing("rk4");
    let cs_only = dir.join("cs-only");
    std::fs::create_dir_all(&cs_only).unwrap();
    let dcmotor = c_fmu(
        &cs_only,
        "dcmotor",
        &[],
        &[Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/dcmotor/dcmotor.c")],
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/dcmotor/modelDescription.xml"),
    );
    std::fs::rename(dcmotor, cs_only.join("motor.fmu")).unwrap();
    let me = "interface = \"model_exchange\"\n";
    let cases = [
        (with_drive(&cs_only, &scenario, "cs-only", Some(me)), "drive.fmu.interface", "offers no model-exchange interface"),
        (
            with_drive(&me_only, &scenario, "co-simulation", Some("interface = \"co_simulation\"\n")),
            "drive.fmu.interface",
            "offers no co-simulation interface",
        ),
        (
            with_drive(&dir, &rotor_timing("semi_implicit_euler"), "semi", Some(me)),
            "timing.integrator",
            "semi_implicit_euler needs cosim's own (q, q̇) split",
        ),
    ];
    for (scenario, key, expected) in cases {
        let err = assert_refused_before_start(&dir, &scenario, key, expected);
        assert!(err.contains("motor.fmu"), "{}: the file is not named: {err}", scenario.display());
    }
    // Without `interface`, the model-exchange-only motor runs as the drive.
    let p = with_drive(&me_only, &scenario, "default", Some(""));
    let o = run(&p, &me_only.join("default"), &["--set", "run.duration=0.05"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
