//! Skips that show: a test that cannot run here says why, on stderr and
//! in `target/tmp/skips.txt` (one `SKIPPED: <test>: <reason>` line each,
//! which the test script prints at the end of the run); under `CI=true`
//! a skip is a failure. Shared by the workspace's test crates
//! (`#[path]`-included, so it has no crate of its own).

use std::io::Write;

/// The file every skip of this target directory is appended to.
/// (The test executable is `target/<profile>/deps/<test>`.)
pub fn skips_file() -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let target = exe.ancestors().nth(3).expect("target/<profile>/deps/<test>");
    target.join("tmp").join("skips.txt")
}

/// Records that the calling test cannot run here because of `reason`;
/// panics instead under `CI=true`. The caller returns right after.
pub fn skip(reason: &str) {
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("?");
    assert!(std::env::var("CI").as_deref() != Ok("true"), "{test} cannot run here and CI=true forbids skips: {reason}");
    let line = format!("SKIPPED: {test}: {reason}");
    eprintln!("{line}");
    let file = skips_file();
    let _ = std::fs::create_dir_all(file.parent().unwrap());
    // One write per line: lines of parallel tests do not interleave (O_APPEND).
    let appended =
        std::fs::OpenOptions::new().create(true).append(true).open(&file).and_then(|mut f| f.write_all(format!("{line}\n").as_bytes()));
    if let Err(e) = appended {
        eprintln!("cannot append to {}: {e}", file.display());
    }
}
