//! Every shell line of README.md and of the user guide (`docs/guide/*.md`)
//! runs as printed: in bash, with the built `cosim` first on `PATH`, each
//! page in a working directory of its own that holds the repository's
//! `configs/`, `robots/`, `examples/` and `target/`, as a checkout does.
//! The lines are read from the pages, so a new line is tested without
//! editing this file; the lines that cannot run here are listed below, each
//! with why, and an entry that matches no line fails the test.
//!
//! Lines that need a running graph (`cosim watch`, `cosim fault`) run
//! against one: the page's own `cosim run … --name N --realtime` when the
//! page starts it, else a paced run of the test's own named `RUN`.

use crate::common::outside_cargo_test;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Lines not run here, by a word they contain, and why.
const NOT_RUN: &[(&str, &str)] = &[
    ("scripts/test", "the test command: this test is part of it"),
    ("cargo install --path cli", "installs the binary this test runs; tests/features.rs checks it is the test build's"),
    ("pip install ./python", "scripts/test installs the package this way into target/pyenv, where tests/python.rs uses it"),
    ("--attach", "waits for a node started by hand: tests/attach.rs starts one"),
    ("--listen", "two hosts: tests/crosshost.rs runs them in network namespaces"),
    ("--connect", "two hosts: tests/crosshost.rs runs them in network namespaces"),
    ("--peer", "two hosts: tests/crosshost.rs runs the bench's pair in network namespaces"),
    ("--two-host", "two hosts: tests/crosshost.rs runs the bench's pair in network namespaces"),
    ("V=(", "a job array on Slurm or GNU parallel: cli/tests/cli.rs runs the same --list, --index and --merge"),
    ("$S", "a job array on Slurm or GNU parallel: cli/tests/cli.rs runs the same --list, --index and --merge"),
    ("sbatch", "a job array on Slurm or GNU parallel: cli/tests/cli.rs runs the same --list, --index and --merge"),
    ("parallel", "a job array on Slurm or GNU parallel: cli/tests/cli.rs runs the same --list, --index and --merge"),
    ("runs/lat/case-*", "a job array on Slurm or GNU parallel: cli/tests/cli.rs runs the same --list, --index and --merge"),
];

/// Arguments appended to shorten a command of `verb` (each of these takes them).
fn shorten(verb: &str) -> &'static str {
    match verb {
        "run" | "sweep" => " --set run.duration=0.05 --set metrics.window_start=0",
        "bench" => " --steps 300 --reps 1",
        "reproduce" => " --quick",
        _ => "",
    }
}

/// A paced graph's duration: longer than the lines that use it take.
const LIVE_RUN: &str = " --set run.duration=150";

/// One page's shell blocks, each a list of its lines: continuation lines
/// joined, comment lines and trailing comments dropped.
fn blocks(page: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = page;
    while let Some(open) = rest.find("```sh\n") {
        let body = &rest[open + "```sh\n".len()..];
        let close = body.find("\n```").expect("a sh block is closed");
        let mut lines = Vec::new();
        let mut joined = String::new();
        for l in body[..close].lines() {
            let l = l.split(" # ").next().unwrap_or("").trim_end();
            if let Some(head) = l.strip_suffix('\\') {
                joined.push_str(head);
                continue;
            }
            joined.push_str(l);
            let line = joined.split_whitespace().collect::<Vec<_>>().join(" ");
            joined.clear();
            if !line.is_empty() && !line.starts_with('#') {
                lines.push(line);
            }
        }
        out.push(lines);
        rest = &body[close..];
    }
    out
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

/// What the placeholders of the commands page stand for here.
struct Placeholders {
    scenario: PathBuf,
    runs: [PathBuf; 2],
    live: String,
}

/// A line with its placeholders replaced (the n-th `T` by the n-th time).
fn substitute(line: &str, p: &Placeholders, dir: &Path) -> String {
    let mut run_dirs = p.runs.iter();
    let mut times = ["100", "200"].into_iter();
    line.split_whitespace()
        .map(|w| match w {
            "SCENARIO" => p.scenario.display().to_string(),
            "RUN_DIR" => run_dirs.next().expect("two run dirs").display().to_string(),
            "RUN_DIR..." => p.runs[1].display().to_string(),
            "RUN" => p.live.clone(),
            "FILE" => dir.join("out.file").display().to_string(),
            "DIR" => dir.join("out.dir").display().to_string(),
            "T" => times.next().expect("two times").to_string(),
            "κ" => "5".to_string(),
            "J" => "2".to_string(),
            _ if w.ends_with("=TARGET") => w.replace("TARGET", "actuator"),
            _ => w.to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The `cosim` verb of a line, if it is a cosim command.
fn verb(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace();
    (words.next() == Some("cosim")).then(|| words.next().unwrap_or(""))
}

/// The word after `flag` in a line.
fn flag_value<'a>(line: &'a str, flag: &str) -> Option<&'a str> {
    let mut words = line.split_whitespace();
    words.by_ref().find(|w| *w == flag)?;
    words.next()
}

/// A page's working directory and the shell the lines run in.
struct Shell {
    dir: PathBuf,
    repo: PathBuf,
    path: String,
}

impl Shell {
    fn new(root: &Path, name: &str, repo: &Path) -> Shell {
        let dir = root.join(name);
        std::fs::create_dir_all(dir.join("home")).unwrap();
        for sub in ["configs", "robots", "examples"] {
            std::os::unix::fs::symlink(repo.join(sub), dir.join(sub)).unwrap();
        }
        let cosim = PathBuf::from(env!("CARGO_BIN_EXE_cosim"));
        let bin = cosim.parent().unwrap();
        // target/, as the configs' relative paths (../../target/release/…) expect.
        std::os::unix::fs::symlink(bin.parent().unwrap(), dir.join("target")).unwrap();
        let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
        Shell { dir, repo: repo.to_path_buf(), path }
    }

    /// bash -c `line`, from the repository for cargo, else from the page's directory.
    fn command(&self, line: &str) -> Command {
        let mut c = Command::new("bash");
        outside_cargo_test(&mut c).args(["-c", line]).env("PATH", &self.path).env("HOME", self.dir.join("home")).env_remove("RUST_LOG");
        c.current_dir(if line.starts_with("cargo ") { &self.repo } else { &self.dir });
        c
    }

    fn run(&self, page: &str, line: &str, shown: &str) -> Output {
        let began = Instant::now();
        let o = self.command(line).stdin(Stdio::null()).output().unwrap();
        eprintln!("{page}: {line} ({:.1} s)", began.elapsed().as_secs_f64());
        assert!(o.status.success(), "{page}: `{shown}` (as `{line}`) failed: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
        // Not a terminal: no progress bar (nor any escape code).
        assert!(!o.stderr.contains(&0x1b), "{page}: `{line}` drew on a non-terminal stderr");
        o
    }

    fn spawn(&self, line: &str) -> Child {
        self.command(line).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
    }
}

/// A paced graph the lines of one block act on.
struct LiveGraph {
    name: String,
    run: Child,
    watchers: Vec<(String, Child)>,
}

impl LiveGraph {
    /// Starts `line` and waits until the graph answers a status request.
    fn start(shell: &Shell, name: &str, line: &str) -> LiveGraph {
        let mut run = shell.spawn(&format!("exec {line}{LIVE_RUN}"));
        let give_up = Instant::now() + Duration::from_secs(120);
        loop {
            let o = shell.command(&format!("cosim fault {name} --status")).output().unwrap();
            if o.status.success() {
                break;
            }
            if let Some(s) = run.try_wait().unwrap() {
                panic!("`{line}` ended ({s}) before it answered: {}", drain(&mut run));
            }
            assert!(Instant::now() < give_up, "`{line}` did not come up in 120 s");
            std::thread::sleep(Duration::from_millis(100));
        }
        LiveGraph { name: name.to_string(), run, watchers: Vec::new() }
    }

    /// Ends the graph with SIGINT; every `cosim watch` of it must end well.
    fn stop(mut self, page: &str) {
        unsafe { libc::kill(self.run.id() as i32, libc::SIGINT) };
        let s = self.run.wait().unwrap();
        assert!(s.code() == Some(1), "{page}: the paced run {} ended {s} on SIGINT: {}", self.name, drain(&mut self.run));
        for (line, mut w) in self.watchers {
            let s = w.wait().unwrap();
            let mut out = String::new();
            w.stdout.take().unwrap().read_to_string(&mut out).unwrap();
            assert!(s.success(), "{page}: `{line}` ended {s}: {}", drain(&mut w));
            assert!(out.contains(&format!("run {} ended", self.name)), "{page}: `{line}` printed {out:?}");
        }
    }
}

fn drain(c: &mut Child) -> String {
    let mut err = String::new();
    if let Some(mut e) = c.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    err
}

/// Runs every line of one page; returns how many ran and the lines not run.
fn run_page(page: &str, text: &str, shell: &Shell, p: &Placeholders) -> (usize, Vec<(String, &'static str)>) {
    let mut ran = 0;
    let mut not_run = Vec::new();
    for block in blocks(text) {
        let mut live: Option<LiveGraph> = None;
        for (i, line) in block.iter().enumerate() {
            if let Some((_, why)) = NOT_RUN.iter().find(|(w, _)| line.contains(w)) {
                not_run.push((line.clone(), *why));
                continue;
            }
            // The first command: its build is this test's; its run is cosim's.
            let line = line.replace("cargo run --release --bin cosim -- ", "cosim ");
            let later_uses = |name: &str| {
                block[i + 1..].iter().any(|l| matches!(verb(l), Some("watch" | "fault")) && l.split_whitespace().nth(2) == Some(name))
            };
            match verb(&line) {
                Some("run") if line.contains("--realtime") && flag_value(&line, "--name").is_some_and(later_uses) => {
                    let name = flag_value(&line, "--name").unwrap();
                    live = Some(LiveGraph::start(shell, name, &line));
                }
                Some(v @ ("watch" | "fault")) => {
                    if live.is_none() {
                        let start = format!("cosim run {} --name {} --realtime", p.scenario.display(), p.live);
                        live = Some(LiveGraph::start(shell, &p.live, &start));
                    }
                    for variant in variants(&line) {
                        let cmd = substitute(&variant, p, &shell.dir);
                        if v == "watch" {
                            live.as_mut().unwrap().watchers.push((cmd.clone(), shell.spawn(&cmd)));
                        } else {
                            shell.run(page, &cmd, &line);
                        }
                    }
                }
                Some(v) => {
                    for variant in variants(&line) {
                        let cmd = format!("{}{}", substitute(&variant, p, &shell.dir), shorten(v));
                        shell.run(page, &cmd, &line);
                    }
                }
                None => {
                    shell.run(page, &line, &line);
                }
            }
            ran += 1;
        }
        if let Some(g) = live {
            g.stop(page);
        }
    }
    (ran, not_run)
}

#[test]
fn every_shell_line_of_the_readme_and_the_guide_runs_as_printed() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("guide");
    let _ = std::fs::remove_dir_all(&root);
    let mut pages = vec![repo.join("README.md")];
    let mut guide: Vec<_> = std::fs::read_dir(repo.join("docs/guide")).unwrap().map(|e| e.unwrap().path()).collect();
    guide.sort();
    pages.extend(guide.into_iter().filter(|p| p.extension().is_some_and(|e| e == "md")));

    // The commands page's placeholders: a scenario with a law with `kp`
    // (ctc), an initial error within fnn_ppcm's bounds, and two faults; two
    // run directories of it.
    let setup = Shell::new(&root, "setup", &repo);
    let scenario = setup.dir.join("scenario.toml");
    let faults = "\n[[fault]]\ntarget = \"actuator\"\njoint = 1\nstart = 10.0\nloss = 0.2\n\n[[fault]]\ntarget = \"actuator\"\njoint = 2\nstart = 10.0\nloss = 0.3\n";
    std::fs::write(&scenario, format!("{}{faults}", include_str!("../../configs/examples/elbow3-ctc.toml"))).unwrap();
    let runs = ["a", "b"].map(|n| setup.dir.join(format!("run-{n}")));
    for r in &runs {
        setup.run("setup", &format!("cosim run --in-process --out {} {}{}", r.display(), scenario.display(), shorten("run")), "setup");
    }
    let p = Placeholders { scenario, runs, live: format!("guide-live-{}", std::process::id()) };

    let mut ran = 0;
    let mut not_run = Vec::new();
    for page in &pages {
        let name = page.strip_prefix(&repo).unwrap().display().to_string();
        let text = std::fs::read_to_string(page).unwrap();
        let shell = Shell::new(&root, &name.replace('/', "-"), &repo);
        let (n, skipped) = run_page(&name, &text, &shell, &p);
        ran += n;
        not_run.extend(skipped.into_iter().map(|(l, why)| (format!("{name}: {l}"), why)));
    }
    for (word, _) in NOT_RUN {
        assert!(not_run.iter().any(|(l, _)| l.contains(word)), "NOT_RUN entry {word:?} matches no line of the pages");
    }
    for (line, why) in &not_run {
        eprintln!("not run: {line}\n  because: {why}");
    }
    assert!(ran >= 40, "only {ran} lines ran: were the blocks found?");
    eprintln!("{ran} lines ran, {} not run", not_run.len());
    let _ = std::fs::remove_dir_all(&root);
}

/// The hint `cosim init` prints works as printed: `cosim …` when `PATH`
/// finds this binary, else the path that reaches it from where it ran.
#[test]
fn the_hint_after_init_works_as_printed_with_and_without_cosim_on_the_path() {
    let cosim = PathBuf::from(env!("CARGO_BIN_EXE_cosim"));
    let bin = cosim.parent().unwrap().display().to_string();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("init-hint");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let plain = "/usr/local/bin:/usr/bin:/bin".to_string();
    let absolute = cosim.canonicalize().unwrap().display().to_string();
    for (path, expected) in [(plain.clone(), absolute), (format!("{bin}:{plain}"), "cosim".to_string())] {
        let _ = std::fs::remove_file(dir.join("my.toml"));
        let o = Command::new(&cosim)
            .args(["init", "--robot", "elbow3", "--controller", "ctc", "--out", "my.toml"])
            .current_dir(&dir)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        let hint = err.lines().find_map(|l| l.split_once("next: ").map(|(_, h)| h.to_string())).expect("a next: hint");
        assert_eq!(hint, format!("{expected} check my.toml"), "PATH={path}");
        let o = Command::new("bash").args(["-c", &hint]).current_dir(&dir).env("PATH", &path).output().unwrap();
        assert!(o.status.success(), "`{hint}` with PATH={path}: {}", String::from_utf8_lossy(&o.stderr));
    }
}
