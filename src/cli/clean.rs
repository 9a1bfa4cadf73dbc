//! `asbuilt clean`: outlier filters and voxel downsampling.

use super::{Context, ReadFlags, print_json};
use asbuilt::base::atomic;
use asbuilt::cloud::io::{self, WriteOptions};
use asbuilt::prep::{self, CleanOptions};
use asbuilt::{Error, Result};
use std::path::PathBuf;

/// Remove outliers and optionally thin a cloud; every kept point keeps all its attributes.
///
/// Steps, in this order (defaults from [clean] of the configuration; `off` or 0 switches one off):
/// statistical outlier removal (mean distance to the k nearest neighbours beyond mean + σ·std of all
/// points — scattered returns, mixed pixels), radius outlier removal (fewer than N others within R),
/// small-cluster removal (connected components of points closer than R with fewer than N points —
/// birds, dust, passers-by; Geomagic's "filter noise"; where the scan is sparser than R, far from every
/// station, a point links over twice its own sampling spacing instead), voxel downsampling (the measured point nearest
/// each voxel's centroid, so the output is a subset). Each step reports how many points it removed.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
    asbuilt clean merged.las --out clean.las\n  \
    asbuilt clean scan.ply --out clean.ply --sor 16,2 --radius off --min-cluster 0.05,100 --voxel 0.02 --json\n\n\
    Typical values: --sor 16,3 (16 neighbours; smaller σ removes more), --radius 0.05,4,\n\
    --min-cluster 0.1,50 (link points closer than 10 cm; drop groups under 50 points), --voxel 0.01.")]
pub struct Args {
    /// Input point cloud.
    input: PathBuf,
    /// Cleaned output cloud (.ply .las .laz .xyz).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Statistical outlier removal: K neighbours, σ multiplier (e.g. 16,3), or `off`.
    #[arg(long, value_name = "K,SIGMA")]
    sor: Option<String>,
    /// Radius outlier removal: radius in m, fewest other points within it (e.g. 0.05,4), or `off`.
    #[arg(long, value_name = "R,N")]
    radius: Option<String>,
    /// Small-cluster removal: link radius in m, smallest component kept (e.g. 0.1,50), or `off`.
    #[arg(long = "min-cluster", value_name = "R,N")]
    min_cluster: Option<String>,
    /// Voxel downsampling: voxel size in m, or `off`.
    #[arg(long, value_name = "SIZE")]
    voxel: Option<String>,
    #[command(flatten)]
    read: ReadFlags,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Parses `A,B` (or `off`/`0`) for a flag.
fn pair<A: std::str::FromStr, B: std::str::FromStr>(flag: &str, v: &str) -> Result<Option<(A, B)>> {
    if v == "off" || v == "0" {
        return Ok(None);
    }
    let bad = || Error::Usage(format!("clean: --{flag} expects two numbers like `16,3` or `off`, got `{v}`"));
    let (a, b) = v.split_once(',').ok_or_else(bad)?;
    Ok(Some((a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?)))
}

fn options(a: &Args, cfg: &asbuilt::config::Config) -> Result<CleanOptions> {
    let mut o = CleanOptions::from_config(&cfg.clean);
    if let Some(v) = &a.sor {
        o.sor = pair("sor", v)?;
    }
    if let Some(v) = &a.radius {
        o.radius = pair("radius", v)?;
    }
    if let Some(v) = &a.min_cluster {
        o.min_cluster = pair("min-cluster", v)?;
    }
    if let Some(v) = &a.voxel {
        o.voxel = match v.as_str() {
            "off" | "0" => None,
            s => Some(
                s.parse()
                    .map_err(|_| Error::Usage(format!("clean: --voxel expects a size in m or `off`, got `{s}`")))?,
            ),
        };
    }
    o.validate()?;
    Ok(o)
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    let opts = options(&a, &cfg)?;
    atomic::protect_input(&a.input);
    let cloud = io::read(&a.input, &a.read.options(&cfg)?)?;
    let bar = asbuilt::progress::bar(1, "cleaning", false);
    bar.tick();
    let cleaned = prep::clean(&cloud, &opts)?;
    bar.finish_and_clear();
    io::write(&a.out, &cleaned.cloud, &WriteOptions::default())?;
    let r = &cleaned.report;
    if a.json {
        return print_json(r);
    }
    for s in &r.steps {
        println!("{:<12} {:>10} removed of {:>10}  ({})", s.step, s.removed, s.before, s.parameters);
    }
    println!("{} of {} points kept, written to {}", r.output, r.input, a.out.display());
    Ok(())
}
