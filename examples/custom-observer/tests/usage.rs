//! `custom-fd` run as a user would start it by mistake: without a cut-off,
//! or with one that is not a frequency, it says so (exit 2); outside
//! `cosim run` it names the missing `COSIM_RUN` (exit 1). Being a test of
//! this package, it also makes `cargo test --workspace` build the binary
//! that tests/external.rs and tests/attach.rs run.

use std::process::Command;

#[test]
fn a_bad_cut_off_or_a_start_outside_cosim_run_says_what_is_wrong() {
    let bin = env!("CARGO_BIN_EXE_custom-fd");
    let err = |o: &std::process::Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let o = Command::new(bin).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("usage: custom-fd --cutoff-hz F"), "{}", err(&o));
    let o = Command::new(bin).args(["--cutoff-hz", "-3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("a frequency > 0 (Hz)"), "{}", err(&o));
    let o = Command::new(bin).args(["--cutoff-hz", "30"]).env_remove("COSIM_RUN").output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("COSIM_RUN is not set"), "{}", err(&o));
}
