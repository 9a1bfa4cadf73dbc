//! `asbuilt run`: the stages chained, from element clouds to model files.

use super::{Context, ReadFlags};
use asbuilt::pipeline::{self, RunReport};
use asbuilt::Result;
use std::path::PathBuf;

/// Fit → model → export in one go: element clouds in, elements.json, characteristic values and the model
/// files (formats from `output.formats` of the configuration: bridge.ifc, bridge.glb, …) out.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt run --segmented scans/segmented --out out\n  \
    asbuilt run --segmented synth/segmented --out out --set 'output.formats=[\"ifc4\",\"glb\",\"usd\",\"xlsx\"]'\n\n\
    The element kind of each file comes from its name (girder*, pier*, foundation*/footing*, terrain*/ground*),\n\
    as `asbuilt synth` writes them and as a hand segmentation is usually named. Starting from raw station\n\
    scans (registration, cleaning, segmentation) is not built yet.")]
pub struct Args {
    /// Folder of element point clouds.
    #[arg(long, value_name = "DIR")]
    segmented: PathBuf,
    /// Output folder (default: output.dir of the configuration).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    read: ReadFlags,
    /// Print the run report as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let loaded = ctx.config()?;
    let cfg = &loaded.config;
    let out = a.out.clone().unwrap_or_else(|| loaded.resolve(&cfg.output.dir));
    let (report, _, _, _) = pipeline::run_segmented(cfg, &a.read.options(cfg)?, &a.segmented, &out)?;
    pipeline::write_report(&report, &out)?;
    if a.json {
        return super::print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// The human summary of a run: stages with times, warnings, files.
pub fn print_report(r: &RunReport) {
    for s in &r.stages {
        println!("{:<8} {:>7.2} s  {}", s.name, s.seconds, s.summary);
    }
    for w in &r.warnings {
        println!("warning: {w}");
    }
    for s in &r.skipped_formats {
        println!("not written: {s}");
    }
    println!("wrote {} files, listed in run.json", r.files.len() + 1);
}
