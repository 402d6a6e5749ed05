//! docs/scenario.md is what `cosim schema --markdown` prints today and
//! REPRODUCTION.md what `cosim reproduce all --update REPRODUCTION.md`
//! writes today (real binary), so neither checked-in document can go stale;
//! and the JSON Schema parses and names every required table.

use std::process::Command;

fn cosim(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim")).args(args).output().unwrap();
    assert!(out.status.success(), "cosim {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn checked_in_scenario_reference_is_current() {
    let generated = cosim(&["schema", "--markdown"]);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/scenario.md");
    let checked_in = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        generated == checked_in,
        "docs/scenario.md is stale: regenerate it with\n    cargo run --release -- schema --markdown > docs/scenario.md"
    );
    // Every top-level table is documented, the required ones as required.
    for t in ["run", "timing", "robot", "reference", "controller"] {
        assert!(generated.contains(&format!("## `[{t}]` — required")), "[{t}] not marked required");
    }
    for t in ["initial", "uncertainty", "friction", "disturbance", "observer", "recording", "metrics", "safety"] {
        assert!(generated.contains(&format!("## `[{t}]`\n")), "[{t}] missing");
    }
    assert!(generated.contains("## `[[fault]]`"));
    // A per-joint gain and a scalar are told apart.
    assert!(generated.contains("| `kp` | per joint |"));
    assert!(generated.contains("| `seed` | integer |"));
    // It reads as prose: no ".;" where value docs are joined, no rustdoc
    // link syntax, and `robot.model` has no default of its own.
    for (i, line) in generated.lines().enumerate() {
        assert!(!line.contains(".;") && !line.contains("[`"), "docs/scenario.md line {}: {line}", i + 1);
    }
    let model = generated.lines().find(|l| l.starts_with("| `model` |")).expect("robot.model documented");
    assert!(model.contains("**required** without `robot.urdf`"), "{model}");
}

#[test]
fn json_schema_parses_and_requires_the_five_tables() {
    let v: serde_json::Value = serde_json::from_str(&cosim(&["schema"])).unwrap();
    assert_eq!(v["$schema"], "http://json-schema.org/draft-07/schema#");
    assert_eq!(v["required"].as_array().unwrap().len(), 5);
    assert_eq!(v["additionalProperties"], false);
}

#[test]
fn checked_in_reproduction_is_current() {
    // The repository's command, from a directory of its own: the figures go
    // to runs/reproduce/ beside the regenerated REPRODUCTION.md.
    let cwd = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reproduction-doc");
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(&cwd).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .current_dir(&cwd)
        .args(["reproduce", "all", "--update", "REPRODUCTION.md"])
        .output()
        .unwrap();
    assert!(out.status.success(), "cosim reproduce all: {}", String::from_utf8_lossy(&out.stderr));
    let generated = std::fs::read_to_string(cwd.join("REPRODUCTION.md")).unwrap();
    let checked_in = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../REPRODUCTION.md")).unwrap_or_default();
    if generated != checked_in {
        let line = generated.lines().zip(checked_in.lines()).position(|(a, b)| a != b).map_or(0, |i| i + 1);
        panic!(
            "REPRODUCTION.md is stale (first differing line {line}): regenerate it with\n    cargo run --release -- reproduce all --update REPRODUCTION.md"
        );
    }
}
