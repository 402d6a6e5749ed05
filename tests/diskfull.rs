//! A run directory on a full file system: a small tmpfs that this test
//! mounts (and unmounts), with both engines. The run stops its nodes, its
//! trace ends on a complete row that is a byte prefix of the same run's
//! trace on a normal disk, its summary is written (into the run directory,
//! or to the fallback location when even that does not fit) and says what
//! was kept, and `cosim run` exits 3 naming the path and the step.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cosim_tests::*;

/// Exit code of a run whose output could not be completely written.
const OUTPUT_FAILED: i32 = 3;

const ENGINES: [(&str, &[&str]); 2] = [("distributed", &[]), ("in-process", &["--in-process"])];

/// A tmpfs mounted on a directory while this lives.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// Mounts a tmpfs of `size` (as `mount -o size=` takes it) on `dir`;
    /// why not, when mounting is not permitted here.
    fn mount(dir: &Path, size: &str) -> Result<Tmpfs, String> {
        std::fs::create_dir_all(dir).unwrap();
        let o = Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"]).arg(dir).output();
        match o {
            Ok(o) if o.status.success() => Ok(Tmpfs(dir.to_path_buf())),
            Ok(o) => Err(format!("mount -t tmpfs failed: {}", String::from_utf8_lossy(&o.stderr).trim())),
            Err(e) => Err(format!("cannot run mount: {e}")),
        }
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn mount_or_skip(dir: &Path, size: &str) -> Option<Tmpfs> {
    match Tmpfs::mount(dir, size) {
        Ok(t) => Some(t),
        Err(why) => {
            skip(&why);
            None
        }
    }
}

fn planar(out: &Path, duration: &str, args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut c = cosim();
    c.arg("run").arg(configs().join("examples/planar2-ctc.toml")).arg("--out").arg(out).arg("--force");
    c.args(["--set", &format!("run.duration={duration}")]).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// Every line of `trace` has the header's column count of numbers, and
/// it ends with a newline; its row count.
fn complete_rows(trace: &[u8]) -> usize {
    let text = std::str::from_utf8(trace).unwrap();
    assert!(text.ends_with('\n'), "the trace ends mid-row: …{:?}", &text[text.len().saturating_sub(80)..]);
    let mut lines = text.lines();
    let cols = lines.next().expect("a header").split(',').count();
    let mut rows = 0;
    for (i, l) in lines.enumerate() {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or_else(|_| panic!("row {i}: {x:?} is not a number"))).collect();
        assert_eq!(v.len(), cols, "row {i} has {} columns, the header {cols}", v.len());
        rows += 1;
    }
    rows
}

/// The number after `at step ` in `text`.
fn step_named(text: &str) -> u64 {
    let at = text.find("at step ").unwrap_or_else(|| panic!("no step named in {text:?}")) + "at step ".len();
    text[at..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
}

fn assert_nothing_left(run_id: &str) {
    wait_until("the run's nodes to be gone", std::time::Duration::from_secs(3), || node_processes(run_id).is_empty());
    assert_eq!(run_leftovers(run_id), (false, false), "{run_id}: iceoryx2 resources left");
}

#[test]
fn a_trace_that_fills_the_disk_ends_on_a_complete_row_with_a_summary_saying_what_was_kept() {
    let dir = scratch("diskfull-trace");
    let mnt = dir.join("mnt");
    let Some(_fs) = mount_or_skip(&mnt, "256k") else { return };
    for (engine, args) in ENGINES {
        let reference = dir.join(format!("ref-{engine}"));
        let o = planar(&reference, "2", args, &[]);
        assert!(o.status.success(), "{engine}: {}", String::from_utf8_lossy(&o.stderr));
        let full = trace(&reference);
        let out = mnt.join(engine);
        let run_id = format!("diskfull-{engine}-{}", std::process::id());
        let o = planar(&out, "2", &[args, &["--name", &run_id]].concat(), &[]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(OUTPUT_FAILED), "{engine}: {stderr}");
        let path = out.join("trace.csv").display().to_string();
        let line = stderr.lines().find(|l| l.starts_with("error:")).unwrap_or_else(|| panic!("{engine}: no error line in {stderr}"));
        assert!(line.contains(&format!("{path}: No space left on device at step ")), "{engine}: {line}");
        assert!(line.contains(&format!("summary written to {}", out.join("summary.json").display())), "{engine}: {line}");
        let at = step_named(line);
        // Whole rows only, the first ones of the same run on a normal disk.
        let kept = trace(&out);
        let rows = complete_rows(&kept);
        assert!(rows > 0 && rows < complete_rows(&full), "{engine}: {rows} rows kept");
        assert!(full.starts_with(&kept), "{engine}: the kept trace is not a prefix of the full one");
        assert!(at >= rows as u64, "{engine}: failed at step {at} with {rows} rows kept");
        assert!(line.contains(&format!("the trace keeps steps 0..={} ({rows} rows)", rows - 1)), "{engine}: {line}");
        let s = summary(&out);
        assert_eq!(s["status"], "aborted", "{engine}");
        assert!(s["reason"].as_str().unwrap().starts_with("disk full: "), "{engine}: {}", s["reason"]);
        assert_eq!(s["output"]["trace_rows"], rows as u64, "{engine}");
        assert_eq!(s["output"]["trace_last_step"], rows as u64 - 1, "{engine}");
        // The step that failed stopped the run, or, when the in-process
        // writer thread lagged behind the whole run, the last flush failed
        // after the last step (2000), which the message names.
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps == at || (at == 2000 && steps == 2001), "{engine}: the summary's steps {steps}, failed at step {at}");
        assert!(!out.join("summary.json.tmp").exists(), "{engine}: summary.json.tmp left");
        assert_nothing_left(&run_id);
        eprintln!("{engine}: disk full at step {at}, {rows} rows kept of {}", complete_rows(&full));
        // The next engine gets the whole tmpfs.
        std::fs::remove_dir_all(&out).unwrap();
    }
}

/// Fills the file system of `dir` with `dir/filler` and frees `bytes`
/// (whole pages) again.
fn fill_leaving(dir: &Path, bytes: u64) {
    let path = dir.join("filler");
    let mut f = std::fs::File::create(&path).unwrap();
    let block = [0u8; 4096];
    let mut len = 0u64;
    while f.write_all(&block).is_ok() {
        len += block.len() as u64;
    }
    let free = bytes.div_ceil(4096) * 4096;
    assert!(len > free, "the tmpfs is too small to leave {free} bytes");
    f.set_len(len - free).unwrap();
}

/// A 0.05 s run on `engine` into `mnt/<engine>` with the tmpfs filled so
/// that `room(config.toml's length, the trace's length)` bytes are left
/// (the summary falls back to `fallback`): the run's output, its trace on
/// a normal disk, its directory and its run id, and the first `error:`
/// line it printed.
fn run_on_filled(
    dir: &Path,
    mnt: &Path,
    fallback: &Path,
    (engine, args): (&str, &[&str]),
    tag: &str,
    room: impl Fn(u64, u64) -> u64,
) -> (Vec<u8>, PathBuf, String, String) {
    let reference = dir.join(format!("ref-{engine}"));
    let o = planar(&reference, "0.05", args, &[]);
    assert!(o.status.success(), "{engine}: {}", String::from_utf8_lossy(&o.stderr));
    let full = trace(&reference);
    let config = std::fs::metadata(reference.join("config.toml")).unwrap().len();
    let out = mnt.join(engine);
    std::fs::create_dir_all(&out).unwrap();
    let _ = std::fs::remove_file(mnt.join("filler"));
    fill_leaving(mnt, room(config, full.len() as u64));
    let run_id = format!("{tag}-{engine}-{}", std::process::id());
    let o = planar(&out, "0.05", &[args, &["--name", &run_id]].concat(), &[("XDG_RUNTIME_DIR", fallback)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(OUTPUT_FAILED), "{engine}: {stderr}");
    let line = stderr.lines().find(|l| l.starts_with("error:")).unwrap_or_else(|| panic!("{engine}: no error line in {stderr}"));
    (full, out, run_id, line.to_string())
}

#[test]
fn a_summary_that_does_not_fit_goes_to_the_fallback_location_and_is_printed() {
    let dir = scratch("diskfull-summary");
    let mnt = dir.join("mnt");
    let Some(_fs) = mount_or_skip(&mnt, "1m") else { return };
    let fallback = dir.join("runtime");
    std::fs::create_dir_all(&fallback).unwrap();
    for (engine, args) in ENGINES {
        // A trace smaller than the summary's reservation, with room for it
        // and config.toml only: the reservation fails, the trace fits, the
        // summary does not.
        let (full, out, run_id, line) =
            run_on_filled(&dir, &mnt, &fallback, (engine, args), "summaryfull", |config, trace| config.div_ceil(4096) * 4096 + trace);
        let moved = fallback.join(format!("cosim-{run_id}-summary.json"));
        let rows = complete_rows(&full);
        assert!(line.contains(&format!("{}: No space left on device", out.join("summary.json").display())), "{engine}: {line}");
        assert!(line.contains(&format!("the trace is complete (steps 0..={}, {rows} rows)", rows - 1)), "{engine}: {line}");
        assert!(line.ends_with(&format!("summary written to {}", moved.display())), "{engine}: {line}");
        // The trace is whole; nothing half-written is left of the summary.
        assert_eq!(trace(&out), full, "{engine}: the trace differs from the same run on a normal disk");
        assert!(
            !out.join("summary.json").exists() && !out.join("summary.json.tmp").exists(),
            "{engine}: a summary file in the run directory"
        );
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&moved).unwrap()).unwrap();
        assert_eq!(s["status"], "ok", "{engine}");
        assert_eq!(s["steps"], rows as u64, "{engine}");
        assert_eq!(s["output"]["trace_rows"], rows as u64, "{engine}");
        assert_eq!(s["output"]["trace_last_step"], rows as u64 - 1, "{engine}");
        assert_eq!(s["output"]["summary_written_to"], moved.display().to_string(), "{engine}");
        assert!(s["output"]["summary_error"].as_str().unwrap().contains("No space left on device"), "{engine}");
        assert_nothing_left(&run_id);
        std::fs::remove_dir_all(&out).unwrap();
    }
}

#[test]
fn a_trace_whose_last_flush_fails_names_the_last_step_and_keeps_whole_rows() {
    let dir = scratch("diskfull-last-flush");
    let mnt = dir.join("mnt");
    let Some(_fs) = mount_or_skip(&mnt, "1m") else { return };
    let fallback = dir.join("runtime");
    std::fs::create_dir_all(&fallback).unwrap();
    for (engine, args) in ENGINES {
        // A trace shorter than one buffer (written at the end) with a page
        // too few: the last flush fails after the last step.
        let (full, out, run_id, line) = run_on_filled(&dir, &mnt, &fallback, (engine, args), "lastflush", |config, trace| {
            config.div_ceil(4096) * 4096 + trace.div_ceil(4096) * 4096 - 4096
        });
        assert!(
            line.contains(&format!("{}: No space left on device at step 50 (t = 0.05 s)", out.join("trace.csv").display())),
            "{engine}: {line}"
        );
        let kept = trace(&out);
        let rows = complete_rows(&kept);
        assert!(rows < complete_rows(&full) && full.starts_with(&kept), "{engine}: {rows} rows, not a prefix of the full trace");
        // The summary is where the message says (the cut may free a page for it).
        let at = PathBuf::from(line.rsplit("summary written to ").next().unwrap());
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&at).unwrap()).unwrap();
        assert_eq!(s["status"], "aborted", "{engine}");
        assert!(s["reason"].as_str().unwrap().starts_with("disk full: "), "{engine}: {}", s["reason"]);
        assert_eq!(s["steps"], 51, "{engine}: every step was computed");
        assert_eq!(s["output"]["trace_rows"], rows as u64, "{engine}");
        assert!(!out.join("summary.json.tmp").exists(), "{engine}: summary.json.tmp left");
        assert_nothing_left(&run_id);
        std::fs::remove_dir_all(&out).unwrap();
    }
}
