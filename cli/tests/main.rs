//! The `cosim` command line through the real binary. One test binary for
//! all of cli/tests (each file a module, so the harness runs their tests
//! side by side and links once); what they share is in `common`.

mod common;

mod book;
mod cartesian;
mod cli;
mod guide;
mod inputs;
mod merge;
mod robust;
mod scenario_doc;
mod swallowed;
mod urdf;
mod variants;
mod warnings;
