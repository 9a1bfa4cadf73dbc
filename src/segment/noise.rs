//! Isolated points (scattered outliers, mixed pixels strung along a ray between two surfaces): points
//! whose voxel and its 26 neighbours hold fewer than a handful of points.
//!
//! A surface sampled at spacing s puts about (3v/s)² points in a 3×3×3 block of voxels of edge v, a
//! return hanging in the air almost none; counting voxels is linear in the point count and needs no k-d
//! tree, which matters at 10⁷ points. Voxel keys are sorted (in parallel) rather than hashed: a voxel's
//! 27-neighbourhood is then nine runs of at most three consecutive keys, each found by one binary search.

use rayon::prelude::*;

/// `true` for every point of `idx` that is isolated at voxel edge `voxel`.
pub fn isolated(xyz: &[[f64; 3]], idx: &[u32], voxel: f64, min_neighbours: u32) -> Vec<bool> {
    if idx.is_empty() {
        return Vec::new();
    }
    let mut lo = [f64::INFINITY; 3];
    for &i in idx {
        for k in 0..3 {
            lo[k] = lo[k].min(xyz[i as usize][k]);
        }
    }
    // Indices start at 1 so that the neighbour at -1 never wraps; 21 bits an axis (2·10⁶ voxels).
    const M: u64 = (1 << 21) - 1;
    let key = |v: [u64; 3]| (v[0].min(M) << 42) | (v[1].min(M) << 21) | v[2].min(M);
    let vox = |i: u32| [0, 1, 2].map(|k| ((xyz[i as usize][k] - lo[k]) / voxel) as u64 + 1);
    let mut keyed: Vec<(u64, u32)> = idx.par_iter().enumerate().map(|(n, &i)| (key(vox(i)), n as u32)).collect();
    keyed.par_sort_unstable();
    let mut unique: Vec<u64> = Vec::new();
    let mut count: Vec<u32> = Vec::new();
    let mut voxel_of = vec![0u32; idx.len()];
    for &(k, n) in &keyed {
        match count.last_mut() {
            Some(c) if unique.last() == Some(&k) => *c += 1,
            _ => {
                unique.push(k);
                count.push(1);
            }
        }
        voxel_of[n as usize] = (unique.len() - 1) as u32;
    }
    let total: Vec<u32> = unique
        .par_iter()
        .map(|&k| {
            let (i, j, z) = (k >> 42, (k >> 21) & M, k & M);
            let mut n = 0;
            for a in i - 1..=i + 1 {
                for b in j - 1..=j + 1 {
                    let (first, last) = (key([a, b, z - 1]), key([a, b, z + 1]));
                    let mut p = unique.partition_point(|&u| u < first);
                    while p < unique.len() && unique[p] <= last {
                        n += count[p];
                        p += 1;
                    }
                }
            }
            n
        })
        .collect();
    voxel_of.par_iter().map(|&v| total[v as usize] < min_neighbours).collect()
}

/// Share of points whose nearest-neighbour spacing the voxel must still serve: all but the sparsest tenth
/// (isolated returns are a small fraction, so this quantile measures surfaces, not them).
const SPACING_QUANTILE: f64 = 0.9;
/// Points sampled for the spacing estimate (spread evenly over the index order).
const SPACING_SAMPLE: usize = 20_000;

/// The voxel edge the isolated-point test needs on this scan: at least `voxel`, and large enough that a
/// single scan column at the scan's sparse spacing s (the 90th percentile of nearest-neighbour distances)
/// still counts `min_neighbours` points in its 3-voxel-high block (3v / s ≥ min_neighbours). A quarter-
/// density scan thus keeps its sparse pier faces instead of losing them as outliers.
pub fn voxel_for(xyz: &[[f64; 3]], idx: &[u32], voxel: f64, min_neighbours: u32) -> f64 {
    if idx.len() < 2 {
        return voxel;
    }
    let pts: Vec<[f64; 3]> = idx.iter().map(|&i| xyz[i as usize]).collect();
    let Some(ix) = crate::prep::knn::Index::new(&pts, crate::prep::knn::box_centre(&pts)) else { return voxel };
    let step = pts.len().div_ceil(SPACING_SAMPLE);
    let mut d: Vec<f64> = (0..pts.len())
        .step_by(step)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&k| ix.knn(pts[k], 2).iter().map(|&j| crate::prep::knn::dist2(pts[k], pts[j])).fold(0.0, f64::max).sqrt())
        .collect();
    let s = crate::base::robust::quantile(&mut d, SPACING_QUANTILE);
    if s.is_finite() { voxel.max(min_neighbours as f64 * s / 3.0) } else { voxel }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lone_point_is_isolated_and_a_plane_is_not() {
        let mut xyz: Vec<[f64; 3]> = (0..400).map(|k| [(k % 20) as f64 * 0.05, (k / 20) as f64 * 0.05, 0.0]).collect();
        xyz.push([0.5, 0.5, 3.0]);
        let idx: Vec<u32> = (0..xyz.len() as u32).collect();
        let iso = isolated(&xyz, &idx, 0.25, 4);
        assert!(iso[400]);
        assert_eq!(iso.iter().filter(|&&b| b).count(), 1);
    }
}
