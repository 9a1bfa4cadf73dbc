//! ASTM E57, through the `e57` crate.
//!
//! Every point cloud ("scan") of the file is read and merged into one cloud, in file order:
//! - **Coordinates**: Cartesian, or spherical (range, azimuth, elevation) converted to Cartesian by the
//!   crate. A point with no valid coordinate in either form (`cartesianInvalidState` /
//!   `sphericalInvalidState` ≠ 0, i.e. direction-only or invalid) is dropped.
//! - **Pose**: each scan's rotation quaternion and translation are applied here in `f64`, with the
//!   quaternion normalised first (files store it in text with limited digits; an unnormalised quaternion
//!   would scale the scan by |q|², 10⁻⁷ of 100 m is already 10 µm).
//! - **Frame**: the first scan's pose translation (the scanner position) rounded to whole metres, or the
//!   first valid point when that scan has no pose or a zero translation (files whose points are already
//!   in world coordinates).
//! - **Intensity** is normalised to 0–1 by the crate, against the scan's `intensityLimits` or, lacking
//!   them, the range of the intensity field's type. Scanners disagree on raw intensity scales, so 0–1 is
//!   the only scale that compares across files; the LAS writer turns it back into 16-bit counts.
//! - **Colour** is normalised the same way and stored as 16 bit (0–1 × 65535).
//! - A point whose intensity or colour is flagged invalid gets 0; a scan without intensity or colour
//!   gets zeros when another scan has them ([`PointCloud::append`]).
//!
//! Errors name the file and the scan (0-based, in file order).

use crate::cloud::{Frame, PointCloud, REACH_METRES};
use crate::error::{Error, Result};
use e57::{CartesianCoordinate, E57Reader};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::io::{BufReader, Read, Seek};
use std::path::Path;

/// A scan's pose: scanner frame → file frame.
#[derive(Debug, Clone, Copy)]
struct Pose {
    rotation: UnitQuaternion<f64>,
    translation: Vector3<f64>,
}

impl Pose {
    /// The pose of a scan, or an error when its quaternion is not usable.
    fn of(scan: &e57::PointCloud) -> std::result::Result<Pose, String> {
        let Some(t) = &scan.transform else {
            return Ok(Pose { rotation: UnitQuaternion::identity(), translation: Vector3::zeros() });
        };
        let q = Quaternion::new(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z);
        let norm = q.norm();
        if !norm.is_finite() || norm < 1e-9 {
            return Err(format!("pose rotation quaternion ({}, {}, {}, {}) is not a rotation", q.w, q.i, q.j, q.k));
        }
        let translation = Vector3::new(t.translation.x, t.translation.y, t.translation.z);
        if !translation.iter().all(|v| v.is_finite()) {
            return Err("pose translation is not finite".to_string());
        }
        Ok(Pose { rotation: UnitQuaternion::from_quaternion(q), translation })
    }

    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let w = self.rotation * Vector3::new(p[0], p[1], p[2]) + self.translation;
        [w.x, w.y, w.z]
    }
}

fn scan_err(path: &Path, scan: usize, reason: impl Into<String>) -> Error {
    Error::at_record(path, "scan", scan as u64, reason)
}

/// Reads every scan of an E57 file into one cloud.
pub fn read(path: &Path) -> Result<PointCloud> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "open", e))?;
    let mut reader = guarded(|| E57Reader::new(BufReader::with_capacity(1 << 20, file)))
        .map_err(|e| Error::in_file(path, format!("not a readable E57 file: {e}")))?;
    let scans = reader.pointclouds();
    let total: u64 = scans.iter().map(|s| s.records).fold(0, u64::saturating_add);
    let progress = crate::progress::bar(total, format!("reading {}", super::file_label(path)), false);
    let mut frame = scans
        .first()
        .and_then(|s| s.transform.as_ref())
        .map(|t| [t.translation.x, t.translation.y, t.translation.z])
        .filter(|t| t.iter().any(|&v| v != 0.0))
        .and_then(Frame::around);
    let mut merged: Option<PointCloud> = None;
    for (k, scan) in scans.iter().enumerate() {
        // A scan of no records may point at a void binary section that the decoder refuses; libE57Format
        // reads it as the 0 points it declares.
        if scan.records == 0 {
            continue;
        }
        let cloud = read_scan(path, &mut reader, k, scan, &mut frame, &progress)?;
        match merged.as_mut() {
            None => merged = Some(cloud),
            // Same frame, so appending only fails on a logic error; keep it an error nonetheless.
            Some(m) => m.append(&cloud).map_err(|i| scan_err(path, k, format!("point {i} out of reach")))?,
        }
    }
    progress.finish_and_clear();
    Ok(merged.unwrap_or_else(|| PointCloud::empty(frame.unwrap_or_else(|| Frame::around_quanta([0; 3])))))
}

/// Collected columns of one scan.
#[derive(Default)]
struct ScanColumns {
    xyz: Vec<[i32; 3]>,
    intensity: Vec<f32>,
    rgb: Vec<[u16; 3]>,
}

/// Reads scan `k` into `frame` (fixing the frame at the first valid point if it is not set yet).
fn read_scan<R: Read + Seek>(
    path: &Path,
    reader: &mut E57Reader<R>,
    k: usize,
    scan: &e57::PointCloud,
    frame: &mut Option<Frame>,
    progress: &indicatif::ProgressBar,
) -> Result<PointCloud> {
    let pose = Pose::of(scan).map_err(|r| scan_err(path, k, r))?;
    let (has_intensity, has_color) = (scan.has_intensity(), scan.has_color());
    let mut cols = ScanColumns::default();
    let result = guarded(|| {
        let mut points = reader.pointcloud_simple(scan)?;
        points.apply_pose(false);
        points.spherical_to_cartesian(true);
        points.intensity_to_color(false);
        points.normalize_intensity(true);
        points.normalize_color(true);
        let mut read = 0u64;
        for (i, p) in points.enumerate() {
            read += 1;
            if read.is_multiple_of(65536) {
                progress.inc(65536);
            }
            let p = p?;
            let CartesianCoordinate::Valid { x, y, z } = p.cartesian else { continue };
            let w = pose.apply([x, y, z]);
            let f = *frame.get_or_insert_with(|| Frame::around(w).unwrap_or_else(|| Frame::around_quanta([0; 3])));
            let Some(local) = f.local_of_world(w) else {
                return Ok(Some((i, w)));
            };
            cols.xyz.push(local);
            if has_intensity {
                cols.intensity.push(p.intensity.unwrap_or(0.0));
            }
            if has_color {
                let c = p.color.as_ref().map_or([0.0; 3], |c| [c.red, c.green, c.blue]);
                cols.rgb.push(c.map(|v| (v * 65535.0).round().clamp(0.0, 65535.0) as u16));
            }
        }
        progress.inc(read % 65536);
        Ok(None)
    });
    match result {
        Err(e) => return Err(scan_err(path, k, e.to_string())),
        Ok(Some((i, w))) => {
            let o = frame.map_or([0.0; 3], |f| f.origin());
            return Err(scan_err(
                path,
                k,
                format!(
                    "point {i} at ({:.3}, {:.3}, {:.3}) is not finite or lies more than {REACH_METRES:.0} m from the cloud \
                     origin ({}, {}, {})",
                    w[0], w[1], w[2], o[0], o[1], o[2]
                ),
            ));
        }
        Ok(None) => {}
    }
    let f = frame.unwrap_or_else(|| Frame::around_quanta([0; 3]));
    let mut cloud = PointCloud::new(f, cols.xyz);
    if has_intensity {
        cloud.set_intensity(cols.intensity);
    }
    if has_color {
        cloud.set_rgb(cols.rgb);
    }
    Ok(cloud)
}

/// An error of the `e57` crate, or a panic inside it turned into one: bad input must stay an error.
#[derive(Debug)]
enum Failure {
    E57(e57::Error),
    Panic,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::E57(e) => write!(f, "{e}"),
            Failure::Panic => write!(f, "corrupt data (the E57 decoder gave up)"),
        }
    }
}

fn guarded<T>(f: impl FnOnce() -> e57::Result<T>) -> std::result::Result<T, Failure> {
    crate::error::guard_panics(f).map_err(|e| e.map_or(Failure::Panic, Failure::E57))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_are_normalised_before_use() {
        let mut scan = e57::PointCloud::default();
        // A quaternion for 90° about z, scaled by 2: must still rotate without scaling.
        let s = std::f64::consts::FRAC_1_SQRT_2 * 2.0;
        scan.transform = Some(e57::Transform {
            rotation: e57::Quaternion { w: s, x: 0.0, y: 0.0, z: s },
            translation: e57::Translation { x: 10.0, y: 20.0, z: 30.0 },
        });
        let w = Pose::of(&scan).unwrap().apply([1.0, 0.0, 0.0]);
        assert!((w[0] - 10.0).abs() < 1e-12 && (w[1] - 21.0).abs() < 1e-12 && (w[2] - 30.0).abs() < 1e-12, "{w:?}");
        scan.transform.as_mut().unwrap().rotation = e57::Quaternion { w: 0.0, x: 0.0, y: 0.0, z: 0.0 };
        assert_eq!(Pose::of(&scan).unwrap_err(), "pose rotation quaternion (0, 0, 0, 0) is not a rotation");
    }
}
