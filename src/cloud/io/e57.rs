//! ASTM E57.
use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use std::path::Path;

pub fn read(path: &Path) -> Result<PointCloud> {
    Err(Error::in_file(path, "E57 reading is not built yet"))
}
