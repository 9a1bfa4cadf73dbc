//! `asbuilt schema`: the JSON schemas of asbuilt's files.

use asbuilt::base::atomic;
use asbuilt::{Error, Result};
use std::path::PathBuf;

/// Print (or write) the JSON schema of a file asbuilt reads.
#[derive(clap::Args)]
pub struct Args {
    /// Which schema.
    #[arg(value_enum)]
    which: Which,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum Which {
    /// asbuilt.toml (the project configuration).
    Config,
    /// elements.json (fitted element definitions, the input of modelling and export).
    Elements,
    /// report.json of `asbuilt inspect` (deviation statistics).
    Report,
}

pub fn run(a: Args) -> Result<()> {
    let value = match a.which {
        Which::Config => asbuilt::config::schema(),
        Which::Elements => asbuilt::element::schema(),
        Which::Report => asbuilt::inspect::report::schema(),
    };
    let mut text = serde_json::to_string_pretty(&value)
        .map_err(|e| Error::internal(format!("schema: JSON serialisation: {e}")))?;
    text.push('\n');
    match a.out {
        Some(p) => atomic::write_bytes(&p, text.as_bytes()),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
