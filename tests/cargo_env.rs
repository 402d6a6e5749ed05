//! A cargo run by a test, apart from the `cargo test` running it (also
//! included by cli/tests/common.rs).

use std::process::Command;

/// `c` without the variables `cargo test` sets for a test (`CARGO_PKG_*`,
/// `CARGO_MANIFEST_DIR`, …). A cargo that a test runs would hand them to
/// ring's build script, which reads them: ring and all that depends on it
/// would be built again, and once more by the next top-level build.
pub fn outside_cargo_test(c: &mut Command) -> &mut Command {
    const SET: [&str; 8] = [
        "CARGO_PKG_",
        "CARGO_MANIFEST_",
        "CARGO_BIN_",
        "CARGO_CRATE_NAME",
        "CARGO_PRIMARY_PACKAGE",
        "CARGO_TARGET_TMPDIR",
        "CARGO_RUSTC_CURRENT_DIR",
        "OUT_DIR",
    ];
    for (var, _) in std::env::vars_os() {
        if var.to_str().is_some_and(|v| SET.iter().any(|s| v.starts_with(s))) {
            c.env_remove(var);
        }
    }
    c
}
