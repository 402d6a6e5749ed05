//! FMI 2.0 and 3.0 for cosim: the FMU archive ([`archive`]), its model description
//! ([`description`]) and an FMU loaded into this process, stepped as a
//! co-simulation FMU or integrated as a model-exchange one ([`host`]). cosim's own plant as an FMU is the `cosim-fmu`
//! crate; docs/guide/fmi.md.
//!
//! Not the `fmi` crate of crates.io: that one builds its FMI bindings with
//! bindgen (libclang) and reads archives with `zip` 8 and its compression
//! backends (zstd, bzip2, lzma, AES), 150 crates for the few FMI calls
//! and two archive formats cosim needs.

pub mod archive;
pub mod description;
mod fmi2;
pub mod host;

pub use description::{Causality, ModelDescription};
pub use host::{Fmu, FmuError, FmuErrorKind, Interface};
