//! No code: see Cargo.toml. Depending on this crate gives a package the
//! feature set of the workspace's test build on shared dependencies.
