//! Surface normals by principal component analysis of the k nearest neighbours.
//!
//! The normal is the eigenvector of the smallest eigenvalue of the neighbourhood covariance, computed in
//! `f64` on coordinates relative to the neighbourhood mean (never at raw projected coordinates, where the
//! covariance of millimetre-scale spreads would cancel catastrophically). The surface variation
//! λ₀ / (λ₀ + λ₁ + λ₂) says how planar the neighbourhood is: ≈ 0 on a face, up to 1/3 on a corner,
//! vegetation or scattered noise; registration uses only planar points.

use super::knn::{Grid, Index};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;

/// A point's normal (unit, unoriented) and its surface variation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal {
    pub n: [f64; 3],
    pub variation: f64,
}

/// The normal of every point of `points` from its `k` nearest neighbours (the point itself included);
/// in parallel, in input order.
///
/// The neighbours come from one whole-cloud [`Grid`] pass (points rounded to a sub-micrometre quantum for
/// the selection only, the fit uses the exact `f64` points), several times faster than a k-d tree query per point;
/// `index` (built over the same points) answers instead when the grid cannot hold the points (spread
/// over more than 21 km, or not finite).
pub fn estimate(points: &[[f64; 3]], index: &Index, k: usize) -> Vec<Normal> {
    estimate_on_grid(points, k).unwrap_or_else(|| points.par_iter().map(|&p| fit(points, &index.knn(p, k))).collect())
}

/// [`estimate`] by the whole-cloud [`Grid`] alone, with no k-d tree to fall back on: `None` when the grid
/// cannot hold the points.
pub fn estimate_on_grid(points: &[[f64; 3]], k: usize) -> Option<Vec<Normal>> {
    let grid = Grid::from_points_finest(points)?;
    Some(grid.map_knn(k.saturating_sub(1), |i, nb| fit_iter(points, std::iter::once(i).chain(nb.iter().map(|n| n.1 as usize)))))
}

/// The PCA normal of the points `idx` of `points`; a degenerate neighbourhood gets variation 1.
pub fn fit(points: &[[f64; 3]], idx: &[usize]) -> Normal {
    fit_iter(points, idx.iter().copied())
}

/// [`fit`] over any (re-iterable) sequence of indices.
fn fit_iter(points: &[[f64; 3]], idx: impl Iterator<Item = usize> + Clone) -> Normal {
    let bad = Normal { n: [0.0, 0.0, 1.0], variation: 1.0 };
    let count = idx.clone().count();
    if count < 3 {
        return bad;
    }
    let m = idx.clone().fold(Vector3::zeros(), |a, i| a + Vector3::from(points[i])) / count as f64;
    let mut c = Matrix3::zeros();
    for i in idx {
        let d = Vector3::from(points[i]) - m;
        c += d * d.transpose();
    }
    let e = SymmetricEigen::new(c);
    let (mut lo, mut sum) = (0, 0.0);
    for k in 0..3 {
        sum += e.eigenvalues[k];
        if e.eigenvalues[k] < e.eigenvalues[lo] {
            lo = k;
        }
    }
    if !(sum > 0.0) {
        return bad;
    }
    let n = e.eigenvectors.column(lo).normalize();
    Normal { n: [n.x, n.y, n.z], variation: (e.eigenvalues[lo] / sum).max(0.0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilted_plane_gives_its_normal_at_projected_coordinates() {
        // z = 0.1 x + 0.2 y around E 500 000, N 6 600 000: normal ∝ (−0.1, −0.2, 1).
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let (x, y) = (i as f64 * 0.05, j as f64 * 0.05);
                pts.push([500_000.0 + x, 6_600_000.0 + y, 150.0 + 0.1 * x + 0.2 * y]);
            }
        }
        let index = Index::new(&pts, super::super::knn::box_centre(&pts)).unwrap();
        let normals = estimate(&pts, &index, 10);
        let want = Vector3::new(-0.1, -0.2, 1.0).normalize();
        for n in normals {
            assert!(Vector3::from(n.n).dot(&want).abs() > 1.0 - 1e-9, "{n:?}");
            assert!(n.variation < 1e-9);
        }
    }

    #[test]
    fn grid_neighbours_give_the_k_d_tree_normals() {
        // A wavy surface with a 1 mm jitter (no distance ties): both selections find the same neighbours.
        let mut pts = Vec::new();
        let mut h = 12345u64;
        for i in 0..60 {
            for j in 0..40 {
                h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let jit = (h >> 40) as f64 / (1u64 << 24) as f64 * 1e-3;
                let (x, y) = (i as f64 * 0.03 + jit, j as f64 * 0.025 - jit);
                pts.push([x, y, (x * 2.0).sin() * 0.3 + y * y * 0.1]);
            }
        }
        let index = Index::new(&pts, super::super::knn::box_centre(&pts)).unwrap();
        let grid = estimate(&pts, &index, 12);
        let tree: Vec<Normal> = pts.iter().map(|&p| fit(&pts, &index.knn(p, 12))).collect();
        for (a, b) in grid.iter().zip(&tree) {
            assert!(Vector3::from(a.n).dot(&Vector3::from(b.n)).abs() > 1.0 - 1e-9, "{a:?} {b:?}");
            assert!((a.variation - b.variation).abs() < 1e-9);
        }
    }
}
