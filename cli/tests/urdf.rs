//! `robot.urdf` through the real `cosim` binary: `cosim check` on good and
//! malformed URDFs (exit 2, one line naming the file, element and
//! attribute), and a run from another directory whose `config.toml` works
//! from anywhere.

use crate::common::{cosim, tmp};
use std::path::Path;

/// The two-joint arm that plant/tests/urdf.rs breaks one way per case.
const ARM: &str = include_str!("../../plant/tests/fixtures/two-joint-arm.urdf");

/// A scenario on `arm.urdf` beside it; `extra` goes into `[robot.urdf]`.
fn scenario(extra: &str) -> String {
    format!(
        "[run]\nname = \"arm\"\nduration = 0.2\n\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\n\
         [robot.urdf]\npath = \"arm.urdf\"\n{extra}\n\n\
         [reference]\nkind = \"sine\"\namplitude = 0.2\nomega = [1.0, 2.0]\n\n[controller]\nkind = \"ctc\"\n"
    )
}

fn edit(from: &str, to: &str) -> String {
    assert!(ARM.contains(from), "{from}");
    ARM.replacen(from, to, 1)
}

fn check(dir: &Path, urdf: &str, toml: &str) -> (Option<i32>, String) {
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    std::fs::write(dir.join("arm.toml"), toml).unwrap();
    let out = cosim().arg("check").arg(dir.join("arm.toml")).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn check_refuses_malformed_urdfs_naming_file_element_and_attribute_with_exit_2() {
    let dir = tmp("bad");
    let file = std::fs::canonicalize(&dir).unwrap().join("arm.urdf").display().to_string();
    // A moving joint below `fore` to its own leaf (plant/tests/urdf.rs uses the same).
    let branch = |name: &str, child: &str| {
        include_str!("../../plant/tests/fixtures/leaf-branch.urdf.part").trim_end().replace("NAME", name).replace("CHILD", child)
    };
    let fore = &ARM[ARM.find(r#"<link name="fore">"#).unwrap()..ARM.rfind("</robot>").unwrap()];
    // (case, URDF, extra [robot.urdf] keys, field, what the message says)
    let cases: Vec<(&str, String, &str, &str, &str)> = vec![
        (
            "singular M: no mass or inertia beyond the elbow",
            edit(fore.trim_end(), r#"<link name="fore"/>"#),
            "",
            "robot.urdf",
            "joint `elbow`: the mass matrix is singular",
        ),
        (
            "inertia violating the triangle inequality",
            edit(r#"izz="0.02""#, r#"izz="0.05""#),
            "",
            "robot.urdf",
            "link `upper`: <inertial> inertia: principal moments",
        ),
        (
            "several leaves and no tip_link",
            edit("</robot>", &(branch("wrist_a", "a") + &branch("wrist_b", "b") + "\n</robot>")),
            "",
            "robot.urdf.tip_link",
            "the tree below `base` branches into more than one moving chain; its leaf links are a, b: give tip_link",
        ),
        (
            "an unknown joint type",
            edit(r#"name="elbow" type="revolute""#, r#"name="elbow" type="hinge""#),
            "",
            "robot.urdf",
            "joint `elbow`: type `hinge` is not a URDF joint type",
        ),
        (
            "negative mass",
            edit(r#"value="1.0""#, r#"value="-1.0""#),
            "",
            "robot.urdf",
            "link `upper`: <inertial> mass value: -1 is negative",
        ),
        (
            "a malformed number",
            edit(r#"value="1.0""#, r#"value="heavy""#),
            "",
            "robot.urdf",
            "link `upper`: <mass value=\"heavy\">: not a number",
        ),
        (
            "a mimic joint",
            edit(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1 0"/><mimic joint="shoulder" multiplier="2"/>"#),
            "",
            "robot.urdf",
            "joint `elbow`: <mimic joint=\"shoulder\">: mimic joints are not supported",
        ),
        (
            "a missing child link",
            edit(r#"<child link="fore"/>"#, r#"<child link="hand"/>"#),
            "",
            "robot.urdf",
            "joint `elbow`: child link `hand` is not defined",
        ),
        (
            "a zero axis",
            edit(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
            "",
            "robot.urdf",
            "joint `elbow`: <axis xyz=\"0 0 0\">: zero",
        ),
        ("broken XML", edit("</link>\n</robot>", "\n</robot>"), "", "robot.urdf", "invalid URDF"),
        ("an unknown tip link", ARM.to_string(), "tip_link = \"hand\"", "robot.urdf.tip_link", "tip_link `hand`: no such link"),
        ("an unknown locked joint", ARM.to_string(), "locked = { wrist = 0.0 }", "robot.urdf.locked", "locked `wrist`: no such joint"),
        (
            "armature of no joint",
            ARM.to_string(),
            "armature = { wrist = 0.1 }",
            "robot.urdf.armature",
            "armature `wrist`: not a moving joint",
        ),
    ];
    for (name, urdf, extra, field, says) in cases {
        let (code, err) = check(&dir, &urdf, &scenario(extra));
        assert_eq!(code, Some(2), "{name}: exit code, stderr: {err}");
        assert!(err.contains(&format!(": {field}: ")), "{name}: does not name {field}: {err}");
        assert!(err.contains(&file), "{name}: does not name the file {file}: {err}");
        assert!(err.contains(says), "{name}: does not say {says:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: one line: {err}");
    }
    // A missing file, and a URDF key on another model.
    std::fs::write(dir.join("gone.toml"), scenario("").replace("arm.urdf", "gone.urdf")).unwrap();
    let out = cosim().arg("check").arg(dir.join("gone.toml")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("robot.urdf") && err.contains("gone.urdf"), "{err}");
    let (code, err) = check(&dir, ARM, &scenario("").replace("[robot.urdf]", "[robot]\nmodel = \"elbow3\"\n\n[robot.urdf]"));
    assert_eq!(code, Some(2));
    assert!(err.contains("robot.urdf: given, but robot.model is Elbow3"), "{err}");
}

#[test]
fn a_urdf_scenario_runs_from_another_directory_and_its_config_toml_works_anywhere() {
    let dir = tmp("good");
    let (code, err) = check(&dir, ARM, &scenario(""));
    assert_eq!(code, Some(0), "{err}");
    let out = dir.join("run");
    // Run from /, with the scenario given by absolute path: arm.urdf is found beside it.
    let st = cosim().current_dir("/").args(["run", "--in-process", "--out"]).arg(&out).arg(dir.join("arm.toml")).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let abs = std::fs::canonicalize(dir.join("arm.urdf")).unwrap();
    assert!(config.contains(&format!("path = \"{}\"", abs.display())), "{config}");
    // The URDF's efforts (10 and 4 N·m) became the safety limits.
    assert!(config.contains("torque_limit = [10.0, 4.0]"), "{config}");
    // Copied elsewhere, the resolved config still checks and runs.
    let other = tmp("elsewhere");
    std::fs::copy(out.join("config.toml"), other.join("config.toml")).unwrap();
    let st = cosim().current_dir(&other).args(["check", "config.toml"]).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
}

/// The TIAGo-like torso of plant/tests/fixtures/torso.urdf under τ = 0 (PD
/// with zero gains) from the state of Pinocchio's free-motion fixture; `sets`
/// are `--set`s.
const TORSO: &str = include_str!("../../plant/tests/fixtures/torso.urdf");

fn torso_scenario() -> &'static str {
    "[run]\nname = \"torso\"\nduration = 0.5\n\n[timing]\nperiod = \"1ms\"\nintegrator = \"rk4\"\n\n\
     [robot]\nurdf = \"torso.urdf\"\n\n[initial]\nq = [0.2, 0.3, -0.4]\nqd = [-0.05, 0.5, -0.8]\n\n\
     [reference]\nkind = \"sine\"\noffset = [0.2, 0.3, -0.4]\namplitude = 0.0\nomega = 1.0\n\n\
     [controller]\nkind = \"pd\"\nkp = 0.0\nkd = 0.0\n"
}

/// Writes the torso scenario into `dir` and runs `cosim ARGS… SCENARIO --set S…`.
fn torso(dir: &Path, args: &[&str], sets: &[&str]) -> std::process::Output {
    std::fs::write(dir.join("torso.urdf"), TORSO).unwrap();
    std::fs::write(dir.join("torso.toml"), torso_scenario()).unwrap();
    let mut c = cosim();
    c.args(args).arg(dir.join("torso.toml"));
    for s in sets {
        c.args(["--set", s]);
    }
    c.output().unwrap()
}

/// `tip_link = "forearm"` (the wheel branches off the base).
const TIP: &str = "robot.urdf.tip_link=forearm";

/// The columns `names` of the last row of `dir/trace.csv`.
fn last_row(dir: &Path, names: &[&str]) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    names.iter().map(|n| last[header.iter().position(|h| h == n).unwrap()].parse().unwrap()).collect()
}

/// `<dynamics damping friction>` is the plant's friction by default: the
/// torso's free motion in a real run ends where Pinocchio's ABA with
/// τ = −d·q̇ − f·sign(q̇) ends (plant/tests/fixtures/pinocchio_friction.json),
/// `cosim check` says what the chain became and which friction applies,
/// config.toml carries the URDF's values (and reloads to the same trace),
/// `joint_dynamics = false` gives Pinocchio's frictionless fall, and a
/// `[friction]` key replaces the URDF's.
#[test]
fn urdf_joint_dynamics_are_the_plants_friction_and_check_and_summary_say_what_the_chain_became() {
    let dir = tmp("torso");
    let fixture: serde_json::Value = serde_json::from_str(include_str!("../../plant/tests/fixtures/pinocchio_friction.json")).unwrap();
    let robot = fixture["robots"].as_array().unwrap().iter().find(|r| r["name"] == "torso").unwrap();
    let end = |key: &str| -> Vec<f64> {
        let last = robot[key].as_array().unwrap().last().unwrap();
        assert_eq!(last["t"], 0.5);
        last["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let q = ["q1", "q2", "q3"];
    let close = |ours: &[f64], theirs: &[f64], what: &str| {
        let gap = ours.iter().zip(theirs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(gap < 1e-9, "{what}: q(0.5 s) = {ours:?}, Pinocchio {theirs:?}");
    };

    let check = torso(&dir, &["check"], &[TIP]);
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    for line in [
        "chain base → forearm",
        "q1 = torso_lift_joint (prismatic, moves torso, merged: head)",
        "q2 = shoulder_joint (revolute, moves upper_arm)",
        "q3 = elbow_joint (revolute, moves forearm, merged: tool)",
        "left out (moving joints off the base, with everything below them): wheel_joint",
        "joint friction: friction.viscous = <dynamics damping> [300.0, 0.8, 0.3]; friction.coulomb = <dynamics friction> [20.0, 0.4, 0.15]",
    ] {
        assert!(out.contains(line), "cosim check does not say {line:?}:\n{out}");
    }

    let run = dir.join("run");
    let o = torso(&dir, &["run", "--in-process", "--force", "--out", run.to_str().unwrap()], &[TIP]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    close(&last_row(&run, &q), &end("free"), "with <dynamics>");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    for key in ["viscous = [300.0, 0.8, 0.3]", "coulomb = [20.0, 0.4, 0.15]"] {
        assert!(config.contains(key), "no {key} in config.toml:\n{config}");
    }
    assert!(!config.contains("form = "), "a URDF robot has no form:\n{config}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let urdf = &summary["urdf"];
    let joints: Vec<&str> = urdf["joints"].as_array().unwrap().iter().map(|j| j["joint"].as_str().unwrap()).collect();
    assert_eq!(joints, ["torso_lift_joint", "shoulder_joint", "elbow_joint"], "{urdf}");
    assert_eq!(urdf["joints"][0]["q"], "q1");
    assert_eq!(urdf["joints"][2]["links"], serde_json::json!(["forearm", "tool"]));
    assert_eq!(urdf["left_out"], serde_json::json!(["wheel_joint"]));
    // The resolved config reloads to the same plant: the friction is not applied twice.
    let again = dir.join("again");
    std::fs::write(dir.join("config.toml"), &config).unwrap();
    let o = cosim().args(["run", "--in-process", "--force", "--out"]).arg(&again).arg(dir.join("config.toml")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(again.join("trace.csv")).unwrap(), std::fs::read(run.join("trace.csv")).unwrap());

    let off = dir.join("off");
    let o = torso(&dir, &["run", "--in-process", "--force", "--out", off.to_str().unwrap()], &[TIP, "robot.urdf.joint_dynamics=false"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    close(&last_row(&off, &q), &end("free_frictionless"), "joint_dynamics = false");
    let fall = last_row(&off, &["q1"])[0] - 0.2;
    assert!(fall < -1.2, "without damping the torso falls about g·t²/2: {fall}");

    let check = torso(&dir, &["check"], &[TIP, "friction.viscous=1.0"]);
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(
        out.contains(
            "friction.viscous of the scenario replaces <dynamics damping> [300.0, 0.8, 0.3]; friction.coulomb = <dynamics friction>"
        ),
        "{out}"
    );
}

/// Either form of `robot.urdf` takes every override: keys of the table on
/// the shorthand `urdf = "file"`, and `robot.urdf=FILE` on a table (which
/// sets its path and keeps its other keys).
#[test]
fn the_urdf_shorthand_and_the_table_take_every_override() {
    let dir = tmp("shorthand");
    std::fs::write(dir.join("arm.urdf"), ARM).unwrap();
    std::fs::write(dir.join("other.urdf"), ARM).unwrap();
    let short = scenario("").replace("[robot.urdf]\npath = \"arm.urdf\"", "[robot]\nurdf = \"arm.urdf\"");
    std::fs::write(dir.join("short.toml"), &short).unwrap();
    std::fs::write(dir.join("table.toml"), scenario("tip_link = \"fore\"")).unwrap();
    for (file, set, says) in [
        ("short.toml", "robot.urdf.tip_link=fore", "chain base → fore"),
        ("short.toml", "robot.urdf.joint_dynamics=false", "joint friction: none: <dynamics> ignored"),
        ("table.toml", "robot.urdf=other.urdf", "other.urdf: chain base → fore"),
    ] {
        let o = cosim().arg("check").arg(dir.join(file)).args(["--set", set]).output().unwrap();
        let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(o.status.success(), "{file} --set {set}: {err}");
        assert!(out.contains(says), "{file} --set {set}: {out}");
    }
}

/// Twelve moving joints (bus::MAX_DOF) pass `cosim check`; a thirteenth is
/// refused naming the field, the count and the range, with exit 2.
#[test]
fn twelve_joints_check_and_a_thirteenth_is_refused_naming_the_range() {
    let dir = tmp("thirteen");
    let snake = include_str!("../../robots/snake12/snake12.urdf");
    let reference = |n: usize| format!("kind = \"constant\"\nq = [{}]", vec!["0.1"; n].join(", "));
    let toml = |n: usize| {
        format!(
            "[run]\nname = \"snake\"\nduration = 0.01\n\n[timing]\nperiod = \"1ms\"\n\n[robot.urdf]\npath = \"arm.urdf\"\n\n\
             [reference]\n{}\n\n[controller]\nkind = \"ctc\"\n",
            reference(n)
        )
    };
    let (code, err) = check(&dir, snake, &toml(12));
    assert_eq!(code, Some(0), "{err}");
    let j13 = "  <joint name=\"j13\" type=\"revolute\">\n    <parent link=\"l12\"/>\n    <child link=\"l13\"/>\n    \
               <origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 0 1\"/>\n    \
               <limit lower=\"-2.8\" upper=\"2.8\" effort=\"400\" velocity=\"2.0\"/>\n  </joint>\n  \
               <link name=\"l13\">\n    <inertial><mass value=\"1.0\"/><inertia ixx=\"0.02\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.02\"/></inertial>\n  </link>\n";
    let thirteen = snake
        .replace("  <joint name=\"tip_joint\"", &format!("{j13}  <joint name=\"tip_joint\""))
        .replace("<parent link=\"l12\"/>\n    <child link=\"tip\"/>", "<parent link=\"l13\"/>\n    <child link=\"tip\"/>");
    assert_ne!(thirteen, snake);
    let (code, err) = check(&dir, &thirteen, &toml(13));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("robot.urdf") && err.contains("13 active joints; 1 to 12 are supported"), "{err}");
}
