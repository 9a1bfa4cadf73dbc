//! `asbuilt inspect`: deviation of the scan from the model, with report and coloured clouds.

use super::{Context, ReadFlags, print_json};
use asbuilt::base::atomic;
use asbuilt::cloud::PointCloud;
use asbuilt::cloud::io;
use asbuilt::element::ElementSet;
use asbuilt::ifc;
use asbuilt::inspect::{self, InspectOptions, Reference, Slab};
use asbuilt::model;
use asbuilt::{Error, Result};
use std::path::{Path, PathBuf};

/// Compare scans with the model: signed distance of every point to its nearest element, statistics per
/// element, class and bridge against the tolerances, 2D compares (each girder segment at its mid-station
/// and each pier at its mid-height, and those asked for), out-of-tolerance clusters.
///
/// Distances are exact (f64, point to triangle over a BVH, sign from angle-weighted pseudo-normals):
/// positive where the scan lies outside the model surface, negative inside. Points farther than the
/// cut-off from every element are counted as not compared. Where the scan carries segmentation labels
/// (asbuilt / ASPRS codes), structural points and clutter get separate figures, and the railing returns
/// (codes 64, 65) are followed along each deck edge: a stretch without them where the edge below was
/// seen is a missing railing (report.json `railing_gaps`; give `segmented/labelled.las` as the scan).
/// Each pier's faces are followed up to the girder's soffit: a pier whose face returns stop short of it by
/// the pier rule's depth (`findings.pier.min_depth_mm`) stands clear of the soffit, settled (report.json
/// `pier_tops`).
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt inspect --model out/elements.json --scan out/scan.las --out out/inspect\n  \
    asbuilt inspect --model out/bridge.ifc --scan out/scan.las --out out/inspect-ifc\n  \
    asbuilt inspect --model elements.json --scan st1.e57 st2.e57 --out inspect --station 20 --height 160.5\n\n\
    Output: report.json (schema: schemas/asbuilt.report.schema.json), report.html (self-contained),\n\
    deviation.ply (scalar_deviation in m, NaN = not compared, colour), deviation.las (the same as the\n\
    LAS 1.4 extra bytes field `deviation`, and colour). Tolerances come from [tolerances] of the configuration.")]
pub struct Args {
    /// The model: elements.json (asbuilt's element definitions) or an IFC file, asbuilt's own (bridge.ifc)
    /// or one another tool wrote or re-exported (IFC2X3, IFC4, IFC 4.3; any length unit; every physical
    /// element: beams, members, slabs and plates as girder, columns and walls as pier, footings and piles as
    /// foundation, geographic elements as terrain, the rest as "other").
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Scan files (any supported format); several are merged.
    #[arg(long, required = true, num_args = 1.., value_name = "FILE")]
    scan: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    read: ReadFlags,
    /// Points farther than this from every element are not compared, m.
    #[arg(long, default_value_t = 0.5, value_name = "M")]
    cutoff: f64,
    /// 2D compare of the girder cross-section at this station along the first segment's axis, m (repeatable;
    /// every report also shows each segment's mid-station).
    #[arg(long, value_name = "M")]
    station: Vec<f64>,
    /// 2D compare of the piers at this world height H, m (repeatable; every report also shows each pier's
    /// mid-height).
    #[arg(long, value_name = "H")]
    height: Vec<f64>,
    /// Half thickness of the 2D compare slabs, m.
    #[arg(long, default_value_t = Slab::HALF_WIDTH, value_name = "M")]
    slab: f64,
    /// Ignore the scan's labels (no structural / clutter split).
    #[arg(long)]
    no_labels: bool,
    /// Print the whole-bridge figures as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Reads and merges the scans, naming the file whose points do not fit the first one's frame.
fn read_scans(files: &[PathBuf], opts: &io::ReadOptions) -> Result<PointCloud> {
    let mut merged: Option<PointCloud> = None;
    for f in files {
        atomic::protect_input(f);
        let c = io::read(f, opts)?;
        match merged.as_mut() {
            None => merged = Some(c),
            Some(m) => m.append(&c).map_err(|i| {
                Error::at_record(f, "point", i as u64, "lies beyond the ±21 km reach of the first scan's frame")
            })?,
        }
    }
    merged.ok_or_else(|| Error::Usage("inspect: no scan given".into()))
}

/// The model to compare with, and its element definitions when it was given as elements.json (an IFC file
/// holds only the surfaces).
fn reference(path: &Path, cfg: &asbuilt::config::Config) -> Result<(Option<ElementSet>, Reference)> {
    atomic::protect_input(path);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ifc")) {
        let loaded = ifc::read::read(path)?;
        for w in &loaded.warnings {
            eprintln!("warning: {}: {w}", path.display());
        }
        return Ok((None, loaded.reference));
    }
    let set = ElementSet::read(path)?;
    let m = model::build(&set, &model::ModelOptions::from_config(cfg)).map_err(|e| e.at(path))?;
    Ok((Some(set), Reference::from_model(&m)))
}

fn name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(a.cutoff) || !positive(a.slab) {
        return Err(Error::Usage(format!(
            "inspect: --cutoff ({}) and --slab ({}) must be positive lengths in metres",
            a.cutoff, a.slab
        )));
    }
    let cfg = ctx.config()?.config;
    let (set, reference) = reference(&a.model, &cfg)?;
    let cloud = read_scans(&a.scan, &a.read.options(&cfg)?)?;
    let mut slabs = Vec::new();
    for &s in &a.station {
        let set = set.as_ref().ok_or_else(|| {
            Error::Usage(format!(
                "inspect: --station needs the girder axis of the element definitions; give elements.json instead of {}",
                a.model.display()
            ))
        })?;
        slabs.push(Slab::girder_station(set, s, a.slab).ok_or_else(|| {
            Error::Usage(format!("inspect: --station {s}: the model has no girder sections to station along"))
        })?);
    }
    slabs.extend(a.height.iter().map(|&h| Slab::pier_height(h, a.slab)));
    slabs.extend(Slab::defaults(set.as_ref(), &reference, a.slab));
    cfg.findings.check().map_err(Error::Usage)?;
    let opts = InspectOptions {
        cutoff: a.cutoff,
        tolerances: cfg.tolerances.clone(),
        findings: cfg.findings.clone(),
        use_labels: !a.no_labels,
        slabs,
        ..InspectOptions::default()
    };
    let scans: Vec<String> = a.scan.iter().map(|p| name(p)).collect();
    let ins = inspect::inspect(&reference, &cloud, &opts, &name(&a.model), &scans);
    let coloured = inspect::output::deviation_cloud(&reference, &cloud, &ins);
    let files = inspect::output::write_outputs(&reference, &coloured, &ins, &a.out)?;
    let r = &ins.report;
    if a.json {
        return print_json(&serde_json::json!({ "counts": r.counts, "bridge": r.bridge_stats, "files": files }));
    }
    println!(
        "{} of {} points compared ({} farther than {} m from the model)",
        r.counts.compared, r.counts.total, r.counts.not_compared, a.cutoff
    );
    let line = |what: &str, s: &Option<inspect::stats::Stats>| {
        if let Some(s) = s {
            println!(
                "  {what:<22} avg {:+7.2}  rms {:6.2}  std {:6.2}  min {:+8.1}  max {:+8.1} mm  in tol {:5.1} %",
                s.avg_mm, s.rms_mm, s.std_dev_mm, s.min_mm, s.max_mm, s.in_tol_pct
            );
        }
    };
    line("whole bridge", &r.bridge_stats.all);
    line("  structural", &r.bridge_stats.structural);
    line("  clutter", &r.bridge_stats.clutter);
    for c in &r.classes {
        line(
            &format!("{:?} (±{} mm)", c.class, c.tolerance_mm).to_lowercase(),
            &c.stats.structural.clone().or(c.stats.all.clone()),
        );
    }
    println!(
        "{} findings ({} raw out-of-tolerance clusters); report in {}",
        r.findings.len(),
        r.clusters.len(),
        a.out.join("report.html").display()
    );
    for f in &r.findings {
        println!(
            "  {}. {} {}: {} {:.2} m², depth {:+.1} mm (mean {:+.1}, max {:+.1}), tolerance ±{:.0} mm, confidence {}",
            f.rank,
            f.element,
            f.region,
            f.direction,
            f.area_m2,
            f.depth_mm,
            f.mean_mm,
            f.max_mm,
            f.tolerance_mm,
            f.confidence
        );
    }
    for l in &r.residue {
        println!("  residue: {}", l.summary);
    }
    for p in asbuilt::inspect::bcf::clear_piers(r) {
        println!("  {} stands {:.0} mm clear of the soffit (settled?)", p.name, p.gap_mm.unwrap_or(0.0));
    }
    for g in &r.railing_gaps {
        println!("  missing railing: {} ({:.1} m)", g.region, g.length_m);
    }
    Ok(())
}
