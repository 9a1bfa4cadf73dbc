//! Exporters behind one trait, one module per format: IFC4 ADD2 TC1 ([`ifc`], over the typed STEP writer
//! [`step`]), glTF 2.0 ([`gltf`]) and USDA ([`usd`]), the last two over the shared [`scene`]; IFC4X3, XLSX
//! and JSON under issue #9. Point-cloud formats are written by [`crate::cloud::io`].

pub mod entities;
pub mod gltf;
pub mod guid;
pub mod ifc;
pub mod scene;
pub mod step;
pub mod usd;

use crate::Result;
use crate::model::Model;
use std::path::Path;

/// A file format for models: model in, file out.
pub trait Exporter {
    /// Short name of the format ("ifc4").
    fn format(&self) -> &'static str;
    /// File name extension, without the dot.
    fn extension(&self) -> &'static str;
    /// Writes `model` to `path`, all or nothing (through [`crate::cloud::io::atomic`]).
    fn export(&self, model: &Model, path: &Path) -> Result<()>;
}
