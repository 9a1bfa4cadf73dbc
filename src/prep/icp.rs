//! Joint point-to-plane ICP of several stations at once, one pyramid level at a time.
//!
//! Every station is a rigid body `world = R·b + t` over its own body coordinates `b` (metres relative to
//! its bounding-box centre, so the unknowns are well conditioned). In one iteration:
//! 1. **Correspondences**, for every ordered pair (i, j) of active stations with one of them free and
//!    overlapping boxes: each sample of i (a planar voxel centroid) is moved to the world, into j's body
//!    frame, and matched to j's nearest voxel centroid. A match is kept only if it is within the level's
//!    maximum distance (overlap-aware: non-overlapping parts find nothing near), j's point is planar, and
//!    the two normals agree within 45° (a point on a web never pairs with the soffit it is near).
//! 2. **Robust weights**: residual r = n_j·(p − q); scale σ = 1.4826·MAD(r) over all matches (floored at
//!    0.1 mm), Tukey biweight with c = 4.685 σ — mixed pixels, vegetation and moving clutter fall out.
//! 3. **Joint normal equations**: r is linearised in both poses (left increments (ω, v) about each
//!    station's centre), so each match adds to the 6×6 blocks of *both* stations and their coupling; the
//!    6F×6F system of the F free stations is solved at once (Cholesky, light Levenberg damping). Solving
//!    every station against every other jointly is what keeps errors from accumulating along a chain.
//!
//! Deterministic: matches are collected in sample order, sums run sequentially per pair, pairs in order.

use super::knn::Index;
use super::normals::{self, Normal};
use crate::error::Result;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

pub type V3 = Vector3<f64>;
pub type Iso = Isometry3<f64>;

/// One level of the coarse-to-fine pyramid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Level {
    /// Voxel size of the level's centroids, m.
    pub voxel: f64,
    /// Farthest a correspondence may be, m (shrinks level by level as the poses improve).
    pub max_distance: f64,
}

/// A station at one level: voxel centroids in body coordinates, their normals and a k-d tree.
pub struct Surface {
    pub points: Vec<[f64; 3]>,
    pub normals: Vec<Normal>,
    index: Index,
    /// Planar points used as correspondence sources (evenly thinned to the sample budget).
    pub samples: Vec<u32>,
    /// Body-frame bounding box.
    lo: V3,
    hi: V3,
}

/// Surface variation above which a point is not planar enough to define a plane.
const MAX_VARIATION: f64 = 0.02;
/// Smallest robust scale: below the noise of any real scanner, so a perfect fit does not collapse c.
const MIN_SIGMA: f64 = 1e-4;
/// Cosine of the largest angle between matched normals.
const MIN_NORMAL_COS: f64 = 0.7;

impl Surface {
    /// Builds a level from body-frame points (already voxel centroids); `None` when fewer than 10 points.
    pub fn build(points: Vec<[f64; 3]>, k: usize, max_samples: usize) -> Option<Surface> {
        if points.len() < 10 {
            return None;
        }
        let index = Index::new(&points, [0.0; 3])?;
        let normals = normals::estimate(&points, &index, k);
        let planar: Vec<u32> = (0..points.len() as u32).filter(|&i| normals[i as usize].variation < MAX_VARIATION).collect();
        let step = planar.len().div_ceil(max_samples.max(1)).max(1);
        let samples = planar.into_iter().step_by(step).collect();
        let lo = points.iter().fold(V3::repeat(f64::INFINITY), |m, p| m.inf(&V3::from(*p)));
        let hi = points.iter().fold(V3::repeat(f64::NEG_INFINITY), |m, p| m.sup(&V3::from(*p)));
        Some(Surface { points, normals, index, samples, lo, hi })
    }

    /// World-axis box of the body box placed by `pose`, grown by `margin`.
    fn world_box(&self, pose: &Iso, margin: f64) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for c in 0..8 {
            let b = V3::new(
                if c & 1 == 0 { self.lo.x } else { self.hi.x },
                if c & 2 == 0 { self.lo.y } else { self.hi.y },
                if c & 4 == 0 { self.lo.z } else { self.hi.z },
            );
            let w = pose * Point3::from(b);
            lo = lo.inf(&w.coords);
            hi = hi.sup(&w.coords);
        }
        (lo.add_scalar(-margin), hi.add_scalar(margin))
    }
}

/// One kept correspondence: source sample, world points, target normal, residual.
#[derive(Clone, Copy)]
struct Match {
    sample: u32,
    p: V3,
    q: V3,
    n: V3,
    r: f64,
}

fn matches(src: &Surface, pi: &Iso, dst: &Surface, pj: &Iso, max_d: f64) -> Vec<Match> {
    let max_d2 = max_d * max_d;
    src.samples
        .par_iter()
        .with_min_len(512)
        .filter_map(|&s| {
            let b = Point3::from(src.points[s as usize]);
            let p = pi * b;
            let in_j = pj.inverse_transform_point(&p);
            let (m, _) = dst.index.nearest([in_j.x, in_j.y, in_j.z]);
            let qb = V3::from(dst.points[m]);
            if (in_j.coords - qb).norm_squared() > max_d2 || dst.normals[m].variation >= MAX_VARIATION {
                return None;
            }
            let n = pj.rotation * V3::from(dst.normals[m].n);
            let ns = pi.rotation * V3::from(src.normals[s as usize].n);
            if n.dot(&ns).abs() < MIN_NORMAL_COS {
                return None;
            }
            let q = pj * Point3::from(qb);
            let r = n.dot(&(p.coords - q.coords));
            Some(Match { sample: s, p: p.coords, q: q.coords, n, r })
        })
        .collect()
}

/// Tukey biweight.
#[inline]
fn tukey(r: f64, c: f64) -> f64 {
    let u = r / c;
    if u.abs() >= 1.0 { 0.0 } else { (1.0 - u * u).powi(2) }
}

/// What one iteration measured for one station as the source of correspondences.
#[derive(Debug, Clone, Default)]
pub struct Fit {
    /// Samples with at least one correspondence.
    pub matched: usize,
    pub samples: usize,
    /// Inlier (non-zero weight) residuals: count and sum of squares, m².
    pub inliers: usize,
    pub sum_r2: f64,
}

impl Fit {
    pub fn rms(&self) -> f64 {
        if self.inliers == 0 { f64::NAN } else { (self.sum_r2 / self.inliers as f64).sqrt() }
    }
    pub fn overlap(&self) -> f64 {
        if self.samples == 0 { 0.0 } else { self.matched as f64 / self.samples as f64 }
    }
}

/// Result of iterating one level.
pub struct LevelRun {
    pub iterations: usize,
    /// Per station, from the last iteration's correspondences.
    pub fits: Vec<Fit>,
}

type Block = (SMatrix<f64, 12, 12>, SVector<f64, 12>);

/// Iterates one level until the largest update is below a thousandth of the voxel size (20 µm at 2 cm)
/// and the same over 100 m in rotation, or `max_iterations`.
/// `active` stations take part, `free` ones move (free ⊆ active); the poses are updated in place.
pub fn run_level(surfaces: &[&Surface], poses: &mut [Iso], active: &[bool], free: &[bool], level: Level, max_iterations: usize) -> Result<LevelRun> {
    let n = surfaces.len();
    let mut fits = vec![Fit::default(); n];
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| i != j && active[i] && active[j] && (free[i] || free[j]))
            .filter(|&(i, j)| {
                let (a, b) = (surfaces[i].world_box(&poses[i], level.max_distance), surfaces[j].world_box(&poses[j], 0.0));
                (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
            })
            .collect();
        let found: Vec<Vec<Match>> = pairs.iter().map(|&(i, j)| matches(surfaces[i], &poses[i], surfaces[j], &poses[j], level.max_distance)).collect();
        let mut abs: Vec<f64> = found.iter().flatten().map(|m| m.r.abs()).collect();
        if abs.is_empty() {
            break;
        }
        let sigma = (1.4826 * crate::fit::robust::median(&mut abs)).max(MIN_SIGMA);
        let c = (4.685 * sigma).min(level.max_distance);
        fits = measure(n, surfaces, active, &pairs, &found, c);
        let blocks: Vec<Block> = pairs
            .par_iter()
            .zip(&found)
            .map(|(&(i, j), ms)| accumulate(ms, poses[i].translation.vector, poses[j].translation.vector, c))
            .collect();
        let Some(steps) = solve(n, free, &pairs, &blocks) else { break };
        let mut largest: f64 = 0.0;
        for (i, step) in steps.iter().enumerate() {
            let Some((w, v)) = step else { continue };
            let rot = UnitQuaternion::from_scaled_axis(*w);
            let t = poses[i].translation.vector + v;
            poses[i] = Iso::from_parts(Translation3::from(t), rot * poses[i].rotation);
            largest = largest.max(v.norm() / (1e-3 * level.voxel)).max(w.norm() / (1e-5 * level.voxel));
        }
        if largest < 1.0 {
            break;
        }
    }
    Ok(LevelRun { iterations, fits })
}

/// Per-station overlap and inlier residuals of one iteration's matches.
fn measure(n: usize, surfaces: &[&Surface], active: &[bool], pairs: &[(usize, usize)], found: &[Vec<Match>], c: f64) -> Vec<Fit> {
    let mut hit: Vec<Vec<bool>> = surfaces.iter().map(|s| vec![false; s.points.len()]).collect();
    let mut fits = vec![Fit::default(); n];
    for (&(i, _), ms) in pairs.iter().zip(found) {
        for m in ms {
            hit[i][m.sample as usize] = true;
            if m.r.abs() < c {
                fits[i].inliers += 1;
                fits[i].sum_r2 += m.r * m.r;
            }
        }
    }
    for i in (0..n).filter(|&i| active[i]) {
        fits[i].samples = surfaces[i].samples.len();
        fits[i].matched = surfaces[i].samples.iter().filter(|&&s| hit[i][s as usize]).count();
    }
    fits
}

/// The 12×12 normal-equation block of one ordered pair: unknowns (ω_i, v_i, ω_j, v_j) about the
/// stations' centres `ci`, `cj`.
fn accumulate(ms: &[Match], ci: V3, cj: V3, c: f64) -> Block {
    let mut h = SMatrix::<f64, 12, 12>::zeros();
    let mut g = SVector::<f64, 12>::zeros();
    for m in ms {
        let w = tukey(m.r, c);
        if w == 0.0 {
            continue;
        }
        let a = (m.p - ci).cross(&m.n);
        let b = (m.q - cj).cross(&m.n);
        let j = SVector::<f64, 12>::from_column_slice(&[a.x, a.y, a.z, m.n.x, m.n.y, m.n.z, -b.x, -b.y, -b.z, -m.n.x, -m.n.y, -m.n.z]);
        h.ger(w, &j, &j, 1.0);
        g.axpy(w * m.r, &j, 1.0);
    }
    (h, g)
}

/// Assembles and solves the joint system; per station `Some((ω, v))` for the free ones.
fn solve(n: usize, free: &[bool], pairs: &[(usize, usize)], blocks: &[Block]) -> Option<Vec<Option<(V3, V3)>>> {
    let slot: Vec<Option<usize>> = {
        let mut k = 0;
        free.iter().map(|&f| f.then(|| { k += 1; k - 1 })).collect()
    };
    let f = slot.iter().flatten().count();
    if f == 0 {
        return None;
    }
    let mut h = DMatrix::<f64>::zeros(6 * f, 6 * f);
    let mut g = DVector::<f64>::zeros(6 * f);
    for (&(i, j), (bh, bg)) in pairs.iter().zip(blocks) {
        let ends = [(slot[i], 0usize), (slot[j], 6usize)];
        for &(a, oa) in &ends {
            let Some(a) = a else { continue };
            for r in 0..6 {
                g[6 * a + r] += bg[oa + r];
            }
            for &(b, ob) in &ends {
                let Some(b) = b else { continue };
                for r in 0..6 {
                    for c in 0..6 {
                        h[(6 * a + r, 6 * b + c)] += bh[(oa + r, ob + c)];
                    }
                }
            }
        }
    }
    let scale = (0..6 * f).map(|k| h[(k, k)]).sum::<f64>() / (6 * f) as f64;
    for k in 0..6 * f {
        h[(k, k)] += 1e-9 * scale + 1e-12;
    }
    let x = h.cholesky()?.solve(&(-g));
    Some((0..n).map(|i| slot[i].map(|s| (V3::new(x[6 * s], x[6 * s + 1], x[6 * s + 2]), V3::new(x[6 * s + 3], x[6 * s + 4], x[6 * s + 5])))).collect())
}
