//! The `cosim` command line on good and bad scenarios (real binary).

use crate::common::{cosim, tmp};

const GOOD: &str = include_str!("../../configs/examples/puma560-ctc.toml");

const FNN: &str = include_str!("../../configs/000-fnn-ppcm/fnn-ppcm.toml");

/// A bad scenario: (name, text, field the message must name, a line of the
/// text the message must point at).
type Case = (&'static str, String, &'static str, Option<&'static str>);

fn edit(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "fixture lost {from:?}");
    base.replacen(from, to, 1)
}

fn bad_cases() -> Vec<Case> {
    let g = GOOD;
    vec![
        ("syntax error", edit(g, "[robot]", "[robot"), "", Some("[robot")),
        ("unknown key", edit(g, "duration = 20.0", "duration = 20.0\ndurration = 3"), "run.durration", Some("durration = 3")),
        ("unknown key in controller", edit(g, "kind = \"ctc\"", "kind = \"ctc\"\nkpp = 3"), "controller.kpp", Some("kpp = 3")),
        ("wrong type", edit(g, "duration = 20.0", "duration = [1, 2]"), "run.duration", Some("duration = [1, 2]")),
        ("wrong type of a gain", edit(g, "kind = \"ctc\"", "kind = \"ctc\"\nkp = \"high\""), "controller", Some("[controller]")),
        ("missing field", edit(g, "name = \"puma560-ctc\"", ""), "name", None),
        ("missing section", edit(g, "[controller]\nkind = \"ctc\"", ""), "controller", None),
        ("negative period", edit(g, "period = \"1ms\"", "period = -0.001"), "timing.period", Some("period = -0.001")),
        ("zero period", edit(g, "period = \"1ms\"", "period = 0"), "timing.period", Some("period = 0")),
        ("negative duration", edit(g, "duration = 20.0", "duration = -5"), "run.duration", Some("duration = -5")),
        (
            "substep larger than period",
            edit(g, "period = \"1ms\"", "period = \"1ms\"\nsubstep = \"2ms\""),
            "timing.substep",
            Some("substep = \"2ms\""),
        ),
        (
            "substep not dividing period",
            edit(g, "period = \"1ms\"", "period = \"1ms\"\nsubstep = \"0.3ms\""),
            "timing.substep",
            Some("substep = \"0.3ms\""),
        ),
        ("bad time unit", edit(g, "period = \"1ms\"", "period = \"1 fortnight\""), "timing.period", Some("period = \"1 fortnight\"")),
        (
            "unknown integrator",
            edit(g, "integrator = \"rk4\"", "integrator = \"rk45\""),
            "timing.integrator",
            Some("integrator = \"rk45\""),
        ),
        (
            "DOF mismatch of controller gains",
            edit(g, "kind = \"ctc\"", "kind = \"ctc\"\nkp = [150.0, 150.0]"),
            "controller.kp",
            Some("kp = [150.0, 150.0]"),
        ),
        ("DOF mismatch of the initial state", edit(g, "q = [0.0, 0.0, 0.0]", "q = [0.0, 0.0]"), "initial.q", Some("q = [0.0, 0.0]")),
        (
            "DOF mismatch of friction",
            edit(g, "[reference]", "[friction]\nviscous = [1, 2, 3, 4]\n\n[reference]"),
            "friction.viscous",
            Some("viscous = [1, 2, 3, 4]"),
        ),
        ("NaN duration", edit(g, "duration = 20.0", "duration = nan"), "run.duration", Some("duration = nan")),
        ("NaN gain", edit(g, "kind = \"ctc\"", "kind = \"ctc\"\nkp = nan"), "controller.kp", Some("kp = nan")),
        ("unknown model", edit(g, "model = \"puma560\"", "model = \"puma600\""), "robot.model", Some("model = \"puma600\"")),
        ("unknown controller", edit(g, "kind = \"ctc\"", "kind = \"mpc\""), "controller", Some("kind = \"mpc\"")),
        (
            "unknown observer",
            edit(g, "[controller]", "[observer]\nkind = \"kalman\"\n\n[controller]"),
            "observer",
            Some("kind = \"kalman\""),
        ),
        (
            "fault on a joint that does not exist",
            format!("{g}\n[[fault]]\ntarget = \"actuator\"\njoint = 4\nloss = 0.5\n"),
            "fault.1.joint",
            Some("joint = 4"),
        ),
        (
            "fault value out of range",
            format!("{g}\n[[fault]]\ntarget = \"actuator\"\njoint = 1\nloss = 1.5\n"),
            "fault.1.loss",
            Some("loss = 1.5"),
        ),
        (
            "overlapping contradictory faults",
            format!(
                "{g}\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstuck = 3.0\nstart = 1.0\n\n[[fault]]\ntarget = \"actuator\"\njoint = 2\ntotal = true\nstart = 2.0\n"
            ),
            "fault.2.total",
            Some("total = true"),
        ),
        (
            "override for another model",
            edit(g, "model = \"puma560\"", "model = \"puma560\"\n\n[robot.planar2]\nm2 = 2.0"),
            "robot.planar2",
            Some("[robot.planar2]"),
        ),
        (
            "omega2 outside (1/2, 1)",
            edit(FNN, "kind = \"fnn_ppcm\"", "kind = \"fnn_ppcm\"\nomega2 = 1.2"),
            "controller.omega2",
            Some("omega2 = 1.2"),
        ),
        ("B0 not above |e(0)|", edit(FNN, "q_offset = [0.30, 0.10, 0.25]", "q_offset = [0.30, 0.20, 0.25]"), "controller.b0", None),
        ("zero initial error for PPC", edit(FNN, "q_offset = [0.30, 0.10, 0.25]", "q_offset = [0.30, 0.0, 0.25]"), "controller.b0", None),
        (
            "cartesian path on a 4-joint robot",
            edit(g, "model = \"puma560\"", "model = \"srs4\"")
                .replace("kind = \"sine\"", "kind = \"cartesian_helix\"")
                .replace("q = [0.0, 0.0, 0.0]", "q = [0.0, 0.0, 0.0, 0.0]"),
            "reference",
            None,
        ),
    ]
}

#[test]
fn bad_scenarios_name_field_and_line_and_exit_2() {
    let dir = tmp("bad");
    let cases = bad_cases();
    assert!(cases.len() >= 25);
    for (name, text, field, needle) in cases {
        let f = dir.join(format!("{}.toml", name.replace([' ', '|', '/', '(', ')', ','], "_")));
        std::fs::write(&f, &text).unwrap();
        let out_dir = dir.join(format!("out-{}", name.replace(' ', "_")));
        let out = cosim().args(["run", "--in-process", "--out"]).arg(&out_dir).arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: exit code, stderr: {err}");
        assert!(err.contains(field), "{name}: message does not name {field:?}: {err}");
        if let Some(n) = needle {
            let line = text.lines().position(|l| l.trim() == n.trim()).map(|i| i + 1).unwrap_or_else(|| panic!("{name}: no line {n:?}"));
            assert!(err.contains(&format!(".toml:{line}:")), "{name}: message does not point at line {line} ({n:?}): {err}");
        } else {
            assert!(err.contains(".toml:") || err.contains(".toml: "), "{name}: no file in {err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "{name}: one clear message, got: {err}");
        assert!(!out_dir.exists(), "{name}: an output directory was created for a bad scenario");
        // The distributed engine refuses it the same way, before any process starts.
        let dist = cosim().args(["run", "--out"]).arg(&out_dir).arg(&f).output().unwrap();
        assert_eq!(dist.status.code(), Some(2), "{name}: distributed exit code");
        assert!(!out_dir.exists());
        let chk = cosim().arg("check").arg(&f).output().unwrap();
        assert_eq!(chk.status.code(), Some(2), "{name}: check exit code");
    }
}

#[test]
fn run_writes_the_run_directory_and_set_overrides_apply() {
    let dir = tmp("good");
    let f = dir.join("puma.toml");
    std::fs::write(&f, GOOD).unwrap();
    let out = dir.join("run");
    let st = cosim().args(["run", "--in-process", "--set", "run.duration=0.5", "--out"]).arg(&out).arg(&f).status().unwrap();
    assert!(st.success());
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["engine"], "in-process");
    assert_eq!(summary["steps"], 501);
    assert!(summary["wall_time_s"].as_f64().unwrap() > 0.0);
    for key in supervisor::record::JointMetrics::NAMES {
        assert!(summary["metrics"][0].get(key).is_some(), "summary metric {key} missing");
    }
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 502);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("duration = 0.5"), "resolved config has the override: {config}");
    // The resolved config is itself a valid scenario.
    assert!(cosim().arg("check").arg(out.join("config.toml")).status().unwrap().success());
    // An existing run directory is refused without --force.
    let again = cosim().args(["run", "--in-process", "--out"]).arg(&out).arg(&f).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    // A --set with a bad value is validated like the file.
    let bad = cosim().args(["check", "--set", "timing.period=-1"]).arg(&f).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("timing.period"));
}

#[test]
fn sweep_shards_merge_to_the_full_grid_and_jobs_do_not_change_results() {
    let dir = tmp("sweep");
    let f = dir.join("puma.toml");
    std::fs::write(&f, GOOD).unwrap();
    let sweep = |out: &str, extra: &[&str]| {
        let o = cosim()
            .args(["sweep"])
            .arg(&f)
            .args([
                "--vary",
                "timing.latency=0ms..2ms:3",
                "--vary",
                "controller.kind=ctc,pd_gravity",
                "--set",
                "run.duration=1",
                "--set",
                "controller.kp=150",
                "--set",
                "controller.kd=20",
                "--out",
            ])
            .arg(dir.join(out))
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.join(out).join("results.csv")).unwrap()
    };
    let one = sweep("j1", &["--jobs", "1"]);
    let two = sweep("j2", &["--jobs", "2"]);
    assert_eq!(one, two);
    assert_eq!(one.lines().count(), 7, "6 cases and a header");
    assert!(dir.join("j1/rmse.svg").exists());
    sweep("s1", &["--shard", "1/2"]);
    sweep("s2", &["--shard", "2/2"]);
    let o = cosim().args(["sweep", "--merge"]).arg(dir.join("s1")).arg(dir.join("s2")).arg("--out").arg(dir.join("m")).output().unwrap();
    assert!(o.status.success());
    assert_eq!(std::fs::read_to_string(dir.join("m/results.csv")).unwrap(), one);
    // A bad case is refused before anything runs.
    let o = cosim().args(["sweep"]).arg(&f).args(["--vary", "timing.period=1ms,-1ms", "--out"]).arg(dir.join("bad")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("bad/results.csv").exists());
}

/// A sweep whose `abort` cases stop at the first step: their metrics are
/// empty cells with the reason, the console names them; `--index` over every
/// case plus `--merge` is the same results.csv and figures byte for byte;
/// `--out` into a non-empty directory needs `--force`; `--keep-traces`
/// keeps each case's run directory.
#[test]
fn sweep_failed_cases_index_merge_list_and_force() {
    let dir = tmp("sweep-index");
    let f = dir.join("puma.toml");
    std::fs::write(&f, GOOD).unwrap();
    let grid = [
        "--vary",
        "safety.policy=saturate,abort",
        "--vary",
        "timing.latency=0..0.001:2",
        "--set",
        "run.duration=0.2",
        "--set",
        "metrics.window_start=0",
        "--set",
        "safety.torque_limit=[5,5,5]",
    ];
    let sweep = |extra: &[&str]| cosim().arg("sweep").arg(&f).args(grid).args(extra).output().unwrap();
    let full = dir.join("full");
    let o = sweep(&["--keep-traces", "--out", full.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("2 not ok (case 2, 3)"), "{stdout}");
    assert!(stderr.contains("case 2 (safety.policy=abort, timing.latency=0): aborted: "), "{stderr}");
    let table = std::fs::read_to_string(full.join("results.csv")).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    let head = &rows[0];
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (status, reason, first) = (col("status"), col("reason"), col("rmse1"));
    assert_eq!(rows.len(), 5);
    for r in &rows[1..] {
        let metrics = &r[first..reason];
        assert_eq!(metrics.len(), 27, "9 metrics × 3 joints");
        if r[status] == "ok" {
            // Every metric is a number (a settling time may be NaN: never settled).
            let numbers = metrics.iter().zip(&head[first..]).filter(|(_, h)| !h.starts_with("settling_time"));
            assert!(numbers.clone().count() == 24 && numbers.clone().all(|(m, _)| m.parse::<f64>().is_ok_and(f64::is_finite)), "{r:?}");
            assert!(r[reason].is_empty());
        } else {
            assert_eq!(r[status], "aborted");
            assert!(metrics.iter().all(|m| m.is_empty()), "a failed case has empty (NaN) metrics, never 0: {r:?}");
            assert!(!r[reason].is_empty());
        }
    }
    // The kept run directories, and an ok row against its own `cosim run`.
    for i in 0..4 {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(full.join(format!("case-{i:04}/summary.json"))).unwrap()).unwrap();
        assert_eq!(s["status"], rows[i + 1][status]);
        assert!(full.join(format!("case-{i:04}/trace.csv")).is_file());
    }
    let one = dir.join("one");
    let o = cosim()
        .args(["run", "--in-process", "--json", "--out"])
        .arg(&one)
        .arg(&f)
        .args(["--set", "run.duration=0.2", "--set", "metrics.window_start=0", "--set", "safety.torque_limit=[5,5,5]"])
        .args(["--set", "timing.latency=1ms"])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rows[2][first].parse::<f64>().unwrap(), s["metrics"][0]["rmse"].as_f64().unwrap());

    // --force.
    let again = sweep(&["--out", full.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert!(sweep(&["--force", "--out", full.to_str().unwrap()]).status.success());

    // --list.
    let o = sweep(&["--list"]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "case,safety.policy,timing.latency\n0,saturate,0\n1,saturate,0.001\n2,abort,0\n3,abort,0.001\n"
    );

    // Each case on its own (one through an environment variable), then merged.
    let arr = dir.join("array");
    for i in 0..4 {
        let o = if i == 2 {
            cosim().arg("sweep").arg(&f).args(grid).args(["--index-env", "TASK_ID", "--out"]).arg(&arr).env("TASK_ID", "2").output()
        } else {
            cosim().arg("sweep").arg(&f).args(grid).args(["--index", &i.to_string(), "--out"]).arg(&arr).output()
        }
        .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(arr.join(format!("case-{i:04}/trace.csv")).is_file());
    }
    let o = sweep(&["--index", "4", "--out", arr.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cases 0..=3"));
    let o = cosim().arg("sweep").arg(&f).args(grid).args(["--index-env", "NO_SUCH_VAR_X"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let cases: Vec<_> = (0..4).rev().map(|i| arr.join(format!("case-{i:04}"))).collect();
    let o = cosim().args(["sweep", "--merge"]).args(&cases).arg("--out").arg(&arr).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(arr.join("results.csv")).unwrap(), table);
    assert_eq!(std::fs::read(arr.join("rmse.svg")).unwrap(), std::fs::read(full.join("rmse.svg")).unwrap());
}

/// Completions and man pages come from the command line's definition: every
/// verb and its flags are in them.
#[test]
fn completions_and_man_pages_name_every_verb() {
    for shell in ["bash", "zsh", "fish"] {
        let o = cosim().args(["completions", shell]).output().unwrap();
        assert!(o.status.success());
        let text = String::from_utf8_lossy(&o.stdout);
        for word in ["sweep", "reproduce", "index-env", "keep-traces"] {
            assert!(text.contains(word), "{shell} completion lacks {word}");
        }
    }
    let dir = tmp("man");
    assert!(cosim().args(["man", "--dir"]).arg(&dir).output().unwrap().status.success());
    let sweep = std::fs::read_to_string(dir.join("cosim-sweep.1")).unwrap();
    assert!(sweep.starts_with(".ie") && sweep.contains(".TH cosim-sweep 1") && sweep.contains("index\\-env"), "{}", &sweep[..200]);
    let top = String::from_utf8(cosim().arg("man").output().unwrap().stdout).unwrap();
    assert!(top.contains(".TH cosim 1") && top.contains("reproduce"));
    // `cosim node` is public since a second host joins a graph with it.
    let node = std::fs::read_to_string(dir.join("cosim-node.1")).unwrap();
    assert!(node.contains("connect"), "the node page documents --connect");
}

#[test]
fn force_replaces_a_linked_trace_and_clears_a_stale_report_and_out_errors_name_the_path() {
    let dir = tmp("force-link");
    let f = dir.join("puma.toml");
    std::fs::write(&f, GOOD).unwrap();
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "not a trace\n").unwrap();
    std::os::unix::fs::symlink(&victim, out.join("trace.csv")).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("summary.json.tmp")).unwrap();
    std::fs::write(out.join("report.html"), "<html>an older run</html>").unwrap();
    // The side file of an earlier two-host run, which this one does not write.
    std::fs::write(out.join("network.csv"), "k,round_trip_ns,remote_ns\n0,1,1\n").unwrap();
    let o = cosim()
        .args(["run", "--in-process", "--set", "run.duration=0.5", "--set", "metrics.window_start=0", "--out"])
        .arg(&out)
        .arg("--force")
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "not a trace\n", "the link's target was written");
    let md = std::fs::symlink_metadata(out.join("trace.csv")).unwrap();
    assert!(md.file_type().is_file(), "trace.csv is a regular file now");
    assert_eq!(std::fs::read_to_string(out.join("trace.csv")).unwrap().lines().count(), 502);
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!report.contains("an older run"), "the stale report.html of the earlier run is replaced by this run's");
    assert!(!out.join("network.csv").exists(), "the stale network.csv of the earlier run is gone");
    // --out errors name the path and the reason.
    let file = dir.join("plain-file");
    std::fs::write(&file, "x").unwrap();
    for target in [file.clone(), file.join("x")] {
        let o = cosim()
            .args(["run", "--in-process", "--set", "run.duration=0.5", "--set", "metrics.window_start=0", "--out"])
            .arg(&target)
            .arg(&f)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("cannot create {}: Not a directory", target.display())), "{err}");
    }
}

#[test]
fn a_cartesian_path_that_leaves_the_reach_is_refused_before_the_run() {
    let dir = tmp("nan-ref");
    let out = dir.join("run");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/examples/elbow3-ctc.toml");
    let o = cosim()
        .args(["run", "--in-process", "--set", "run.duration=210", "--set", "recording.every=1000", "--out"])
        .arg(&out)
        .arg(scenario)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("reference") && err.contains("leaves the robot's workspace"), "{err}");
    assert!(!out.exists(), "run wrote {}", out.display());
    // The Cartesian path leaves the arm's reach at t ≈ 199.7 s (issue 15).
    let rest = &err[err.find("at t = ").unwrap() + 7..];
    let t: f64 = rest[..rest.find(' ').unwrap()].parse().unwrap();
    assert!((199.0..200.5).contains(&t), "refused at t = {t}");
}

/// A column of a trace.csv.
fn trace_column(path: &std::path::Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let i = lines.next().unwrap().split(',').position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

/// The guide's latency case (docs/guide/studies.md): FNN-PPCM at 3 ms input–output latency
/// drives its command past 1e32 N·m with the drive clipped, every number
/// finite. Its row is `unstable` with the reason, the 0 ms row `ok`, and the
/// sweep counts it.
#[test]
fn a_sweep_case_whose_command_blows_up_is_unstable_with_its_reason() {
    let dir = tmp("sweep-unstable");
    let f = dir.join("fnn.toml");
    std::fs::write(&f, FNN).unwrap();
    let out = dir.join("s");
    let o = cosim()
        .arg("sweep")
        .arg(&f)
        .args(["--vary", "timing.latency=0ms,3ms", "--set", "timing.substep=0.1ms", "--keep-traces", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("2 case(s)") && stdout.contains("1 not ok (case 1)"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!((rows[0][col("status")], rows[0][col("reason")]), ("ok", ""));
    assert_eq!(rows[1][col("status")], "unstable", "{csv}");
    // Recomputed from the kept trace: the first joint and step whose
    // command is over 100 × the torque limit its config.toml records.
    let config: toml::Value = toml::from_str(&std::fs::read_to_string(out.join("case-0001/config.toml")).unwrap()).unwrap();
    let limit = config["safety"]["torque_limit"].as_float().expect("one torque limit for every joint");
    let column = |case: &str, name: &str| trace_column(&out.join(case).join("trace.csv"), name);
    let cmd: Vec<Vec<f64>> = (1..=3).map(|j| column("case-0001", &format!("tau_cmd{j}"))).collect();
    let first = (0..cmd[0].len())
        .find_map(|k| (0..3).find(|&j| cmd[j][k].abs() > 100.0 * limit).map(|j| (j + 1, k)))
        .expect("the 3 ms command blows up");
    let reason = rows[1][col("reason")];
    assert!(
        reason.starts_with(&format!("joint {}: max |tau_cmd|", first.0)) && reason.contains(&format!("(step {})", first.1)),
        "{reason}"
    );
    assert!(rows[1][col("rmse1")].is_empty(), "no metric of an unstable case: {csv}");
    let console = String::from_utf8_lossy(&o.stderr).to_string() + &stdout;
    assert!(console.contains("case 1 (timing.latency=3ms): unstable: joint"), "{console}");
    // elbow3's default limit is a drive sized for the task: above the
    // nominal run's peak command (its t = 0 spike, never clipped) and less
    // than twice it; the blown-up command is clipped there and counted.
    let max_abs = |case: &str, name: &str| column(case, name).iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let peak = (1..=3).map(|j| max_abs("case-0000", &format!("tau_cmd{j}"))).fold(0.0, f64::max);
    assert!(peak < limit && limit < 2.0 * peak, "nominal peak {peak} N·m, limit {limit} N·m");
    let summary = |case: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(case).join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(summary("case-0000")["safety"]["events"], 0);
    assert!(summary("case-0001")["safety"]["events"].as_u64().unwrap() > 0);
    assert_eq!((1..=3).map(|j| max_abs("case-0001", &format!("tau_act{j}"))).fold(0.0, f64::max), limit);
}

#[test]
fn scenario_files_must_be_regular_files_of_at_most_16_mib() {
    let d = tmp("scenario-size");
    // /dev/zero would be read for ever; a FIFO would block.
    let o = cosim().args(["check", "/dev/zero"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/dev/zero") && err.contains("not a regular file"), "{err}");
    let big = d.join("big.toml");
    std::fs::File::create(&big).unwrap().set_len((16 << 20) + 1).unwrap();
    let o = cosim().arg("check").arg(&big).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("big.toml") && err.contains("larger than the 16 MiB"), "{err}");
    // `run` refuses them the same way, before writing anything.
    let out = d.join("run");
    let o = cosim().args(["run", "/dev/zero", "--out"]).arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.exists(), "run wrote {}", out.display());
}

#[test]
fn step_deadline_out_of_range_is_refused_naming_the_flag_before_writing() {
    let d = tmp("step-deadline");
    for v in ["inf", "1e30", "0", "NaN", "1e-9", "-1", "86401"] {
        let out = d.join(format!("run-{v}"));
        let o = cosim().arg("run").arg(format!("--step-deadline={v}")).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--step-deadline {v}: {err}");
        assert!(err.contains("--step-deadline") && err.contains("0.001 to 86400"), "--step-deadline {v}: {err}");
        assert!(!out.exists(), "--step-deadline {v} wrote {}", out.display());
    }
}

/// `cosim ps` says a graph is unstable from the progress report after its
/// first blow-up on (FNN-PPCM at 3 ms latency, paced), at the step the
/// summary's reason names; the run then exits 4.
#[test]
fn ps_shows_a_blown_up_graph_as_unstable_and_the_run_exits_4() {
    let dir = tmp("ps-unstable");
    let f = dir.join("fnn.toml");
    std::fs::write(&f, FNN).unwrap();
    let run_id = format!("ps-unstable-{}", std::process::id());
    let sets = ["timing.latency=3ms", "timing.substep=0.1ms", "run.duration=4"];
    let mut child = cosim()
        .arg("run")
        .arg(&f)
        .args(sets.iter().flat_map(|s| ["--set", s]))
        .args(["--realtime", "--name", &run_id, "--out"])
        .arg(dir.join("run"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait for the event: ps's row for the run says unstable (a run that
    // ends without it fails here, not by a timeout).
    let row = loop {
        let json: serde_json::Value = serde_json::from_slice(&cosim().args(["ps", "--json"]).output().unwrap().stdout).unwrap();
        let me = json.as_array().unwrap().iter().find(|r| r["run"] == run_id.as_str()).cloned();
        if let Some(me) = me.filter(|r| !r["unstable_since_step"].is_null()) {
            break me;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before ps showed it unstable");
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let table = String::from_utf8_lossy(&cosim().arg("ps").output().unwrap().stdout).to_string();
    let line = table.lines().find(|l| l.starts_with(&run_id));
    assert!(line.is_none_or(|l| l.contains(" unstable ")), "{table}");
    assert_eq!(child.wait().unwrap().code(), Some(4));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "unstable");
    let step = row["unstable_since_step"].as_u64().unwrap();
    assert!(s["reason"].as_str().unwrap().contains(&format!("(step {step})")), "ps: step {step}; {}", s["reason"]);
}
