//! The integration tests, in one binary with a module per pipeline stage: one link of the crate instead of one
//! per test file (each link of a test binary takes as long as the crate's own), and one set of shared helpers
//! ([`common`]: scratch folders, a seeded generator, the runner of the `asbuilt` binary).
//!
//! Run one stage with `cargo test --test it io::` (or any test-name filter).

// Test code: a failed unwrap is a failed test with its message. clippy.toml allows it in #[test]s; this
// covers the helpers beside them too.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

mod cli;
mod e2e;
mod fit;
mod gltf;
mod ifc;
mod inspect;
mod io;
mod model;
mod prep;
mod robustness;
mod segment;
mod synth;
mod usd;
