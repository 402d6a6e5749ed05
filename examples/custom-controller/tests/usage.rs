//! `custom-pd` run as a user would start it by mistake: without a gain it
//! says how to call it (exit 2); outside `cosim run` it names the missing
//! `COSIM_RUN` (exit 1). Being a test of this package, it also makes
//! `cargo test --workspace` build the binary that tests/external.rs runs.

use std::process::Command;

#[test]
fn without_a_gain_or_outside_cosim_run_it_says_what_is_missing() {
    let bin = env!("CARGO_BIN_EXE_custom-pd");
    let o = Command::new(bin).args(["--kp", "200"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("usage: custom-pd --kp KP --kd KD (missing --kd)"));
    let o = Command::new(bin).args(["--kp", "200", "--kd", "30"]).env_remove("COSIM_RUN").output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("COSIM_RUN is not set"), "{}", String::from_utf8_lossy(&o.stderr));
}
