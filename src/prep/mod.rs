//! Preparation of station scans: registration of stations into one frame and cleaning.
//!
//! - [`register()`] / [`align`]: multi-station point-to-plane ICP (robust Tukey kernel, voxel pyramid,
//!   overlap-aware correspondences, joint global refinement) from initial poses ([`register`](mod@register) module docs).
//! - [`clean()`]: statistical, radius and small-cluster outlier removal, then voxel downsampling; each step
//!   reports what it removed and every kept point keeps all its attributes.
//!
//! Both are plain functions over [`PointCloud`](crate::PointCloud)s, for `asbuilt register`,
//! `asbuilt clean` and the chained `asbuilt run`:
//! ```no_run
//! # fn demo(stations: Vec<asbuilt::PointCloud>, poses: Vec<asbuilt::prep::Pose>) -> asbuilt::Result<()> {
//! use asbuilt::prep;
//! let reg = prep::register(stations, poses, &prep::RegisterOptions::default())?;
//! let cleaned = prep::clean(&reg.cloud, &prep::CleanOptions::default())?;
//! println!("{} points kept, {} removed", cleaned.cloud.len(), cleaned.report.removed());
//! # Ok(()) }
//! ```

pub mod clean;
pub(crate) mod icp;
pub mod knn;
pub(crate) mod normals;
pub mod register;
mod sieve;
pub mod targets;
pub mod voxel;

pub use crate::base::pose::Pose;
pub use clean::{CleanOptions, CleanReport, Cleaned, clean};
pub use register::{Alignment, RegisterOptions, Registered, StationReport, align, register};

/// The identity pose: station files already in the world frame.
pub fn identity() -> Pose {
    Pose { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], translation: [0.0; 3] }
}
