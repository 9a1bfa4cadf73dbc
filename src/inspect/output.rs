//! The files of `asbuilt inspect`: report.json, statistics.csv (its tables), report.html, and the scan
//! coloured by deviation. Each goes through [`atomic`], so within a command's transaction they appear
//! together or not at all.
//!
//! - deviation.ply: every scan point with `scalar_deviation` (signed, metres like the coordinates, NaN
//!   where not compared — CloudCompare's "invalid" value) and the colour of the report's palette.
//! - deviation.las: the same points, colour and labels, the deviation as the LAS 1.4 extra bytes field
//!   `deviation` (f32, metres, NaN where not compared): the LAS writer drops CloudCompare's PLY prefix
//!   `scalar_`, so CloudCompare shows the same scalar field name for both files.

use super::html;
use super::{Inspection, Reference, tolerance};
use crate::base::atomic;
use crate::cloud::PointCloud;
use crate::cloud::io::{self, WriteOptions};
use crate::error::{Error, Result};
use crate::formats::gltf::PointLayer;
use std::path::{Path, PathBuf};

/// Name of the per-point deviation property of deviation.ply.
pub const DEVIATION_SCALAR: &str = "scalar_deviation";

/// The scan with the deviation as a scalar field and colour-mapped RGB (16 bit, as the cloud stores it).
pub fn deviation_cloud(reference: &Reference, cloud: &PointCloud, ins: &Inspection) -> PointCloud {
    let colour = point_colours(reference, ins);
    let rgb = (0..cloud.len()).map(|i| colour(i).map(|v| v as u16 * 257)).collect();
    let d = &ins.deviations;
    let mut out = cloud.clone();
    out.set_rgb(rgb);
    out.set_scalar(DEVIATION_SCALAR, d.distance.iter().map(|&v| v as f32).collect());
    out
}

/// The report palette's colour of point `i`: its deviation in units of its element's tolerance, grey where
/// not compared.
fn point_colours<'a>(reference: &Reference, ins: &'a Inspection) -> impl Fn(usize) -> [u8; 3] + 'a {
    let tol: Vec<f64> =
        reference.elements.iter().map(|e| tolerance(&ins.report.parameters.tolerances, e.class)).collect();
    let d = &ins.deviations;
    move |i| if d.compared(i) { html::colour(d.distance[i] / tol[d.element[i] as usize]) } else { html::GREY }
}

/// The glTF deviation layer: at most `limit` of the compared points, evenly spaced in scan order (the
/// same every run), in the reference's local frame with the report palette's colours; the colour scale
/// (stops in mm per class, tolerances, units) goes into the layer's extras. `None` when `limit` is 0 or
/// no point was compared.
pub fn gltf_layer(reference: &Reference, cloud: &PointCloud, ins: &Inspection, limit: usize) -> Option<PointLayer> {
    let d = &ins.deviations;
    let compared: Vec<usize> = (0..cloud.len()).filter(|&i| d.compared(i)).collect();
    if limit == 0 || compared.is_empty() {
        return None;
    }
    let n = limit.min(compared.len());
    let chosen: Vec<usize> =
        (0..n).map(|k| compared[(k as u128 * compared.len() as u128 / n as u128) as usize]).collect();
    let colour = point_colours(reference, ins);
    let tolerances = &ins.report.parameters.tolerances;
    let mut classes: Vec<_> = reference.elements.iter().map(|e| e.class).collect();
    classes.sort();
    classes.dedup();
    let per_class: serde_json::Map<String, serde_json::Value> = classes
        .iter()
        .map(|&c| {
            let tol_mm = tolerance(tolerances, c) * 1e3;
            let stops: Vec<f64> = html::COLOUR_STOPS.iter().map(|s| s.0 * tol_mm).collect();
            (format!("{c:?}").to_lowercase(), serde_json::json!({ "tolerance_mm": tol_mm, "stops_mm": stops }))
        })
        .collect();
    let extras = serde_json::json!({
        "deviationLayer": {
            "value": "signed deviation of the scan from the model surface, positive outside / in front",
            "units": "mm",
            "points": n,
            "comparedPoints": compared.len(),
            "scanPoints": cloud.len(),
            "selection": "every (compared / points)-th compared point in scan order",
            "toleranceClass": tolerances.class,
            "colourMap": html::COLOUR_STOPS.iter().map(|(t, rgb)| serde_json::json!({ "tolerances": t, "srgb": rgb })).collect::<Vec<_>>(),
            "beyondEnds": "clamped to the end colours",
            "colourSpace": "stops in sRGB 0-255; COLOR_0 holds them converted to linear as glTF requires",
            "classes": per_class,
        }
    });
    Some(PointLayer {
        name: "Deviation (scan)".into(),
        positions: chosen.iter().map(|&i| reference.local_of(cloud, i)).collect(),
        colours: chosen.iter().map(|&i| colour(i)).collect(),
        extras,
    })
}

/// Writes every output into `dir` (created if missing); returns the paths written. `coloured` is the
/// inspected scan as [`deviation_cloud`] makes it (built once by the caller, who may need it again).
pub fn write_outputs(
    reference: &Reference,
    coloured: &PointCloud,
    ins: &Inspection,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create", e))?;
    let mut written = Vec::new();
    let json = dir.join("report.json");
    let mut text = serde_json::to_string_pretty(&ins.report)
        .map_err(|e| Error::internal(format!("report: JSON serialisation: {e}")))?;
    text.push('\n');
    atomic::write_bytes(&json, text.as_bytes())?;
    written.push(json);
    let csv = dir.join("statistics.csv");
    atomic::write_bytes(&csv, super::csv::statistics(&ins.report).as_bytes())?;
    written.push(csv);
    let tol: Vec<f64> =
        reference.elements.iter().map(|e| tolerance(&ins.report.parameters.tolerances, e.class)).collect();
    let figures = html::figures(reference, coloured, &ins.deviations, ins.structural.as_deref(), &tol, &ins.report);
    let page = dir.join("report.html");
    atomic::write_bytes(&page, html::render(&ins.report, &figures).as_bytes())?;
    written.push(page);
    for name in ["deviation.ply", "deviation.las"] {
        let p = dir.join(name);
        io::write(&p, coloured, &WriteOptions::default())?;
        written.push(p);
    }
    Ok(written)
}
