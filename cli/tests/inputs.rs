//! Inputs a new user writes: `cosim init` for every robot × law, scalar
//! per-joint keys, fault addressing in `--set`/`--vary`, and `cosim check`
//! refusing what a run would refuse (real binary).

use crate::common::{cosim, outside_cargo_test, tmp};
use std::path::Path;
use std::process::Command;

/// The values clap lists for `cosim init --FLAG`.
fn possible(flag: &str) -> Vec<String> {
    let help = String::from_utf8(cosim().args(["init", "--help"]).output().unwrap().stdout).unwrap();
    let at = help.find(&format!("  --{flag} <")).unwrap_or_else(|| panic!("no --{flag} in\n{help}"));
    let rest = &help[at..];
    let list = &rest[rest.find("[possible values: ").unwrap() + 18..];
    list[..list.find(']').unwrap()].split(',').map(|s| s.split_whitespace().collect::<String>()).collect()
}

#[test]
fn init_writes_a_valid_scenario_for_every_robot_and_law() {
    let dir = tmp("init");
    let robots = possible("robot");
    let laws = possible("controller");
    assert!(robots.len() >= 10 && robots.contains(&"panda".to_string()), "{robots:?}");
    assert!(laws.len() >= 19 && laws.contains(&"cafntsm_ftc".to_string()), "{laws:?}");
    let mut failures = Vec::new();
    for r in &robots {
        for c in &laws {
            let f = dir.join(format!("{r}-{c}.toml"));
            let o = cosim().args(["init", "--robot", r, "--controller", c, "--out"]).arg(&f).output().unwrap();
            if !o.status.success() {
                failures.push(format!("init {r} {c}: {}", String::from_utf8_lossy(&o.stderr)));
                continue;
            }
            let o = cosim().arg("check").arg(&f).output().unwrap();
            if !o.status.success() {
                failures.push(format!("check {r} {c}: {}", String::from_utf8_lossy(&o.stderr)));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Complete: every key of the law is set, the optional ones commented out.
    let text = std::fs::read_to_string(dir.join("ur5-cafntsm_ftc.toml")).unwrap();
    for key in ["\nk1 = ", "\nvarpi2 = ", "\n# [timing.link.sensor]", "\n# [[fault]]", "\npolicy = ", "\n# substep = "] {
        assert!(text.contains(key), "no {key:?} in\n{text}");
    }
    // An existing file is not overwritten without --force.
    let again = cosim().args(["init", "--robot", "ur5", "--controller", "ctc", "--out"]).arg(dir.join("ur5-ctc.toml")).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    // Observers too.
    for obs in possible("observer") {
        let f = dir.join(format!("obs-{obs}.toml"));
        assert!(
            cosim()
                .args(["init", "--robot", "exo3", "--controller", "omfat", "--observer", &obs, "--out"])
                .arg(&f)
                .status()
                .unwrap()
                .success()
        );
        assert!(cosim().arg("check").arg(&f).status().unwrap().success(), "{obs}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `text` with every commented-out key line (`# key = value`) and table
/// header (`# [table]`) uncommented; description comments stay, and so
/// does the commented `# [[fault]]` entry, which lists every field a fault
/// may have (alternatives, not defaults: a fault is a loss or stuck or …).
fn uncomment(text: &str) -> String {
    let is_key =
        |l: &str| l.split_once(" = ").is_some_and(|(k, _)| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    let mut in_fault = false;
    let lines = text.lines().map(|l| {
        if l.starts_with("# [") || l.starts_with('[') {
            in_fault = l == "# [[fault]]";
        }
        match l.strip_prefix("# ") {
            Some(rest) if !in_fault && (is_key(rest) || (rest.starts_with('[') && rest.ends_with(']'))) => rest,
            _ => l,
        }
    });
    lines.collect::<Vec<_>>().join("\n") + "\n"
}

/// `cosim init`'s commented defaults are valid values: uncommenting every
/// commented key and table of its output gives a scenario `cosim check`
/// accepts, for every robot (and a URDF given by --urdf) under a few laws.
/// A URDF robot's output has no other model's tables, and no output has
/// rustdoc link syntax.
#[test]
fn init_commented_defaults_check_when_uncommented_and_urdf_output_has_only_its_tables() {
    let dir = tmp("init-uncommented");
    let mut failures = Vec::new();
    let mut cases: Vec<(Vec<String>, String)> = Vec::new();
    for r in possible("robot") {
        for c in ["ctc", "fnn_ppcm", "cafntsm_ftc", "pd"] {
            cases.push((vec!["--robot".into(), r.clone(), "--controller".into(), c.into()], format!("{r}-{c}")));
        }
    }
    let ur5 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/ur5/ur5_robot.urdf");
    cases.push((vec!["--urdf".into(), ur5.display().to_string(), "--controller".into(), "ctc".into()], "urdf-ur5-ctc".into()));
    for (args, name) in cases {
        let o = cosim().arg("init").args(&args).output().unwrap();
        if !o.status.success() {
            failures.push(format!("init {args:?}: {}", String::from_utf8_lossy(&o.stderr)));
            continue;
        }
        let text = String::from_utf8(o.stdout).unwrap();
        if text.contains("[`") || text.contains("`]") {
            failures.push(format!("init {args:?}: rustdoc link syntax in\n{text}"));
        }
        let urdf = args.contains(&"--urdf".to_string()) || ["ur5", "panda", "elbow3-urdf", "puma560-urdf"].contains(&args[1].as_str());
        if urdf {
            for table in ["[robot.elbow3]", "[robot.exo3]", "[robot.planar2]", "[robot.chain]", "variant = ", "form = "] {
                if text.contains(table) {
                    failures.push(format!("init {args:?}: {table} for a URDF robot"));
                }
            }
        }
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, uncomment(&text)).unwrap();
        let o = cosim().arg("check").arg(&f).output().unwrap();
        if !o.status.success() {
            failures.push(format!("check {name} uncommented: {}", String::from_utf8_lossy(&o.stderr)));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `cosim init --urdf FILE` writes a scenario on that file that checks and
/// runs; a branching URDF is refused with exit 2 naming its leaves.
#[test]
fn init_urdf_writes_a_scenario_on_any_urdf_file() {
    let dir = tmp("init-urdf");
    let arm = Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/tests/fixtures/two-joint-arm.urdf");
    let f = dir.join("arm.toml");
    let o = cosim().args(["init", "--controller", "ctc", "--urdf"]).arg(&arm).arg("--out").arg(&f).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&f).unwrap();
    let abs = std::fs::canonicalize(&arm).unwrap();
    assert!(text.contains(&format!("urdf = \"{}\"", abs.display())) || text.contains(&format!("path = \"{}\"", abs.display())), "{text}");
    let out = dir.join("run");
    let o = cosim().args(["run", "--in-process", "--json", "--set", "run.duration=1", "--out"]).arg(&out).arg(&f).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let panda = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/panda/panda.urdf");
    let o = cosim().args(["init", "--controller", "ctc", "--urdf"]).arg(&panda).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("give tip_link") && err.contains("panda_hand_tcp"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_few_init_scenarios_run_and_track() {
    let dir = tmp("init-run");
    for (r, c) in [("elbow3", "ctc"), ("ur5", "ctc"), ("puma560", "cafntsm_ftc"), ("planar2", "pd_gravity")] {
        let f = dir.join(format!("{r}-{c}.toml"));
        assert!(cosim().args(["init", "--robot", r, "--controller", c, "--out"]).arg(&f).status().unwrap().success());
        let out = dir.join(format!("run-{r}-{c}"));
        let o = cosim().args(["run", "--in-process", "--json", "--set", "run.duration=1", "--out"]).arg(&out).arg(&f).output().unwrap();
        assert!(o.status.success(), "{r} {c}: {}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(s["status"], "ok", "{r} {c}");
        // Tracking, recomputed from the trace: |e| stays below 0.5 rad.
        let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let mut lines = trace.lines();
        let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
        let e: Vec<usize> =
            cols.iter().enumerate().filter(|(_, c)| c.starts_with('e') && c[1..].parse::<u32>().is_ok()).map(|(i, _)| i).collect();
        assert!(!e.is_empty());
        let worst = lines.flat_map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            e.iter().map(move |&i| v[i].abs()).collect::<Vec<_>>()
        });
        let worst = worst.fold(0.0, f64::max);
        assert!(worst < 0.5, "{r} {c}: max |e| = {worst}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

const ROTOR: &str = "[run]\nname = \"rotor\"\nduration = 1.0\n\n[timing]\nperiod = \"1ms\"\n\n[robot]\nmodel = \"chain\"\n\n[robot.chain]\n\
link = [{ a = 0.5, mass = 2.0, com = [-0.25, 0.0, 0.0], inertia = [0.05, 0.05, 0.1, 0.0, 0.0, 0.0] }]\n\n[initial]\nq = 0.3\n\n\
[reference]\nkind = \"sine\"\namplitude = 0.2\nomega = 3.0\n\n[controller]\nkind = \"pd\"\nkp = 40.0\nkd = 4.0\n\n[safety]\ntorque_limit = 100\n\n\
[[fault]]\ntarget = \"actuator\"\nstart = 0.2\nbias = 1.0\n\n[[fault]]\ntarget = \"actuator\"\nstart = 0.5\nloss = 0.2\n";

fn metric(csv: &str, row: usize, col: &str) -> f64 {
    let mut l = csv.lines();
    let head: Vec<&str> = l.next().unwrap().split(',').collect();
    let i = head.iter().position(|h| *h == col).unwrap_or_else(|| panic!("no {col} in {head:?}"));
    l.nth(row).unwrap().split(',').nth(i).unwrap().parse().unwrap()
}

#[test]
fn vary_addresses_faults_and_matches_single_runs_with_set() {
    let dir = tmp("fault-vary");
    let f = dir.join("rotor.toml");
    std::fs::write(&f, ROTOR).unwrap();
    let out = dir.join("sweep");
    let o = cosim()
        .arg("sweep")
        .arg(&f)
        .args(["--vary", "fault.2.loss=0..0.6:4", "--vary", "fault.1.start=0.1..0.3:3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12, "{csv}");
    // Case (loss 0.6, start 0.3) is the last row; the same run with --set.
    let single = dir.join("single");
    let o = cosim()
        .args(["run", "--in-process", "--json", "--set", "fault.2.loss=0.6", "--set", "fault.1.start=0.3", "--out"])
        .arg(&single)
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rmse = s["metrics"][0]["rmse"].as_f64().unwrap();
    let col = csv.lines().next().unwrap().split(',').find(|c| c.contains("rmse")).unwrap().to_string();
    assert_eq!(metric(&csv, 11, &col), rmse, "{csv}");
    assert_ne!(metric(&csv, 0, &col), rmse);
    // A fault that does not exist names the override.
    let o = cosim().arg("check").arg(&f).args(["--set", "fault.3.loss=0.5"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("--set fault.3.loss=0.5") && err.contains("numbered 1 to 2"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scalar_per_joint_keys_broadcast() {
    let dir = tmp("scalar");
    let f = dir.join("rotor.toml");
    // Scalars for torque_limit, initial.q, friction and disturbance amplitudes.
    let text = format!("{ROTOR}\n[friction]\nviscous = 0.1\ncoulomb = 0.2\n\n[[disturbance.sine]]\namplitude = 0.5\nomega = 2.0\n");
    std::fs::write(&f, &text).unwrap();
    let list = dir.join("list.toml");
    std::fs::write(
        &list,
        text.replace("q = 0.3", "q = [0.3]")
            .replace("torque_limit = 100", "torque_limit = [100]")
            .replace("viscous = 0.1", "viscous = [0.1]")
            .replace("coulomb = 0.2", "coulomb = [0.2]")
            .replace("amplitude = 0.5", "amplitude = [0.5]"),
    )
    .unwrap();
    let trace = |scenario: &Path, name: &str| {
        let out = dir.join(name);
        assert!(cosim().args(["run", "--in-process", "--out"]).arg(&out).arg(scenario).output().unwrap().status.success());
        std::fs::read(out.join("trace.csv")).unwrap()
    };
    assert_eq!(trace(&f, "a"), trace(&list, "b"), "a scalar and its one-joint list give different traces");
    // On a 3-joint robot, a scalar limit equals the list of three.
    let puma = "../configs/examples/puma560-ctc.toml";
    let ok = cosim().args(["check", puma, "--set", "safety.torque_limit=100", "--set", "initial.qd=0.0"]).output().unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    // A list of the wrong length names the field and the override.
    let e = cosim().args(["check", puma, "--set", "controller.kp=[1,2]"]).output().unwrap();
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(err.contains("--set controller.kp=[1,2]") && err.contains("controller.kp") && err.contains("one number"), "{err}");
    let e = cosim().args(["check", "../configs/003-cafntsm-ftc/s2-cafntsm-ftc.toml", "--set", "controller.k1=[1,2,3]"]).output().unwrap();
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(err.contains("controller.k1: --set controller.k1=[1,2,3]") && err.contains("one number, not one per joint"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_refuses_non_physical_chain_links_naming_the_link() {
    let dir = tmp("physical");
    for (from, to, field) in [
        ("mass = 2.0", "mass = -2.0", "robot.chain.link.1.mass"),
        ("inertia = [0.05, 0.05, 0.1,", "inertia = [0.05, -0.05, 0.1,", "robot.chain.link.1.inertia"),
        ("inertia = [0.05, 0.05, 0.1,", "inertia = [0.01, 0.01, 0.1,", "robot.chain.link.1.inertia"),
    ] {
        let f = dir.join("bad.toml");
        std::fs::write(&f, ROTOR.replace(from, to)).unwrap();
        let o = cosim().arg("check").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(field) && err.contains("bad.toml:"), "{to}: {err}");
        // And run refuses it the same way, without writing its directory.
        let out = dir.join("never");
        let o = cosim().args(["run", "--in-process", "--out"]).arg(&out).arg(&f).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert!(!out.exists(), "{to}: run wrote its directory");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_two_host_endpoints_are_checked_before_anything_runs() {
    // The pings take the endpoint's port + 1, so 65535 cannot be given.
    for (flag, ep, said) in [
        ("--two-host", "nonsense", "expected quic/ADDRESS:PORT"),
        ("--two-host", "quic/127.0.0.1:65535", "a port below 65535"),
        ("--two-host", "tcp/127.0.0.1:7447", "neither authenticated nor encrypted"),
        ("--peer", "tcp/10.0.0.1", "no port"),
    ] {
        let o = cosim().args(["bench", flag, ep]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {ep}: {err}");
        assert!(err.contains(&format!("{flag} {ep}: ")) && err.contains(said), "{err}");
        assert!(o.stdout.is_empty(), "{flag} {ep}: the bench started");
    }
}

/// The repository's external-controller example runs from any directory:
/// its command, like a URDF path, is resolved beside the scenario file, and
/// config.toml records it absolute.
#[test]
fn the_external_controller_example_runs_from_another_directory() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_cosim")).with_file_name("custom-pd");
    if !bin.exists() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        assert!(
            outside_cargo_test(&mut Command::new(cargo))
                .args(["build", "--release", "-p", "custom-controller"])
                .status()
                .unwrap()
                .success()
        );
    }
    let named = repo.join("target/release/custom-pd");
    assert_eq!(named.canonicalize().unwrap(), bin.canonicalize().unwrap(), "the example names {}", named.display());
    let out = tmp("example-elsewhere");
    let o = cosim()
        .current_dir("/")
        .arg("run")
        .arg(repo.join("configs/examples/custom-pd.toml"))
        .args(["--set", "run.duration=0.2", "--set", "metrics.window_start=0", "--force", "--name"])
        .arg(format!("custom-pd-elsewhere-{}", std::process::id()))
        .arg("--out")
        .arg(out.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = std::fs::read_to_string(out.join("run/config.toml")).unwrap();
    assert!(config.contains(&format!("command = [\"{}\", \"--kp\"", named.display())), "{config}");
}

/// A non-integer `p`, `q`, `a` or `b` of `cafntsm_ftc` (documented as
/// integers) is refused, exit 2, naming the field and why; integers pass.
#[test]
fn non_integer_cafntsm_exponents_are_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let s1 = root.join("configs/003-cafntsm-ftc/s1-cafntsm-ftc.toml");
    for (file, set, says) in [
        (&s1, "controller.p=5.5", "controller.p: --set controller.p=5.5: 5.5 is not an integer"),
        (&s1, "controller.b=4.5", "controller.b: --set controller.b=4.5: 4.5 is not an integer"),
    ] {
        let o = cosim().arg("check").arg(file).args(["--set", set]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(says), "{set}: {err}");
    }
    let o = cosim().arg("check").arg(&s1).args(["--set", "controller.p=7"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `[placement] tls` names host A's keys relative to the scenario file:
/// `cosim check` refuses a directory that is not there with the field and
/// its line, `cosim run` refuses one that holds no keys naming the field
/// before anything starts, and keys `cosim keys` made there check.
#[test]
fn placement_tls_is_found_beside_the_scenario_and_refused_by_name() {
    let dir = tmp("placement-tls");
    std::fs::create_dir_all(dir.join("scn")).unwrap();
    let init = cosim().args(["init", "--robot", "planar2", "--controller", "pd"]).output().unwrap();
    assert!(init.status.success());
    let base = String::from_utf8(init.stdout).unwrap();
    let scn = dir.join("scn/two.toml");
    std::fs::write(&scn, format!("{base}\n[placement]\ncontroller = \"remote\"\ntls = \"../keys/a\"\n")).unwrap();
    let line = base.lines().count() + 4;
    let o = cosim().current_dir("/").arg("check").arg(&scn).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("two.toml:{line}: placement.tls: ")) && err.contains("no such directory"), "{err}");
    std::fs::create_dir_all(dir.join("keys/a")).unwrap();
    let out = dir.join("run");
    let o = cosim().current_dir("/").arg("run").arg(&scn).args(["--listen", "quic/127.0.0.1:7447", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("placement.tls: ") && err.contains("ca.pem"), "{err}");
    assert!(!out.exists(), "run wrote its directory");
    std::fs::remove_dir_all(dir.join("keys")).unwrap();
    let keys = cosim().arg("keys").arg(dir.join("keys")).args(["--graph", "g", "--host", "a=127.0.0.1", "--host", "b"]).output().unwrap();
    assert!(keys.status.success(), "{}", String::from_utf8_lossy(&keys.stderr));
    let o = cosim().current_dir("/").arg("check").arg(&scn).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}
