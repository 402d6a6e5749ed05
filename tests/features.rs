//! One build for the README's two commands: `cargo run --bin cosim`, the
//! workspace's test build and the Python extension's maturin build resolve
//! every shared dependency with one feature set (hack/Cargo.toml), so the
//! test command compiles test targets only, and maturin only the PyO3 part.

use std::collections::BTreeMap;
use std::process::Command;

/// `cargo tree` of `selection`: each package with the union of its features.
fn features(selection: &[&str]) -> BTreeMap<String, Vec<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let o = Command::new(cargo)
        .current_dir(root)
        .args(["tree", "--frozen", "--prefix", "none", "-f", "{p}|{f}"])
        .args(selection)
        .output()
        .expect("cargo tree");
    assert!(o.status.success(), "cargo tree {selection:?}: {}", String::from_utf8_lossy(&o.stderr));
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let Some((package, feats)) = line.replace(" (*)", "").split_once('|').map(|(p, f)| (p.trim().to_string(), f.to_string())) else {
            continue;
        };
        let set = out.entry(package).or_default();
        set.extend(feats.split(',').map(str::trim).filter(|f| !f.is_empty()).map(String::from));
        set.sort();
        set.dedup();
    }
    out
}

/// The packages of `part` whose features differ from the workspace's.
fn differing(part: &BTreeMap<String, Vec<String>>, whole: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    part.iter()
        .filter_map(|(p, f)| whole.get(p).filter(|w| *w != f).map(|w| format!("{p}: {f:?}, the workspace's test build {w:?}")))
        .collect()
}

#[test]
fn the_binary_the_tests_and_the_python_extension_share_one_feature_set() {
    let whole = features(&["--workspace", "-e", "normal,build,dev"]);
    for package in ["cosim", "cosim-py"] {
        let part = features(&["-p", package, "-e", "normal,build"]);
        assert!(part.len() > 100, "{package}: only {} packages in its tree", part.len());
        let d = differing(&part, &whole);
        assert!(
            d.is_empty(),
            "{package} would compile these again in the test build; add their features to hack/Cargo.toml:\n{}",
            d.join("\n")
        );
    }
}
