//! A Python virtual environment under the target directory with the PyPI
//! packages the whole-graph tests subscribe and read with (iceoryx2,
//! flatbuffers, mcap), created and filled by the tests themselves; with
//! [`cosim_python`] also maturin, numpy and this checkout's package `cosim`.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The pinned packages.
const PACKAGES: &[&str] = &["iceoryx2==0.10.0", "flatbuffers", "mcap", "zstandard"];

/// The environment's python, created and filled on first use; panics with
/// what failed (a missing python3, a pip that cannot reach PyPI).
pub fn python() -> PathBuf {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pyenv");
        let py = dir.join("bin/python");
        let ready =
            || Command::new(&py).args(["-c", "import iceoryx2, flatbuffers, mcap, zstandard"]).output().is_ok_and(|o| o.status.success());
        if ready() {
            return py;
        }
        if !py.exists() {
            let o = Command::new("python3").arg("-m").arg("venv").arg(&dir).output();
            match o {
                Ok(o) if o.status.success() => {}
                Ok(o) => panic!("python3 -m venv {}: {}", dir.display(), String::from_utf8_lossy(&o.stderr)),
                Err(e) => panic!("this test needs python3 (for a venv with {PACKAGES:?}): {e}"),
            }
        }
        let o = Command::new(&py).args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"]).args(PACKAGES).output().unwrap();
        assert!(
            o.status.success(),
            "pip install {PACKAGES:?} into {} failed (PyPI unreachable?):\n{}{}",
            dir.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(ready(), "the venv {} still cannot import {PACKAGES:?}", dir.display());
        py
    })
    .clone()
}

/// A script of tests/python/.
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
        if !(has("maturin") && has("numpy")) {
            let o = Command::new(&py)
                .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "maturin>=1.7,<2", "numpy"])
                .output()
                .unwrap();
            assert!(o.status.success(), "pip install maturin numpy failed (PyPI unreachable?):\n{}", String::from_utf8_lossy(&o.stderr));
        }
        let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().to_path_buf();
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().join("python");
        let o = Command::new(&py)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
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
