//! `[drive.fmu]`: a drive FMU written in C (tests/fmus/dcmotor/, the same
//! motor and current loop as the built-in `[drive]`, coded apart from it)
//! under docs/papers/003.md's fault-tolerant law with an open phase: the
//! built-in drive and the FMU drive give the same trace, distributed and
//! in-process, and as an FMI 2.0 build of the same C; bad drive FMUs are refused naming the key; a drive FMU that
//! fails stops the run naming the drive.

use std::path::{Path, PathBuf};

use cosim_tests::*;

mod pyenv;

/// The scenario with the C drive FMU.
const EXAMPLE: &str = "examples/drive-fmu-puma560-cafntsm.toml";

/// Compiles tests/fmus/dcmotor into `dir/<id>.fmu`, its model description
/// edited by `edit`.
fn dcmotor(dir: &Path, id: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/dcmotor");
    let xml = dir.join(format!("{id}.xml"));
    let text = std::fs::read_to_string(src.join("modelDescription.xml")).unwrap().replace("\"dcmotor\"", &format!("\"{id}\""));
    std::fs::write(&xml, edit(&text)).unwrap();
    let c = dir.join(format!("{id}.c"));
    std::fs::copy(src.join("dcmotor.c"), &c).unwrap();
    c_fmu(dir, id, &[], &[c], &xml)
}

/// tests/fmus/dcmotor built for FMI 2.0 (`tests/fmus/fmi2/face.c` over
/// the same C) into `dir/dcmotor2.fmu`.
fn dcmotor_fmi2(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/dcmotor");
    let text = std::fs::read_to_string(src.join("modelDescription.xml")).unwrap().replace("\"dcmotor\"", "\"dcmotor2\"");
    fmi2_c_fmu(dir, "dcmotor2", &[src.join("dcmotor.c")], &text)
}

/// The example with its FMU at `fmu`, `edit`ed, in `dir/<name>.toml`.
fn with_drive_fmu(dir: &Path, name: &str, fmu: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(configs().join(EXAMPLE)).unwrap();
    let text = text.replace("path = \"fmus/dcmotor.fmu\"", &format!("path = {:?}", fmu.display().to_string()));
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

/// `text` with `by` after the first `at`.
fn after(at: &'static str, by: &'static str) -> impl Fn(String) -> String {
    move |text| text.replacen(at, &format!("{at}{by}"), 1)
}

/// Besides the example's open phase: a current-sensor bias and a bus sag
/// (off the control grid; the FMU reads them from its inputs).
const MORE_FAULTS: &str = "\n[[fault]]\ntarget = \"drive\"\njoint = 3\nstart = 12.0004\ncurrent_bias = 0.5\n\n[[fault]]\ntarget = \"drive\"\njoint = 1\nstart = 15.00035\nend = 17.5\nbus_sag = 0.9\n";

/// The example with the built-in drive of the same motors instead of the
/// FMU, and `faults` after it.
fn with_built_in_drive(dir: &Path, faults: &str) -> PathBuf {
    let text = std::fs::read_to_string(configs().join(EXAMPLE)).unwrap();
    let (before, after) = text.split_once("\n[drive.fmu]\n").unwrap();
    let p = dir.join("built-in.toml");
    std::fs::write(&p, format!("{before}{DCMOTOR_BUILT_IN}\n{}{faults}", &after[after.find("[[fault]]").unwrap()..])).unwrap();
    p
}

#[test]
fn the_c_drive_fmu_gives_the_built_in_drives_trace_under_003_with_an_open_phase() {
    let dir = scratch("fmu-drive-equal");
    let fmu = dcmotor(&dir, "dcmotor", str::to_string);
    let built_in = with_built_in_drive(&dir, MORE_FAULTS);
    let o = run(&built_in, &dir.join("built-in"), &["--in-process"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = [
        ("distributed", with_drive_fmu(&dir, "fmu", &fmu, |t| t + MORE_FAULTS), None),
        ("in-process", with_drive_fmu(&dir, "fmu", &fmu, |t| t + MORE_FAULTS), Some("--in-process")),
        // The same C as an FMI 2.0 FMU.
        ("FMI 2.0", with_drive_fmu(&dir, "fmi2", &dcmotor_fmi2(&dir), |t| t + MORE_FAULTS), Some("--in-process")),
        // The FMU kept in configs/ for the example.
        (
            "the example's FMU",
            with_drive_fmu(&dir, "example", &configs().join("examples/fmus/dcmotor.fmu"), |t| t + MORE_FAULTS),
            Some("--in-process"),
        ),
    ];
    for (name, scenario, extra) in runs {
        let out = dir.join(name.replace(' ', "-"));
        let o = run(&scenario, &out, &extra.into_iter().collect::<Vec<_>>());
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert_same_20s_trace(&dir.join("built-in"), &out, name);
    }
    // The open phase acts from 8 s: joint 2's applied torque is n η k_t i
    // times what is left of k_t, recomputed from the trace's current.
    let (head, rows) = trace_table(&dir.join("built-in"));
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (t, i2, tau2) = (col("t"), col("i2"), col("tau_drive2"));
    for r in &rows {
        let left = if r[t] >= 8.0 { 0.5 } else { 1.0 };
        let expected = 100.0 * 0.9 * 0.2 * r[i2] * left;
        assert!((r[tau2] - expected).abs() <= 1e-12 * (1.0 + expected.abs()), "t = {}: {} vs {expected}", r[t], r[tau2]);
    }
    assert!(rows.iter().any(|r| r[t] > 8.0 && r[i2].abs() > 1.0), "joint 2 draws current after the fault");
    // The bus sag limits joint 1's voltage to 10 % of 48 V while it lasts, and the loop runs into it.
    let u1 = col("u1");
    let sagged = rows.iter().filter(|r| r[t] > 15.00035 && r[t] < 17.5).map(|r| r[u1].abs()).fold(0.0f64, f64::max);
    assert!((sagged - 0.1 * 48.0).abs() < 1e-9, "the largest |u1| under the sag is {sagged} V");
}

/// Refused before any process starts, naming the key: an electrical key
/// beside the FMU, a variable it lacks, one of the wrong unit, a parameter
/// it lacks, and a current-bias fault for an FMU without the input for it.
#[test]
fn a_bad_drive_fmu_is_refused_naming_the_key_before_a_graph_starts() {
    let dir = scratch("fmu-drive-refused");
    let fmu = dcmotor(&dir, "dcmotor", str::to_string);
    let unbiased = dcmotor(&dir, "unbiased", |x| x.lines().filter(|l| !l.contains("current_bias")).collect::<Vec<_>>().join("\n"));
    let bias_fault = |t: String| t + "\n[[fault]]\ntarget = \"drive\"\njoint = 3\nstart = 1.0\ncurrent_bias = 0.5\n";
    let cases = [
        (
            with_drive_fmu(&dir, "electrical", &fmu, after("rotor_inertia = 1.0e-5", "\nresistance = 1.2")),
            "drive.resistance",
            "is the FMU's with [drive.fmu]",
        ),
        (
            with_drive_fmu(&dir, "missing", &fmu, after("[drive.fmu]\n", "commands = [\"tau_cmd1\", \"tau_cmd2\", \"torque3\"]\n")),
            "drive.fmu.commands",
            "no Float64 variable torque3",
        ),
        (
            with_drive_fmu(&dir, "unit", &fmu, after("[drive.fmu]\n", "velocities = [\"tau_cmd1\", \"tau_cmd2\", \"tau_cmd3\"]\n")),
            "drive.fmu.velocities",
            "tau_cmd1 is in N.m, not rad/s",
        ),
        (
            with_drive_fmu(&dir, "parameter", &fmu, after("[drive.fmu.parameters]", "\nstiffness = 2.0")),
            "drive.fmu.parameters.stiffness",
            "no Float64 variable stiffness",
        ),
        (
            with_drive_fmu(&dir, "unbiased", &unbiased, bias_fault),
            "drive.fmu.current_bias",
            "a current_bias drive fault needs the FMU's inputs",
        ),
    ];
    for (scenario, key, expected) in cases {
        assert_refused_before_start(&dir, &scenario, key, expected);
    }
    // Nor is a plant with a drive FMU exported (it would not carry the drive's FMU).
    let o = cosim().args(["export-fmu"]).arg(configs().join(EXAMPLE)).arg("--out").arg(dir.join("never.fmu")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("drive.fmu: the drive is the FMU"), "{}", String::from_utf8_lossy(&o.stderr));
    // With the input, the same fault runs.
    let o = run(
        &with_drive_fmu(&dir, "biased", &fmu, bias_fault),
        &dir.join("biased"),
        &["--set", "run.duration=1.5", "--set", "metrics.window_start=0", "--in-process"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A drive FMU whose `fmi3DoStep` fails at 0.5 s stops the run there,
/// naming the plant, the drive, the file and the FMU's error; the trace up
/// to it is kept.
#[test]
fn a_drive_fmu_failing_mid_run_stops_the_run_naming_the_drive() {
    let dir = scratch("fmu-drive-fails");
    let fmu = dcmotor(&dir, "failing", str::to_string);
    let scenario = with_drive_fmu(&dir, "failing", &fmu, after("[drive.fmu.parameters]", "\nfail_after = 0.5"));
    for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
        let out = dir.join(name);
        let args: Vec<&str> = ["--set", "run.duration=1", "--set", "metrics.window_start=0"].into_iter().chain(extra).collect();
        let o = run(&scenario, &out, &args);
        assert!(!o.status.success(), "{name}: the run should fail");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{name}: {s}");
        let reason = s["reason"].as_str().unwrap();
        for part in ["the plant at t = 0.5 s: the drive: ", "failing.fmu: fmi3DoStep returned fmi3Error"] {
            assert!(reason.contains(part), "{name}: {reason}");
        }
        let (_, rows) = trace_table(&out);
        assert_eq!(rows.len(), 501, "{name}: the trace up to 0.5 s");
    }
}

/// `cosim bench` on the example adds the (g) rows: the drive FMU's calls
/// per control step made by cosim, and the same calls in FMPy's master
/// loop (FMPy from the tests' venv); each a measured, finite time.
#[test]
fn bench_on_a_drive_fmu_scenario_measures_the_fmus_calls_in_cosim_and_in_fmpy() {
    let o = cosim()
        .args(["bench", "--steps", "50", "--reps", "1", "--json"])
        .arg(configs().join(EXAMPLE))
        .env("COSIM_PYTHON", pyenv::python())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let g = &r["drive_fmu"];
    for key in ["cosim_calls_us", "fmpy_loop_us", "in_process_step_us", "ratio_fmpy_loop_to_in_process_step"] {
        let v = g[key].as_f64().unwrap_or(f64::NAN);
        assert!(v.is_finite() && v > 0.0, "{key}: {g}");
    }
    let names: Vec<&str> =
        r["rows"].as_array().unwrap().iter().filter_map(|row| row["name"].as_str()).filter(|n| n.starts_with("(g) ")).collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names[0].contains("(20 segments)"), "{names:?}");
}
