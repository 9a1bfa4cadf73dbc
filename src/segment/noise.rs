//! Isolated points (scattered outliers, mixed pixels strung along a ray between two surfaces): points
//! whose voxel and its 26 neighbours hold fewer than a handful of points.
//!
//! A surface sampled at spacing s puts about (3v/s)² points in a 3×3×3 block of voxels of edge v, a
//! return hanging in the air almost none; counting voxels is linear in the point count and needs no k-d
//! tree, which matters at 10⁷ points. Voxel keys are sorted (in parallel) rather than hashed: a voxel's
//! 27-neighbourhood is then nine runs of at most three consecutive keys, each found by one binary search.
//!
//! A fixed voxel judges every point against one density, though a scan's density falls with range and
//! incidence: a wall seen far off or at a grazing angle returns a point or two per square metre, and its
//! points fail the count like strays. [`on_sparse_surface`] therefore judges the points the count flags
//! once more, against the density of their own neighbourhood.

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
        .map(|&k| kth_distance(&ix, &pts, pts[k], 1))
        .collect();
    let s = crate::base::robust::quantile(&mut d, SPACING_QUANTILE);
    if s.is_finite() { voxel.max(min_neighbours as f64 * s / 3.0) } else { voxel }
}

/// Distance from `p` to its `k`-th nearest other point of `pts` (indexed by `ix`, `p` among them), m;
/// infinite when there are not that many.
fn kth_distance(ix: &crate::prep::knn::Index, pts: &[[f64; 3]], p: [f64; 3], k: usize) -> f64 {
    kth_of(pts, &ix.knn(p, k + 1), p, k)
}

/// The distance from `p` to the k-th nearest of `nn` after the nearest (`p` itself where it is one of
/// `pts`); infinite when `nn` holds no more than `k`.
fn kth_of(pts: &[[f64; 3]], nn: &[usize], p: [f64; 3], k: usize) -> f64 {
    if nn.len() <= k {
        return f64::INFINITY;
    }
    let mut d: Vec<f64> = nn.iter().map(|&j| crate::prep::knn::dist2(p, pts[j])).collect();
    d.select_nth_unstable_by(k, f64::total_cmp);
    d[k].sqrt()
}

/// How many voxels away a flagged point's neighbours are looked for: farther than that, a point is
/// isolated at any density worth surveying (2 m at the default 0.25 m voxel).
const REACH_VOXELS: f64 = 8.0;

/// How far off its neighbours' surface a point on it may lie, as a share of its distance to the k-th of
/// them: range noise and curvature are a small fraction of even a sparse scan's spacing.
const OFF_SURFACE: f64 = 0.25;

/// Most surface variation (λ₀ / Σλ of the neighbourhood's covariance) of a sampled surface: a plane or a
/// scan column is near 0 (noise and curvature only), a neighbourhood reaching round a face's edge a few
/// hundredths, a pier's corner about 0.05, and a handful of scattered strays, which may stand as evenly
/// apart as a sparse face's points, about 0.1. At 0.01 foreign p4's end pier lost 17 of its 1044 face
/// returns, enough to tip its fit into the plan envelope (0.65 m off).
const PLANARITY: f64 = 0.03;

/// Whether `p` lies on the surface sampled by `nb` (its nearest neighbours, itself among them): they are
/// flat ([`PLANARITY`]) and `p` lies within `off` of their plane.
fn on_their_surface(pts: &[[f64; 3]], nb: &[usize], p: [f64; 3], off: f64) -> bool {
    // Fewer than 3 neighbours give no plane: `Normal::NONE`, whose variation of 1 fails the bound.
    let n = crate::prep::normals::fit(pts, nb);
    if n.variation > PLANARITY {
        return false;
    }
    let m = nb.iter().fold([0.0; 3], |a, &j| [a[0] + pts[j][0], a[1] + pts[j][1], a[2] + pts[j][2]]);
    let m = m.map(|c| c / nb.len() as f64);
    ((p[0] - m[0]) * n.n[0] + (p[1] - m[1]) * n.n[1] + (p[2] - m[2]) * n.n[2]).abs() <= off
}

/// How much farther than its neighbours' own a point's k-th neighbour may lie while the point still
/// samples their surface. Within a surface sampled evenly the ratio is about 1; at the edge of a face,
/// where half or three quarters of the neighbourhood is empty, it grows to √2–2; a stray return beside a
/// surface of spacing s at a distance D has a ratio of about D / s.
const DENSITY_RATIO: f64 = 3.0;

/// The isolated-point flags `iso` of `idx` (from [`isolated`] at voxel edge `voxel`), with the points
/// that lie on a sparse surface cleared: those whose `min_neighbours`-th nearest neighbour is within
/// [`REACH_VOXELS`] voxels and no more than [`DENSITY_RATIO`] times as far as their neighbours' own, and
/// whose twice as many nearest neighbours are flat, with the point on their plane ([`on_their_surface`]):
/// strays scattered evenly enough to pass the density test do not line up in a plane.
/// Returns the flags and how many were cleared.
///
/// Why: the voxel count is absolute. On foreign p4 (a quarter of the reference density) it took 29 % of
/// one twin wall's returns and a third of the other's for strays, and the wall behind came apart into two
/// piers. Judged against its neighbours, a point of an evenly sampled surface is like them at any density;
/// a stray is not, however sparse the scan. Only flagged points are judged, so a dense scan pays for the
/// few it flags (their neighbourhood is indexed, not the whole cloud).
pub fn on_sparse_surface(
    xyz: &[[f64; 3]],
    idx: &[u32],
    iso: &[bool],
    voxel: f64,
    min_neighbours: u32,
) -> (Vec<bool>, usize) {
    let flagged: Vec<usize> = (0..idx.len()).filter(|&n| iso[n]).collect();
    if flagged.is_empty() {
        return (iso.to_vec(), 0);
    }
    let reach = REACH_VOXELS * voxel;
    let cell = |p: [f64; 3]| p.map(|c| (c / reach).floor() as i64);
    let mut near: std::collections::HashSet<[i64; 3]> = std::collections::HashSet::new();
    for &n in &flagged {
        let c = cell(xyz[idx[n] as usize]);
        for d in 0..27 {
            near.insert([c[0] + d % 3 - 1, c[1] + (d / 3) % 3 - 1, c[2] + d / 9 - 1]);
        }
    }
    // Every point within `reach` of a flagged one (and those a little farther, which serve as the
    // neighbours' neighbours; one at the edge of this set sees its own k-th neighbour a little too far,
    // which only errs towards keeping).
    let pts: Vec<[f64; 3]> = idx.iter().map(|&i| xyz[i as usize]).filter(|&p| near.contains(&cell(p))).collect();
    let Some(ix) = crate::prep::knn::Index::new(&pts, crate::prep::knn::box_centre(&pts)) else {
        return (iso.to_vec(), 0);
    };
    let k = min_neighbours.max(1) as usize;
    let keep: Vec<bool> = flagged
        .par_iter()
        .map(|&n| {
            let p = xyz[idx[n] as usize];
            // One query serves both: the k-th distance (the point itself first, at 0) and the plane.
            let nb = ix.knn(p, 2 * k + 1);
            let own = kth_of(&pts, &nb, p, k);
            if own > reach {
                return false;
            }
            if !on_their_surface(&pts, &nb, p, OFF_SURFACE * own) {
                return false;
            }
            let mut theirs: Vec<f64> = nb
                .iter()
                .filter(|&&j| crate::prep::knn::dist2(p, pts[j]) > 0.0)
                .map(|&j| kth_distance(&ix, &pts, pts[j], k))
                .collect();
            !theirs.is_empty() && own <= DENSITY_RATIO * crate::base::robust::median(&mut theirs)
        })
        .collect();
    let mut out = iso.to_vec();
    let mut cleared = 0;
    for (&n, &kept) in flagged.iter().zip(&keep) {
        if kept {
            out[n] = false;
            cleared += 1;
        }
    }
    (out, cleared)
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

    /// A wall sampled every 0.6 m (a far or grazing view of a sparse scan) fails the 0.25 m voxel count
    /// everywhere; judged against its neighbours every one of its points is kept, while a stray 1.5 m in
    /// front of it and one 0.6 m over a dense 2 cm plane stay flagged.
    #[test]
    fn a_sparse_wall_is_kept_and_strays_beside_surfaces_are_not() {
        let mut xyz: Vec<[f64; 3]> = (0..150).map(|k| [(k % 15) as f64 * 0.6, 0.0, (k / 15) as f64 * 0.6]).collect();
        xyz.push([4.0, 1.5, 2.0]);
        let dense = xyz.len();
        xyz.extend((0..2500).map(|k| [20.0 + (k % 50) as f64 * 0.02, (k / 50) as f64 * 0.02, 0.0]));
        xyz.push([20.5, 0.5, 0.6]);
        let idx: Vec<u32> = (0..xyz.len() as u32).collect();
        let iso = isolated(&xyz, &idx, 0.25, 4);
        assert!(iso[..150].iter().all(|&b| b), "every wall point fails the voxel count");
        let (kept, cleared) = on_sparse_surface(&xyz, &idx, &iso, 0.25, 4);
        assert!(kept[..150].iter().all(|&b| !b), "the wall is kept");
        assert!(kept[150], "the stray in front of the wall stays flagged");
        assert!(kept[xyz.len() - 1], "the stray over the dense plane stays flagged");
        assert!(kept[dense..xyz.len() - 1].iter().all(|&b| !b));
        assert_eq!(cleared, 150);
    }
}
