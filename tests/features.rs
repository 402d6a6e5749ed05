//! One build for the README's two commands: `cargo run --bin cosim`, the
//! workspace's test build, the Python extension's maturin build, the
//! examples' `cargo build -p custom-controller` (the guide's) and the FMU
//! library's `cargo build -p cosim-fmu` resolve every shared dependency
//! with one feature set (hack/Cargo.toml), so the test command compiles
//! test targets only, and maturin only the PyO3 part.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `cargo tree` of `selection`: each package with every feature set it is
/// built with. A package can be built twice, for the target and for build
/// scripts and proc macros (the host), each with its own features: a union
/// would hide a host build that differs.
fn features(selection: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let o = Command::new(cargo)
        .current_dir(root)
        .args(["tree", "--frozen", "--prefix", "none", "-f", "{p}|{f}"])
        .args(selection)
        .output()
        .expect("cargo tree");
    assert!(o.status.success(), "cargo tree {selection:?}: {}", String::from_utf8_lossy(&o.stderr));
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let Some((package, feats)) = line.replace(" (*)", "").split_once('|').map(|(p, f)| (p.trim().to_string(), f.to_string())) else {
            continue;
        };
        out.entry(package).or_default().insert(feats);
    }
    out
}

/// The builds of `part` (package and feature set) that the workspace's test
/// build does not make.
fn differing(part: &BTreeMap<String, BTreeSet<String>>, whole: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    part.iter()
        .filter_map(|(p, sets)| {
            let w = whole.get(p)?;
            let extra: Vec<_> = sets.difference(w).collect();
            (!extra.is_empty()).then(|| format!("{p}: {extra:?}, the workspace's test build {w:?}"))
        })
        .collect()
}

#[test]
fn the_binary_the_tests_and_the_python_extension_share_one_feature_set() {
    let whole = features(&["--workspace", "-e", "normal,build,dev"]);
    for package in ["cosim", "cosim-py", "cosim-fmu", "custom-controller", "custom-observer"] {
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

/// The distinct packages (name and version) of `package`'s normal
/// dependency tree, itself included, with `features`.
fn crates(package: &str, features: &[&str]) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let o = Command::new(cargo)
        .current_dir(root)
        .args(["tree", "--frozen", "-e", "normal", "--prefix", "none", "--no-dedupe", "-p", package])
        .args(features)
        .output()
        .expect("cargo tree");
    assert!(o.status.success(), "cargo tree -p {package}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap().lines().map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).collect()
}

/// Whether one of `tree`'s packages is named `name`.
fn has(tree: &BTreeSet<String>, name: &str) -> bool {
    tree.iter().any(|p| p.split(' ').next() == Some(name))
}

#[test]
fn a_users_node_needs_at_most_100_crates_and_zenoh_only_with_remote() {
    let sdk = crates("cosim-node", &[]);
    assert!(sdk.len() <= 100, "cosim-node has {} crates in its tree:\n{}", sdk.len(), sdk.iter().cloned().collect::<Vec<_>>().join("\n"));
    for heavy in ["zenoh", "cosim-supervisor", "cosim-graph", "clap", "schemars", "toml_edit"] {
        assert!(!has(&sdk, heavy), "cosim-node depends on {heavy}");
    }
    assert!(has(&sdk, "iceoryx2"), "cosim-node without iceoryx2: {sdk:?}");
    let remote = crates("cosim-node", &["--features", "remote"]);
    assert!(has(&remote, "zenoh"), "cosim-node's remote feature without zenoh");
    // The examples are a user's crate: the SDK (and the hack, which adds no code).
    for example in ["custom-controller", "custom-observer"] {
        let tree = crates(example, &[]);
        assert!(has(&tree, "cosim-node") && !has(&tree, "cosim-graph"), "{example} should build on cosim-node alone");
    }
}
