//! Cleaning a scan: outlier filters, then voxel downsampling; every step says how many points it removed.
//!
//! In order (each step sees the survivors of the previous one; downsampling comes last so the filters
//! judge the full density):
//! 1. **Statistical outlier removal** (as Open3D's `remove_statistical_outlier`, PCL's
//!    `StatisticalOutlierRemoval`): per point the mean distance to its k nearest neighbours; points whose
//!    mean exceeds μ + σ-multiplier · std of all means are removed. Scattered returns and mixed pixels go.
//! 2. **Radius outlier removal**: points with fewer than N other points within R are removed.
//! 3. **Small-cluster removal** (Geomagic's "filter noise" / disconnected components): connected components
//!    of the graph linking points closer than R (union-find); components under N points are removed —
//!    birds, dust, a passing person: dense but detached. Where the scan is sparser than R (far from every
//!    station) a removed point links over twice its own sampling spacing and comes back when that joins
//!    it to a kept point or to N others (`rescue_sparse`).
//! 4. **Voxel downsampling**: one point per occupied voxel, the measured point nearest the voxel centroid
//!    ([`super::voxel::representatives`]), so the output is a subset with every attribute kept.
//!
//! Neighbour search: the statistical filter's k nearest come from one exact whole-cloud pass of
//! [`knn::Grid`] on the integer 10 µm coordinates; the radius and cluster filters use a k-d tree
//! ([`super::knn::Index`], f32 offsets from the cloud's centre). Queries run
//! in parallel and results are collected in point order, so the output is the same for any thread count.

use super::knn::{self, Index};
use super::voxel;
use crate::base::sets::Sets;
use crate::cloud::{PointCloud, QUANTUM};
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// Which cleaning steps run, with their parameters (`None` skips a step).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CleanOptions {
    /// Statistical outlier removal: (k neighbours, σ multiplier).
    pub sor: Option<(usize, f64)>,
    /// Radius outlier removal: (radius m, minimum neighbours).
    pub radius: Option<(f64, usize)>,
    /// Small-cluster removal: (link radius m, minimum points per component).
    pub min_cluster: Option<(f64, usize)>,
    /// Voxel downsampling: voxel size, m.
    pub voxel: Option<f64>,
}

impl Default for CleanOptions {
    fn default() -> Self {
        Self::from_config(&crate::config::Clean::default())
    }
}

impl CleanOptions {
    /// From the `[clean]` configuration section (a zero switches a step off).
    pub fn from_config(c: &crate::config::Clean) -> CleanOptions {
        CleanOptions {
            sor: (c.sor_k > 0).then_some((c.sor_k, c.sor_sigma)),
            radius: (c.radius > 0.0 && c.radius_min_neighbours > 0).then_some((c.radius, c.radius_min_neighbours)),
            min_cluster: (c.cluster_radius > 0.0 && c.cluster_min_points > 1)
                .then_some((c.cluster_radius, c.cluster_min_points)),
            voxel: (c.voxel > 0.0).then_some(c.voxel),
        }
    }

    /// Refuses parameters no step can work with, naming the step.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: String| Err(Error::Usage(format!("clean: {what}")));
        if let Some((k, s)) = self.sor
            && !((1..=1000).contains(&k) && s.is_finite() && s > 0.0)
        {
            return bad(format!("statistical filter k = {k} (1–1000), σ multiplier {s} (> 0)"));
        }
        for (what, p) in [("radius filter", self.radius), ("cluster filter", self.min_cluster)] {
            if let Some((r, n)) = p
                && (!(r.is_finite() && r > 0.0) || n == 0 || n > 1_000_000)
            {
                return bad(format!("{what} radius {r} m (> 0) and count {n} (1–10⁶)"));
            }
        }
        if let Some(v) = self.voxel.filter(|v| !(v.is_finite() && *v >= QUANTUM)) {
            return bad(format!("voxel size {v} m (≥ 10 µm)"));
        }
        Ok(())
    }
}

/// What one step did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    /// `statistical`, `radius`, `min_cluster` or `voxel`.
    pub step: String,
    /// The parameters, readable.
    pub parameters: String,
    /// Points going into the step.
    pub before: usize,
    /// Points the step took out (for the voxel step: merged into their voxel's representative).
    pub removed: usize,
    /// For the statistical filter: the distance threshold it derived, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// For the cluster filter: components found and removed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub components: Option<(usize, usize)>,
}

/// What cleaning did to a cloud, step by step (`asbuilt clean` prints and writes it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CleanReport {
    /// Points of the input cloud.
    pub input: usize,
    /// Points of the cleaned cloud.
    pub output: usize,
    /// The steps that ran, in order (switched-off steps are absent).
    pub steps: Vec<StepReport>,
}

impl CleanReport {
    /// Points removed by all steps together.
    pub fn removed(&self) -> usize {
        self.input - self.output
    }
}

/// A cleaned cloud and what was removed.
#[derive(Debug, Clone)]
pub struct Cleaned {
    /// The kept points, every attribute kept with them.
    pub cloud: PointCloud,
    /// What each step removed.
    pub report: CleanReport,
}

/// Runs the configured steps in order.
pub fn clean(cloud: &PointCloud, opts: &CleanOptions) -> Result<Cleaned> {
    opts.validate()?;
    let mut current = cloud.clone();
    let mut steps = Vec::new();
    let mut step =
        |current: &mut PointCloud, name: &str, parameters: String, keep: Vec<usize>, threshold, components| {
            steps.push(StepReport {
                step: name.into(),
                parameters,
                before: current.len(),
                removed: current.len() - keep.len(),
                threshold,
                components,
            });
            *current = current.select(&keep);
        };
    if let Some((k, sigma)) = opts.sor {
        let (keep, threshold) = statistical(&current, k, sigma);
        step(&mut current, "statistical", format!("k = {k}, σ × {sigma}"), keep, Some(threshold), None);
    }
    if let Some((r, n)) = opts.radius {
        let keep = radius(&current, r, n);
        step(&mut current, "radius", format!("≥ {n} neighbours within {r} m"), keep, None, None);
    }
    if let Some((r, n)) = opts.min_cluster {
        let (keep, found, dropped) = min_cluster(&current, r, n);
        step(
            &mut current,
            "min_cluster",
            format!("components of ≥ {n} points linked within {r} m"),
            keep,
            None,
            Some((found, dropped)),
        );
    }
    if let Some(v) = opts.voxel {
        let keep = voxel::representatives(&current, v)?;
        step(&mut current, "voxel", format!("{v} m voxels, point nearest each centroid"), keep, None, None);
    }
    Ok(Cleaned { report: CleanReport { input: cloud.len(), output: current.len(), steps }, cloud: current })
}

/// Local f64 point `i` (metres from the frame origin).
#[inline]
fn at(raw: &[[i32; 3]], i: usize) -> [f64; 3] {
    raw[i].map(|v| v as f64 * QUANTUM)
}

/// The k-d tree of a cloud around its box centre.
fn index(cloud: &PointCloud) -> Option<Index> {
    let raw = cloud.raw();
    let b = cloud.bounds()?;
    let o = cloud.frame().origin();
    let c = [0, 1, 2].map(|k| (b.min[k] + b.max[k]) / 2.0 - o[k]);
    let pts: Vec<[f32; 3]> = raw.par_iter().map(|p| [0, 1, 2].map(|k| (p[k] as f64 * QUANTUM - c[k]) as f32)).collect();
    Index::from_f32(&pts, c)
}

/// Statistical outlier removal: the kept indices (ascending) and the distance threshold.
///
/// The k nearest of every point come from one whole-cloud [`knn::Grid`] pass over the exact integer
/// coordinates (a point's duplicates count as neighbours at distance 0, as in Open3D and PCL).
pub fn statistical(cloud: &PointCloud, k: usize, sigma: f64) -> (Vec<usize>, f64) {
    let Some(grid) = knn::Grid::from_quanta(cloud.raw(), QUANTUM) else {
        return ((0..cloud.len()).collect(), f64::NAN);
    };
    let q = grid.quantum();
    let mean: Vec<f64> = grid
        .map_knn_distances(k, |_, nb| nb.iter().map(|&d| (d as f64).sqrt()).sum::<f64>() * q / nb.len().max(1) as f64);
    // Sequential sums: the same bits whatever the thread count.
    let n = mean.len() as f64;
    let mu = mean.iter().sum::<f64>() / n;
    let var = mean.iter().map(|m| (m - mu) * (m - mu)).sum::<f64>() / (n - 1.0).max(1.0);
    let threshold = mu + sigma * var.sqrt();
    ((0..mean.len()).filter(|&i| mean[i] <= threshold).collect(), threshold)
}

/// Radius outlier removal: indices of the points with at least `n` others within `r`.
pub fn radius(cloud: &PointCloud, r: f64, n: usize) -> Vec<usize> {
    let Some(tree) = index(cloud) else { return Vec::new() };
    let raw = cloud.raw();
    // Counting in the tree's f32 offsets; a neighbour within 15 µm of the radius may count either way.
    let keep: Vec<bool> = (0..raw.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| tree.count_within(at(raw, i), r, n + 1) > n)
        .collect();
    (0..raw.len()).filter(|&i| keep[i]).collect()
}

/// Small-cluster removal: kept indices, components found, components removed.
///
/// The components of the graph linking points at most `r` apart, on a grid of cubes of side r/√3 (exact
/// integer coordinates): the points of one cube are all linked to each other, so components are unions of
/// cubes, and two cubes (at most two apart on every axis) are joined when any pair of their points is
/// within `r`. The cube pairs inside one 3×3×3 block are tested first; the outer ones only when the two
/// cubes are not already in one component, which on a dense surface is nearly never.
pub fn min_cluster(cloud: &PointCloud, r: f64, n: usize) -> (Vec<usize>, usize, usize) {
    let (keep, found, dropped) = fixed_radius_components(cloud, r, n);
    let (keep, rescued, still) = rescue_sparse(cloud, keep, r, n);
    (keep, found - dropped + rescued + still, still)
}

/// Components linked within the fixed radius `r`: the kept indices (ascending), the number of components
/// and the number of those under `n` points.
fn fixed_radius_components(cloud: &PointCloud, r: f64, n: usize) -> (Vec<usize>, usize, usize) {
    let raw = cloud.raw();
    if raw.is_empty() {
        return (Vec::new(), 0, 0);
    }
    let Some(cubes) = Cubes::new(raw, r) else { return min_cluster_tree(cloud, r, n) };
    let mut sets = Sets::new(cubes.len());
    let near: Vec<[i64; 3]> = offsets(1);
    let far: Vec<[i64; 3]> =
        offsets(2).into_iter().filter(|d| d.iter().any(|v| v.abs() == 2) && cubes.may_link(*d)).collect();
    for (pass, offs) in [near, far].iter().enumerate() {
        let roots: Vec<u32> = (0..cubes.len() as u32).map(|c| sets.root(c)).collect();
        let links: Vec<Vec<u32>> = (0..cubes.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|a| {
                offs.iter()
                    .filter_map(|d| cubes.find(a, *d))
                    .filter(|&b| pass == 0 || roots[a] != roots[b as usize])
                    .filter(|&b| cubes.linked(a, b as usize))
                    .collect()
            })
            .collect();
        for (a, bs) in links.into_iter().enumerate() {
            for b in bs {
                sets.join(a as u32, b);
            }
        }
    }
    let mut size = vec![0usize; cubes.len()];
    let roots: Vec<u32> = (0..cubes.len() as u32).map(|c| sets.root(c)).collect();
    for c in 0..cubes.len() {
        size[roots[c] as usize] += cubes.count(c);
    }
    let found = size.iter().filter(|&&s| s > 0).count();
    let dropped = size.iter().filter(|&&s| s > 0 && s < n).count();
    let mut keep: Vec<usize> = (0..cubes.len())
        .filter(|&c| size[roots[c] as usize] >= n)
        .flat_map(|c| cubes.members(c).iter().map(|&i| i as usize))
        .collect();
    keep.par_sort_unstable();
    (keep, found, dropped)
}

/// Link radius of a point in sampling spacings (its distance to its [`SPACING_NEIGHBOUR`]-th nearest
/// neighbour): a surface sampled that coarsely is still one surface.
const SPARSE_LINK: f64 = 2.0;
/// The neighbour whose distance measures a point's sampling spacing (the 4th: across a scan grid's diagonal).
const SPACING_NEIGHBOUR: usize = 4;

/// Gives back the points of small components that are only small because the scan is sparse there: a
/// fixed link radius cuts a surface far from every station (a pier at 60 m under a 0.19° step is sampled
/// every 0.2 m) into pieces of a few points each, and would drop it whole (the foreign p3 case lost 621 k
/// of 2.6 M points, its end piers and walls among them). Each dropped point links within the larger of `r`
/// and [`SPARSE_LINK`] times its own sampling spacing; a point so linked to a kept point is kept, and
/// dropped points so linked among themselves are kept when their component reaches `n`. Dense detached
/// clusters (birds, dust, a passer-by) have a small spacing, keep the radius `r` and still go. Returns
/// the kept indices (ascending), the number of components of dropped points given back (standing alone
/// or joined to a kept one) and the number still dropped.
fn rescue_sparse(cloud: &PointCloud, keep: Vec<usize>, r: f64, n: usize) -> (Vec<usize>, usize, usize) {
    let raw = cloud.raw();
    if keep.len() == raw.len() {
        return (keep, 0, 0);
    }
    let Some(tree) = index(cloud) else { return (keep, 0, 0) };
    let mut kept = vec![false; raw.len()];
    keep.iter().for_each(|&i| kept[i] = true);
    let dropped: Vec<usize> = (0..raw.len()).filter(|&i| !kept[i]).collect();
    let slot: std::collections::HashMap<usize, u32> = dropped.iter().enumerate().map(|(k, &i)| (i, k as u32)).collect();
    let links: Vec<Vec<u32>> = dropped
        .par_iter()
        .map(|&i| {
            let p = at(raw, i);
            let spacing = tree.knn(p, SPACING_NEIGHBOUR + 1).last().map_or(0.0, |&j| knn::dist2(p, at(raw, j)).sqrt());
            let mut out = Vec::new();
            tree.within(p, r.max(SPARSE_LINK * spacing), &mut out);
            out
        })
        .collect();
    let mut sets = Sets::new(dropped.len());
    let mut attached = vec![false; dropped.len()];
    for (k, js) in links.iter().enumerate() {
        for &j in js {
            match slot.get(&(j as usize)) {
                Some(&m) => sets.join(k as u32, m),
                None => attached[k] = true,
            }
        }
    }
    let roots: Vec<u32> = (0..dropped.len() as u32).map(|k| sets.root(k)).collect();
    let (mut size, mut anchored) = (vec![0usize; dropped.len()], vec![false; dropped.len()]);
    for (k, &root) in roots.iter().enumerate() {
        size[root as usize] += 1;
        anchored[root as usize] |= attached[k];
    }
    let back = |k: usize| anchored[roots[k] as usize] || size[roots[k] as usize] >= n;
    let alone = |k: usize| roots[k] as usize == k && !anchored[k];
    let rescued = (0..dropped.len()).filter(|&k| alone(k) && size[k] >= n).count();
    let still = (0..dropped.len()).filter(|&k| alone(k) && size[k] < n).count();
    let mut out = keep;
    out.extend((0..dropped.len()).filter(|&k| back(k)).map(|k| dropped[k]));
    out.par_sort_unstable();
    (out, rescued, still)
}

/// Forward offsets (lexicographically after zero) of the (2h+1)³ block.
fn offsets(h: i64) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for dx in -h..=h {
        for dy in -h..=h {
            for dz in -h..=h {
                if [dx, dy, dz] > [0, 0, 0] {
                    out.push([dx, dy, dz]);
                }
            }
        }
    }
    out
}

/// Points grouped by cube of side r/√3 (row-major cube keys, sorted).
struct Cubes<'a> {
    raw: &'a [[i32; 3]],
    /// Cube coordinates of every occupied cube, ascending.
    keys: Vec<[i64; 3]>,
    /// Members of cube c: `members[start[c]..start[c + 1]]` (input indices).
    start: Vec<usize>,
    members: Vec<u32>,
    side: i64,
    r2: i64,
}

impl<'a> Cubes<'a> {
    /// `None` when the radius is below two quanta or the cloud holds 2³² points or more.
    fn new(raw: &'a [[i32; 3]], r: f64) -> Option<Cubes<'a>> {
        let rq = r / QUANTUM;
        let side = (rq / 3f64.sqrt()).floor() as i64;
        if side < 1 || raw.len() >= u32::MAX as usize || !(rq < 4e9) {
            return None;
        }
        let r2 = (rq * rq).floor() as i64;
        let mut keyed: Vec<([i64; 3], u32)> =
            raw.par_iter().enumerate().map(|(i, p)| (p.map(|v| (v as i64).div_euclid(side)), i as u32)).collect();
        keyed.par_sort_unstable();
        let mut keys = Vec::new();
        let mut start = Vec::new();
        for (i, (k, _)) in keyed.iter().enumerate() {
            if i == 0 || keyed[i - 1].0 != *k {
                keys.push(*k);
                start.push(i);
            }
        }
        start.push(keyed.len());
        Some(Cubes { raw, keys, start, members: keyed.into_iter().map(|(_, i)| i).collect(), side, r2 })
    }

    fn len(&self) -> usize {
        self.keys.len()
    }

    fn count(&self, c: usize) -> usize {
        self.start[c + 1] - self.start[c]
    }

    fn members(&self, c: usize) -> &[u32] {
        &self.members[self.start[c]..self.start[c + 1]]
    }

    /// Whether cubes `d` apart can hold two points within r at all.
    fn may_link(&self, d: [i64; 3]) -> bool {
        d.iter().map(|v| ((v.abs() - 1).max(0) * self.side).pow(2)).sum::<i64>() <= self.r2
    }

    /// The occupied cube at offset `d` from cube `a`.
    fn find(&self, a: usize, d: [i64; 3]) -> Option<u32> {
        let k = [0, 1, 2].map(|i| self.keys[a][i] + d[i]);
        self.keys.binary_search(&k).ok().map(|b| b as u32)
    }

    /// Whether some point of cube `a` and some point of cube `b` are at most r apart. Points of each
    /// cube farther than r from the other cube's box are skipped first.
    fn linked(&self, a: usize, b: usize) -> bool {
        let close = |c: usize, other: usize| -> Vec<[i64; 3]> {
            let lo = self.keys[other].map(|v| v * self.side);
            self.members(c)
                .iter()
                .map(|&i| self.raw[i as usize].map(|v| v as i64))
                .filter(|p| {
                    (0..3).map(|k| (lo[k] - p[k]).max(p[k] - (lo[k] + self.side - 1)).max(0).pow(2)).sum::<i64>()
                        <= self.r2
                })
                .collect()
        };
        let (pa, pb) = (close(a, b), close(b, a));
        pa.iter().any(|p| pb.iter().any(|q| (0..3).map(|k| (p[k] - q[k]).pow(2)).sum::<i64>() <= self.r2))
    }
}

/// [`min_cluster`] by k-d tree radius queries, for radii under two quanta.
fn min_cluster_tree(cloud: &PointCloud, r: f64, n: usize) -> (Vec<usize>, usize, usize) {
    let Some(tree) = index(cloud) else { return (Vec::new(), 0, 0) };
    let raw = cloud.raw();
    let mut sets = Sets::new(raw.len());
    const CHUNK: usize = 1 << 15;
    for start in (0..raw.len()).step_by(CHUNK) {
        let end = (start + CHUNK).min(raw.len());
        let links: Vec<Vec<u32>> = (start..end)
            .into_par_iter()
            .map(|i| {
                let mut out = Vec::new();
                tree.within(at(raw, i), r, &mut out);
                out.retain(|&j| (j as usize) > i);
                out
            })
            .collect();
        for (i, js) in (start..end).zip(links) {
            for j in js {
                sets.join(i as u32, j);
            }
        }
    }
    let roots: Vec<u32> = (0..raw.len() as u32).map(|i| sets.root(i)).collect();
    let mut size = vec![0u32; raw.len()];
    for &root in &roots {
        size[root as usize] += 1;
    }
    let found = size.iter().filter(|&&s| s > 0).count();
    let dropped = size.iter().filter(|&&s| s > 0 && (s as usize) < n).count();
    ((0..raw.len()).filter(|&i| size[roots[i] as usize] as usize >= n).collect(), found, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_components_equal_the_k_d_tree_components() {
        let mut h = 99u64;
        let mut f = || {
            h = h.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (h >> 11) as f64 / (1u64 << 53) as f64
        };
        // Sparse random points in a 4 m × 4 m × 1 m box: many components of every size near r = 0.1 m.
        let pts: Vec<[f64; 3]> =
            (0..3000).map(|_| [500_000.0 + 4.0 * f(), 6_600_000.0 + 4.0 * f(), 150.0 + f()]).collect();
        let c = PointCloud::from_world(&pts).unwrap();
        for (r, n) in [(0.1, 5), (0.2, 50), (0.05, 2)] {
            assert_eq!(fixed_radius_components(&c, r, n), min_cluster_tree(&c, r, n), "r = {r}, n = {n}");
        }
    }

    #[test]
    fn sparse_surfaces_stay_and_dense_detached_clusters_go() {
        // A wall sampled every 0.3 m (a far pier: every point its own component at r = 0.1 m), a dense
        // plane sampled every 2 cm, and 30 points within 3 cm of each other hanging 1 m in front of it (a
        // bird): the wall and the plane stay whole, the bird goes.
        let o = [500_000.0, 6_600_000.0, 150.0];
        let mut pts: Vec<[f64; 3]> = Vec::new();
        for i in 0..30 {
            for j in 0..30 {
                pts.push([o[0] + 20.0 + 0.3 * i as f64, o[1], o[2] + 0.3 * j as f64]);
            }
        }
        let wall = pts.len();
        for i in 0..50 {
            for j in 0..50 {
                pts.push([o[0] + 0.02 * i as f64, o[1], o[2] + 0.02 * j as f64]);
            }
        }
        let plane = pts.len() - wall;
        for k in 0..30 {
            let t = k as f64 / 30.0;
            pts.push([o[0] + 0.5 + 0.03 * t, o[1] + 1.0, o[2] + 0.5 + 0.03 * (1.0 - t)]);
        }
        let c = PointCloud::from_world(&pts).unwrap();
        let (keep, _, dropped) = min_cluster(&c, 0.1, 50);
        assert_eq!(keep, (0..wall + plane).collect::<Vec<_>>());
        assert_eq!(dropped, 1, "the bird is the one component dropped");
    }
}
