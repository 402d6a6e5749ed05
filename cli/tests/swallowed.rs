//! Errors that used to be swallowed surface with a message (real binary):
//! a scenario written to a full disk, and an iceoryx2 registry that cannot
//! be read when `cosim run` checks that no graph of the same name runs.

use crate::common::cosim;
use std::path::Path;
use std::process::Stdio;

#[test]
fn init_to_a_full_disk_fails_saying_so() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full (Linux)");
    let o = cosim().args(["init", "--robot", "planar2", "--controller", "ctc"]).stdout(Stdio::from(full)).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot write the scenario to standard output") && err.contains("No space left on device"), "{err}");
}

#[test]
fn a_registry_that_cannot_be_read_refuses_a_graph_before_it_starts() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("swallowed-root");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("run");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/examples/planar2-ctc.toml");
    // A root open to other users is refused (graph::root).
    let open = dir.join("open-root");
    std::fs::create_dir_all(&open).unwrap();
    std::fs::set_permissions(&open, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let o = cosim()
        .args(["run", scenario, "--set", "run.duration=0.05", "--name", "swallowed-root", "--out"])
        .arg(&out)
        .env("COSIM_IOX2_ROOT", &open)
        .env_remove("RUST_LOG")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot check for a graph named swallowed-root") && err.contains("mode 755"), "{err}");
    assert!(!out.exists(), "nothing written before the refusal");
    // An in-process run needs no registry: it runs, and says what it could not check.
    let o = cosim()
        .args(["run", "--in-process", scenario, "--set", "run.duration=0.05", "--name", "swallowed-root", "--out"])
        .arg(&out)
        .env("COSIM_IOX2_ROOT", &open)
        .env_remove("RUST_LOG")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot check for a graph named"), "{}", String::from_utf8_lossy(&o.stderr));
}
