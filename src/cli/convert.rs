//! `asbuilt convert`: one point-cloud format to another.

use super::{Context, ReadFlags};
use asbuilt::Result;
use asbuilt::base::atomic;
use asbuilt::cloud::io::{self, Format, WriteOptions};
use std::path::PathBuf;

/// Convert a point cloud between formats (written all-or-nothing; the input is never overwritten).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  asbuilt convert scan.e57 scan.las\n  asbuilt convert export.txt export.ply --columns \"x y z intensity\""
)]
pub struct Args {
    /// Input point cloud.
    input: PathBuf,
    /// Output file: .ply (binary), .las, .laz or .xyz.
    output: PathBuf,
    #[command(flatten)]
    read: ReadFlags,
    /// Force the output format instead of guessing from the extension.
    #[arg(long, value_enum)]
    to: Option<Format>,
    /// Decimals of ASCII output coordinates (0–5).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(0..=5))]
    decimals: u8,
}

pub fn run(ctx: &Context, a: Args) -> Result<()> {
    let cfg = ctx.config()?.config;
    atomic::protect_input(&a.input);
    let cloud = io::read(&a.input, &a.read.options(&cfg)?)?;
    io::write(&a.output, &cloud, &WriteOptions { format: a.to, decimals: a.decimals })?;
    eprintln!("wrote {} points to {}", cloud.len(), a.output.display());
    Ok(())
}
