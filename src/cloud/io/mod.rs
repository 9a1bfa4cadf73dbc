//! Reading and writing point clouds.
//!
//! The format is chosen by the file extension, or forced with [`ReadOptions::format`] (`--format` on the
//! command line). Every reader returns a [`PointCloud`]; every writer goes through [`atomic`](crate::base::atomic), so a
//! failed write never leaves a partial file and an input is never overwritten.

pub(crate) mod ascii;
pub(crate) mod e57;
pub(crate) mod las;
pub(crate) mod las_extra;
pub(crate) mod ply;
pub(crate) mod pts;

use super::PointCloud;
use crate::base::atomic;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// ASCII columns (XYZ, TXT, CSV, ASC): space, tab, comma or semicolon separated.
    Xyz,
    /// Leica PTS: a point-count line, then `x y z intensity [r g b]`.
    Pts,
    /// Leica PTX: per scan a header with the scanner pose, then a grid of points in the scanner frame.
    Ptx,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// ASPRS LAS 1.2–1.4.
    Las,
    /// LAZ (compressed LAS).
    Laz,
    /// ASTM E57.
    E57,
}

impl Format {
    /// The format a file extension stands for.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        Ok(match ext.as_deref() {
            Some("xyz" | "txt" | "csv" | "asc") => Format::Xyz,
            Some("pts") => Format::Pts,
            Some("ptx") => Format::Ptx,
            Some("ply") => Format::Ply,
            Some("las") => Format::Las,
            Some("laz") => Format::Laz,
            Some("e57") => Format::E57,
            _ => {
                return Err(Error::in_file(
                    path,
                    "unknown point-cloud extension (expected .xyz .txt .csv .asc .pts .ptx .ply .las .laz .e57); \
                     use --format to say what it is",
                ));
            }
        })
    }

    /// The format's lower-case name, as `--format` and `input.format` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Format::Xyz => "xyz",
            Format::Pts => "pts",
            Format::Ptx => "ptx",
            Format::Ply => "ply",
            Format::Las => "las",
            Format::Laz => "laz",
            Format::E57 => "e57",
        }
    }
}

/// Options for reading.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Forces a format instead of guessing it from the extension.
    pub format: Option<Format>,
    /// Column meaning for ASCII files; `None` reads it from a header line, else `x y z` then scalars.
    pub columns: Option<ascii::Columns>,
}

/// Options for writing.
#[derive(Debug, Clone)]
pub struct WriteOptions {
    /// Forces a format instead of guessing it from the extension.
    pub format: Option<Format>,
    /// Decimals of ASCII coordinates (0–5; the cloud holds 10 µm steps, so more would be noise).
    pub decimals: u8,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions { format: None, decimals: 4 }
    }
}

/// Reads a point cloud from any supported format.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<PointCloud> {
    // A folder named like a cloud (`girder.ply/`) is a mistake to report, not a file to skip or map.
    if path.is_dir() {
        return Err(Error::in_file(path, "is a folder, not a point-cloud file"));
    }
    let format = match opts.format {
        Some(f) => f,
        None => Format::from_path(path)?,
    };
    match format {
        Format::Xyz => ascii::read(path, opts.columns.as_ref()),
        Format::Pts => pts::read_pts(path),
        Format::Ptx => pts::read_ptx(path),
        Format::Ply => ply::read(path),
        Format::Las | Format::Laz => las::read(path),
        Format::E57 => e57::read(path),
    }
}

/// Writes a point cloud; the file appears only when complete. Refuses to replace `inputs`.
pub fn write(path: &Path, cloud: &PointCloud, opts: &WriteOptions) -> Result<()> {
    let format = match opts.format {
        Some(f) => f,
        None => Format::from_path(path)?,
    };
    match format {
        Format::Xyz => atomic::write_with(path, |w| ascii::write(w, cloud, opts.decimals).map_err(atomic::werr(path))),
        Format::Ply => atomic::write_with(path, |w| ply::write(w, cloud).map_err(atomic::werr(path))),
        Format::Las => las::write(path, cloud, false),
        Format::Laz => las::write(path, cloud, true),
        Format::Pts | Format::Ptx | Format::E57 => {
            Err(Error::Usage(format!("writing {} is not supported; write .ply, .las, .laz or .xyz", format.name())))
        }
    }
}

/// Refuses a claimed element count that the file cannot hold, before anything of that size is allocated.
///
/// `bytes_each` is the smallest size one element can take in the file (a text line needs at least
/// 6 bytes for `x y z`, a binary record its record length).
pub fn check_claimed_count(path: &Path, what: &str, claimed: u64, bytes_available: u64, bytes_each: u64) -> Result<()> {
    let possible = bytes_available / bytes_each.max(1);
    if claimed > possible {
        return Err(Error::in_header(
            path,
            format!(
                "header claims {claimed} {what} but the file holds at most {possible} ({bytes_available} bytes left, \
                 at least {bytes_each} bytes each): truncated or corrupt"
            ),
        ));
    }
    Ok(())
}

/// The file name alone, for progress-bar labels.
pub(crate) fn file_label(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

/// Runs `body` over the bytes of `path` (memory-mapped; `&[]` for an empty file, which cannot be mapped).
///
/// Not pre-faulted: `MAP_POPULATE` maps every page in the calling thread before any work starts, while
/// demand faults (16 pages at a time with the kernel's fault-around) spread over the parsing threads —
/// measured 5–10 % faster on a 340 MB file.
#[allow(unsafe_code)] // memmap2's map is unsafe: see the SAFETY comment
pub(crate) fn with_bytes<T>(path: &Path, body: impl FnOnce(&[u8]) -> Result<T>) -> Result<T> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "open", e))?;
    let len = file.metadata().map_err(|e| Error::io(path, "stat", e))?.len();
    if len == 0 {
        return body(&[]);
    }
    // SAFETY: the map is read-only and dropped before returning; a file truncated by another process
    // while we read it is the one case memory maps cannot guard against, as for every mmap reader.
    let map = unsafe { memmap2::MmapOptions::new().map(&file) }.map_err(|e| Error::io(path, "map", e))?;
    body(&map)
}

/// Writes `n` records encoded by `encode(range, out)` in parallel: blocks of 65 536 records, a bounded
/// number of blocks in memory at a time, written in order — so the output is the same bytes as a serial
/// encoding, at the speed of all cores, without holding the whole file in memory.
pub(crate) fn write_blocks<W, F>(w: &mut W, n: usize, bytes_per_record: usize, encode: F) -> std::io::Result<()>
where
    W: std::io::Write,
    F: Fn(std::ops::Range<usize>, &mut Vec<u8>) + Sync,
{
    use rayon::prelude::*;
    const BLOCK: usize = 1 << 16;
    let blocks: Vec<usize> = (0..n).step_by(BLOCK).collect();
    for group in blocks.chunks(rayon::current_num_threads() * 4) {
        let encoded: Vec<Vec<u8>> = group
            .par_iter()
            .map(|&start| {
                let end = (start + BLOCK).min(n);
                let mut out = Vec::with_capacity((end - start) * bytes_per_record);
                encode(start..end, &mut out);
                out
            })
            .collect();
        for block in encoded {
            w.write_all(&block)?;
        }
    }
    Ok(())
}
