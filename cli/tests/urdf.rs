//! `robot.urdf` through the real `cosim` binary: `cosim check` on good and
//! malformed URDFs (exit 2, one line naming the file, element and
//! attribute), and a run from another directory whose `config.toml` works
//! from anywhere.

use std::path::{Path, PathBuf};
use std::process::Command;

fn cosim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-urdf-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
