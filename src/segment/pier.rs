//! Piers: seeds at mid-clearance, then each pier followed slice by slice up to the soffit and down to the
//! ground or its footing.
//!
//! Why this way: half-way between the ground and the girder's underside nothing but piers stands (vehicles
//! and bushes are lower, the girder higher), so plan-connected clusters of points in that band are the
//! piers, one cluster per pier, even when two stand side by side on one footing. From there a pier is
//! followed through horizontal slices: a slice's points belong to it when they lie within a margin of the
//! convex outline of the slice before, so a flaring or battered pier is followed while a bush or the
//! foundation's mantle beside its foot is not swallowed (growth downwards is limited to a third of the
//! margin per slice, since clutter gathers at the foot). Convex outlines suit solid piers of any plan shape
//! (rectangular, round, oblong).

use super::grid::Grid;
use std::collections::BTreeMap;

/// A plan point in the cloud's local frame, m.
pub type P2 = [f64; 2];

/// A convex polygon, counter-clockwise.
#[derive(Debug, Clone, Default)]
pub struct Hull(pub Vec<P2>);

impl Hull {
    /// Convex hull of plan points.
    pub fn of(points: impl Iterator<Item = P2>) -> Hull {
        let p: Vec<P2> = points.collect();
        if p.len() < 3 {
            let mut q = p;
            q.dedup();
            return Hull(q);
        }
        Hull(crate::base::robust::convex_hull(&p).into_iter().map(|i| p[i]).collect())
    }

    /// Distance outside the polygon (max over edges of the signed distance; ≤ 0 inside). Slightly under-
    /// states the distance off a vertex, which only widens the margin at corners.
    pub fn outside(&self, q: P2) -> f64 {
        let h = &self.0;
        match h.len() {
            0 => f64::INFINITY,
            1 => (q[0] - h[0][0]).hypot(q[1] - h[0][1]),
            _ => {
                let mut d = f64::NEG_INFINITY;
                for k in 0..h.len() {
                    let (a, b) = (h[k], h[(k + 1) % h.len()]);
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let l = ex.hypot(ey);
                    if l > 0.0 {
                        d = d.max(((q[0] - a[0]) * ey - (q[1] - a[1]) * ex) / l);
                    }
                }
                if h.len() == 2 { d.abs() } else { d }
            }
        }
    }

    /// Plan area, m².
    pub fn area(&self) -> f64 {
        let h = &self.0;
        (0..h.len()).map(|k| h[k][0] * h[(k + 1) % h.len()][1] - h[(k + 1) % h.len()][0] * h[k][1]).sum::<f64>().abs()
            / 2.0
    }

    /// Mean of the vertices (not the area centroid: a point inside, for numbering and reports).
    pub fn centroid(&self) -> P2 {
        let n = self.0.len().max(1) as f64;
        [self.0.iter().map(|p| p[0]).sum::<f64>() / n, self.0.iter().map(|p| p[1]).sum::<f64>() / n]
    }

    /// Plan bounding box.
    pub fn bbox(&self) -> (P2, P2) {
        self.0.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
            ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
        })
    }
}

/// A pier found in the scan.
#[derive(Debug, Clone)]
pub struct TrackedPier {
    /// Points (indices into the cloud) of the pier, before the cut at the soffit.
    pub points: Vec<u32>,
    /// Outline of the lowest slice with points.
    pub bottom_hull: Hull,
    /// Bottom height of that slice (local z), m.
    pub bottom_z: f64,
    /// Outline of the seed band, for numbering and reports.
    pub seed_hull: Hull,
}

/// Seed clusters: plan-connected cells (of `cell` metres, at least three points each) holding points of
/// the band `[lo, hi]` of height above ground, whose points cover most of the band's height (a pier spans
/// it; junk in the air does not), and of which at least [`MIN_SEED_POINTS`] are `anchored` (under the
/// girder's footprint). The cells are finer than the main grid so that two piers a metre apart stay apart
/// even when mixed pixels hang between them.
///
/// Why clusters are anchored rather than cut at the footprint: the footprint holds the cells where the
/// girder was seen from below or above, and over an end pier the girder's end is seen from neither (the
/// pier itself hides the soffit above it, and no station sees the deck top there). On foreign p1 the
/// footprint stopped 1.2 m short of an end pier's outer face, and seeds cut there left the pier 0.55–0.9 m
/// short of that face in segmentation. A cluster that stands under the girder is kept whole; one that never reaches under it
/// (a tree, a lamp post beside the bridge) is no pier.
#[allow(clippy::too_many_arguments)] // the grid, per-point inputs and the band: one call site, all distinct
pub fn seeds(
    grid: &Grid,
    xyz: &[[f64; 3]],
    h: &[f64],
    candidate: &[bool],
    anchored: &[bool],
    [lo, hi]: [f64; 2],
    slice: f64,
    cell: f64,
) -> Vec<Vec<u32>> {
    let band: Vec<u32> = (0..grid.cell_count())
        .flat_map(|c| grid.points(c).iter().copied())
        .filter(|&i| candidate[i as usize] && h[i as usize] >= lo && h[i as usize] <= hi)
        .collect();
    let key = |i: u32| ((xyz[i as usize][0] / cell).floor() as i64, (xyz[i as usize][1] / cell).floor() as i64);
    let mut cells: BTreeMap<(i64, i64), Vec<u32>> = BTreeMap::new();
    for &i in &band {
        cells.entry(key(i)).or_default().push(i);
    }
    cells.retain(|_, v| v.len() >= 3);
    let mut seen: BTreeMap<(i64, i64), bool> = cells.keys().map(|&k| (k, false)).collect();
    let mut members: Vec<Vec<u32>> = Vec::new();
    for &k0 in cells.keys() {
        if seen[&k0] {
            continue;
        }
        seen.insert(k0, true);
        let (mut stack, mut m) = (vec![k0], Vec::new());
        while let Some(k) = stack.pop() {
            m.extend_from_slice(&cells[&k]);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let q = (k.0 + di, k.1 + dj);
                    if seen.get(&q) == Some(&false) {
                        seen.insert(q, true);
                        stack.push(q);
                    }
                }
            }
        }
        members.push(m);
    }
    let members = join_fragments(xyz, members);
    let bins = ((hi - lo) / slice).ceil().max(1.0) as usize;
    members
        .into_iter()
        .filter(|m| {
            let mut occupied = vec![false; bins];
            for &i in m {
                occupied[(((h[i as usize] - lo) / slice) as usize).min(bins - 1)] = true;
            }
            m.len() >= MIN_SEED_POINTS
                && occupied.iter().filter(|&&b| b).count() as f64 >= 0.6 * bins as f64
                && m.iter().filter(|&&i| anchored[i as usize]).count() >= MIN_SEED_POINTS
        })
        .map(|mut m| {
            m.sort_unstable();
            m
        })
        .collect()
}

/// Fewest points of a seed cluster.
const MIN_SEED_POINTS: usize = 20;

/// Steepest incidence at which a face still returns usable points, degrees. A face seen at incidence i
/// holds scan columns spaced s / cos i apart, s being the spacing along a column (range × angular step);
/// past about 80° a face returns too little (and too many mixed pixels) to be surveyed.
const MAX_INCIDENCE_DEG: f64 = 80.0;

/// Joins seed clusters that are scan columns of one face. A wall seen at a grazing angle is sampled in
/// columns farther apart than the seed cell, each its own cluster; the gap a face can show between its
/// columns follows from the sampling, which each cluster measures for itself: the median spacing of its
/// points (along a column) over cos [`MAX_INCIDENCE_DEG`]. Two seed-sized clusters are one element when
/// the larger of their two gaps bridges them, directly or through a chain of clusters (of any size) that
/// lie within their joint plan outline, each step of the chain shorter than that gap. Distinct piers stand
/// further apart than that: their gap is empty at every height, while a face's columns are a fraction of
/// the sampling apart. The link is measured, so a denser scan joins over shorter gaps and a sparse one
/// over longer.
///
/// Why chains: at a quarter of the reference density (foreign p4) a wall's two narrow end faces, seen
/// square on, are the only seed-sized clusters, and each long face between them returns columns of 3–13
/// points half a metre apart: one wall came out as two piers 8 m apart. Why within the pair's outline,
/// and stepped at the pair's gap: a small cluster measures its spacing from a handful of points spread
/// over the band's height (links up to 7 m on p4), so it sets no gap of its own, and a chain free to
/// wander would join twin walls through any strays between them.
fn join_fragments(xyz: &[[f64; 3]], members: Vec<Vec<u32>>) -> Vec<Vec<u32>> {
    if members.len() < 2 {
        return members;
    }
    let frags: Vec<Fragment> = members.iter().map(|m| Fragment::of(xyz, m)).collect();
    let big: Vec<usize> = (0..members.len()).filter(|&a| members[a].len() >= MIN_SEED_POINTS).collect();
    let mut sets = crate::base::sets::Sets::new(members.len());
    for (n, &a) in big.iter().enumerate() {
        for &b in &big[n + 1..] {
            let d = frags[a].link.max(frags[b].link);
            if d > 0.0 && sets.root(a as u32) != sets.root(b as u32) && chained(&frags, a, b, d) {
                sets.join(a as u32, b as u32);
            }
        }
    }
    let mut joined: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for (k, m) in members.into_iter().enumerate() {
        joined.entry(sets.root(k as u32)).or_default().extend(m);
    }
    joined.into_values().collect()
}

/// What [`join_fragments`] needs of one seed cluster.
struct Fragment {
    /// Plan points (z = 0).
    plan: Vec<[f64; 3]>,
    /// Widest gap between scan columns of the face it samples, m (0 when unmeasurable).
    link: f64,
    /// Plan bounding box.
    lo: P2,
    hi: P2,
    /// Plan k-d tree.
    index: Option<crate::prep::knn::Index>,
}

impl Fragment {
    fn of(xyz: &[[f64; 3]], m: &[u32]) -> Fragment {
        let pts: Vec<[f64; 3]> = m.iter().map(|&i| xyz[i as usize]).collect();
        let spacing = crate::prep::knn::Index::new(&pts, crate::prep::knn::box_centre(&pts)).and_then(|ix| {
            let mut d: Vec<f64> = pts
                .iter()
                .map(|&p| {
                    let nn = ix.knn(p, 2);
                    nn.iter().map(|&j| crate::prep::knn::dist2(p, pts[j])).fold(0.0, f64::max).sqrt()
                })
                .filter(|d| *d > 0.0)
                .collect();
            (!d.is_empty()).then(|| crate::base::robust::median(&mut d))
        });
        let plan: Vec<[f64; 3]> = pts.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let (lo, hi) = plan.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
            ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
        });
        let index = crate::prep::knn::Index::new(&plan, crate::prep::knn::box_centre(&plan));
        let link = spacing.map_or(0.0, |s| s / MAX_INCIDENCE_DEG.to_radians().cos());
        Fragment { plan, link, lo, hi, index }
    }

    /// Some point of `other` lies within `d` of this fragment in plan.
    fn near(&self, other: &Fragment, d: f64) -> bool {
        let apart = self.lo[0] > other.hi[0] + d
            || other.lo[0] > self.hi[0] + d
            || self.lo[1] > other.hi[1] + d
            || other.lo[1] > self.hi[1] + d;
        if apart {
            return false;
        }
        let (ix, pts) =
            if self.plan.len() >= other.plan.len() { (&self.index, &other.plan) } else { (&other.index, &self.plan) };
        ix.as_ref().is_some_and(|ix| pts.iter().any(|&p| (ix.nearest(p).1 as f64) < d * d))
    }
}

/// Fragments `a` and `b` are linked by steps shorter than `d` through fragments lying within `d / 2` of
/// their joint plan outline (the direct step included).
fn chained(frags: &[Fragment], a: usize, b: usize, d: f64) -> bool {
    if frags[a].near(&frags[b], d) {
        return true;
    }
    let outline = Hull::of(frags[a].plan.iter().chain(&frags[b].plan).map(|p| [p[0], p[1]]));
    let (lo, hi) = outline.bbox();
    let inside = |k: usize| {
        let f = &frags[k];
        f.lo[0] >= lo[0] - d
            && f.hi[0] <= hi[0] + d
            && f.lo[1] >= lo[1] - d
            && f.hi[1] <= hi[1] + d
            && f.plan.iter().all(|p| outline.outside([p[0], p[1]]) <= 0.5 * d)
    };
    let mut open: Vec<usize> = (0..frags.len()).filter(|&k| k != a && (k == b || inside(k))).collect();
    let mut front = vec![a];
    while let Some(k) = front.pop() {
        let (reached, rest): (Vec<usize>, Vec<usize>) = open.into_iter().partition(|&j| frags[k].near(&frags[j], d));
        if reached.contains(&b) {
            return true;
        }
        front.extend(reached);
        open = rest;
    }
    false
}

/// Follows one pier from its seed through slices of height `slice`, taking points of `pool` (not yet
/// taken by another pier) within `margin` of the previous slice's outline.
pub fn track(xyz: &[[f64; 3]], seed: &[u32], pool: &[u32], taken: &[bool], slice: f64, margin: f64) -> TrackedPier {
    let xy = |i: u32| [xyz[i as usize][0], xyz[i as usize][1]];
    let seed_hull = Hull::of(seed.iter().map(|&i| xy(i)));
    let (zlo, zhi) = seed
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| (a.min(xyz[i as usize][2]), b.max(xyz[i as usize][2])));
    let mut pool: Vec<u32> = pool.iter().copied().filter(|&i| !taken[i as usize]).collect();
    pool.sort_by(|&a, &b| xyz[a as usize][2].total_cmp(&xyz[b as usize][2]).then(a.cmp(&b)));
    let z_of = |i: u32| xyz[i as usize][2];
    let lo_idx = pool.partition_point(|&i| z_of(i) < zlo);
    let hi_idx = pool.partition_point(|&i| z_of(i) <= zhi);
    let seed_count = pool[lo_idx..hi_idx].iter().filter(|&&i| seed_hull.outside(xy(i)) <= margin).count().max(1) as f64;
    let per_slice = seed_count * slice / (zhi - zlo).max(slice);
    let min_count = (0.05 * per_slice).max(3.0) as usize;
    // Upwards from the seed band's bottom: the outline may grow by the whole margin per slice (flare towards
    // the girder). The band is followed slice by slice too, not taken against the seed's outline at once:
    // the band is a height above the ground, so over sloping ground it spans metres of height, and a wall
    // flaring within it leaves the seed outline (foreign p1's mid walls: the end faces 0.1–1.1 m outside
    // it over their top 3 m, those points left as noise). Within the band a thin slice never ends the pier.
    let mut points = Vec::new();
    let mut hull = seed_hull.clone();
    let mut k = lo_idx;
    let mut misses = 0;
    while k < pool.len() && misses < 2 {
        let z0 = z_of(pool[k]);
        let end = pool.partition_point(|&i| z_of(i) < z0 + slice).max(k + 1);
        let got: Vec<u32> = pool[k..end].iter().copied().filter(|&i| hull.outside(xy(i)) <= margin).collect();
        if got.len() >= min_count {
            hull = Hull::of(got.iter().map(|&i| xy(i)).chain(hull.0.iter().copied()));
            misses = 0;
        } else if end > hi_idx {
            misses += 1;
        }
        points.extend(got);
        k = end;
    }
    // Downwards: growth limited to a third of the margin per slice.
    let mut hull = seed_hull.clone();
    let (mut bottom_hull, mut bottom_z) = (seed_hull.clone(), zlo);
    let mut k = lo_idx;
    let mut misses = 0;
    while k > 0 && misses < 2 {
        let z1 = z_of(pool[k - 1]);
        let begin = pool.partition_point(|&i| z_of(i) <= z1 - slice).min(k - 1);
        let got: Vec<u32> = pool[begin..k].iter().copied().filter(|&i| hull.outside(xy(i)) <= margin / 3.0).collect();
        if got.len() >= min_count {
            let slice_hull = Hull::of(got.iter().map(|&i| xy(i)));
            hull = Hull::of(slice_hull.0.iter().copied().chain(hull.0.iter().copied()));
            bottom_hull = slice_hull;
            bottom_z = got.iter().map(|&i| z_of(i)).fold(f64::INFINITY, f64::min);
            misses = 0;
        } else {
            misses += 1;
        }
        points.extend(got);
        k = begin;
    }
    points.sort_unstable();
    TrackedPier { points, bottom_hull, bottom_z, seed_hull }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plan points of a wall face or end in the seed band (heights 5–9 m), as one seed cluster.
    fn column(xyz: &mut Vec<[f64; 3]>, plan: &[[f64; 2]], heights: &[f64]) -> Vec<u32> {
        let first = xyz.len() as u32;
        for p in plan {
            for &z in heights {
                xyz.push([p[0], p[1], z]);
            }
        }
        (first..xyz.len() as u32).collect()
    }

    /// Two twin walls 3 m apart across x, each 1.9 m thick and 8 m wide: their ends (seen square on, 0.1 m
    /// spacing) are the seed-sized clusters, and their long faces return columns of five points every
    /// 0.5 m, too few points to measure a gap of their own. Each wall's ends join through its faces; the
    /// walls stay apart although a stray three-point cluster hangs in the gap between them.
    #[test]
    fn wall_ends_join_through_face_columns_and_twin_walls_stay_apart() {
        let mut xyz = Vec::new();
        let dense: Vec<f64> = (0..=40).map(|k| 5.0 + 0.1 * k as f64).collect();
        let sparse = [5.0, 5.8, 6.6, 7.4, 8.2];
        let mut members = Vec::new();
        let mut ends = Vec::new();
        for (u0, u1) in [(-3.4, -1.5), (1.5, 3.4)] {
            let mut wall = Vec::new();
            for v in [-4.0, 4.0] {
                let plan: Vec<[f64; 2]> = (0..=19).map(|k| [u0 + (u1 - u0) * k as f64 / 19.0, v]).collect();
                wall.push(members.len());
                members.push(column(&mut xyz, &plan, &dense));
            }
            for u in [u0, u1] {
                for k in 0..16 {
                    members.push(column(&mut xyz, &[[u, -3.75 + 0.5 * k as f64]], &sparse));
                }
            }
            ends.push(wall);
        }
        members.push(column(&mut xyz, &[[0.0, 0.0], [0.05, 0.1], [0.1, 0.0]], &[7.0]));
        let first: Vec<u32> = members.iter().map(|m| m[0]).collect();
        let joined = join_fragments(&xyz, members);
        let set_of = |k: usize| joined.iter().position(|m| m.contains(&first[k])).expect("every point kept");
        assert_eq!(set_of(ends[0][0]), set_of(ends[0][1]), "the first wall's ends join");
        assert_eq!(set_of(ends[1][0]), set_of(ends[1][1]), "the second wall's ends join");
        assert_ne!(set_of(ends[0][0]), set_of(ends[1][0]), "the twin walls stay apart");
    }

    #[test]
    fn hull_and_distance() {
        let h = Hull::of([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [1.0, 0.5]].into_iter());
        assert_eq!(h.0.len(), 4);
        assert!((h.area() - 2.0).abs() < 1e-12);
        assert!(h.outside([1.0, 0.5]) < 0.0);
        assert!((h.outside([3.0, 0.5]) - 1.0).abs() < 1e-12);
    }
}
