//! asbuilt — terrestrial laser scans of existing bridges to as-built BIM models.
//!
//! The pipeline, one module per stage (see README.md and the module docs):
//! ```text
//! cloud (I/O) → prep (register, clean) → segment → fit → element definitions (elements.json, the pivot)
//!   → model (solids) → ifc (IFC4, IFC 4.3) / formats (glTF, USD) → inspect (deviations, reports, BCF)
//! ```
//! Every stage is a plain function over plain data, and each has a subcommand of the `asbuilt` binary
//! (`src/cli/`, which uses the library only through `asbuilt::`).
//!
//! # Module map
//! ```text
//! error, progress   errors and exit codes; progress bars
//! base              stage-neutral: robust numerics, rng, sets, mesh and loft, label codes, poses,
//!                   atomic file writing
//! cloud             point clouds and their file formats (LAS/LAZ, E57, PLY, PTS, ASCII)
//! config            the project configuration (asbuilt.toml)
//! element           element definitions, elements.json: the editable pivot between fit and model
//! prep              registration and cleaning of station scans
//! segment           girder, piers, foundation, terrain, clutter out of one cloud
//! fit               characteristic parameters per element, their XLSX/CSV tables, and their error
//!                   against an element truth record (`fit --truth`)
//! model             solids from element definitions, the inspection Reference, the semantics every
//!                   format writes (GlobalIds, IFC classes, property sets, groups, colours), the
//!                   Exporter trait
//! ifc               STEP writer and reader, IFC4 and IFC 4.3 writers, IFC reader (asbuilt's and other
//!                   tools' IFC, their units; other tools' geometry meshed by IFClite), alignment
//! formats           viewer formats: glTF, USD over their shared scene (from the model's semantics)
//! export            the model-format factory (file extension → Exporter)
//! inspect           deviations, statistics, findings, report.json/html, BCF
//! pipeline          the chained run (`asbuilt run`, `asbuilt demo`)
//! synth             synthetic scans with truth: a leaf, imported by no production module
//! ```
//! **Dependency rule:** a module imports only modules above it in this list (so imports follow the
//! pipeline and form no cycle); `synth` is imported by nothing in the library and, of the binary, only by
//! `cli/synth.rs` and `cli/demo.rs` (the commands that generate a survey). The `layering` unit tests
//! check this on the sources.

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

#[cfg(test)]
mod layering;

pub use cloud::PointCloud;
pub use error::{Error, Result};

/// The tool version written into provenance records.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
