//! Picks the writer of a model file by its name: [`ModelFormat`] maps `.ifc`, `.glb`, `.gltf` and `.usda` to
//! the [`Exporter`] of [`crate::ifc`] or [`crate::formats`]. The one module that knows every model format,
//! so the writers need not know one another; `asbuilt run` and `asbuilt export` both go through it.

use crate::formats::{gltf, usd};
use crate::ifc;
pub use crate::model::Exporter;
use crate::{Error, Result};
use std::path::Path;

/// A model file format, chosen by the file name extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    /// `.ifc`: IFC4 or IFC 4.3 ([`crate::ifc`]), the BIM model.
    Ifc,
    /// `.glb`: binary glTF 2.0 ([`gltf`]), for web viewers.
    Glb,
    /// `.gltf`: glTF 2.0 JSON with the buffer embedded ([`gltf`]), readable text.
    Gltf,
    /// `.usda`: a USD text layer ([`usd`]), for digital-twin platforms.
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
    pub fn exporter(self, options: &ifc::ExportOptions) -> Box<dyn Exporter> {
        self.exporter_in(options, ifc::Schema::Ifc4)
    }

    /// The exporter that writes this format, IFC in `schema`.
    pub fn exporter_in(self, options: &ifc::ExportOptions, schema: ifc::Schema) -> Box<dyn Exporter> {
        let options = options.clone();
        match self {
            ModelFormat::Ifc => ifc::exporter(schema, options),
            ModelFormat::Glb => Box::new(gltf::Gltf { options, container: gltf::Container::Glb, points: None }),
            ModelFormat::Gltf => Box::new(gltf::Gltf { options, container: gltf::Container::Embedded, points: None }),
            ModelFormat::Usda => Box::new(usd::Usd { options }),
        }
    }
}
