//! Surface normals by principal component analysis of the k nearest neighbours.
//!
//! The normal is the eigenvector of the smallest eigenvalue of the neighbourhood covariance, computed in
//! `f64` on coordinates relative to the neighbourhood mean (never at raw projected coordinates, where the
//! covariance of millimetre-scale spreads would cancel catastrophically). The surface variation
//! λ₀ / (λ₀ + λ₁ + λ₂) says how planar the neighbourhood is: ≈ 0 on a face, up to 1/3 on a corner,
//! vegetation or scattered noise; registration uses only planar points.

use super::knn::Index;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;

/// A point's normal (unit, unoriented) and its surface variation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal {
    pub n: [f64; 3],
    pub variation: f64,
}

/// The normal of every point of `points` from its `k` nearest neighbours in `index` (built over the same
/// points); in parallel, in input order.
pub fn estimate(points: &[[f64; 3]], index: &Index, k: usize) -> Vec<Normal> {
    points.par_iter().map(|&p| fit(points, &index.knn(p, k))).collect()
}

/// The PCA normal of the points `idx` of `points`; a degenerate neighbourhood gets variation 1.
pub fn fit(points: &[[f64; 3]], idx: &[usize]) -> Normal {
    let bad = Normal { n: [0.0, 0.0, 1.0], variation: 1.0 };
    if idx.len() < 3 {
        return bad;
    }
    let m = idx.iter().fold(Vector3::zeros(), |a, &i| a + Vector3::from(points[i])) / idx.len() as f64;
    let mut c = Matrix3::zeros();
    for &i in idx {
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
}
