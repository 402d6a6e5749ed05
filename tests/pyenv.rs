//! The Python virtual environment of the whole-graph tests: the PyPI
//! packages they subscribe and read with (iceoryx2, flatbuffers, mcap,
//! maturin, numpy; FMPy, an independent FMI master; Zenoh's own binding),
//! pinned with hashes in
//! `tests/python/requirements.lock`
//! and installed by `scripts/test` into `target/pyenv` (no test installs
//! anything or reaches the network); with [`cosim_python`] also this
//! checkout's package `cosim`, built from the workspace.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// What every test script imports.
const MODULES: &str = "iceoryx2, flatbuffers, mcap, zstandard, numpy, maturin, fmpy, zenoh";

/// The environment's python: `$COSIM_TEST_PYTHON` (set by `scripts/test`),
/// else `target/pyenv/bin/python`; panics naming `scripts/test` when it is
/// missing or cannot import the locked packages.
pub fn python() -> PathBuf {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let py = std::env::var_os("COSIM_TEST_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().join("pyenv/bin/python"));
        let o = Command::new(&py).args(["-c", &format!("import {MODULES}")]).output();
        match o {
            Ok(o) if o.status.success() => py,
            Ok(o) => panic!(
                "{} cannot import the tests' packages ({}): run scripts/test, which installs tests/python/requirements.lock",
                py.display(),
                String::from_utf8_lossy(&o.stderr).trim()
            ),
            Err(e) => panic!("{}: {e}: run scripts/test, which creates the tests' venv", py.display()),
        }
    })
    .clone()
}

/// A script of tests/python/.
#[allow(dead_code)] // tests/fmu_drive.rs runs none
pub fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python").join(name)
}

/// The environment's python with the package `cosim` (python/) built by
/// maturin from this checkout and installed, plus numpy: what README.md's
/// `pip install ./python` gives a user. Built once per test binary (cargo
/// rebuilds only what changed, in this target directory).
#[allow(dead_code)] // tests/python.rs only
pub fn cosim_python() -> PathBuf {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let py = python();
        let has = |m: &str| Command::new(&py).args(["-c", &format!("import {m}")]).output().is_ok_and(|o| o.status.success());
        // scripts/test built it for the whole run: reinstalling it here would
        // replace it under a test that is running it.
        if std::env::var_os("COSIM_TEST_COSIM_INSTALLED").is_some() {
            assert!(has("cosim"), "COSIM_TEST_COSIM_INSTALLED is set but {} cannot import cosim", py.display());
            return py;
        }
        let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().to_path_buf();
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().join("python");
        let o = cosim_tests::outside_cargo_test(&mut Command::new(&py))
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "--no-index",
                "--no-build-isolation",
                "--no-deps",
                "--force-reinstall",
            ])
            .arg(&src)
            .env("CARGO_TARGET_DIR", &target)
            // The build backend runs the venv's `maturin` by name.
            .env(
                "PATH",
                std::env::join_paths(
                    std::iter::once(py.parent().unwrap().to_path_buf())
                        .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
                )
                .unwrap(),
            )
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "pip install {} failed:\n{}{}",
            src.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(has("cosim"), "the venv cannot import cosim after pip install");
        py
    })
    .clone()
}
