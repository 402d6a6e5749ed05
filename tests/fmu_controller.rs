//! `[controller] kind = "fmu"`: a PD law written in C as an FMU
//! (tests/fmus/pd/, apart from cosim's `pd`) under cosim's observer, an
//! actuator fault, latency and jitter: the trace of cosim's own PD, byte
//! for byte, distributed and in-process, and as an FMI 2.0 build of the
//! same C; a bad one refused naming the key;
//! one that fails stops the run naming the controller; a model-exchange
//! PID FMU (tests/fmus/pid) integrated by cosim over each period.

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

/// tests/fmus/pid (a PID law with a filtered derivative, in continuous
/// time on the Reference FMUs' framework, both interfaces) into `dir/pid.fmu`.
fn pid_fmu(dir: &Path) -> PathBuf {
    framework_fmu(dir, &Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/pid"), "pid", 3, &[])
}

fn pid_law(fmu: &Path, interface: &str) -> String {
    format!("kind = \"fmu\"\npath = {:?}\ninterface = \"{interface}\"\n", fmu.display().to_string())
}

/// A model-exchange controller: cosim integrates its states over each
/// control period, under the faults and latency of the PD test. Its
/// torques follow the law recomputed from the trace's estimate and
/// reference, with its states in closed form (the inputs are held over a
/// period: `z += e T`, `w = e + (w − e) e^{−T/tf}`); distributed equals
/// in-process; under `euler` it equals its own co-simulation interface
/// (the framework's Euler at the plant's substep) byte for byte.
#[test]
fn a_model_exchange_fmu_as_the_controller_is_integrated_over_each_period() {
    let dir = scratch("fmu-controller-exchange");
    let fmu = pid_fmu(&dir);
    let me = scenario(&dir, "model-exchange", &pid_law(&fmu, "model_exchange"));
    for (name, extra) in [("distributed", None), ("in-process", Some("--in-process"))] {
        let o = run(&me, &dir.join(name), &extra.into_iter().collect::<Vec<_>>());
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(trace(&dir.join("distributed")) == trace(&dir.join("in-process")), "distributed and in-process differ");
    let table = trace_table(&dir.join("in-process"));
    let (kp, kd, ki, kf, tf, period) = (400.0, 40.0, 200.0, 30.0, 0.02, 1e-3);
    let (mut z, mut w, mut worst) = ([0.0f64; 3], [0.0f64; 3], 0.0f64);
    for k in 0..table.1.len() {
        for j in 0..3 {
            let at = |c: &str| table.1[k][table.0.iter().position(|h| *h == format!("{c}{}", j + 1)).unwrap()];
            let (e, ed) = (at("qref") - at("qhat"), at("qdref") - at("qdhat"));
            let tau = kp * e + kd * ed + ki * z[j] + kf * (e - w[j]);
            worst = worst.max((at("tau_cmd") - tau).abs() / (1.0 + tau.abs()));
            z[j] += e * period;
            w[j] = e + (w[j] - e) * (-period / tf).exp();
        }
    }
    assert!(worst <= 1e-9, "the FMU's torques leave the recomputed law by {worst:e}");
    // The states matter: the integral and the filter are far from zero.
    assert!(z.iter().chain(&w).any(|x| x.abs() > 1e-4), "z {z:?}, w {w:?}");
    let euler = |name: &str, interface: &str| {
        let p = scenario(&dir, name, &pid_law(&fmu, interface));
        let o = run(&p, &dir.join(name), &["--in-process", "--set", "timing.integrator=euler", "--set", "run.duration=2"]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        trace(&dir.join(name))
    };
    assert!(euler("euler-me", "model_exchange") == euler("euler-cs", "co_simulation"), "cosim's Euler and the FMU's own differ");
}

/// What a model-exchange controller cannot run is refused before a graph
/// starts, naming the key and the file.
#[test]
fn what_a_model_exchange_controller_cannot_run_is_refused_naming_the_key() {
    let dir = scratch("fmu-controller-exchange-refused");
    let semi = scenario(&dir, "semi", &pid_law(&pid_fmu(&dir), "model_exchange"));
    let text = std::fs::read_to_string(&semi).unwrap();
    let edited = text.replace("integrator = \"rk4\"", "integrator = \"semi_implicit_euler\"");
    assert_ne!(text, edited, "elbow3-timing.toml's integrator moved");
    std::fs::write(&semi, edited).unwrap();
    let cases = [
        (scenario(&dir, "cs", &pid_law(&pd_fmu(&dir), "model_exchange")), "controller.interface", "offers no model-exchange interface"),
        (semi, "timing.integrator", "semi_implicit_euler needs cosim's own (q, q̇) split"),
    ];
    for (p, key, expected) in cases {
        let err = assert_refused_before_start(&dir, &p, key, expected);
        assert!(err.contains(".fmu"), "{}: the file is not named: {err}", p.display());
    }
}
