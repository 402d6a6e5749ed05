//! `cosim export-fmu`: cosim's plant as an FMI 3.0 co-simulation FMU,
//! stepped by FMPy (an independent master) under the applied torques of a
//! cosim run; its q and q̇ must be the run's trace to 1e-12 (they are equal
//! to the bit): a named robot, a URDF arm, a robot with `[drive]` and
//! drive faults, and disturbances. And the input refused.

use std::path::Path;
use std::process::Command;

use cosim_tests::*;

mod pyenv;

/// `cosim export-fmu` with the FMU library of this test build: `cargo test`
/// builds cosim-fmu's cdylib for its own tests, in `deps/`, and leaves it
/// there (only `cargo build` copies it beside `cosim`).
fn export_fmu() -> Command {
    let library = cosim_bin().with_file_name("deps").join("libcosim_fmu.so");
    assert!(library.is_file(), "{} not built: run the tests with `cargo test --workspace`", library.display());
    let mut c = cosim();
    c.arg("export-fmu").env("COSIM_FMU_LIBRARY", library);
    c
}

/// Runs `scenario` (distributed), exports its plant and replays the run in FMPy.
fn replay(name: &str, scenario: &Path, duration: &str) {
    let dir = scratch(&format!("fmu-{name}"));
    let o = run(scenario, &dir.join("run"), &["--set", &format!("run.duration={duration}")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&dir.join("run"))["engine"], "distributed");
    let fmu = dir.join("robot.fmu");
    let o = export_fmu().arg(scenario).arg("--out").arg(&fmu).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(pyenv::python())
        .arg(pyenv::script("fmu_replay.py"))
        .arg(&fmu)
        .arg(dir.join("run/trace.csv"))
        .arg("0.001")
        .output()
        .unwrap();
    assert!(o.status.success(), "fmu_replay.py: {}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["problems"], serde_json::json!([]), "FMPy's validator: {r}");
    assert_eq!(r["fmi_version"], "3.0");
    assert_eq!(r["rows"], r["trace_rows"], "{r}");
    let max = r["max_abs"].as_object().unwrap();
    assert!(!max.is_empty());
    for (column, d) in max {
        assert!(d.as_f64().unwrap() <= 1e-12, "{name}: FMPy's {column} differs from the trace by {d}");
    }
}

#[test]
fn fmpy_stepping_the_exported_elbow3_gives_the_runs_trace() {
    replay("elbow3", &configs().join("examples/elbow3-ctc.toml"), "2");
}

#[test]
fn fmpy_stepping_an_exported_urdf_arm_gives_the_runs_trace() {
    replay("panda", &configs().join("examples/panda-ctc.toml"), "2");
}

/// The drive's open phase on joint 2 at 10 s is inside the FMU.
#[test]
fn fmpy_stepping_an_exported_plant_with_drives_and_a_drive_fault_gives_the_runs_trace() {
    replay("drive", &configs().join("examples/drive-puma560-ctc.toml"), "12");
}

/// Seeded noise, a sine and a step that starts between two steps.
#[test]
fn fmpy_stepping_an_exported_plant_with_disturbances_gives_the_runs_trace() {
    let scenario = scratch("fmu-disturbed-scenario").join("disturbed.toml");
    let disturbance = "\n[disturbance.noise]\nband_hz = 20.0\nstd = [0.5, 0.3, 0.2]\n\n[[disturbance.sine]]\namplitude = [1.0, 0.5, 0.0]\nomega = 7.0\n\n[[disturbance.step]]\nat = 0.7005\nuntil = 1.2\nvalue = [2.0, -1.0, 0.5]\n";
    let text = std::fs::read_to_string(configs().join("examples/elbow3-ctc.toml")).unwrap();
    std::fs::write(&scenario, format!("{text}{disturbance}")).unwrap();
    replay("disturbed", &scenario, "2");
}

#[test]
fn export_fmu_refuses_a_bad_scenario_and_an_existing_output() {
    let dir = scratch("fmu-refused");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[run]\nname = \"x\"\nduration = -1.0\n").unwrap();
    let o = export_fmu().arg(&bad).arg("--out").arg(dir.join("x.fmu")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("x.fmu").exists());
    let out = dir.join("kept.fmu");
    std::fs::write(&out, "mine").unwrap();
    let o = export_fmu().arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), b"mine");
    let o = export_fmu().arg("--out").arg(&out).arg("--force").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(Path::new(&out).metadata().unwrap().len() > 1000);
    // Without the FMU's library: what to build.
    let o = cosim().arg("export-fmu").arg("--out").arg(dir.join("y.fmu")).env("COSIM_FMU_LIBRARY", dir.join("none.so")).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cargo build --release -p cosim-fmu"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("y.fmu").exists());
}

/// cosim's own FMI host (crate cosim-fmi) steps the exported plant under
/// the run's applied torques: the run's trace again, as FMPy gives it.
#[test]
fn cosims_fmi_host_stepping_the_exported_plant_gives_the_runs_trace() {
    let dir = scratch("fmu-host");
    let scenario = configs().join("examples/elbow3-ctc.toml");
    let o = run(&scenario, &dir.join("run"), &["--set", "run.duration=1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fmu_path = dir.join("robot.fmu");
    let o = export_fmu().arg(&scenario).arg("--out").arg(&fmu_path).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut fmu = fmi::Fmu::load(&fmu_path).unwrap();
    let names = |p: &str| (1..=3).map(|j| format!("{p}{j}")).collect::<Vec<_>>();
    let refs = |fmu: &fmi::Fmu, p: &str| names(p).iter().map(|n| fmu.reference(n).unwrap()).collect::<Vec<u32>>();
    let (tau, q, qd) = (refs(&fmu, "tau"), refs(&fmu, "q"), refs(&fmu, "qd"));
    fmu.initialize(0.0).unwrap();
    let (cols, rows) = trace_table(&dir.join("run"));
    let c = |n: &str| cols.iter().position(|x| x == n).unwrap();
    let mut state = [0.0; 3];
    for (k, w) in rows.windows(2).enumerate() {
        let applied: Vec<f64> = names("tau_act").iter().map(|n| w[0][c(n)]).collect();
        fmu.set(&tau, &applied).unwrap();
        fmu.do_step(w[0][c("t")], 0.001).unwrap();
        for (refs, prefix) in [(&q, "q"), (&qd, "qd")] {
            fmu.get(refs, &mut state).unwrap();
            for j in 0..3 {
                let traced = w[1][c(&format!("{prefix}{}", j + 1))];
                assert!((state[j] - traced).abs() <= 1e-12, "step {k}: {prefix}{} {} against the trace's {traced}", j + 1, state[j]);
            }
        }
    }
    // The FMU's own error, with what it logged: a step that skips time.
    let e = fmu.do_step(5.0, 0.001).unwrap_err().to_string();
    assert!(e.contains("fmi3DoStep returned fmi3Error") && e.contains("steps must follow one another"), "{e}");
    assert!(e.starts_with(&fmu_path.display().to_string()), "{e}");
    let e = fmu.reference("tau9").unwrap_err().to_string();
    assert!(e.contains("no Float64 variable tau9"), "{e}");
}

/// The exported FMU's entries, `edit`ed and written to `name`.
fn altered(dir: &Path, fmu: &Path, name: &str, edit: impl Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)>) -> std::path::PathBuf {
    let mut z = fmi::archive::Zip::default();
    for (entry, data) in fmi::archive::entries(&std::fs::read(fmu).unwrap()).unwrap() {
        if let Some((entry, data)) = edit(&entry, data) {
            z.add(&entry, &data, entry.ends_with(".so")).unwrap();
        }
    }
    let out = dir.join(name);
    std::fs::write(&out, z.finish().unwrap()).unwrap();
    out
}

/// Bad FMUs are refused naming the file and what is wrong, and leave no
/// extracted directory behind.
#[test]
fn bad_fmus_are_refused_naming_the_file_and_what_is_wrong() {
    let dir = scratch("fmu-bad");
    let good = dir.join("good.fmu");
    let o = export_fmu().arg("--out").arg(&good).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let not_zip = dir.join("not-a-zip.fmu");
    std::fs::write(&not_zip, "this is text").unwrap();
    let windows = altered(&dir, &good, "windows.fmu", |e, d| Some((e.replace("x86_64-linux", "x86_64-windows"), d)));
    let broken =
        altered(&dir, &good, "broken-xml.fmu", |e, d| Some((e.into(), if e == "modelDescription.xml" { d[..200].to_vec() } else { d })));
    let fmi1 = altered(&dir, &good, "fmi1.fmu", |e, d| {
        Some((
            e.into(),
            if e == "modelDescription.xml" {
                String::from_utf8(d).unwrap().replace("fmiVersion=\"3.0\"", "fmiVersion=\"1.0\"").into_bytes()
            } else {
                d
            },
        ))
    });
    let edited = altered(&dir, &good, "edited.fmu", |e, d| {
        Some((e.into(), if e.ends_with("scenario.toml") { [d, b"\n# edited\n".to_vec()].concat() } else { d }))
    });
    let missing = dir.join("missing.fmu");
    let cases = [
        (&not_zip, "not a ZIP archive"),
        (&windows, "no binary for x86_64-linux (binaries/x86_64-linux/cosim_plant.so); it has: x86_64-windows"),
        (&broken, "modelDescription.xml does not parse"),
        (&fmi1, "fmiVersion 1.0: cosim reads FMI 2.0 and 3.0 FMUs"),
        (&edited, "fmi3InstantiateCoSimulation returned NULL: instantiation token"),
        (&missing, "No such file"),
    ];
    // The extracted directories of this test's FMUs (other tests load theirs beside).
    let stems = ["good", "not-a-zip", "windows", "broken-xml", "fmi2", "edited", "missing"];
    let leftovers = || {
        let mine = |name: &str| {
            name.strip_prefix(&format!("cosim-fmu-{}-", std::process::id()))
                .is_some_and(|r| stems.iter().any(|s| r.ends_with(&format!("-{s}"))))
        };
        std::fs::read_dir(std::env::temp_dir()).unwrap().flatten().filter(|e| mine(&e.file_name().to_string_lossy())).count()
    };
    for (fmu, expected) in cases {
        let e = fmi::Fmu::load(fmu).err().unwrap_or_else(|| panic!("{} loaded", fmu.display())).to_string();
        assert!(e.starts_with(&fmu.display().to_string()) && e.contains(expected), "{}: {e}", fmu.display());
    }
    assert_eq!(leftovers(), 0, "an FMU refused left its extracted files");
    drop(fmi::Fmu::load(&good).unwrap());
    assert_eq!(leftovers(), 0, "an FMU dropped left its extracted files");
}

/// Exports `scenario`'s plant to `dir/name` and returns the scenario text
/// with `[plant.fmu]` on it, written to `dir/<name>.toml`.
fn with_fmu_plant(dir: &Path, scenario: &Path, name: &str, extra: &str) -> std::path::PathBuf {
    let fmu = dir.join(format!("{name}.fmu"));
    let o = export_fmu().arg(scenario).arg("--out").arg(&fmu).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(configs().join("examples/elbow3-ctc.toml")).unwrap();
    let outer = dir.join(format!("{name}.toml"));
    std::fs::write(&outer, format!("{text}\n[plant.fmu]\npath = \"{name}.fmu\"\n{extra}")).unwrap();
    outer
}

/// `[plant.fmu]` with the FMU of elbow3's own plant: the run is the run of
/// cosim's plant, byte for byte, distributed and in-process.
#[test]
fn an_fmu_as_the_plant_gives_the_native_plants_trace_distributed_and_in_process() {
    let dir = scratch("fmu-as-plant");
    let native = configs().join("examples/elbow3-ctc.toml");
    let outer = with_fmu_plant(&dir, &native, "elbow3", "");
    let set = ["--set", "run.duration=2"];
    let o = run(&native, &dir.join("native"), &set);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
        let out = dir.join(name);
        let args: Vec<&str> = set.iter().copied().chain(extra).collect();
        let o = run(&outer, &out, &args);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(summary(&out)["engine"], name);
        assert!(trace(&out) == trace(&dir.join("native")), "{name}: the FMU plant's trace differs from cosim's plant's");
    }
}

/// An FMU that fails inside a step stops the run there, naming the plant,
/// the file and the FMU's message; the trace up to the failure is kept.
#[test]
fn an_fmu_plant_that_fails_mid_run_stops_the_run_naming_it() {
    let dir = scratch("fmu-plant-fails");
    let inner = dir.join("inner.toml");
    let text = std::fs::read_to_string(configs().join("examples/elbow3-ctc.toml")).unwrap();
    // A disturbance step that overflows the state at 0.5 s: the FMU reports it from fmi3DoStep.
    std::fs::write(&inner, format!("{text}\n[[disturbance.step]]\nat = 0.5\nvalue = [1e308, 1e308, 1e308]\n")).unwrap();
    let outer = with_fmu_plant(&dir, &inner, "diverging", "");
    for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
        let out = dir.join(name);
        let args: Vec<&str> = ["--set", "run.duration=1"].into_iter().chain(extra).collect();
        let o = run(&outer, &out, &args);
        assert!(!o.status.success(), "{name}: the run should fail");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{name}: {s}");
        let reason = s["reason"].as_str().unwrap();
        for part in ["the plant at t = 0.5 s", "diverging.fmu: fmi3DoStep returned fmi3Error", "the plant diverged"] {
            assert!(reason.contains(part), "{name}: {reason}");
        }
        if name == "distributed" {
            assert!(reason.starts_with("plant node failed"), "{reason}");
        }
        let (_, rows) = trace_table(&out);
        assert_eq!(rows.len(), 501, "{name}: the trace up to 0.5 s");
    }
}

/// `[plant.fmu]` refused before any process starts, naming the key: the
/// keys it replaces, variables it lacks or that are of the wrong kind or
/// unit, a parameter it lacks, and a file that is not an FMU.
#[test]
fn a_bad_fmu_plant_is_refused_naming_the_key_before_a_graph_starts() {
    let dir = scratch("fmu-plant-refused");
    let native = configs().join("examples/elbow3-ctc.toml");
    let with = |name: &str, extra: &str| with_fmu_plant(&dir, &native, name, extra);
    std::fs::write(dir.join("text.fmu"), "not an FMU").unwrap();
    let text_fmu = {
        let body = std::fs::read_to_string(&native).unwrap();
        let p = dir.join("text.toml");
        std::fs::write(&p, format!("{body}\n[plant.fmu]\npath = \"text.fmu\"\n")).unwrap();
        p
    };
    let friction = {
        let body = std::fs::read_to_string(with("friction", "")).unwrap();
        let p = dir.join("friction-too.toml");
        std::fs::write(&p, format!("{body}\n[friction]\nviscous = 1.0\n")).unwrap();
        p
    };
    let moved = {
        let body =
            std::fs::read_to_string(with("moved", "")).unwrap().replace("q_offset = [0.1, 0.05, 0.1]", "q_offset = [0.2, 0.05, 0.1]");
        let p = dir.join("moved-initial.toml");
        std::fs::write(&p, body).unwrap();
        p
    };
    let cases = [
        (friction, "friction", "which [plant.fmu] replaces"),
        (moved, "initial", "the FMU plant starts at q = [0.3310906671958971, "),
        (with("input", "inputs = [\"tau1\", \"tau2\", \"torque3\"]\n"), "plant.fmu.inputs", "no Float64 variable torque3"),
        (with("kind", "inputs = [\"tau1\", \"tau2\", \"q3\"]\n"), "plant.fmu.inputs", "q3 is not an input of the FMU"),
        (with("unit", "positions = [\"qd1\", \"qd2\", \"qd3\"]\n"), "plant.fmu.positions", "qd1 is in rad/s, not rad"),
        (with("count", "velocities = [\"qd1\", \"qd2\"]\n"), "plant.fmu.velocities", "2 names for a robot of 3 joints"),
        (with("parameter", "parameters = { stiffness = 2.0 }\n"), "plant.fmu.parameters.stiffness", "no Float64 variable stiffness"),
        (text_fmu, "plant.fmu.path", "not a ZIP archive"),
    ];
    // Nor is an FMU plant exported again.
    let o = export_fmu().arg(with("again", "")).arg("--out").arg(dir.join("again-again.fmu")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("plant.fmu: the plant is the FMU"), "{}", String::from_utf8_lossy(&o.stderr));
    for (scenario, key, expected) in cases {
        assert_refused_before_start(&dir, &scenario, key, expected);
    }
}

/// An FMU that crashes inside `fmi3DoStep` (a NULL write at 0.5 s,
/// tests/fmus/crash/) as `[plant.fmu]` of a distributed run: it takes the
/// plant's process down, and the graph names that process and its signal;
/// the trace up to the crash is kept.
#[test]
fn an_fmu_plant_crashing_inside_a_step_is_named_by_the_graphs_crash_detection() {
    let dir = scratch("fmu-plant-crash");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/crash");
    c_fmu(&dir, "crash", &[], &[src.join("crash.c")], &src.join("modelDescription.xml"));
    let text = std::fs::read_to_string(configs().join("examples/elbow3-ctc.toml")).unwrap();
    let scenario = dir.join("crash.toml");
    std::fs::write(&scenario, format!("{text}\n[plant.fmu]\npath = \"crash.fmu\"\n")).unwrap();
    let out = dir.join("run");
    let o = run(&scenario, &out, &["--set", "run.duration=1"]);
    assert!(!o.status.success(), "a run whose plant crashed succeeded");
    let s = summary(&out);
    assert_eq!(s["status"], "aborted", "{s}");
    let reason = s["reason"].as_str().unwrap();
    assert!(reason.contains("plant") && reason.contains("signal 11"), "{reason}");
    let (_, rows) = trace_table(&out);
    assert!((450..=501).contains(&rows.len()), "{} rows: the trace up to the crash at 0.5 s", rows.len());
}
