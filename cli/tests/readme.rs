//! Every command line of README.md's "Using it" block that does not need a
//! running graph runs as printed (real binary). The block is parsed from
//! the README, so a new line is tested without editing this file.

use std::path::{Path, PathBuf};
use std::process::Command;

const README: &str = include_str!("../../README.md");

/// Lines not run here, by a word they contain, and why.
const SKIP: &[(&str, &str)] = &[
    ("cosim watch", "needs a running graph"),
    ("cosim fault", "needs a running graph"),
    ("--attach", "waits for a node started by hand"),
    ("--realtime", "paced at the control period: as long as the simulated time"),
];

/// Arguments appended to shorten a command (each of these takes them).
fn shorten(verb: &str) -> &'static [&'static str] {
    match verb {
        "run" | "sweep" => &["--set", "run.duration=0.05", "--set", "metrics.window_start=0"],
        "bench" => &["--steps", "300", "--reps", "1"],
        "reproduce" => &["--quick"],
        _ => &[],
    }
}

/// The command lines of the first `sh` block after "## Using it", without
/// their comments.
fn using_it() -> Vec<String> {
    let start = README.find("## Using it").expect("README has a \"Using it\" section");
    let block = &README[start..];
    let open = block.find("```sh\n").expect("\"Using it\" has a sh block") + "```sh\n".len();
    let close = block[open..].find("```").expect("the sh block is closed");
    block[open..open + close].lines().map(|l| l.split(" # ").next().unwrap_or("").trim().to_string()).filter(|l| !l.is_empty()).collect()
}

/// The variants of a line: every optional `[...]` group left out, and every
/// one given (its brackets removed).
fn variants(line: &str) -> Vec<String> {
    let without = strip_optional(line, false);
    let with = strip_optional(line, true);
    if without == with { vec![without] } else { vec![without, with] }
}

fn strip_optional(line: &str, keep: bool) -> String {
    let mut out = String::new();
    let mut depth = 0;
    for c in line.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 || keep => out.push(c),
            _ => {}
        }
    }
    out.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The words of a command with the README's placeholders replaced.
fn substitute(cmd: &str, scenario: &Path, runs: &[PathBuf; 2], dir: &Path) -> Vec<String> {
    let mut run_dirs = runs.iter();
    cmd.split_whitespace()
        .map(|w| match w {
            "SCENARIO" => scenario.display().to_string(),
            "RUN_DIR" => run_dirs.next().expect("two run dirs").display().to_string(),
            "RUN_DIR..." => runs[1].display().to_string(),
            "FILE" => dir.join("out.file").display().to_string(),
            "DIR" => dir.join("out.dir").display().to_string(),
            _ => w.to_string(),
        })
        .collect()
}

#[test]
fn the_readme_using_it_lines_run_as_printed() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("readme");
    let _ = std::fs::remove_dir_all(&root);
    // Each command in a fresh working directory holding the repository's
    // configs/ and robots/, as a checkout does.
    let workdir = |name: &str| {
        let d = root.join(name);
        std::fs::create_dir_all(&d).unwrap();
        for sub in ["configs", "robots"] {
            std::os::unix::fs::symlink(repo.join(sub), d.join(sub)).unwrap();
        }
        d
    };
    let cosim = |cwd: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_cosim"));
        c.current_dir(cwd);
        c
    };
    let setup = workdir("setup");
    // A scenario for every line: a law with `kp` (ctc), an initial error
    // within fnn_ppcm's bounds, and two faults.
    let scenario = setup.join("scenario.toml");
    let faults = "\n[[fault]]\ntarget = \"actuator\"\njoint = 1\nstart = 10.0\nloss = 0.2\n\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstart = 10.0\nloss = 0.3\n";
    std::fs::write(&scenario, format!("{}{faults}", include_str!("../../configs/examples/elbow3-ctc.toml"))).unwrap();
    let runs = ["a", "b"].map(|n| setup.join(format!("run-{n}")));
    for r in &runs {
        let o = cosim(&setup).args(["run", "--in-process", "--out"]).arg(r).arg(&scenario).args(shorten("run")).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }

    let lines = using_it();
    assert!(lines.len() >= 10, "the block was not found whole: {lines:?}");
    for (word, _) in SKIP {
        assert!(lines.iter().any(|l| l.contains(word)), "skip entry {word:?} matches no README line");
    }
    let mut ran = 0;
    for line in &lines {
        assert!(line.starts_with("cosim "), "not a cosim command: {line}");
        if SKIP.iter().any(|(w, _)| line.contains(w)) {
            continue;
        }
        for (i, v) in variants(line).iter().enumerate() {
            let cwd = workdir(&format!("line-{ran}-{i}"));
            let mut words = substitute(v, &scenario, &runs, &cwd);
            words.remove(0);
            words.extend(shorten(&words[0]).iter().map(|s| s.to_string()));
            let o = cosim(&cwd).args(&words).output().unwrap();
            assert!(
                o.status.success(),
                "README line `{line}` (as `cosim {}`) failed: {}\n{}",
                words.join(" "),
                o.status,
                String::from_utf8_lossy(&o.stderr)
            );
            // Not a terminal: no progress bar (nor any escape code).
            assert!(!o.stderr.contains(&0x1b), "`cosim {}` drew on a non-terminal stderr", words.join(" "));
        }
        ran += 1;
    }
    assert!(ran >= 10, "only {ran} lines ran");
    let _ = std::fs::remove_dir_all(&root);
}
