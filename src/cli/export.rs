//! `asbuilt export`: element definitions → solids → IFC4 file.

use super::Context;
use asbuilt::cloud::io::atomic;
use asbuilt::element::ElementSet;
use asbuilt::export::Exporter;
use asbuilt::export::ifc::{self, Ifc4};
use asbuilt::model::{self, Options};
use asbuilt::{Error, Result};
use std::path::{Path, PathBuf};

/// Model fitted elements as closed solids and write them as an IFC4 (ADD2 TC1, Reference View) file.
///
/// Girder segments become IfcBeam, piers IfcColumn, foundations IfcFooting, the terrain an
/// IfcGeographicElement, in IfcSite → IfcBuilding 'Bridge' → storeys 'Superstructure' / 'Substructure',
/// with Pset_*Common, Qto_*BaseQuantities, material 'Concrete' and the fit quality ('Asbuilt_Fit').
/// Geometry is written near the origin; the projected offset goes into IfcMapConversion.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt export --elements tests/data/elements_small.json --out bridge.ifc\n  \
    asbuilt export --elements out/elements.json --out out/bridge.ifc --epsg 25832 --report out/ifc-report.json\n\n\
    The file is the same byte for byte for the same input: GlobalIds derive from the element ids, and the\n\
    header time stamp is 1970-01-01T00:00:00 unless you ask for one (--stamp-time, or SOURCE_DATE_EPOCH).")]
pub struct Args {
    /// Element definitions (elements.json, as written by `asbuilt fit`).
    #[arg(long, value_name = "FILE")]
    elements: PathBuf,
    /// IFC file to write.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// EPSG code of the projected coordinates (default: project.epsg of the configuration, else the one in
    /// the elements file; 0 = unknown).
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
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    atomic::protect_input(&a.elements);
    let set = ElementSet::read(&a.elements)?;
    let opts = Options {
        smooth_crown: a.smooth_crown,
        fillets: a.fillets || cfg.fit.girder.fillets,
        cylinder_tolerance: cfg.fit.foundation.cylinder_tolerance,
        align_to_girder: a.align_to_girder,
        ..Options::default()
    };
    let mut model = model::build(&set, &opts).map_err(|e| e.at(&a.elements))?;
    model.epsg = a.epsg.or((cfg.project.epsg > 0).then_some(cfg.project.epsg)).unwrap_or(set.epsg);
    let exporter = Ifc4 {
        options: ifc::Options {
            time_stamp: time_stamp(a.stamp_time),
            concrete_class: Some(cfg.project.concrete_class.clone()).filter(|c| !c.is_empty()),
            source: file_name(&a.elements),
        },
    };
    exporter.export(&model, &a.out)?;
    if let Some(path) = &a.report {
        let (_, report) = exporter.document(&model, &file_name(&a.out)).map_err(|e| Error::Usage(e.to_string()))?;
        let mut text = serde_json::to_string_pretty(&report).map_err(|e| Error::Usage(format!("report: {e}")))?;
        text.push('\n');
        atomic::write_bytes(path, text.as_bytes())?;
    }
    eprintln!("wrote {}: {}", a.out.display(), summary(&model));
    Ok(())
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

/// The header time: SOURCE_DATE_EPOCH when set (reproducible builds), now with `--stamp-time`, else the
/// Unix epoch — outputs carry no time unless asked, so the same input always gives the same bytes.
fn time_stamp(now: bool) -> String {
    let secs = match std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse::<i64>().ok()) {
        Some(secs) => secs,
        None if now => std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64),
        None => 0,
    };
    ifc::iso8601(secs)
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
