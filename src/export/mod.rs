//! Exporters behind one trait, one module per format: IFC4 ADD2 TC1 and IFC4X3 ADD2 ([`ifc`], over the typed
//! STEP writer [`step`]; the 4.3 girder alignment in [`alignment`]), glTF 2.0 ([`gltf`]) and USDA ([`usd`]),
//! the last two over the shared [`scene`]; all three write the terrain TIN cleaned by [`tin`]. Point-cloud formats are written by [`crate::cloud::io`].
//! [`ifc_read`] (over [`step_read`]) reads asbuilt's own IFC back for inspection.

pub mod alignment;
pub mod bcf;
pub mod entities;
pub mod gltf;
pub mod guid;
pub mod ifc;
pub mod ifc_read;
pub mod scene;
pub mod step;
pub mod step_read;
pub mod tin;
pub mod usd;

use crate::model::Model;
use crate::{Error, Result};
use std::path::Path;

/// A file format for models: model in, file out.
pub trait Exporter {
    /// Short name of the format ("ifc4").
    fn format(&self) -> &'static str;
    /// File name extension, without the dot.
    fn extension(&self) -> &'static str;
    /// Writes `model` to `path`, all or nothing (through [`crate::base::atomic`]).
    fn export(&self, model: &Model, path: &Path) -> Result<()>;
}

/// A model file format, chosen by the file name extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    Ifc,
    Glb,
    Gltf,
    Usda,
}

impl ModelFormat {
    const KNOWN: &str = ".ifc, .glb, .gltf or .usda";

    /// The format of an output path, from its extension.
    pub fn of(path: &Path) -> Result<ModelFormat> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        match ext.as_str() {
            "ifc" => Ok(ModelFormat::Ifc),
            "glb" => Ok(ModelFormat::Glb),
            "gltf" => Ok(ModelFormat::Gltf),
            "usda" => Ok(ModelFormat::Usda),
            "" => Err(Error::Usage(format!(
                "{}: no extension to choose the format by (use {})",
                path.display(),
                ModelFormat::KNOWN
            ))),
            other => {
                Err(Error::Usage(format!("{}: unknown format '.{other}' (use {})", path.display(), ModelFormat::KNOWN)))
            }
        }
    }

    /// The exporter that writes this format (IFC as IFC4).
    pub fn exporter(self, options: &ifc::Options) -> Box<dyn Exporter> {
        self.exporter_in(options, ifc::Schema::Ifc4)
    }

    /// The exporter that writes this format, IFC in `schema`.
    pub fn exporter_in(self, options: &ifc::Options, schema: ifc::Schema) -> Box<dyn Exporter> {
        let options = options.clone();
        match self {
            ModelFormat::Ifc => ifc::exporter(schema, options),
            ModelFormat::Glb => Box::new(gltf::Gltf { options, container: gltf::Container::Glb, points: None }),
            ModelFormat::Gltf => Box::new(gltf::Gltf { options, container: gltf::Container::Embedded, points: None }),
            ModelFormat::Usda => Box::new(usd::Usd { options }),
        }
    }
}

/// The header time: SOURCE_DATE_EPOCH when set (reproducible builds), now with `--stamp-time`, else the
/// Unix epoch — outputs carry no time unless asked, so the same input always gives the same bytes.
pub fn time_stamp(now: bool) -> String {
    let secs = match std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse::<i64>().ok()) {
        Some(secs) => secs,
        None if now => {
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64)
        }
        None => 0,
    };
    ifc::iso8601(secs)
}
