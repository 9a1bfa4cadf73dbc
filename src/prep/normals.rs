//! Surface normals by principal component analysis of the k nearest neighbours.
//!
//! The normal is the eigenvector of the smallest eigenvalue of the neighbourhood covariance, computed in
//! `f64` on coordinates relative to the neighbourhood mean (never at raw projected coordinates, where the
//! covariance of millimetre-scale spreads would cancel catastrophically). The surface variation
//! λ₀ / (λ₀ + λ₁ + λ₂) says how planar the neighbourhood is: ≈ 0 on a face, up to 1/3 on a corner,
//! vegetation or scattered noise; registration uses only planar points. The spread λ₁ / λ₂ (the in-plane
//! spreads: the neighbours projected on the plane have exactly these variances) tells a patch of a face
//! (≈ 1) from a row of points along a rail, a post or an edge (≈ 0), which is flat too but has no normal
//! about its own axis. Both come from the one neighbour query and the one decomposition.
//!
//! The 3×3 decomposition is closed-form (see [`smallest_eigen`]): several times faster than an iterative
//! solver, and exact to rounding where it matters — the normal of a planar neighbourhood.

use super::knn::{Grid, Index};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;

/// A point's normal (unit, unoriented), its surface variation and its in-plane spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normal {
    pub n: [f64; 3],
    /// λ₀ / (λ₀ + λ₁ + λ₂): ≈ 0 on a plane.
    pub variation: f64,
    /// λ₁ / λ₂ (≤ 1): ≈ 1 for a patch of a face, ≈ 0 for points along a line.
    pub spread: f64,
}

impl Normal {
    /// What a neighbourhood with no defined plane gets (fewer than 3 points, all on one spot).
    pub const NONE: Normal = Normal { n: [0.0, 0.0, 1.0], variation: 1.0, spread: 0.0 };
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
    Some(grid.map_knn_unordered(k.saturating_sub(1), |i, nb| {
        fit_iter(points, std::iter::once(i).chain(nb.iter().map(|n| n.1 as usize)))
    }))
}

/// The PCA normal of the points `idx` of `points`; a degenerate neighbourhood gets variation 1.
pub fn fit(points: &[[f64; 3]], idx: &[usize]) -> Normal {
    fit_iter(points, idx.iter().copied())
}

/// [`fit`] over any (re-iterable) sequence of indices.
fn fit_iter(points: &[[f64; 3]], idx: impl Iterator<Item = usize> + Clone) -> Normal {
    let count = idx.clone().count();
    if count < 3 {
        return Normal::NONE;
    }
    let m = idx.clone().fold(Vector3::zeros(), |a, i| a + Vector3::from(points[i])) / count as f64;
    let mut c = [0.0; 6];
    for i in idx {
        let d = Vector3::from(points[i]) - m;
        c[0] += d.x * d.x;
        c[1] += d.x * d.y;
        c[2] += d.x * d.z;
        c[3] += d.y * d.y;
        c[4] += d.y * d.z;
        c[5] += d.z * d.z;
    }
    let sum = c[0] + c[3] + c[5];
    if !(sum > 0.0) {
        return Normal::NONE;
    }
    let (l, n) = smallest_eigen(c);
    let spread = if l[2] > 0.0 { (l[1] / l[2]).max(0.0) } else { 0.0 };
    Normal { n, variation: (l[0] / sum).max(0.0), spread }
}

/// Eigenvalues (ascending) of the symmetric 3×3 matrix (c00, c01, c02, c11, c12, c22) and the unit
/// eigenvector of the smallest.
///
/// Eigenvalues in closed form (the trigonometric solution of the characteristic cubic); the smallest is
/// accurate to rounding of the largest even for a disk-like planar patch (λ₁ ≈ λ₂, where the cosine's
/// argument sits at its stationary point). Its eigenvector is the largest cross product of two rows of
/// C − λ₀I — exact to rounding when λ₀ is separated from λ₁, i.e. for every planar neighbourhood. When it
/// is not (a line, an isotropic blob: λ₀ ≈ λ₁) the rows are nearly parallel and the iterative solver
/// decides instead.
fn smallest_eigen(c: [f64; 6]) -> ([f64; 3], [f64; 3]) {
    let [a00, a01, a02, a11, a12, a22] = c;
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p = ((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0).sqrt();
    if off > 0.0 && p > 0.0 {
        let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02);
        let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
        let phi = r.acos() / 3.0;
        let hi = q + 2.0 * p * phi.cos();
        let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
        let mid = 3.0 * q - hi - lo;
        let rows =
            [Vector3::new(a00 - lo, a01, a02), Vector3::new(a01, a11 - lo, a12), Vector3::new(a02, a12, a22 - lo)];
        let cands = [rows[0].cross(&rows[1]), rows[0].cross(&rows[2]), rows[1].cross(&rows[2])];
        // The largest, the last of equals (as `max_by`).
        let best = cands[1..]
            .iter()
            .fold(&cands[0], |m, c| if c.norm_squared().total_cmp(&m.norm_squared()).is_ge() { c } else { m });
        // |best| ≈ (λ₁ − λ₀)(λ₂ − λ₀): trusted while λ₁ − λ₀ is more than 10⁻⁶ of the spread.
        if best.norm_squared() > (1e-6 * 9.0 * p * p).powi(2) {
            let n = best.normalize();
            return ([lo, mid.clamp(lo, hi), hi], [n.x, n.y, n.z]);
        }
    }
    iterative(c)
}

/// [`smallest_eigen`] by nalgebra's iterative solver: diagonal and near-degenerate matrices.
fn iterative(c: [f64; 6]) -> ([f64; 3], [f64; 3]) {
    let [a00, a01, a02, a11, a12, a22] = c;
    let e = SymmetricEigen::new(Matrix3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22));
    let mut order = [0, 1, 2];
    order.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
    let n = e.eigenvectors.column(order[0]).normalize();
    (order.map(|i| e.eigenvalues[i]), [n.x, n.y, n.z])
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

    #[test]
    fn closed_form_eigen_agrees_with_the_iterative_solver() {
        // Neighbourhoods from a plane (thin, disk-like or elongated), a line and a blob, at any orientation.
        let mut h = 99u64;
        let mut rnd = || {
            h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..3000 {
            let spreads = match case % 5 {
                0 => [1e-3, 0.05, 0.05],
                1 => [1e-4, 0.02, 0.08],
                2 => [1e-3, 1e-3, 0.1],
                3 => [0.05, 0.05, 0.05],
                _ => [0.0, 0.03, 0.06],
            };
            let axes = nalgebra::Rotation3::from_scaled_axis(Vector3::new(rnd(), rnd(), rnd()) * 6.0);
            let pts: Vec<[f64; 3]> = (0..12)
                .map(|_| {
                    let v = axes * Vector3::new(rnd() * spreads[0], rnd() * spreads[1], rnd() * spreads[2])
                        + Vector3::new(40.0, -25.0, 3.0);
                    [v.x, v.y, v.z]
                })
                .collect();
            let idx: Vec<usize> = (0..12).collect();
            let got = fit(&pts, &idx);
            let m = pts.iter().fold(Vector3::zeros(), |a, p| a + Vector3::from(*p)) / 12.0;
            let mut c = [0.0; 6];
            for p in &pts {
                let d = Vector3::from(*p) - m;
                c = [
                    c[0] + d.x * d.x,
                    c[1] + d.x * d.y,
                    c[2] + d.x * d.z,
                    c[3] + d.y * d.y,
                    c[4] + d.y * d.z,
                    c[5] + d.z * d.z,
                ];
            }
            let (l, n) = iterative(c);
            let sum = l.iter().sum::<f64>();
            // Exact to rounding on planes; a line's two equal small eigenvalues sit where the cubic's
            // solution loses digits (≈ 10⁻¹¹, far below any threshold applied to them).
            let tol = if case % 5 == 2 { 1e-10 } else { 1e-13 };
            assert!((got.variation - l[0] / sum).abs() < tol, "case {case}: {got:?} {l:?}");
            assert!((got.spread - l[1] / l[2]).abs() < tol, "case {case}: {got:?} {l:?}");
            if l[1] - l[0] > 1e-3 * l[2] {
                assert!(Vector3::from(got.n).dot(&Vector3::from(n)).abs() > 1.0 - 1e-12, "case {case}: {got:?} {n:?}");
            }
        }
    }
}
