//! Leica PTS and PTX.
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use std::path::Path;

pub fn read_pts(path: &Path) -> Result<PointCloud> {
    Err(Error::in_file(path, "PTS reading is not built yet"))
}

pub fn read_ptx(path: &Path) -> Result<PointCloud> {
    Err(Error::in_file(path, "PTX reading is not built yet"))
}
