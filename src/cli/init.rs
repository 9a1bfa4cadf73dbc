//! `asbuilt init`: a commented project configuration to start from.

use asbuilt::base::atomic;
use asbuilt::config::TEMPLATE;
use asbuilt::{Error, Result};
use std::path::PathBuf;

/// Write a commented asbuilt.toml with every option at its default.
#[derive(clap::Args)]
pub struct Args {
    /// Where to write it.
    #[arg(default_value = "asbuilt.toml")]
    path: PathBuf,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<()> {
    if a.path.exists() && !a.force {
        return Err(Error::Usage(format!("{} exists; use --force to replace it", a.path.display())));
    }
    atomic::write_bytes(&a.path, TEMPLATE.as_bytes())?;
    eprintln!("wrote {}", a.path.display());
    Ok(())
}
