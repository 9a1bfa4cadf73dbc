//! Exporters behind one trait, one module per format: IFC4 ADD2 TC1 ([`ifc`], over the typed STEP writer
//! [`step`]) now; IFC4X3, glTF, USD, XLSX and JSON under issues #8 and #9. Point-cloud formats are written
//! by [`crate::cloud::io`].

pub mod entities;
pub mod guid;
pub mod ifc;
pub mod step;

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
