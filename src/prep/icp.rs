//! Joint point-to-plane ICP of several stations at once, one pyramid level at a time.
//!
//! Every station is a rigid body `world = R·b + t` over its own body coordinates `b` (metres relative to
//! its bounding-box centre, so the unknowns are well conditioned). Per level:
//! 1. **Overlap, once**: for every ordered pair (i, j) of active stations with one of them free and
//!    overlapping boxes, every planar sample of i (a voxel centroid) that lands inside j's box is matched
//!    to j's nearest compatible centroid within the level's maximum distance (a bounded search, so samples
//!    over empty space cost almost nothing). The samples that found a partner are the pair's overlap; it is
//!    thinned evenly to a per-pair budget. Sampling per *pair* keeps every match of a weakly overlapping
//!    pair (a deck station sees the ground stations' surfaces only on lamp posts) while large overlaps are
//!    thinned; a per-station budget would thin the few shared surfaces away with the rest.
//! 2. **Correspondences**, every iteration, for the pair's overlap samples only: moved to the world, into
//!    j's body frame and paired with the nearest compatible centroid: planar, and with a normal within 45°
//!    of the sample's. Normals are oriented towards their scanner when its position is known, so the two
//!    faces of a rail, a post or a thin web (seen from opposite sides by different stations) never pair.
//! 3. **Robust weights**: residual r = n_j·(p − q); scale σ = 1.4826·MAD(r) over all matches (floored at
//!    0.1 mm), Tukey biweight with c = 4.685 σ — mixed pixels, vegetation and moving clutter fall out.
//! 4. **Joint normal equations**: r is linearised in both poses (left increments (ω, v) about each
//!    station's centre), so each match adds to the 6×6 blocks of *both* stations and their coupling; the
//!    6F×6F system of the F free stations is solved at once. Solving every station against every other
//!    jointly is what keeps errors from accumulating along a chain.
//! 5. **Degeneracy**: the system is solved in its eigenbasis (rotations scaled by a 10 m lever so they
//!    compare with translations). A direction whose standard error σ/√λ exceeds [`MAX_STD`] is not
//!    determined by the overlap — a station seeing one plane, or a group of stations tied to the rest only
//!    by a few parallel faces — and gets no update: it keeps its initial value instead of drifting on noise,
//!    and is reported ([`Degenerate`]). Only those directions are constrained; the others are solved freely.
//!
//! Deterministic: matches are collected in sample order, sums run sequentially per pair, pairs in order.

use super::knn::{Index, dist2};
use super::normals::{self, Normal};
use crate::error::{Error, Result};
use nalgebra::{
    DMatrix, DVector, Isometry3, Point3, SMatrix, SVector, SymmetricEigen, Translation3, UnitQuaternion, Vector3,
};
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
    /// Planar points: the correspondence sources.
    pub samples: Vec<u32>,
    /// Per point: planar and two-dimensional ([`Normal::spread`]) — a plane that can be matched.
    planar: Vec<bool>,
    /// Normals point towards the station's scanner.
    oriented: bool,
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
/// Smallest ratio of the in-plane spreads of a planar neighbourhood: a row of centroids along a rail, a
/// post or an edge has a tiny surface variation too, but no defined normal about its own axis.
const MIN_SPREAD_RATIO: f64 = 0.15;
/// How many samples per pair the overlap search tries, in pair budgets: enough that a pair overlapping
/// by a few per cent still fills its budget, without searching every centroid of a million-point station.
const OVERLAP_SCAN: usize = 12;
/// Lever arm that turns a rotation into a displacement when rotations and translations are compared
/// (degeneracy test, convergence): 10 m, the scale of a station's overlap with its neighbours.
pub const LEVER: f64 = 10.0;
/// Largest standard error (m, rotations at [`LEVER`]) of a direction the overlap is trusted to fix: above
/// it the initial pose (GNSS, targets: a few centimetres) is the better estimate and the direction is held.
pub const MAX_STD: f64 = 0.005;

impl Surface {
    /// Builds a level from body-frame points (already voxel centroids); `None` when fewer than 10 points.
    /// With `viewpoint` (the scanner, body coordinates) every normal is turned to face it.
    pub fn build(points: Vec<[f64; 3]>, k: usize, viewpoint: Option<V3>) -> Option<Surface> {
        if points.len() < 10 {
            return None;
        }
        let index = Index::new(&points, [0.0; 3])?;
        let mut normals = normals::estimate(&points, &index, k);
        if let Some(v) = viewpoint {
            normals.par_iter_mut().zip(&points).for_each(|(n, p)| {
                if V3::from(n.n).dot(&(v - V3::from(*p))) < 0.0 {
                    n.n = n.n.map(|c| -c);
                }
            });
        }
        let planar: Vec<bool> =
            normals.iter().map(|n| n.variation < MAX_VARIATION && n.spread > MIN_SPREAD_RATIO).collect();
        let samples = (0..points.len() as u32).filter(|&i| planar[i as usize]).collect();
        let lo = points.iter().fold(V3::repeat(f64::INFINITY), |m, p| m.inf(&V3::from(*p)));
        let hi = points.iter().fold(V3::repeat(f64::NEG_INFINITY), |m, p| m.sup(&V3::from(*p)));
        Some(Surface { points, normals, index, samples, planar, oriented: viewpoint.is_some(), lo, hi })
    }

    /// A surface with no samples and no points anyone can match (a station too small for a level).
    pub fn empty() -> Result<Surface> {
        let points: Vec<[f64; 3]> = (0..10).map(|i| [i as f64 * 1e3, 0.0, 0.0]).collect();
        let index = Index::new(&points, [0.0; 3])
            .ok_or_else(|| Error::internal("registration: no neighbour index of ten distinct points"))?;
        let normals = vec![Normal::NONE; points.len()];
        Ok(Surface {
            points,
            normals,
            index,
            samples: Vec::new(),
            planar: vec![false; 10],
            oriented: false,
            lo: V3::zeros(),
            hi: V3::zeros(),
        })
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

    /// The nearest planar point within `max_d` of body point `q` whose normal agrees with `n` (body
    /// frame; sign-aware when both surfaces are oriented), by f64 distance, ties to the lower index.
    fn partner(&self, q: [f64; 3], n: &V3, oriented: bool, max_d: f64, buf: &mut Vec<u32>) -> Option<usize> {
        buf.clear();
        self.index.within(q, max_d, buf);
        let max_d2 = max_d * max_d;
        let mut best: Option<(f64, usize)> = None;
        for &m in buf.iter() {
            let m = m as usize;
            let nm = &self.normals[m];
            let c = V3::from(nm.n).dot(n);
            if !self.planar[m] || (if oriented { c } else { c.abs() }) < MIN_NORMAL_COS {
                continue;
            }
            let d = dist2(self.points[m], q);
            if d <= max_d2 && best.is_none_or(|(bd, bm)| d < bd || (d == bd && m < bm)) {
                best = Some((d, m));
            }
        }
        best.map(|(_, m)| m)
    }
}

fn inside(p: &V3, b: &(V3, V3)) -> bool {
    (0..3).all(|k| p[k] >= b.0[k] && p[k] <= b.1[k])
}

/// One kept correspondence: source sample, world points, target normal, residual.
#[derive(Clone, Copy)]
struct Match {
    p: V3,
    q: V3,
    n: V3,
    r: f64,
}

/// The correspondence of source sample `s` of `src` (at `pi`) in `dst` (at `pj`), if any.
fn pair_up(src: &Surface, pi: &Iso, dst: &Surface, pj: &Iso, s: u32, max_d: f64, buf: &mut Vec<u32>) -> Option<Match> {
    let p = pi * Point3::from(src.points[s as usize]);
    let in_j = pj.inverse_transform_point(&p);
    let ns = pj.rotation.inverse_transform_vector(&(pi.rotation * V3::from(src.normals[s as usize].n)));
    let m = dst.partner([in_j.x, in_j.y, in_j.z], &ns, src.oriented && dst.oriented, max_d, buf)?;
    let n = pj.rotation * V3::from(dst.normals[m].n);
    let q = pj * Point3::from(dst.points[m]);
    Some(Match { p: p.coords, q: q.coords, n, r: n.dot(&(p.coords - q.coords)) })
}

/// The samples of `src` with a partner in `dst`: the pair's overlap, in sample order.
/// At most `scan` samples, evenly spread ([`tried`]), are tried.
fn overlap(src: &Surface, pi: &Iso, dst: &Surface, pj: &Iso, max_d: f64, scan: usize) -> Vec<u32> {
    let b = dst.world_box(pj, max_d);
    tried(src, scan)
        .par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |buf, &s| {
            let p = (pi * Point3::from(src.points[s as usize])).coords;
            (inside(&p, &b) && pair_up(src, pi, dst, pj, s, max_d, buf).is_some()).then_some(s)
        })
        .flatten()
        .collect()
}

/// The samples of `src` the overlap search tries: every one, or an even `scan` of them.
fn tried(src: &Surface, scan: usize) -> Vec<u32> {
    let step = src.samples.len().div_ceil(scan).max(1);
    src.samples.iter().copied().step_by(step).collect()
}

fn matches(src: &Surface, pi: &Iso, dst: &Surface, pj: &Iso, samples: &[u32], max_d: f64) -> Vec<Match> {
    samples
        .par_iter()
        .with_min_len(256)
        .map_init(Vec::new, |buf, &s| pair_up(src, pi, dst, pj, s, max_d, buf))
        .flatten()
        .collect()
}

/// Tukey biweight.
#[inline]
fn tukey(r: f64, c: f64) -> f64 {
    let u = r / c;
    if u.abs() >= 1.0 { 0.0 } else { (1.0 - u * u).powi(2) }
}

/// What one level measured for one station as the source of correspondences.
#[derive(Debug, Clone, Default)]
pub struct Fit {
    /// Planar samples with a partner in at least one other station, and all planar samples.
    pub matched: usize,
    pub samples: usize,
    /// Inlier (non-zero weight) residuals of the last iteration: count and sum of squares, m².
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

/// A direction of the joint system the overlap does not determine (held at its value).
#[derive(Debug, Clone)]
pub struct Degenerate {
    /// Standard error the overlap would give it, m (rotations at [`LEVER`]); infinite for none at all.
    pub std: f64,
    /// Per station its part of the direction: (rotation axis × angle at [`LEVER`], translation).
    pub parts: Vec<(usize, V3, V3)>,
}

/// Result of iterating one level.
pub struct LevelRun {
    pub iterations: usize,
    /// Per station: overlap of the level, residuals of the last iteration.
    pub fits: Vec<Fit>,
    /// Directions held in the last iteration.
    pub degenerate: Vec<Degenerate>,
}

/// A registration target seen by two stations: its centre in each one's body frame. The pair's residual is
/// the 3-D gap between the two centres once both are placed; it enters the joint system like three
/// point-to-plane matches along the world axes, weighted by [`TIE_WEIGHT`] and `weight`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tie {
    pub a: usize,
    pub b: usize,
    pub in_a: V3,
    pub in_b: V3,
    /// Share of one target's weight (a target seen by m stations gives m(m−1)/2 ties of 2/m each).
    pub weight: f64,
}

/// What one tie weighs, in pair budgets of cloud matches: a quarter of a pair's whole overlap per axis.
/// A sphere centre fitted to hundreds of returns is good to a few tenths of a millimetre and independent
/// of the surfaces around it, whereas the cloud matches of a pair share their systematic errors (mixed
/// pixels on rails, centroids on curved faces): in the directions a pair's surfaces barely fix, those
/// errors would otherwise decide, and the targets must.
pub const TIE_WEIGHT: f64 = 0.25;

/// Robust scale assumed when a level has ties but no surface matches, m.
const TIES_ONLY_SIGMA: f64 = 1e-3;

/// A tie's two centres placed by `poses`, world axes.
fn tie_ends(t: &Tie, poses: &[Iso]) -> (V3, V3) {
    ((poses[t.a] * Point3::from(t.in_a)).coords, (poses[t.b] * Point3::from(t.in_b)).coords)
}

/// The gap between a tie's two centres, world axes.
pub fn tie_gap(t: &Tie, poses: &[Iso]) -> V3 {
    let (p, q) = tie_ends(t, poses);
    p - q
}

/// How one level is run.
#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    pub level: Level,
    /// Correspondence samples per ordered pair of stations at most.
    pub pair_samples: usize,
    pub max_iterations: usize,
}

type Block = (SMatrix<f64, 12, 12>, SVector<f64, 12>);

/// Ordered pairs (i, j) of active stations, one of them free, whose boxes overlap.
fn pairs(surfaces: &[&Surface], poses: &[Iso], active: &[bool], free: &[bool], max_d: f64) -> Vec<(usize, usize)> {
    let n = surfaces.len();
    (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .filter(|&(i, j)| i != j && active[i] && active[j] && (free[i] || free[j]))
        .filter(|&(i, j)| {
            let (a, b) = (surfaces[i].world_box(&poses[i], max_d), surfaces[j].world_box(&poses[j], 0.0));
            (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
        })
        .collect()
}

/// Iterates one level until the largest update is below 1/400 of the voxel size (0.1 mm at 4 cm;
/// rotations at [`LEVER`]) or `max_iterations`. `active` stations take part, `free` ones move
/// (free ⊆ active); the poses are updated in place.
pub fn run_level(
    surfaces: &[&Surface],
    ties: &[Tie],
    poses: &mut [Iso],
    active: &[bool],
    free: &[bool],
    sch: Schedule,
) -> Result<LevelRun> {
    let n = surfaces.len();
    let level = sch.level;
    let pairs = pairs(surfaces, poses, active, free, level.max_distance);
    let scan = OVERLAP_SCAN * sch.pair_samples.max(1);
    let full: Vec<Vec<u32>> = pairs
        .iter()
        .map(|&(i, j)| overlap(surfaces[i], &poses[i], surfaces[j], &poses[j], level.max_distance, scan))
        .collect();
    let mut fits = overlap_fits(n, surfaces, active, &pairs, &full, scan);
    let thinned: Vec<Vec<u32>> = full
        .into_iter()
        .map(|s| {
            let step = s.len().div_ceil(sch.pair_samples.max(1)).max(1);
            s.into_iter().step_by(step).collect()
        })
        .collect();
    let mut iterations = 0;
    let mut degenerate = Vec::new();
    let tolerance = level.voxel / 400.0;
    while iterations < sch.max_iterations {
        iterations += 1;
        let found: Vec<Vec<Match>> = pairs
            .iter()
            .zip(&thinned)
            .map(|(&(i, j), s)| matches(surfaces[i], &poses[i], surfaces[j], &poses[j], s, level.max_distance))
            .collect();
        let mut abs: Vec<f64> = found.iter().flatten().map(|m| m.r.abs()).collect();
        let tied: Vec<&Tie> = ties.iter().filter(|t| active[t.a] && active[t.b] && (free[t.a] || free[t.b])).collect();
        if abs.is_empty() && tied.is_empty() {
            break;
        }
        // Targets alone (no surface matches) still place a station; the scale then only sets the
        // degeneracy threshold, at a scanner's noise.
        let sigma = if abs.is_empty() {
            TIES_ONLY_SIGMA
        } else {
            (1.4826 * crate::base::robust::median(&mut abs)).max(MIN_SIGMA)
        };
        let c = (4.685 * sigma).min(level.max_distance);
        residuals(&mut fits, &pairs, &found, c);
        let mut blocks: Vec<Block> = pairs
            .par_iter()
            .zip(&found)
            .map(|(&(i, j), ms)| {
                accumulate(ms, poses[i].translation.vector, poses[j].translation.vector, |m| tukey(m.r, c))
            })
            .collect();
        let mut all_pairs = pairs.clone();
        for t in tied {
            all_pairs.push((t.a, t.b));
            blocks.push(tie_block(t, poses, level.max_distance / 2.0, TIE_WEIGHT * sch.pair_samples as f64));
        }
        let Some((steps, held)) = solve(n, free, &all_pairs, &blocks, sigma) else { break };
        degenerate = held;
        let mut largest: f64 = 0.0;
        for (i, step) in steps.iter().enumerate() {
            let Some((w, v)) = step else { continue };
            let rot = UnitQuaternion::from_scaled_axis(*w);
            let t = poses[i].translation.vector + v;
            poses[i] = Iso::from_parts(Translation3::from(t), rot * poses[i].rotation);
            largest = largest.max(v.norm()).max(w.norm() * LEVER);
        }
        if largest < tolerance {
            break;
        }
    }
    Ok(LevelRun { iterations, fits, degenerate })
}

/// Per active station: the planar samples tried and how many found a partner in some other station.
fn overlap_fits(
    n: usize,
    surfaces: &[&Surface],
    active: &[bool],
    pairs: &[(usize, usize)],
    full: &[Vec<u32>],
    scan: usize,
) -> Vec<Fit> {
    let mut hit: Vec<Vec<bool>> = surfaces.iter().map(|s| vec![false; s.points.len()]).collect();
    for (&(i, _), s) in pairs.iter().zip(full) {
        for &k in s {
            hit[i][k as usize] = true;
        }
    }
    (0..n)
        .map(|i| {
            if active[i] {
                Fit {
                    samples: tried(surfaces[i], scan).len(),
                    matched: hit[i].iter().filter(|&&h| h).count(),
                    ..Fit::default()
                }
            } else {
                Fit::default()
            }
        })
        .collect()
}

/// Inlier residual counts and sums of one iteration, per source station.
fn residuals(fits: &mut [Fit], pairs: &[(usize, usize)], found: &[Vec<Match>], c: f64) {
    for f in fits.iter_mut() {
        f.inliers = 0;
        f.sum_r2 = 0.0;
    }
    for (&(i, _), ms) in pairs.iter().zip(found) {
        for m in ms.iter().filter(|m| m.r.abs() < c) {
            fits[i].inliers += 1;
            fits[i].sum_r2 += m.r * m.r;
        }
    }
}

/// A tie's block: its three axis residuals as matches, all weighted `weight` × Tukey of the gap's length
/// at `c` (a target matched wrongly, metres off, weighs nothing).
fn tie_block(t: &Tie, poses: &[Iso], c: f64, weight: f64) -> Block {
    let (p, q) = tie_ends(t, poses);
    let w = weight * t.weight * tukey((p - q).norm(), c);
    let axes = [V3::x(), V3::y(), V3::z()].map(|n| Match { p, q, n, r: n.dot(&(p - q)) });
    accumulate(&axes, poses[t.a].translation.vector, poses[t.b].translation.vector, |_| w)
}

/// The 12×12 normal-equation block of one ordered pair: unknowns (ω_i, v_i, ω_j, v_j) about the
/// stations' centres `ci`, `cj`; `weight` per match.
fn accumulate(ms: &[Match], ci: V3, cj: V3, weight: impl Fn(&Match) -> f64) -> Block {
    let mut h = SMatrix::<f64, 12, 12>::zeros();
    let mut g = SVector::<f64, 12>::zeros();
    for m in ms {
        let w = weight(m);
        if w == 0.0 {
            continue;
        }
        let a = (m.p - ci).cross(&m.n);
        let b = (m.q - cj).cross(&m.n);
        let j = SVector::<f64, 12>::from_column_slice(&[
            a.x, a.y, a.z, m.n.x, m.n.y, m.n.z, -b.x, -b.y, -b.z, -m.n.x, -m.n.y, -m.n.z,
        ]);
        h.ger(w, &j, &j, 1.0);
        g.axpy(w * m.r, &j, 1.0);
    }
    (h, g)
}

type Steps = Vec<Option<(V3, V3)>>;

/// Assembles and solves the joint system; per station `Some((ω, v))` for the free ones, and the
/// directions left out as undetermined (standard error σ/√λ above [`MAX_STD`]).
fn solve(
    n: usize,
    free: &[bool],
    pairs: &[(usize, usize)],
    blocks: &[Block],
    sigma: f64,
) -> Option<(Steps, Vec<Degenerate>)> {
    let slot: Vec<Option<usize>> = {
        let mut k = 0;
        free.iter()
            .map(|&f| {
                f.then(|| {
                    k += 1;
                    k - 1
                })
            })
            .collect()
    };
    let f = slot.iter().flatten().count();
    if f == 0 {
        return None;
    }
    // Unknowns y = (LEVER·ω, v) per station: H_y = S⁻¹ H S⁻¹, g_y = S⁻¹ g with S = diag(LEVER ×3, 1 ×3).
    let s = |r: usize| if r % 6 < 3 { 1.0 / LEVER } else { 1.0 };
    let mut h = DMatrix::<f64>::zeros(6 * f, 6 * f);
    let mut g = DVector::<f64>::zeros(6 * f);
    for (&(i, j), (bh, bg)) in pairs.iter().zip(blocks) {
        let ends = [(slot[i], 0usize), (slot[j], 6usize)];
        for &(a, oa) in &ends {
            let Some(a) = a else { continue };
            for r in 0..6 {
                g[6 * a + r] += bg[oa + r] * s(r);
            }
            for &(b, ob) in &ends {
                let Some(b) = b else { continue };
                for r in 0..6 {
                    for c in 0..6 {
                        h[(6 * a + r, 6 * b + c)] += bh[(oa + r, ob + c)] * s(r) * s(c);
                    }
                }
            }
        }
    }
    let e = SymmetricEigen::new(h);
    let threshold = (sigma / MAX_STD).powi(2);
    let mut y = DVector::<f64>::zeros(6 * f);
    let mut held = Vec::new();
    // Eigenvalues in ascending order, so the report lists the least determined first.
    let mut order: Vec<usize> = (0..6 * f).collect();
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    for k in order {
        let (lambda, v) = (e.eigenvalues[k], e.eigenvectors.column(k));
        if lambda >= threshold {
            y.axpy(-v.dot(&g) / lambda, &v, 1.0);
            continue;
        }
        let parts = (0..n)
            .filter_map(|i| {
                slot[i].map(|a| {
                    (
                        i,
                        V3::new(v[6 * a], v[6 * a + 1], v[6 * a + 2]),
                        V3::new(v[6 * a + 3], v[6 * a + 4], v[6 * a + 5]),
                    )
                })
            })
            .collect();
        held.push(Degenerate { std: if lambda > 0.0 { sigma / lambda.sqrt() } else { f64::INFINITY }, parts });
    }
    let steps = (0..n)
        .map(|i| {
            slot[i].map(|a| {
                (
                    V3::new(y[6 * a], y[6 * a + 1], y[6 * a + 2]) / LEVER,
                    V3::new(y[6 * a + 3], y[6 * a + 4], y[6 * a + 5]),
                )
            })
        })
        .collect();
    Some((steps, held))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m × 4 m plane of points at height `z`, centred on (`x`, 0).
    fn plane(x: f64, z: f64) -> Vec<[f64; 3]> {
        (0..40).flat_map(|i| (0..40).map(move |j| [x - 2.0 + i as f64 * 0.1, -2.0 + j as f64 * 0.1, z])).collect()
    }

    #[test]
    fn three_shared_targets_place_a_station_whose_surfaces_overlap_nothing() {
        // Two stations 100 m apart: their surfaces never pair, only the targets tie them.
        let a = Surface::build(plane(0.0, 0.0), 8, None).unwrap();
        let b = Surface::build(plane(100.0, 0.0), 8, None).unwrap();
        let targets = [V3::new(40.0, 5.0, 1.0), V3::new(50.0, -6.0, 2.0), V3::new(60.0, 4.0, 0.5)];
        let truth = Iso::identity();
        let start =
            Iso::from_parts(Translation3::new(0.03, -0.02, 0.01), UnitQuaternion::from_euler_angles(2e-4, -3e-4, 5e-4));
        // Station b's body frame is the world moved by its true pose (identity): centres as b measured them.
        let ties: Vec<Tie> = targets
            .iter()
            .map(|c| Tie {
                a: 0,
                b: 1,
                in_a: *c,
                in_b: truth.inverse_transform_point(&Point3::from(*c)).coords,
                weight: 1.0,
            })
            .collect();
        let mut poses = vec![Iso::identity(), start];
        let sch = Schedule { level: Level { voxel: 0.1, max_distance: 0.25 }, pair_samples: 1000, max_iterations: 20 };
        let run = run_level(&[&a, &b], &ties, &mut poses, &[true, true], &[false, true], sch).unwrap();
        assert!(run.iterations > 1);
        let moved = poses[1].translation.vector.norm();
        let turned = poses[1].rotation.angle();
        assert!(moved < 1e-6 && turned < 1e-8, "{moved} m, {turned} rad off after {} iterations", run.iterations);
        // Without the ties nothing pairs and the station stays where it started.
        let mut held = vec![Iso::identity(), start];
        run_level(&[&a, &b], &[], &mut held, &[true, true], &[false, true], sch).unwrap();
        assert_eq!(held[1], start);
    }
}
