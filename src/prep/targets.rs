//! Sphere registration targets in a station's cloud: found by their surface, fitted to their centre.
//!
//! Where stations share little surface (a deck station sees the ground stations' surfaces only on lamp
//! and railing posts; stations on opposite sides of a bridge mostly the girder soffit), cloud-to-cloud
//! ICP leaves the tie between them undetermined or biased by millimetres to centimetres. Surveys place
//! shared targets for exactly those set-ups; a sphere's centre is the same point from every side, so
//! each target seen by two stations ties them with a point-to-point constraint ([`super::icp::Tie`]).
//!
//! # Finding them
//! 1. Voxel centroids at a seventh of the radius and their PCA normals, turned towards the scanner.
//! 2. Every planar-enough centroid votes for a centre one radius behind it (`p − r·n`); votes are counted
//!    in cells of half a radius. A sphere's votes pile up in one cell; a plane's spread over a parallel
//!    plane, a cylinder's along its axis.
//! 3. Each local maximum of the votes is refined on the raw points within the radius + 2 cm: a
//!    Gauss–Newton fit of the centre with the radius held (known targets), Tukey-weighted, so mixed pixels
//!    at the limb and the stem fall out.
//! 4. A fit is a target when enough points sit on it, its residuals are scanner noise, and the points
//!    cover a cap (they do not line up in a band, as on a cylinder of the same radius).
//!
//! Without a scanner position (files already in a project frame) both sides of every normal vote.

use super::icp::V3;
use super::knn::Index;
use super::normals;
use rayon::prelude::*;
use std::collections::HashMap;

/// A target found in a cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    /// Centre, in the coordinates of the points given.
    pub centre: V3,
    /// Points on the sphere (inliers of the fit).
    pub points: usize,
    /// RMS of their radial residuals, m.
    pub rms: f64,
}

/// Fewest votes in a cell for a candidate, fewest inliers and the largest RMS for a target.
const MIN_VOTES: u32 = 15;
const MIN_POINTS: usize = 60;
const MAX_RMS: f64 = 0.003;
/// Largest surface variation of a voting centroid (a 1 cm patch of a 7 cm sphere has ≈ 0.01).
const MAX_VARIATION: f64 = 0.05;
/// A cap of half-angle ≥ ≈ 35° has a mean direction of at most 0.9; a band must be at least 0.3 as wide
/// across as along.
const MAX_MEAN_DIRECTION: f64 = 0.9;
const MIN_CAP_ROUNDNESS: f64 = 0.3;

/// The spheres of radius `radius` in `points`, by centre (x, then y, then z).
pub fn detect(points: &[[f64; 3]], viewpoint: Option<V3>, radius: f64) -> Vec<Sphere> {
    if points.len() < MIN_POINTS || !(radius > 0.0) {
        return Vec::new();
    }
    let Ok(c) = super::voxel::centroids(points, radius / 7.0) else { return Vec::new() };
    let Some(normals) = normals::estimate_on_grid(&c, 10) else { return Vec::new() };
    let cell = radius / 2.0;
    let key = |v: &V3| [v.x, v.y, v.z].map(|x| (x / cell).floor() as i64);
    let mut votes: HashMap<[i64; 3], (u32, V3)> = HashMap::new();
    for (p, n) in c.iter().zip(&normals) {
        if n.variation > MAX_VARIATION {
            continue;
        }
        let (p, n) = (V3::from(*p), V3::from(n.n));
        let sides: &[f64] = match viewpoint {
            Some(v) => {
                if n.dot(&(v - p)) >= 0.0 {
                    &[1.0]
                } else {
                    &[-1.0]
                }
            }
            None => &[1.0, -1.0],
        };
        for s in sides {
            let centre = p - n * (s * radius);
            let e = votes.entry(key(&centre)).or_insert((0, V3::zeros()));
            e.0 += 1;
            e.1 += centre;
        }
    }
    let candidates = peaks(&votes);
    let near = nearby(points, &candidates, radius + 0.02);
    let mut found: Vec<Sphere> =
        candidates.par_iter().zip(near).filter_map(|(c0, idx)| fit(points, &idx, *c0, radius)).collect();
    found.sort_by(|a, b| b.points.cmp(&a.points).then(a.centre.x.total_cmp(&b.centre.x)));
    let mut kept: Vec<Sphere> = Vec::new();
    for s in found {
        if kept.iter().all(|k| (k.centre - s.centre).norm() > radius) {
            kept.push(s);
        }
    }
    kept.sort_by(|a, b| {
        a.centre
            .x
            .total_cmp(&b.centre.x)
            .then(a.centre.y.total_cmp(&b.centre.y))
            .then(a.centre.z.total_cmp(&b.centre.z))
    });
    kept
}

/// Vote cells that are local maxima of their 27-cell block with enough votes; the mean vote of the block.
fn peaks(votes: &HashMap<[i64; 3], (u32, V3)>) -> Vec<V3> {
    let mut keys: Vec<&[i64; 3]> = votes.iter().filter(|(_, v)| v.0 >= MIN_VOTES).map(|(k, _)| k).collect();
    keys.sort();
    keys.into_iter()
        .filter_map(|k| {
            let (own, _) = votes[k];
            let (mut count, mut sum) = (0u32, V3::zeros());
            for d in block() {
                let q = [k[0] + d[0], k[1] + d[1], k[2] + d[2]];
                let Some(&(n, s)) = votes.get(&q) else { continue };
                // Strictly the largest, ties to the lower key, so one plateau gives one peak.
                if n > own || (n == own && q < *k) {
                    return None;
                }
                count += n;
                sum += s;
            }
            Some(sum / count as f64)
        })
        .collect()
}

fn block() -> impl Iterator<Item = [i64; 3]> {
    (-1..=1).flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| [x, y, z])))
}

/// Per candidate, the indices of the points within `reach` of it (each point to its nearest candidate).
fn nearby(points: &[[f64; 3]], candidates: &[V3], reach: f64) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); candidates.len()];
    let centres: Vec<[f64; 3]> = candidates.iter().map(|c| [c.x, c.y, c.z]).collect();
    let Some(index) = Index::new(&centres, super::knn::box_centre(&centres)) else { return out };
    let hits: Vec<(usize, usize)> = points
        .par_iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let (k, _) = index.nearest(*p);
            ((V3::from(*p) - candidates[k]).norm() <= reach).then_some((k, i))
        })
        .collect();
    for (k, i) in hits {
        out[k].push(i);
    }
    out
}

/// The sphere of radius `r` through the points `idx`, from the centre `c0`: Tukey-weighted Gauss–Newton
/// on the radial residuals; `None` unless it is a target (see the module docs).
fn fit(points: &[[f64; 3]], idx: &[usize], c0: V3, r: f64) -> Option<Sphere> {
    if idx.len() < MIN_POINTS {
        return None;
    }
    let pts: Vec<V3> = idx.iter().map(|&i| V3::from(points[i])).collect();
    let mut c = c0;
    let mut scale = 0.01;
    for _ in 0..20 {
        let res: Vec<f64> = pts.iter().map(|p| (p - c).norm() - r).collect();
        let mut abs: Vec<f64> = res.iter().map(|x| x.abs()).collect();
        scale = (1.4826 * crate::base::robust::median(&mut abs)).clamp(2e-4, 0.02);
        let k = 4.685 * scale;
        let (mut h, mut g) = (nalgebra::Matrix3::<f64>::zeros(), V3::zeros());
        for (p, e) in pts.iter().zip(&res) {
            let u = e / k;
            if u.abs() >= 1.0 {
                continue;
            }
            let w = (1.0 - u * u).powi(2);
            let j = -(p - c).try_normalize(1e-12).unwrap_or(V3::z());
            h += w * j * j.transpose();
            g += w * j * *e;
        }
        let step = h.try_inverse()? * g;
        c -= step;
        if step.norm() < 1e-6 {
            break;
        }
    }
    let inliers: Vec<&V3> = pts.iter().filter(|p| ((*p - c).norm() - r).abs() < 3.0 * scale.max(1e-3)).collect();
    if inliers.len() < MIN_POINTS {
        return None;
    }
    let rms = (inliers.iter().map(|p| ((*p - c).norm() - r).powi(2)).sum::<f64>() / inliers.len() as f64).sqrt();
    (rms <= MAX_RMS && covers_a_cap(&inliers, c)).then_some(Sphere { centre: c, points: inliers.len(), rms })
}

/// The directions from the centre to the points spread over a cap, not along a band.
fn covers_a_cap(pts: &[&V3], c: V3) -> bool {
    let dirs: Vec<V3> = pts.iter().filter_map(|p| (*p - c).try_normalize(1e-12)).collect();
    let mean = dirs.iter().sum::<V3>() / dirs.len() as f64;
    if mean.norm() > MAX_MEAN_DIRECTION {
        return false;
    }
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for d in &dirs {
        let e = d - mean;
        cov += e * e.transpose();
    }
    let mut ev: Vec<f64> = cov.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    // The two largest spreads are the cap's tangential ones; a band has one much smaller than the other.
    ev[2] > 0.0 && ev[1] / ev[2] >= MIN_CAP_ROUNDNESS
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the part of a sphere facing `eye`, on a grid of directions from it, with a little noise.
    fn visible_sphere(c: V3, r: f64, eye: V3, step: f64, seed: &mut u64) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        let axis = (c - eye).normalize();
        let u = axis.cross(&V3::z()).normalize();
        let v = axis.cross(&u);
        let half = (r / (c - eye).norm()).asin();
        let n = (2.0 * half / step).ceil() as i64;
        for i in -n..=n {
            for j in -n..=n {
                let d = (axis + u * (i as f64 * step) + v * (j as f64 * step)).normalize();
                // Ray–sphere: |eye + t d − c| = r, nearest t.
                let oc = eye - c;
                let b = oc.dot(&d);
                let disc = b * b - (oc.norm_squared() - r * r);
                if disc < 0.0 {
                    continue;
                }
                *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let noise = ((*seed >> 40) as f64 / (1u64 << 24) as f64 - 0.5) * 0.002;
                let t = -b - disc.sqrt() + noise;
                let p = eye + d * t;
                out.push([p.x, p.y, p.z]);
            }
        }
        out
    }

    #[test]
    fn finds_the_sphere_centres_among_planes_and_a_cylinder_of_the_same_radius() {
        let eye = V3::new(0.0, 0.0, 1.5);
        let r = 0.0725;
        let truths = [V3::new(12.0, 3.0, 2.0), V3::new(20.0, -4.0, 1.0)];
        let mut seed = 7;
        let mut pts = Vec::new();
        for c in truths {
            pts.extend(visible_sphere(c, r, eye, 0.004 / (c - eye).norm(), &mut seed));
        }
        // A ground plane and a wall, 1 cm apart, and a vertical cylinder of the target's radius.
        for i in 0..400 {
            for j in 0..100 {
                pts.push([2.0 + i as f64 * 0.05, -2.5 + j as f64 * 0.05, 0.0]);
                pts.push([30.0, -10.0 + i as f64 * 0.05, j as f64 * 0.03]);
            }
        }
        for k in 0..300 {
            for a in 0..24 {
                let t = std::f64::consts::PI * (0.5 + a as f64 / 24.0);
                pts.push([8.0 + r * t.cos(), -3.0 + r * t.sin(), k as f64 * 0.01]);
            }
        }
        let found = detect(&pts, Some(eye), r);
        assert_eq!(found.len(), 2, "{found:?}");
        for (s, c) in found.iter().zip(truths) {
            assert!((s.centre - c).norm() < 3e-4, "{s:?} vs {c:?}");
            assert!(s.points > 200 && s.rms < 1e-3, "{s:?}");
        }
    }
}
