//! `cosim sweep --merge` as an array job uses it (real binary): the one
//! directory every `--index` case wrote into, a case that did not finish
//! (refused, or merged with `--partial`), tables of another sweep and a
//! differing copy of a case (refused), a short or hand-edited results.csv
//! (exit 2 naming file and line), and a quoted reason with commas kept
//! through the merge.

use crate::common::{cosim, text, tmp};
use std::path::{Path, PathBuf};
use std::process::Output;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/examples/planar2-ctc.toml");

/// The grid: three gains written in scientific notation.
fn sweep(extra: &[&str]) -> Output {
    cosim()
        .args(["sweep", SCENARIO, "--set", "run.duration=0.05", "--set", "metrics.window_start=0", "--vary", "controller.kp=1e2..1e3:3"])
        .args(extra)
        .output()
        .unwrap()
}

fn merge(dirs: &[&Path], out: &Path) -> Output {
    cosim().args(["sweep", "--merge"]).args(dirs).arg("--out").arg(out).output().unwrap()
}

/// A scratch directory with two empty shard directories `a` and `b` of one
/// two-case sweep, `a` holding case 1 and `b` case 0 (their `sweep.json`).
fn two_shards(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = tmp(name);
    let (a, b) = (dir.join("a"), dir.join("b"));
    for (d, case) in [(&a, 1), (&b, 0)] {
        std::fs::create_dir_all(d).unwrap();
        let origin = serde_json::json!({
            "scenario_sha256": "0".repeat(64), "set": [], "vary": ["controller.kp=100,200"], "cases": 2, "selected": [case],
        });
        std::fs::write(d.join("sweep.json"), origin.to_string()).unwrap();
    }
    (dir, a, b)
}

#[test]
fn merge_takes_the_directory_of_an_array_job_and_names_what_is_missing() {
    let dir = tmp("array");
    let full = dir.join("full");
    let o = sweep(&["--out", full.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let table = std::fs::read_to_string(full.join("results.csv")).unwrap();
    assert_eq!(table.lines().count(), 4, "{table}");
    let arr = dir.join("array");
    for i in 0..3 {
        let o = sweep(&["--index", &i.to_string(), "--out", arr.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
    }
    // The directory itself, as a Slurm script passes it: the whole grid.
    let merged = dir.join("merged");
    let o = merge(&[&arr], &merged);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("missing"), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(merged.join("results.csv")).unwrap(), table);
    assert_eq!(std::fs::read(merged.join("rmse.svg")).unwrap(), std::fs::read(full.join("rmse.svg")).unwrap());
    // Into that directory too (the default --out of both is the same).
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    for i in 0..3 {
        let case = format!("case-{i:04}");
        std::fs::create_dir_all(copy.join(&case)).unwrap();
        for f in ["results.csv", "sweep.json"] {
            std::fs::copy(arr.join(&case).join(f), copy.join(&case).join(f)).unwrap();
        }
    }
    let o = merge(&[&copy], &copy);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(copy.join("results.csv")).unwrap(), table);

    // Another copy of case 2, the same row: kept once.
    let again = dir.join("again");
    let o = sweep(&["--index", "2", "--out", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let twice = dir.join("twice");
    let o = merge(&[&arr, &again], &twice);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(twice.join("results.csv")).unwrap(), table);
    // A copy that differs (edited, or run from a changed build) is refused, naming both.
    let edited = again.join("case-0002/results.csv");
    let t = std::fs::read_to_string(&edited).unwrap();
    let row = t.lines().nth(1).unwrap();
    std::fs::write(&edited, t.replace(row, &row.replacen(",ok,", ",diverged,", 1))).unwrap();
    let o = merge(&[&arr, &again], &dir.join("conflict"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("case 2 differs between") && said.contains("case-0002/results.csv line 2"), "{said}");
    assert!(!dir.join("conflict").exists(), "a refused merge wrote {}", dir.join("conflict").display());

    // A case that did not finish: refused, naming the case and its directory;
    // with --partial the others are merged and the gap named.
    std::fs::remove_file(arr.join("case-0001/results.csv")).unwrap();
    let partial = dir.join("partial");
    let o = merge(&[&arr], &partial);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("case(s) 1 of the grid's 3") && said.contains("case-0001/results.csv") && said.contains("--partial"), "{said}");
    assert!(!partial.exists());
    let o = cosim().args(["sweep", "--partial", "--merge"]).arg(&arr).arg("--out").arg(&partial).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("warning: missing: case(s) 1 ") && said.contains("case-0001/results.csv"), "{said}");
    let rows: Vec<String> = std::fs::read_to_string(partial.join("results.csv")).unwrap().lines().map(String::from).collect();
    let expected: Vec<String> = table.lines().enumerate().filter(|(i, _)| *i != 2).map(|(_, l)| l.to_string()).collect();
    assert_eq!(rows, expected);

    // A directory of neither kind says what it lacks.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = merge(&[&empty], &dir.join("none"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("neither results.csv") && text(&o).contains("case-NNNN"), "{}", text(&o));
}

#[test]
fn tables_of_another_scenario_or_grid_are_refused() {
    let dir = tmp("foreign");
    let (one, other, wider) = (dir.join("one"), dir.join("other"), dir.join("wider"));
    for (out, shard, extra) in [(&one, "1/2", "run.duration=0.05"), (&other, "2/2", "run.duration=0.04")] {
        let o = cosim()
            .args(["sweep", SCENARIO, "--set", extra, "--set", "metrics.window_start=0", "--vary", "controller.kp=1e2..1e3:3"])
            .args(["--shard", shard, "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
    }
    let o = merge(&[&one, &other], &dir.join("m"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let want = format!(
        "{}: from another sweep than {}: other --set overrides",
        other.join("results.csv").display(),
        one.join("results.csv").display()
    );
    assert!(text(&o).contains(&want), "{}", text(&o));
    // Another grid of the same scenario.
    let o = sweep(&["--vary", "controller.kd=10,20", "--shard", "2/2", "--out", wider.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let o = merge(&[&one, &wider], &dir.join("m"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("another grid"), "{}", text(&o));
    // A table without its sweep.json cannot be checked.
    std::fs::remove_file(wider.join("sweep.json")).unwrap();
    let o = merge(&[&one, &wider], &dir.join("m"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(&format!("{}: ", wider.join("sweep.json").display())), "{}", text(&o));
    assert!(!dir.join("m").exists());
}

#[test]
fn a_short_or_edited_table_is_refused_naming_file_and_line() {
    let (dir, a, b) = two_shards("short");
    std::fs::write(a.join("results.csv"), "case,controller.kp,status,rmse1,reason\n0,100,ok,0.5,\n").unwrap();
    std::fs::write(b.join("results.csv"), "case,controller.kp,status,rmse1,reason\n1,200,ok,0.25,\n2,300\n").unwrap();
    let o = merge(&[&a, &b], &dir.join("out"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let want = format!("{} line 3: 2 field(s), the header has 5", b.join("results.csv").display());
    assert!(text(&o).contains(&want), "{}", text(&o));
    std::fs::write(b.join("results.csv"), "case,controller.kp,status,rmse1,reason\none,200,ok,0.25,\n").unwrap();
    let o = merge(&[&a, &b], &dir.join("out"));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(&format!("{} line 2: case \"one\"", b.join("results.csv").display())), "{}", text(&o));
}

#[test]
fn a_reason_with_commas_survives_the_merge() {
    let (dir, a, b) = two_shards("quoted");
    let head = "case,controller.kp,status,rmse1,reason\n";
    let why = "\"torque 1e32 N·m, error 5 rad: diverged, \"\"see\"\" docs\"";
    std::fs::write(a.join("results.csv"), format!("{head}1,200,diverged,,{why}\n")).unwrap();
    std::fs::write(b.join("results.csv"), format!("{head}0,100,ok,0.5,\n")).unwrap();
    let out = dir.join("out");
    let o = merge(&[&a, &b], &out);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(out.join("results.csv")).unwrap(), format!("{head}0,100,ok,0.5,\n1,200,diverged,,{why}\n"));
}
