//! `asbuilt fit`: element points → element definitions (`elements.json`).

use super::{Context, ReadFlags};
use asbuilt::element::ElementClass;
use asbuilt::element::{ElementSet, Geometry};
use asbuilt::fit;
use asbuilt::{Error, Result};
use std::path::PathBuf;

/// Fit characteristic parameters (girder sections, pier corners, footing circles, terrain TIN) to
/// segmented element clouds and write them as element definitions with their fit quality.
#[derive(clap::Args)]
#[command(
    after_help = "The class of each file comes from its name (case-insensitive prefix): girder*/box* → box girder,\n\
    pier* → pier wall or circular column, foundation*/footing* → drum or pad footing, terrain*/ground* → terrain TIN.\n\
    Within a class the fitter tells the kind from the points. `--kind footing` is accepted for `foundation`.\n\n\
    Examples:\n  asbuilt fit --segmented segmented/ --out elements.json\n  asbuilt fit girder.las pier_1.las pier_2.las --out elements.json\n  asbuilt fit --kind pier column.e57 --out pier.json"
)]
pub struct Args {
    /// Folder of segmented element clouds.
    #[arg(long, value_name = "DIR", conflicts_with = "files")]
    segmented: Option<PathBuf>,
    /// Element clouds (instead of --segmented).
    files: Vec<PathBuf>,
    /// Class of every given file, instead of the file-name prefix.
    #[arg(long, value_enum)]
    kind: Option<ElementClass>,
    /// Output element definitions.
    #[arg(long, default_value = "elements.json")]
    out: PathBuf,
    /// Also write each girder segment's and pier's characteristic values as DIR/<id>.xlsx (reference layout).
    #[arg(long, value_name = "DIR")]
    xlsx: Option<PathBuf>,
    /// Also write all characteristic values as one CSV table.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// A synthetic scan's truth.json (`asbuilt synth`): also print the fitted points' error against it
    /// (RMS and max per element class, measured and inferred vertices apart).
    #[arg(long, value_name = "FILE")]
    truth: Option<PathBuf>,
    #[command(flatten)]
    read: ReadFlags,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    let files = inputs(&a)?;
    for (_, f) in &files {
        asbuilt::base::atomic::protect_input(f);
    }
    let mut set = fit::fit_files(&files, &a.read.options(&cfg)?, &cfg.fit, &cfg.project.name, cfg.project.epsg)?;
    set.alignment = asbuilt::ifc::fit_alignment(&set);
    set.write(&a.out)?;
    if let Some(dir) = &a.xlsx {
        for e in &set.elements {
            fit::table::write_xlsx(&dir.join(format!("{}.xlsx", e.id)), e)?;
        }
    }
    if let Some(csv) = &a.csv {
        fit::table::write_csv(csv, &set)?;
    }
    print_summary(&set);
    if let Some(t) = &a.truth {
        print_truth_errors(&set, t)?;
    }
    eprintln!("wrote {} elements to {}", set.elements.len(), a.out.display());
    Ok(())
}

/// The fitted characteristic points against a synthetic truth (what no real survey can measure).
fn print_truth_errors(set: &asbuilt::element::ElementSet, path: &std::path::Path) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
    let bad = |e: serde_json::Error| Error::at_line(path, e.line() as u64, e.to_string());
    // synth writes the truth inside a record of the options and parameters that made it.
    let mut doc: serde_json::Value = serde_json::from_str(&text).map_err(bad)?;
    let doc = doc.get_mut("truth").map(serde_json::Value::take).unwrap_or(doc);
    let truth: fit::truth::ElementTruth = serde_json::from_value(doc)
        .map_err(|e| Error::in_file(path, format!("not an element truth (girder, piers, footings): {e}")))?;
    println!("error against {}:", path.display());
    for e in fit::truth::errors(set, &truth) {
        println!(
            "  {:<10} {:<8} {:>6} values  RMS {:>6.2} mm  max {:>6.2} mm",
            format!("{:?}", e.class).to_lowercase(),
            e.what,
            e.count,
            e.rms_mm,
            e.max_mm
        );
    }
    Ok(())
}

/// The (kind, file) pairs to fit: the folder's recognised files, or the listed files with their kind.
fn inputs(a: &Args) -> Result<Vec<(ElementClass, PathBuf)>> {
    if let Some(dir) = &a.segmented {
        let (known, other) = fit::scan_folder(dir)?;
        for o in &other {
            eprintln!("skipped {}: the name does not start with an element kind", o.display());
        }
        if known.is_empty() {
            return Err(Error::Usage(format!(
                "{}: no girder*, pier*, foundation*/footing* or terrain*/ground* point clouds",
                dir.display()
            )));
        }
        return Ok(known.into_iter().map(|(k, p)| (a.kind.unwrap_or(k), p)).collect());
    }
    if a.files.is_empty() {
        return Err(Error::Usage("give --segmented DIR or element point-cloud files".into()));
    }
    a.files
        .iter()
        .map(|f| {
            a.kind.or_else(|| fit::class_from_path(f)).map(|k| (k, f.clone())).ok_or_else(|| {
                Error::Usage(format!("{}: cannot tell the element kind from the name; use --kind", f.display()))
            })
        })
        .collect()
}

/// One line per element, then its warnings.
fn print_summary(set: &ElementSet) {
    for e in &set.elements {
        let what = match &e.geometry {
            Geometry::GirderSegment(g) => format!("{} sections", g.sections.len()),
            Geometry::Pier(p) => {
                format!("{} sections, {:.2} m high", p.sections.len(), p.top.station - p.bottom.station)
            }
            Geometry::Column(c) => format!(
                "{} circles, r {:.3} m, {:.2} m high",
                c.sections.len(),
                c.sections.iter().map(|x| x.radius).sum::<f64>() / c.sections.len() as f64,
                c.top.station - c.bottom.station
            ),
            Geometry::PadFooting(f) => format!("rectangle, {:.2} m high", f.z_max - f.z_min),
            Geometry::DrumFooting(f) => format!(
                "{} circles, r {:.3} m",
                f.circles.len(),
                f.circles.iter().map(|c| c.radius).sum::<f64>() / f.circles.len() as f64
            ),
            Geometry::Terrain(t) => format!("{} vertices, {} triangles", t.vertices.len(), t.triangles.len()),
        };
        let q = &e.quality;
        println!(
            "{:<22} {what}; rms {:.1} mm, {:.0} % inferred, {} slices dropped",
            e.id,
            q.residual_rms * 1e3,
            q.inferred_share * 100.0,
            q.dropped.len()
        );
        for w in &q.warnings {
            println!("  warning: {w}");
        }
    }
}
