//! A model-exchange FMU as `[plant.fmu]`, its states integrated by cosim's
//! integrators at the substep and at every actuation instant. The FMU is a
//! rotor (J q̈ = τ, tests/fmus/rotor), written on the Reference FMUs'
//! framework (tests/fmus/reference, BSD-2-Clause) with both interfaces,
//! for FMI 3.0 and (the first two tests) FMI 2.0.

use std::path::{Path, PathBuf};

use cosim_tests::*;

/// Compiles the rotor FMU for FMI `version` with `defines` into `dir/rotor.fmu`.
fn rotor(dir: &Path, version: u8, defines: &[&str]) -> PathBuf {
    framework_fmu(dir, &Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/rotor"), "rotor", version, defines)
}

/// `scenario` with `[plant.fmu]` on the rotor FMU of `dir`, written to `dir/name.toml`.
fn with_rotor(dir: &Path, scenario: &str, name: &str, plant: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{scenario}\n[plant.fmu]\npath = \"rotor.fmu\"\n{plant}")).unwrap();
    p
}

/// configs/examples/rotor-timing.toml: a rotor under PD with 2.7 ms of
/// latency and jitter on every link, so the torque changes off the substep
/// grid. Under a torque held over each segment the rotor's q is quadratic
/// in t, which RK4 integrates exactly: the ME FMU integrated by cosim's RK4
/// and cosim's own rigid-body rotor must give the same trace up to rounding
/// (1e-10); only the segments, split at each actuation instant, make it so.
#[test]
fn a_model_exchange_rotor_integrated_by_rk4_gives_cosims_own_rotor_under_latency_and_jitter() {
    let dir = scratch("fmu-exchange-rotor");
    let native = configs().join("examples/rotor-timing.toml");
    let o = run(&native, &dir.join("native"), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs = trace_table(&dir.join("native"));
    let text = std::fs::read_to_string(&native).unwrap();
    for version in [3, 2] {
        let dir = dir.join(format!("fmi{version}"));
        rotor(&dir, version, &[]);
        let outer = with_rotor(&dir, &text, "me", "interface = \"model_exchange\"\n");
        for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
            let out = dir.join(name);
            let o = run(&outer, &out, &extra.into_iter().collect::<Vec<_>>());
            assert!(o.status.success(), "FMI {version}, {name}: {}", String::from_utf8_lossy(&o.stderr));
            assert_eq!(summary(&out)["engine"], name);
        }
        assert!(trace(&dir.join("distributed")) == trace(&dir.join("in-process")), "FMI {version}: the two engines differ");
        let ours = trace_table(&dir.join("distributed"));
        assert_eq!(ours.1.len(), 501);
        assert_eq!(ours.0, theirs.0, "the columns");
        for name in ["q1", "qd1", "tau_cmd1", "tau_act1"] {
            let (a, b) = (column(&ours, name), column(&theirs, name));
            let gap = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(gap <= 1e-10, "FMI {version}, {name}: the ME rotor and cosim's differ by {gap:e}");
        }
        // The loop moved it: the rotor tracks the sine from q = 0.3.
        let q = column(&ours, "q1");
        assert!(q.iter().fold(0.0f64, |m, x| m.max((x - 0.3).abs())) > 0.05, "the rotor never moved");
    }
}

/// With no timing effects the segments are the substeps (0.1 ms): the
/// rotor's own co-simulation interface, which steps itself by explicit
/// Euler at its fixed 0.1 ms (the framework's code, not cosim's), and cosim
/// integrating its model-exchange interface by `euler` at the substep give
/// the same trace, byte for byte.
#[test]
fn cosim_integrating_the_rotor_by_euler_equals_the_rotor_stepping_itself_to_the_bit() {
    let dir = scratch("fmu-exchange-euler");
    // rotor-timing.toml with its [timing] tables (latency, jitter, links) replaced.
    let text = std::fs::read_to_string(configs().join("examples/rotor-timing.toml")).unwrap();
    let (timing, robot) = (text.find("[timing]").unwrap(), text.find("[robot]").unwrap());
    let scenario =
        format!("{}[timing]\nperiod = \"1ms\"\nsubstep = \"0.1ms\"\nintegrator = \"euler\"\n\n{}", &text[..timing], &text[robot..]);
    for version in [3, 2] {
        let dir = dir.join(format!("fmi{version}"));
        rotor(&dir, version, &[]);
        for interface in ["co_simulation", "model_exchange"] {
            let p = with_rotor(&dir, &scenario, interface, &format!("interface = \"{interface}\"\n"));
            let o = run(&p, &dir.join(interface), &[]);
            assert!(o.status.success(), "FMI {version}, {interface}: {}", String::from_utf8_lossy(&o.stderr));
        }
        let same = trace(&dir.join("co_simulation")) == trace(&dir.join("model_exchange"));
        assert!(same, "FMI {version}: the rotor's Euler and cosim's differ");
        let q = column(&trace_table(&dir.join("model_exchange")), "q1");
        assert!(q.iter().fold(0.0f64, |m, x| m.max((x - 0.3).abs())) > 0.05, "the rotor never moved");
    }
}

/// What cosim's model-exchange master cannot do is refused before a graph
/// starts, naming the key and the file.
#[test]
fn what_model_exchange_cannot_run_is_refused_naming_the_key() {
    let dir = scratch("fmu-exchange-refused");
    let text = std::fs::read_to_string(configs().join("examples/rotor-timing.toml")).unwrap();
    rotor(&dir, 3, &[]);
    // cosim's exported rotor offers co-simulation only.
    let exported = dir.join("exported");
    std::fs::create_dir_all(&exported).unwrap();
    let o = cosim()
        .arg("export-fmu")
        .arg(configs().join("examples/rotor-timing.toml"))
        .arg("--out")
        .arg(exported.join("rotor.fmu"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let me = "interface = \"model_exchange\"\n";
    let cases = [
        (with_rotor(&exported, &text, "cs-only", me), "plant.fmu.interface", "offers no model-exchange interface"),
        (
            with_rotor(&dir, &text.replace("integrator = \"rk4\"", "integrator = \"semi_implicit_euler\""), "semi", me),
            "timing.integrator",
            "semi_implicit_euler needs cosim's own (q, q̇) split",
        ),
    ];
    for (scenario, key, expected) in cases {
        let err = assert_refused_before_start(&dir, &scenario, key, expected);
        assert!(err.contains("rotor.fmu"), "{}: the file is not named: {err}", scenario.display());
    }
}

/// Events end the pieces of a segment without changing what is
/// integrated: the rotor with a state event where q1 = 0.25 (which the
/// rotor crosses), and the rotor with a time event at 0.25037 s, each
/// integrated by RK4 in rotor-timing.toml, give cosim's own rotor within
/// 1e-10, as the rotor without events does. (tests/reference_fmus.rs
/// shows that events act: BouncingBall's impacts.)
#[test]
fn a_rotor_with_state_and_time_events_still_gives_cosims_own_rotor() {
    let dir = scratch("fmu-exchange-events");
    let native = configs().join("examples/rotor-timing.toml");
    let o = run(&native, &dir.join("native"), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs = trace_table(&dir.join("native"));
    let q = column(&theirs, "q1");
    assert!(q.iter().any(|x| *x < 0.25) && q.iter().any(|x| *x > 0.25), "the rotor never crosses q1 = 0.25");
    let text = std::fs::read_to_string(&native).unwrap();
    for (name, define) in [("state", "-DROTOR_EVENT_INDICATOR"), ("time", "-DROTOR_TIME_EVENT")] {
        let d = dir.join(name);
        rotor(&d, 3, &[define]);
        let p = with_rotor(&d, &text, name, "interface = \"model_exchange\"\n");
        let o = run(&p, &d.join("run"), &[]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let ours = trace_table(&d.join("run"));
        for c in ["q1", "qd1", "tau_act1"] {
            let gap = column(&ours, c).iter().zip(column(&theirs, c)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(gap <= 1e-10, "{name} events, {c}: {gap:e} off cosim's rotor");
        }
    }
}
