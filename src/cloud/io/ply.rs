//! Stanford PLY (ASCII, binary little and big endian).
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

pub fn read(path: &Path) -> Result<PointCloud> {
    Err(Error::in_file(path, "PLY reading is not built yet"))
}

pub fn write<W: Write>(_w: &mut W, _cloud: &PointCloud) -> std::io::Result<()> {
    Err(std::io::Error::other("PLY writing is not built yet"))
}
