//! asbuilt — terrestrial laser scans of existing bridges to as-built BIM models.
//!
//! The pipeline, one module per stage (see README.md and the module docs):
//! ```text
//! cloud (I/O) → prep (register, clean) → segment → fit → model → export → inspect
//! ```
//! Every stage is a plain function over plain data, and each has a subcommand of the `asbuilt` binary.

pub mod base;
pub mod cloud;
pub mod config;
pub mod element;
pub mod error;
pub mod progress;

pub mod export;
pub mod fit;
pub mod formats;
pub mod ifc;
pub mod inspect;
pub mod model;
pub mod pipeline;
pub mod prep;
pub mod segment;
pub mod synth;

pub use cloud::PointCloud;
pub use error::{Error, Result};

/// The tool version written into provenance records.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
