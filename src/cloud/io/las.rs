//! ASPRS LAS 1.2–1.4 and LAZ.
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use std::path::Path;

pub fn read(path: &Path) -> Result<PointCloud> {
    Err(Error::in_file(path, "LAS reading is not built yet"))
}

pub fn write(path: &Path, _cloud: &PointCloud, _compressed: bool) -> Result<()> {
    Err(Error::in_file(path, "LAS writing is not built yet"))
}
