//! The files of `asbuilt inspect`: report.json, report.html, and the scan coloured by deviation.
//!
//! - deviation.ply: every scan point with `scalar_deviation` (signed, metres like the coordinates, NaN
//!   where not compared — CloudCompare's "invalid" value) and the colour of the report's palette.
//! - deviation.las: the same points, colour and labels, the deviation as the LAS 1.4 extra bytes field
//!   `deviation` (f32, metres, NaN where not compared): the LAS writer drops CloudCompare's PLY prefix
//!   `scalar_`, so CloudCompare shows the same scalar field name for both files.

use super::html;
use super::{Inspection, Reference, tolerance};
use crate::cloud::PointCloud;
use crate::cloud::io::{self, WriteOptions, atomic};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Name of the per-point deviation property of deviation.ply.
pub const DEVIATION_SCALAR: &str = "scalar_deviation";

/// The scan with the deviation as a scalar field and colour-mapped RGB (16 bit, as the cloud stores it).
pub fn deviation_cloud(reference: &Reference, cloud: &PointCloud, ins: &Inspection) -> PointCloud {
    let d = &ins.deviations;
    let tol: Vec<f64> = reference.elements.iter().map(|e| tolerance(&ins.report.parameters.tolerances, e.class)).collect();
    let rgb = (0..cloud.len())
        .map(|i| {
            let c = if d.compared(i) { html::colour(d.distance[i] / tol[d.element[i] as usize]) } else { html::GREY };
            c.map(|v| v as u16 * 257)
        })
        .collect();
    let mut out = cloud.clone();
    out.set_rgb(rgb);
    out.set_scalar(DEVIATION_SCALAR, d.distance.iter().map(|&v| v as f32).collect());
    out
}

/// Writes every output into `dir` (created if missing); returns the paths written.
pub fn write_outputs(reference: &Reference, cloud: &PointCloud, ins: &Inspection, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create", e))?;
    let mut written = Vec::new();
    let json = dir.join("report.json");
    let mut text = serde_json::to_string_pretty(&ins.report).map_err(|e| Error::Usage(format!("report: {e}")))?;
    text.push('\n');
    atomic::write_bytes(&json, text.as_bytes())?;
    written.push(json);
    let tol: Vec<f64> = reference.elements.iter().map(|e| tolerance(&ins.report.parameters.tolerances, e.class)).collect();
    let views = html::views(reference, cloud, &ins.deviations, ins.structural.as_deref(), &tol);
    let page = dir.join("report.html");
    atomic::write_bytes(&page, html::render(&ins.report, &views).as_bytes())?;
    written.push(page);
    let coloured = deviation_cloud(reference, cloud, ins);
    for name in ["deviation.ply", "deviation.las"] {
        let p = dir.join(name);
        io::write(&p, &coloured, &WriteOptions::default())?;
        written.push(p);
    }
    Ok(written)
}
