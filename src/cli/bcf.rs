//! `asbuilt bcf`: the findings of an inspection as a BCF 3.0 or 2.1 archive.

use super::Context;
use asbuilt::base::atomic;
use asbuilt::cloud::io;
use asbuilt::ifc::time_stamp;
use asbuilt::inspect::bcf::{self, ModelRef, Version};
use asbuilt::inspect::report::InspectReport;
use asbuilt::{Error, Result};
use std::path::PathBuf;

/// Write the findings of `asbuilt inspect` as BCF topics on the IFC model, one topic per finding, most
/// severe first: title, description (region, area, depth, mean and largest deviation, tolerance,
/// confidence: the numbers of report.json), the element's GlobalId, a viewpoint looking at the finding
/// and a snapshot of its scan points in deviation colours. Specks and residue are never topics.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt bcf --report out/inspect/report.json --model out/bridge.ifc --out out/findings.bcf\n  \
    asbuilt bcf --report out/inspect/report.json --model out/bridge.ifc --out findings21.bcf --version 2.1\n\n\
    The archive is the same byte for byte for the same input: GUIDs derive from the bridge and the findings,\n\
    dates are the fixed header time (1970-01-01T00:00:00Z unless --stamp-time or SOURCE_DATE_EPOCH).")]
pub struct Args {
    /// report.json of `asbuilt inspect` (or of `asbuilt run`, in out/inspect/).
    #[arg(long, value_name = "FILE")]
    report: PathBuf,
    /// The IFC model the findings refer to (written by asbuilt from the same elements; IFC4 or IFC4X3).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// The BCF archive to write (.bcf or .bcfzip).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// BCF version.
    #[arg(long, value_name = "VERSION", default_value = "3.0")]
    version: Version,
    /// Deviation cloud for the snapshots (default: deviation.ply next to the report, when there).
    #[arg(long, value_name = "FILE")]
    deviations: Option<PathBuf>,
    /// Date the topics now (by default the fixed header time, so the archive is reproducible).
    #[arg(long)]
    stamp_time: bool,
}

pub fn run(_ctx: &Context, a: Args) -> Result<()> {
    for p in [&a.report, &a.model] {
        atomic::protect_input(p);
    }
    atomic::check_not_input(&a.out)?;
    let text = std::fs::read_to_string(&a.report).map_err(|e| Error::io(&a.report, "read", e))?;
    let report: InspectReport =
        serde_json::from_str(&text).map_err(|e| Error::in_file(&a.report, format!("not an inspection report: {e}")))?;
    let guids: Vec<String> =
        bcf::topic_elements(&report).iter().map(|e| asbuilt::ifc::guid::derive(&report.bridge, e)).collect();
    let model = ModelRef::from_ifc(&a.model, &report.bridge, &guids)?;
    let cloud_path =
        a.deviations.clone().or_else(|| a.report.parent().map(|d| d.join("deviation.ply")).filter(|p| p.is_file()));
    let points = match &cloud_path {
        Some(p) => bcf::finding_points(&io::read(p, &io::ReadOptions::default())?, &report.findings),
        None => vec![Vec::new(); report.findings.len()],
    };
    let topics = bcf::write(&a.out, a.version, &report, &model, &time_stamp(a.stamp_time), |k| {
        points.get(k).cloned().unwrap_or_default()
    })?;
    eprintln!("wrote {}: BCF {} with {} topics on {}", a.out.display(), a.version.id(), topics.len(), model.file_name);
    Ok(())
}
