//! Voxel grids: points grouped by the cube of side `size` they fall in.
//!
//! Grouping sorts packed cell keys (21 bits per axis, counted from the cloud's minimum corner) instead of
//! hashing: a parallel sort of 10 M (key, index) pairs is faster than a hash map of that size, and the
//! groups come out in key order, so every result is deterministic whatever the thread count.
//!
//! Two products:
//! - [`representatives`]: per occupied voxel the *measured point nearest the voxel's centroid* — the
//!   downsampling of `asbuilt clean --voxel`. A subset, so every attribute (label, intensity, colour,
//!   scalars) stays that of a real return, coordinates stay exact, and no label is averaged across an
//!   edge; the centroid would smear corners and need a vote for categorical attributes.
//! - [`centroids`]: per voxel the mean point — the registration pyramid, where averaging is wanted
//!   (it divides range noise by √n, and only geometry matters there).

use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use rayon::prelude::*;

const BITS: u32 = 21;
const CELLS: u64 = 1 << BITS;

#[inline]
fn pack(c: [u64; 3]) -> u64 {
    (c[0] << (2 * BITS)) | (c[1] << BITS) | c[2]
}

/// Sorted (key, index) pairs and the start of each run of equal keys (with a final sentinel).
fn runs(mut keyed: Vec<(u64, u32)>) -> (Vec<(u64, u32)>, Vec<usize>) {
    keyed.par_sort_unstable();
    let mut starts: Vec<usize> = (0..keyed.len()).filter(|&i| i == 0 || keyed[i].0 != keyed[i - 1].0).collect();
    starts.push(keyed.len());
    (keyed, starts)
}

fn too_fine(size: f64, extent: f64) -> Error {
    Error::Usage(format!(
        "voxel size {size} m is too fine for a cloud {extent:.0} m across (at most {CELLS} voxels per axis)"
    ))
}

/// The mean point of every occupied voxel of side `size`, in key order.
pub fn centroids(points: &[[f64; 3]], size: f64) -> Result<Vec<[f64; 3]>> {
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let lo = points.iter().fold([f64::INFINITY; 3], |m, p| [0, 1, 2].map(|k| m[k].min(p[k])));
    let cell = |p: &[f64; 3]| [0, 1, 2].map(|k| ((p[k] - lo[k]) / size).floor() as u64);
    let hi = points.iter().map(|p| cell(p).into_iter().max().unwrap_or(0)).max().unwrap_or(0);
    if hi >= CELLS {
        return Err(too_fine(size, hi as f64 * size));
    }
    let keyed: Vec<(u64, u32)> = points.par_iter().enumerate().map(|(i, p)| (pack(cell(p)), i as u32)).collect();
    let (keyed, starts) = runs(keyed);
    Ok(starts
        .par_windows(2)
        .map(|w| {
            let run = &keyed[w[0]..w[1]];
            let s = run.iter().fold([0.0; 3], |a, &(_, i)| [0, 1, 2].map(|k| a[k] + points[i as usize][k]));
            s.map(|v| v / run.len() as f64)
        })
        .collect())
}

/// Per occupied voxel of side `size`, the index of the point nearest the voxel's centroid (ties to the
/// lower index); ascending, so the subset keeps the input order. Cells are computed on the exact integer
/// coordinates, so the grid does not depend on floating-point rounding.
pub fn representatives(cloud: &PointCloud, size: f64) -> Result<Vec<usize>> {
    let q = (size * crate::cloud::QUANTA_PER_METRE as f64).round() as i64;
    if !(size.is_finite() && q >= 1) {
        return Err(Error::Usage(format!("voxel size {size} m must be at least 10 µm")));
    }
    let raw = cloud.raw();
    if raw.is_empty() {
        return Ok(Vec::new());
    }
    let lo = raw.iter().fold([i32::MAX; 3], |m, p| [0, 1, 2].map(|k| m[k].min(p[k])));
    let cell = |p: &[i32; 3]| [0, 1, 2].map(|k| ((p[k] as i64 - lo[k] as i64) / q) as u64);
    let hi = raw.par_iter().map(|p| cell(p).into_iter().max().unwrap_or(0)).max().unwrap_or(0);
    if hi >= CELLS {
        return Err(too_fine(size, hi as f64 * size));
    }
    let keyed: Vec<(u64, u32)> = raw.par_iter().enumerate().map(|(i, p)| (pack(cell(p)), i as u32)).collect();
    let (keyed, starts) = runs(keyed);
    let mut picked: Vec<usize> = starts
        .par_windows(2)
        .map(|w| {
            let run = &keyed[w[0]..w[1]];
            let at = |i: u32| raw[i as usize].map(|v| v as f64);
            let s = run.iter().fold([0.0; 3], |a, &(_, i)| [0, 1, 2].map(|k| a[k] + at(i)[k]));
            let c = s.map(|v| v / run.len() as f64);
            // Runs are sorted by index within a key, so `min_by` keeps the lowest index among ties.
            let best =
                run.iter().min_by(|a, b| super::knn::dist2(at(a.1), c).total_cmp(&super::knn::dist2(at(b.1), c)));
            best.map_or(0, |&(_, i)| i as usize)
        })
        .collect();
    picked.par_sort_unstable();
    Ok(picked)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroids_average_each_cell() {
        let pts = [[0.1, 0.1, 0.1], [0.3, 0.3, 0.3], [1.5, 0.2, 0.2]];
        let c = centroids(&pts, 1.0).unwrap();
        assert_eq!(c.len(), 2);
        assert!((c[0][0] - 0.2).abs() < 1e-12 && (c[1][0] - 1.5).abs() < 1e-12, "{c:?}");
    }
}
