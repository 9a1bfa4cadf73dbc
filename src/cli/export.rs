//! `asbuilt export`: element definitions → solids → IFC4, glTF 2.0 and USD files (format by extension).

use super::Context;
use asbuilt::base::atomic;
use asbuilt::element::ElementSet;
use asbuilt::export::ModelFormat as Format;
use asbuilt::ifc;
use asbuilt::model::{self, ModelOptions};
use asbuilt::{Error, Result};
use std::path::{Path, PathBuf};

/// Model fitted elements as closed solids and write them as IFC4 (ADD2 TC1, Reference View), glTF 2.0 or
/// USD files: the format follows each --out extension (.ifc, .glb, .gltf, .usda).
///
/// Girder segments become IfcBeam, piers IfcColumn, foundations IfcFooting, the terrain an
/// IfcGeographicElement, in IfcSite → IfcBuilding 'Bridge' → storeys 'Superstructure' / 'Substructure',
/// with Pset_*Common, Qto_*BaseQuantities, material 'Concrete' and the fit quality ('Asbuilt_Fit').
/// Geometry is written near the origin; the projected offset goes into IfcMapConversion (glTF: the asset
/// extras; USD: the bridge prim's asbuilt:origin). glTF is turned to Y-up; USD keeps Z-up. glTF extras and
/// USD custom attributes carry the same GlobalIds and property sets as the IFC file.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt export --elements tests/data/elements_small.json --out bridge.ifc\n  \
    asbuilt export --elements out/elements.json --out out/bridge.ifc --epsg 25832 --report out/ifc-report.json\n  \
    asbuilt export --elements out/elements.json --out bridge.ifc --out bridge.glb --out bridge.usda\n  \
    asbuilt export --elements out/elements.json --out bridge43.ifc --schema IFC4X3\n\n\
    Each file is the same byte for byte for the same input: GlobalIds derive from the element ids, and the\n\
    IFC header time stamp is 1970-01-01T00:00:00 unless you ask for one (--stamp-time, or SOURCE_DATE_EPOCH).")]
pub struct Args {
    /// Element definitions (elements.json, as written by `asbuilt fit`).
    #[arg(long, value_name = "FILE")]
    elements: PathBuf,
    /// File to write, its format from the extension: .ifc (IFC4), .glb (binary glTF 2.0), .gltf (glTF 2.0
    /// JSON, buffer embedded), .usda (USD text). Repeat for several formats from one modelling run.
    #[arg(long, value_name = "FILE", required = true)]
    out: Vec<PathBuf>,
    /// EPSG code of the projected coordinates (default: project.epsg of the configuration, else the one in
    /// the elements file; 0 = none known: no IfcMapConversion is written, with a warning).
    #[arg(long, value_name = "N")]
    epsg: Option<u32>,
    /// Also write a JSON report of every value written (GlobalIds, property sets, quantities, georeferencing).
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Turn the local x axis along the girder (written as the IfcMapConversion rotation).
    #[arg(long)]
    align_to_girder: bool,
    /// Replace the crown points (IP5) by a straight regression line (off: measured deformations survive).
    #[arg(long)]
    smooth_crown: bool,
    /// Model fitted corner fillets as arcs (default: fit.girder.fillets of the configuration).
    #[arg(long)]
    fillets: bool,
    /// Put the current time into the file header (by default a fixed time, so the output is reproducible).
    #[arg(long)]
    stamp_time: bool,
    /// IFC schema of .ifc outputs: IFC4 (ADD2 TC1, Reference View; what every importer reads) or IFC4X3
    /// (ADD2: IfcBridge / IfcBridgePart, GIRDER_SEGMENT, PIERSTEM, a terrain TIN, the girder axis as an
    /// IfcAlignment).
    #[arg(long, value_name = "SCHEMA", default_value = "IFC4")]
    schema: ifc::Schema,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    atomic::protect_input(&a.elements);
    // Every output is checked before the modelling starts, so a typo in the last --out writes nothing.
    let formats = a
        .out
        .iter()
        .map(|p| {
            atomic::check_not_input(p)
                .and_then(|_| Format::of(p).map_err(|e| Error::Usage(format!("--out {e}"))))
                .map(|f| (f, p))
        })
        .collect::<Result<Vec<_>>>()?;
    let set = ElementSet::read(&a.elements)?;
    let girder = set.elements.iter().any(|e| e.class() == asbuilt::element::ElementClass::Girder);
    if set.alignment.is_none() && girder && a.schema == ifc::Schema::Ifc4x3 {
        eprintln!(
            "warning: {}: no girder alignment in the element definitions (written before asbuilt kept it there): the IFC 4.3 alignment is fitted from the modelled girder",
            a.elements.display()
        );
    }
    let base = ModelOptions::from_config(&cfg);
    let opts = ModelOptions {
        smooth_crown: a.smooth_crown,
        fillets: a.fillets || base.fillets,
        align_to_girder: a.align_to_girder,
        ..base
    };
    let mut model = model::build(&set, &opts).map_err(|e| e.at(&a.elements))?;
    model.epsg = a.epsg.or((cfg.project.epsg > 0).then_some(cfg.project.epsg)).unwrap_or(set.epsg);
    if model.epsg == 0 {
        eprintln!("{}", ifc::no_crs_warning());
    }
    let options = ifc::ExportOptions::from_config(&cfg, file_name(&a.elements), a.stamp_time);
    for (format, path) in &formats {
        format.exporter_in(&options, a.schema).export(&model, path)?;
    }
    if let Some(path) = &a.report {
        let ifc_name = formats.iter().find(|(f, _)| *f == Format::Ifc).map_or_else(String::new, |(_, p)| file_name(p));
        let (_, report) =
            ifc::document(a.schema, &options, &model, &ifc_name).map_err(|e| Error::Usage(e.to_string()))?;
        let mut text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::internal(format!("report: JSON serialisation: {e}")))?;
        text.push('\n');
        atomic::write_bytes(path, text.as_bytes())?;
    }
    let written: Vec<String> = a.out.iter().map(|p| p.display().to_string()).collect();
    eprintln!("wrote {}: {}", written.join(", "), summary(&model));
    Ok(())
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

fn summary(m: &model::Model) -> String {
    use asbuilt::element::ElementClass as C;
    let count = |c: C, one: &str, many: &str, class: &str| {
        let n = m.solids.iter().filter(|s| s.class == c).count();
        format!("{n} {} ({class})", if n == 1 { one } else { many })
    };
    let concrete: f64 = m.solids.iter().filter_map(|s| s.quantities.volume).sum();
    format!(
        "{}, {}, {}, {}; {concrete:.1} m³ concrete",
        count(C::Girder, "girder segment", "girder segments", "IfcBeam"),
        count(C::Pier, "pier", "piers", "IfcColumn"),
        count(C::Foundation, "foundation", "foundations", "IfcFooting"),
        count(C::Terrain, "terrain", "terrains", "IfcGeographicElement"),
    )
}
