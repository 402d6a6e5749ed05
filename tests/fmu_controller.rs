//! `[controller] kind = "fmu"`: a PD law written in C as an FMU
//! (tests/fmus/pd/, apart from cosim's `pd`) under cosim's observer, an
//! actuator fault, latency and jitter: the trace of cosim's own PD, byte
//! for byte, distributed and in-process, and as an FMI 2.0 build of the
//! same C; a bad one refused naming the key;
//! one that fails stops the run naming the controller.

use std::path::{Path, PathBuf};

use cosim_tests::*;

/// elbow3 with a 0.3 ms latency and 0.2 ms of sampling jitter, an actuator
/// loss on joint 2 from 1 s and `controller` as its law.
fn scenario(dir: &Path, name: &str, controller: &str) -> PathBuf {
    let text = std::fs::read_to_string(configs().join("examples/elbow3-timing.toml")).unwrap();
    let (before, _) = text.split_once("[controller]").unwrap();
    let fault = "\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstart = 1.0\nloss = 0.4\n";
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{before}[controller]\n{controller}\n{fault}")).unwrap();
    p
}

fn pd_fmu(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/pd");
    c_fmu(dir, "pd", &[], &[src.join("pd.c")], &src.join("modelDescription.xml"))
}

/// The same C as an FMI 2.0 FMU (tests/fmus/fmi2/face.c).
fn pd_fmu_fmi2(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/pd");
    let text = std::fs::read_to_string(src.join("modelDescription.xml")).unwrap().replace("\"pd\"", "\"pd2\"");
    fmi2_c_fmu(dir, "pd2", &[src.join("pd.c")], &text)
}

fn fmu_law(fmu: &Path, extra: &str) -> String {
    format!("kind = \"fmu\"\npath = {:?}\n{extra}parameters = {{ kp = 400.0, kd = 40.0 }}\n", fmu.display().to_string())
}

#[test]
fn a_c_pd_fmu_as_the_controller_gives_cosims_pd_trace_under_faults_and_latency() {
    let dir = scratch("fmu-controller-equal");
    let fmu = pd_fmu(&dir);
    let built_in = scenario(&dir, "built-in", "kind = \"pd\"\nkp = 400.0\nkd = 40.0");
    let o = run(&built_in, &dir.join("built-in"), &["--in-process"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let with_fmu = scenario(&dir, "fmu", &fmu_law(&fmu, ""));
    let with_fmi2 = scenario(&dir, "fmi2", &fmu_law(&pd_fmu_fmi2(&dir), ""));
    let runs = [("distributed", &with_fmu, None), ("in-process", &with_fmu, Some("--in-process")), ("FMI 2.0", &with_fmi2, None)];
    for (name, scenario, extra) in runs {
        let out = dir.join(name.replace(' ', "-"));
        let o = run(scenario, &out, &extra.into_iter().collect::<Vec<_>>());
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(summary(&out)["engine"], extra.map_or("distributed", |_| "in-process"));
        assert!(trace(&out) == trace(&dir.join("built-in")), "{name}: the FMU law's trace differs from cosim's PD's");
    }
    // The law is a PD of the estimate: recomputed from the trace.
    let (head, rows) = trace_table(&dir.join("in-process"));
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    for r in &rows {
        for j in 1..=3 {
            let (e, ed) =
                (r[col(&format!("qhat{j}"))] - r[col(&format!("qref{j}"))], r[col(&format!("qdhat{j}"))] - r[col(&format!("qdref{j}"))]);
            let tau = -400.0 * e - 40.0 * ed;
            assert!((r[col(&format!("tau_cmd{j}"))] - tau).abs() <= 1e-9 * (1.0 + tau.abs()), "t = {}: joint {j}", r[0]);
        }
    }
    // The loss acts on the command after the law.
    let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] > 1.0).collect();
    assert!(after.iter().all(|r| (r[col("tau_act2")] - 0.6 * r[col("tau_cmd2")]).abs() <= 1e-12 * (1.0 + r[col("tau_cmd2")].abs())));
}

/// Refused before any process starts, naming the key.
#[test]
fn a_bad_fmu_controller_is_refused_naming_the_key() {
    let dir = scratch("fmu-controller-refused");
    let fmu = pd_fmu(&dir);
    let cases = [
        ("missing", fmu_law(&fmu, "torques = [\"tau1\", \"tau2\", \"torque3\"]\n"), "controller.torques", "no Float64 variable torque3"),
        ("kind", fmu_law(&fmu, "positions = [\"q1\", \"q2\", \"tau3\"]\n"), "controller.positions", "tau3 is not an input of the FMU"),
        ("unit", fmu_law(&fmu, "positions = [\"qd1\", \"qd2\", \"qd3\"]\n"), "controller.positions", "qd1 is in rad/s, not rad"),
        ("file", "kind = \"fmu\"\npath = \"nowhere.fmu\"\n".to_string(), "controller.path", "nowhere.fmu"),
    ];
    for (name, law, key, expected) in cases {
        let run_id = format!("controller-refused-{name}-{}", std::process::id());
        let out = dir.join("never");
        let o = run(&scenario(&dir, name, &law), &out, &["--name", &run_id]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let err = assert_refused(&o, &run_id, expected);
        assert!(err.contains(key), "{name}: {err}");
        assert!(!out.join("trace.csv").exists(), "{name}: a run started");
    }
}

/// An FMU law whose `fmi3DoStep` fails from 0.5 s stops the run at that
/// step, naming the controller and the FMU's error; the trace before it is kept.
#[test]
fn an_fmu_controller_failing_mid_run_stops_the_run_naming_it() {
    let dir = scratch("fmu-controller-fails");
    let fmu = pd_fmu(&dir);
    let law =
        format!("kind = \"fmu\"\npath = {:?}\nparameters = {{ kp = 400.0, kd = 40.0, fail_after = 0.5 }}\n", fmu.display().to_string());
    let scenario = scenario(&dir, "failing", &law);
    for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
        let out = dir.join(name);
        // Without jitter, step 500 samples at 0.5 s exactly.
        let args: Vec<&str> = ["--set", "run.duration=1", "--set", "timing.jitter=0ms"].into_iter().chain(extra).collect();
        let o = run(&scenario, &out, &args);
        assert!(!o.status.success(), "{name}: the run should fail");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{name}: {s}");
        let reason = s["reason"].as_str().unwrap();
        for part in ["the controller at t = 0.5 s: ", "pd.fmu: fmi3DoStep returned fmi3Error"] {
            assert!(reason.contains(part), "{name}: {reason}");
        }
        if name == "distributed" {
            assert!(reason.starts_with("controller node failed"), "{reason}");
        }
        let (_, rows) = trace_table(&out);
        assert_eq!(rows.len(), 500, "{name}: the trace of steps 0 … 499");
    }
}
