//! Bring your own controller (issue 16) with real processes: the protocol
//! version check, `kind = "external"` reproducing the built-in PD byte for
//! byte, and an external node that dies, hangs or replies wrongly.

use cosim_tests::*;

/// A node announcing another protocol version is refused at the handshake,
/// with both versions named.
#[test]
fn a_node_of_another_protocol_version_is_refused() {
    let dir = scratch("version");
    let f = configs().join("000-fnn-ppcm/fnn-ppcm.toml");
    let run_id = format!("version-{}", std::process::id());
    let o = cosim()
        .env("COSIM_TEST_HOOK", "controller:version:99")
        .arg("run")
        .arg(&f)
        .args(["--set", "run.duration=1", "--set", "metrics.window_start=0", "--force", "--out"])
        .arg(dir.join("run"))
        .args(["--name", &run_id])
        .output()
        .unwrap();
    assert!(!o.status.success(), "the run succeeded");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("controller node speaks node protocol version 99, this supervisor version 1"), "{err}");
    assert!(node_processes(&run_id).is_empty(), "node processes left");
}
