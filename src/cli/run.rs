//! `asbuilt run`: the stages chained, from element clouds to model files.

use super::{Context, ReadFlags};
use asbuilt::Result;
use asbuilt::pipeline::{self, RunReport};
use std::path::PathBuf;

/// The whole job in one go: station scans (--input) or element clouds (--segmented) in; elements.json,
/// characteristic values, the model files (formats from `output.formats`: bridge.ifc, bridge.glb, …), the
/// deviation report and run.json out.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt run --segmented scans/segmented --out out\n  \
    asbuilt run --segmented synth/segmented --out out --set 'output.formats=[\"ifc4\",\"glb\",\"usd\",\"xlsx\"]'\n\n\
    The element kind of each file comes from its name (girder*, pier*, foundation*/footing*, terrain*/ground*),\n\
    as `asbuilt synth` writes them and as a hand segmentation is usually named.\n\n\
    With --input the scans go through register (when there are several stations) → clean → segment\n\
    (into DIR/segmented/) first:\n  \
    asbuilt run --input st1.e57 st2.e57 st3.e57 --out out\n  \
    asbuilt run --input sm/stations/station_*.ply --poses sm/stations.json --out out\n  \
    asbuilt run --input merged.las --out out\n\n\
    run.json lists per stage what it did (points, elements, RMS …), the files written and every warning;\n\
    --timings adds the stages' wall times.")]
pub struct Args {
    /// Folder of element point clouds.
    #[arg(long, value_name = "DIR", required_unless_present = "input", conflicts_with = "input")]
    segmented: Option<PathBuf>,
    /// Station scans (one file per station) or one merged scan: registered, cleaned and segmented first.
    #[arg(long, value_name = "SCAN", num_args = 1..)]
    input: Vec<PathBuf>,
    /// Initial station poses for --input (file coordinates → world): a synth stations.json or a JSON list
    /// of {"rotation", "translation"}; without it every station starts where its file puts it.
    #[arg(long, value_name = "JSON", requires = "input")]
    poses: Option<PathBuf>,
    /// Output folder (default: output.dir of the configuration).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    read: ReadFlags,
    /// EPSG code of the scans' projected coordinates, written as the IFC georeference (overrides
    /// project.epsg; 0 = none known: no IfcMapConversion, with a warning).
    #[arg(long, value_name = "N")]
    epsg: Option<u32>,
    /// Print the run report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Record every stage's wall time (s) and their total in run.json (and --json). Off by default, so
    /// that the same input gives a byte-identical run.json; the console shows the times either way.
    #[arg(long)]
    timings: bool,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let loaded = ctx.config()?;
    let mut cfg = loaded.config.clone();
    if let Some(epsg) = a.epsg {
        cfg.project.epsg = epsg;
    }
    if cfg.project.epsg == 0 {
        eprintln!("{}", asbuilt::ifc::no_crs_warning());
    }
    let cfg = &cfg;
    let out = a.out.clone().unwrap_or_else(|| loaded.resolve(&cfg.output.dir));
    if a.poses.is_some() && a.input.is_empty() {
        return Err(asbuilt::Error::Usage("--poses gives the initial poses of --input station scans".into()));
    }
    let read = a.read.options(cfg)?;
    let (mut report, _, _, _) = match &a.segmented {
        Some(dir) => pipeline::run_segmented(cfg, &read, dir, &out)?,
        None => {
            let poses = a.poses.as_deref().map(|p| super::register::read_poses(p, a.input.len())).transpose()?;
            pipeline::run_stations(cfg, &read, &a.input, poses, &out)?
        }
    };
    if a.timings {
        report = report.with_timings();
    }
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
    println!("wrote {} files, listed in run.json", r.files.len() + 1);
}
