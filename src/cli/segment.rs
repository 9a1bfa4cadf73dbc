//! `asbuilt segment`: a merged scan → element clouds (girder, piers, foundation, terrain) + labelled cloud.

use super::{Context, ReadFlags};
use asbuilt::segment::{self, truth};
use asbuilt::{Error, Result};
use serde::Serialize;
use std::path::PathBuf;

/// Segment a merged bridge scan into the element clouds `asbuilt fit --segmented` reads, with no hand work.
///
/// Finds the terrain (progressive morphological filter), isolated points and mixed pixels, the girder
/// (the large elevated footprint, cut at its soffit), the piers (clusters half-way up, followed slice by
/// slice, numbered along the girder axis), a cylindrical footing under piers that stand on one, and the
/// clutter (railings and lamp posts above the deck, vegetation and vehicles, noise), which is kept out of
/// the element clouds. Nothing is assumed about the bridge's position, bearing or size; the input's own
/// classification is never used (only compared with, under --truth-labels). Options: [segment] in
/// asbuilt.toml.
#[derive(clap::Args)]
#[command(after_help = "Writes into --out: girder.ply, pier_1.ply … pier_K.ply, foundation.ply, terrain.ply,\n\
    labelled.las (every input point, classification = the codes below) and segment.json (points per class,\n\
    piers, footings, girder axis, warnings).\n\n\
    Classification codes of labelled.las (ASPRS where one fits; the codes of `asbuilt synth`'s truth):\n  \
    2 ground         3/4/5 other objects above ground (vegetation, vehicles) < 0.5 m / 0.5–2 m / > 2 m\n  \
    7 low noise      17 girder (bridge deck)     18 high noise (isolated points, stray returns)\n  \
    64 railing       65 lamp post / tall deck furniture\n  \
    70 foundation    70+k pier k (numbered along the girder axis, left to right at one station)\n\n\
    Examples:\n  asbuilt segment scan.las --out segmented/\n  asbuilt fit --segmented segmented/ --out elements.json\n  \
    asbuilt synth --preset small --out s && asbuilt segment s/scan.las --out seg --truth-labels")]
pub struct Args {
    /// Merged scan (any supported point-cloud format).
    input: PathBuf,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Treat the input's classification as truth (`asbuilt synth` codes) and print precision and recall
    /// per element class (also written to segment.json).
    #[arg(long)]
    truth_labels: bool,
    #[command(flatten)]
    read: ReadFlags,
}

#[derive(Serialize)]
struct Summary<'a> {
    report: &'a segment::SegmentReport,
    truth: Option<&'a [truth::ClassScore]>,
    files: Vec<PathBuf>,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    asbuilt::base::atomic::protect_input(&a.input);
    let cloud = asbuilt::cloud::io::read(&a.input, &a.read.options(&cfg)?)?;
    let truth_labels = match (a.truth_labels, cloud.label()) {
        (true, Some(l)) => Some(l.to_vec()),
        (true, None) => return Err(Error::in_file(&a.input, "--truth-labels: the cloud has no classification")),
        _ => None,
    };
    let t = std::time::Instant::now();
    let mut seg = segment::segment(&cloud, &cfg.segment)?;
    let seconds = t.elapsed().as_secs_f64();
    let scores = truth_labels.map(|t| truth::compare(&t, &seg.labels));
    seg.report.truth = scores.clone();
    let files = segment::write_folder(&cloud, &seg, &a.out)?;
    if a.json {
        return super::print_json(&Summary { report: &seg.report, truth: scores.as_deref(), files });
    }
    let r = &seg.report;
    eprintln!(
        "segmented {} points in {seconds:.2} s: {} piers, {} footings",
        r.points,
        r.piers.len(),
        r.footings.len()
    );
    for (class, n) in &r.classes {
        println!("{class:<14} {n:>10}");
    }
    for p in &r.piers {
        println!(
            "pier_{:<9} {:>10} points, station {:.2} m, offset {:+.2} m{}",
            p.index,
            p.points,
            p.station,
            p.offset,
            p.footing.map_or(String::new(), |f| format!(", on footing {f}"))
        );
    }
    for w in &r.warnings {
        println!("warning: {w}");
    }
    if let Some(s) = &scores {
        print!("{}", truth::table(s));
    }
    eprintln!("wrote {} files to {}", files.len(), a.out.display());
    Ok(())
}
