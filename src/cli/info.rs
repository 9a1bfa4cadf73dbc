//! `asbuilt info`: what is in a point-cloud file.

use super::{Context, ReadFlags, print_json};
use asbuilt::Result;
use asbuilt::cloud::io::{self, Format};
use asbuilt::cloud::{AttributeSet, Bounds, stats};
use serde::Serialize;
use std::path::PathBuf;

/// Show format, point count, bounding box (full projected coordinates), attributes and point spacing.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  asbuilt info scan.las\n  asbuilt info --json station_*.e57\n  asbuilt info --columns \"x y z _ label\" export.txt"
)]
pub struct Args {
    /// Point-cloud files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    #[command(flatten)]
    read: ReadFlags,
    /// Machine-readable output: a JSON array with one object per file.
    #[arg(long)]
    json: bool,
    /// Skip the point-spacing estimate (it builds a k-d tree over all points).
    #[arg(long)]
    no_spacing: bool,
}

#[derive(Serialize)]
struct FileInfo {
    file: PathBuf,
    format: &'static str,
    bytes: u64,
    points: usize,
    origin: [f64; 3],
    bounds: Option<Bounds>,
    size: Option<[f64; 3]>,
    attributes: AttributeSet,
    spacing: Option<stats::Spacing>,
}

/// One file of the report: what is in it, or why it could not be read.
#[derive(Serialize)]
#[serde(untagged)]
enum Entry {
    Read(FileInfo),
    Failed { file: PathBuf, error: String },
}

fn describe(f: &PathBuf, opts: &io::ReadOptions, spacing: bool) -> Result<FileInfo> {
    let format = match opts.format {
        Some(x) => x,
        None => Format::from_path(f)?,
    };
    let cloud = io::read(f, opts)?;
    let bounds = cloud.bounds();
    Ok(FileInfo {
        file: f.clone(),
        format: format.name(),
        bytes: std::fs::metadata(f).map(|m| m.len()).unwrap_or(0),
        points: cloud.len(),
        origin: cloud.frame().origin(),
        size: bounds.map(|b| b.size()),
        bounds,
        attributes: cloud.attributes(),
        spacing: if spacing { stats::spacing(&cloud, 20_000) } else { None },
    })
}

/// Every file is reported, those that fail too (as `{"file", "error"}` in JSON, on stderr otherwise): one
/// bad file among fifty must not hide the other 49. The command fails if any file did.
pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    let opts = a.read.options(&cfg)?;
    if let [f] = a.files.as_slice() {
        let info = describe(f, &opts, !a.no_spacing)?;
        if a.json {
            return print_json(&[info]);
        }
        print_human(&info);
        return Ok(());
    }
    let mut entries = Vec::new();
    let mut failed = 0;
    for f in &a.files {
        match describe(f, &opts, !a.no_spacing) {
            Ok(info) => {
                if !a.json {
                    print_human(&info);
                }
                entries.push(Entry::Read(info));
            }
            Err(e) => {
                failed += 1;
                if !a.json {
                    eprintln!("error: {e}");
                }
                entries.push(Entry::Failed { file: f.clone(), error: e.to_string() });
            }
        }
    }
    if a.json {
        print_json(&entries)?;
    }
    match failed {
        0 => Ok(()),
        n => Err(asbuilt::Error::Usage(format!("{n} of {} files could not be read", a.files.len()))),
    }
}

fn print_human(i: &FileInfo) {
    println!("{}", i.file.display());
    println!("  format      {} ({} bytes)", i.format, i.bytes);
    println!("  points      {}", i.points);
    if let Some(b) = i.bounds {
        let s = b.size();
        println!("  min         {:.5}  {:.5}  {:.5}", b.min[0], b.min[1], b.min[2]);
        println!("  max         {:.5}  {:.5}  {:.5}", b.max[0], b.max[1], b.max[2]);
        println!("  size        {:.3} × {:.3} × {:.3} m", s[0], s[1], s[2]);
    }
    let at = &i.attributes;
    let mut names: Vec<String> = Vec::new();
    if at.intensity {
        names.push("intensity".into());
    }
    if at.rgb {
        names.push("rgb".into());
    }
    if at.label {
        names.push("label".into());
    }
    names.extend(at.scalars.iter().cloned());
    println!("  attributes  {}", if names.is_empty() { "none".to_string() } else { names.join(", ") });
    if let Some(s) = i.spacing {
        println!(
            "  spacing     {:.1} mm median, {:.1} mm mean nearest-neighbour (from {} points)",
            s.median * 1e3,
            s.mean * 1e3,
            s.sample
        );
    }
}
