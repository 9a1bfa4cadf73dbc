//! One k-d tree wrapper for the preparation stages: kiddo's `ImmutableKdTree` over `f32` coordinates
//! relative to a centre the caller chooses (the cloud's bounding-box centre).
//!
//! # Why f32 is enough here
//! A station or a bridge spans at most a few hundred metres around its centre; `f32` holds such offsets
//! to ≤ 15 µm (2⁻²⁴ × 256 m), below the 10 µm quantum's own rounding scale and 100× below scanner noise.
//! The tree only *selects* neighbours; every distance, normal and residual that reaches an output is
//! recomputed in `f64` from the exact coordinates. A tie broken differently by 15 µm changes nothing
//! measurable, and `f32` halves the tree's memory and makes queries faster than `f64`.

use super::sieve::sieve;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZero;

type D = SquaredEuclidean<f32>;

/// A k-d tree over points given in `f64` metres, queried in the same coordinates.
pub struct Index {
    tree: ImmutableKdTree<f32, 3>,
    centre: [f64; 3],
}

impl Index {
    /// Indexes `points` (metres, any frame) around `centre`; `None` for no points or more than 2³² − 1.
    pub fn new(points: &[[f64; 3]], centre: [f64; 3]) -> Option<Index> {
        let pts: Vec<[f32; 3]> = points.iter().map(|p| to_f32(*p, centre)).collect();
        Self::from_f32(&pts, centre)
    }

    /// Indexes points already offset from `centre` in `f32`.
    pub fn from_f32(pts: &[[f32; 3]], centre: [f64; 3]) -> Option<Index> {
        if pts.is_empty() || pts.len() >= u32::MAX as usize {
            return None;
        }
        let tree = ImmutableKdTree::new_from_slice(pts).ok()?;
        Some(Index { tree, centre })
    }

    #[inline]
    fn q(&self, p: [f64; 3]) -> [f32; 3] {
        to_f32(p, self.centre)
    }

    /// The nearest point: (index, squared distance in f32 m²).
    #[inline]
    pub fn nearest(&self, p: [f64; 3]) -> (usize, f32) {
        let n = self.tree.query(&self.q(p)).nearest_one::<D>().execute();
        (n.item as usize, n.distance)
    }

    /// Indices of the `k` nearest points (the query point itself included when it is in the tree), in no
    /// particular order.
    #[inline]
    pub fn knn(&self, p: [f64; 3], k: usize) -> Vec<usize> {
        let k = NonZero::new(k).unwrap_or(NonZero::<usize>::MIN);
        self.tree
            .query(&self.q(p))
            .nearest_n::<D>(k)
            .unsorted()
            .execute()
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }

    /// How many points lie within `radius` of `p`, counting at most `cap`.
    #[inline]
    pub fn count_within(&self, p: [f64; 3], radius: f64, cap: usize) -> usize {
        let cap = NonZero::new(cap).unwrap_or(NonZero::<usize>::MIN);
        let r2 = (radius * radius) as f32;
        self.tree.query(&self.q(p)).nearest_n::<D>(cap).within(r2).unsorted().execute().len()
    }

    /// Indices of every point within `radius` of `p`, appended to `out`.
    #[inline]
    pub fn within(&self, p: [f64; 3], radius: f64, out: &mut Vec<u32>) {
        let r2 = (radius * radius) as f32;
        out.extend(self.tree.query(&self.q(p)).within::<D>(r2).unsorted().execute().into_iter().map(|n| n.item));
    }
}

#[inline]
fn to_f32(p: [f64; 3], c: [f64; 3]) -> [f32; 3] {
    [(p[0] - c[0]) as f32, (p[1] - c[1]) as f32, (p[2] - c[2]) as f32]
}

/// The centre of the bounding box of `points` (origin for none).
pub fn box_centre(points: &[[f64; 3]]) -> [f64; 3] {
    let Some(first) = points.first() else { return [0.0; 3] };
    let (lo, hi) = points.iter().fold((*first, *first), |(mut lo, mut hi), p| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
        (lo, hi)
    });
    [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0)
}

/// Squared f64 distance.
#[inline]
pub fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

// ───────────── Whole-cloud self queries: a Morton-sorted implicit octree ─────────────

/// Bits per axis of a Morton key (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// Spreads the low 21 bits of `v` to every third bit.
#[inline]
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

#[inline]
fn morton(c: [u64; 3]) -> u64 {
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

/// One neighbour of a query: squared distance in quanta² and the neighbour's index in the input.
pub type Neighbour = (u64, u32);

/// Exact k nearest neighbours of *every* point of a cloud at once — the query SOR and normal estimation
/// make — on the points sorted along a Morton curve.
///
/// # How
/// Coordinates are integers (the cloud's own 10 µm quanta, or `f64` points rounded to a quantum) counted
/// from the minimum corner; their Morton keys, sorted, form an implicit octree: every aligned cube of side
/// 2^L base cells is one contiguous run of the sorted array. The array is cut into leaves, the largest
/// cubes holding at most a few times k points, so a leaf's size follows the local density (dense near a
/// scanner, sparse far from it). All queries of one leaf share one candidate set: the points of the 3×3×3
/// block of same-size cubes around the leaf, each cube's run found by a galloping search from the leaf
/// (neighbours are mostly close along the curve). The cubes are visited own cube first, then the face,
/// edge and corner neighbours, each skipped when its box is farther than a threshold. A query gathers
/// every candidate within the threshold with no branch (each distance is written and kept by advancing
/// the end) and selects the k smallest at the end: a running sorted top-k costs a mispredicted branch on
/// most candidates. The threshold is a guess, 1.15 × the k-th distance² of the previous query (a
/// neighbour along the curve), capped by a proven upper bound (that k-th distance plus their
/// separation); when fewer than k candidates lie within the guess, the query gathers again under the
/// bound. A query is answered when its k-th distance is *below* its distance to the block's boundary
/// (integers, so the proof is exact); the few that are not (a sparse edge, an isolated outlier) retry
/// with the block of the parent cube, until the block holds the whole cloud. Memory access is local (a
/// leaf and its neighbours are close in the array), leaves run in parallel, and the output is in input
/// order, the same for any thread count.
///
/// # Exact
/// Distances are exact integers (squared quanta in `u64`); ties are broken by the lower input index. So
/// the answer is *the* k nearest under that order, equal to a brute-force search (tested), whether
/// handed on sorted, unordered or as distances alone.
///
/// # Measured
/// `cargo bench --bench prep` (10 M dade points, k = 16, 2 shared cores, best of 3 on both sides): SOR
/// 3.25 s against Open3D's 15.95 s in the same run (4.91×), the same points removed as Open3D. The
/// steps, timing the grid alone: 9.99 s before the galloping cube search; 5.1 s with box-ordered
/// visits, a running top-k and the carried bound; 4.1 s gathering and selecting; 3.2–3.7 s with the
/// guessed threshold; 2.9 s with the AVX-512 sieve (`prep::sieve`). Tried and not faster: opening
/// dense neighbour cubes into their children (more boxes tested than candidates saved, with the
/// running top-k and again with the gathered threshold), an AVX2 distance kernel for the running top-k.
pub struct Grid {
    /// Morton keys of the sorted points (base cells of 2^shift quanta).
    keys: Vec<u64>,
    /// Integer coordinates from the minimum corner, sorted.
    pts: Vec<[i32; 3]>,
    /// Input index of every sorted point.
    order: Vec<u32>,
    shift: u32,
    quantum: f64,
}

/// A leaf of the implicit octree: sorted positions `start..end`, a cube of 2^level base cells.
#[derive(Clone, Copy)]
struct Leaf {
    start: u32,
    end: u32,
    level: u32,
}

impl Grid {
    /// From integer coordinates in units of `quantum` metres (a [`PointCloud`](crate::PointCloud)'s raw
    /// offsets); `None` for no points, more than 2³² − 1 or an extent of 2³¹ quanta or more (21 km at
    /// 10 µm).
    pub fn from_quanta(raw: &[[i32; 3]], quantum: f64) -> Option<Grid> {
        if raw.is_empty() || raw.len() >= u32::MAX as usize {
            return None;
        }
        let lo = raw.par_iter().copied().reduce(|| [i32::MAX; 3], |a, b| [0, 1, 2].map(|k| a[k].min(b[k])));
        Self::from_offsets(raw.len(), |i| [0, 1, 2].map(|k| raw[i][k] as i64 - lo[k] as i64), quantum)
    }

    /// From `f64` points rounded to `quantum` metres (10 µm keeps every neighbour selection within the
    /// scanner's noise of the exact one); `None` as for [`Grid::from_quanta`] or for non-finite points.
    pub fn from_points(points: &[[f64; 3]], quantum: f64) -> Option<Grid> {
        if points.is_empty() || !points.iter().all(|p| p.iter().all(|v| v.is_finite())) {
            return None;
        }
        let lo = points.iter().fold([f64::INFINITY; 3], |m, p| [0, 1, 2].map(|k| m[k].min(p[k])));
        let rel: Vec<[i64; 3]> =
            points.par_iter().map(|p| [0, 1, 2].map(|k| ((p[k] - lo[k]) / quantum).round() as i64)).collect();
        Self::from_offsets(rel.len(), |i| rel[i], quantum)
    }

    /// From `f64` points at the finest quantum their extent allows (2³⁰ units across: 0.3 µm for a
    /// 300 m station), so the selection is that of the exact points but for sub-micrometre near-ties.
    pub fn from_points_finest(points: &[[f64; 3]]) -> Option<Grid> {
        let (lo, hi) = points.iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(lo, hi), p| {
            ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k])))
        });
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        Self::from_points(points, (extent / (1u64 << 30) as f64).max(1e-12))
    }

    /// From `len` non-negative integer offsets, `rel(i)` (computed on the fly: no copy of the cloud).
    fn from_offsets(len: usize, rel: impl Fn(usize) -> [i64; 3] + Sync, quantum: f64) -> Option<Grid> {
        if len >= u32::MAX as usize {
            return None;
        }
        let hi = (0..len).into_par_iter().map(|i| rel(i).into_iter().max().unwrap_or(0)).max()?;
        if hi >= 1 << 31 {
            return None;
        }
        let bits = 64 - (hi as u64).leading_zeros();
        let shift = bits.saturating_sub(BITS);
        let mut keyed: Vec<(u64, u32)> =
            (0..len).into_par_iter().map(|i| (morton(rel(i).map(|v| (v as u64) >> shift)), i as u32)).collect();
        keyed.par_sort_unstable();
        let pts = keyed.par_iter().map(|&(_, i)| rel(i as usize).map(|v| v as i32)).collect();
        let (keys, order) = keyed.into_par_iter().unzip();
        Some(Grid { keys, pts, order, shift, quantum })
    }

    /// Metres per coordinate unit (distances are reported in these units, squared).
    pub fn quantum(&self) -> f64 {
        self.quantum
    }

    /// Number of points in the grid.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the grid holds no points.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Cuts the sorted points into the largest aligned cubes holding at most `cap` points (a cube of one
    /// base cell is a leaf whatever it holds: duplicates).
    fn leaves(&self, cap: usize) -> Vec<Leaf> {
        fn split(keys: &[u64], base: usize, level: u32, cap: usize, out: &mut Vec<Leaf>) {
            if keys.len() <= cap || level == 0 {
                out.push(Leaf { start: base as u32, end: (base + keys.len()) as u32, level });
                return;
            }
            let s = 3 * (level - 1);
            let mut start = 0;
            while start < keys.len() {
                let child = keys[start] >> s;
                let end = start + keys[start..].partition_point(|&k| k >> s == child);
                split(&keys[start..end], base + start, level - 1, cap, out);
                start = end;
            }
        }
        let mut out = Vec::with_capacity(self.keys.len() / cap.max(1) * 2);
        split(&self.keys, 0, BITS, cap, &mut out);
        out
    }

    /// The occupied cubes of the 3×3×3 block of level-`level` cubes around cube `c`, own cube first,
    /// appended to `out`. Each cube's run is found by a galloping search from `near` (a position inside
    /// cube `c`): neighbours are mostly close along the curve, so the search stays in cached memory where
    /// a binary search over the whole array would miss the cache on every step.
    fn block(&self, c: [i64; 3], level: u32, near: usize, out: &mut Vec<Cube>) {
        let cells = 1i64 << (BITS - level);
        let s = 3 * level;
        let side = 1i64 << (self.shift + level);
        let mut push = |d: [i64; 3]| {
            let n = [0, 1, 2].map(|k| c[k] + d[k]);
            if n.iter().any(|&v| v < 0 || v >= cells) {
                return;
            }
            // Keys are below 2⁶³ and cube-aligned, so the next cube's first key does not overflow.
            let lo_key = morton(n.map(|v| v as u64)) << s;
            let start = gallop(&self.keys, near, lo_key);
            // Most of the 27 cubes are empty on a surface: one look past `start` tells.
            if self.keys.get(start).is_some_and(|&k| k < lo_key + (1u64 << s)) {
                let end = gallop(&self.keys, start, lo_key + (1u64 << s));
                let lo = n.map(|v| v * side);
                out.push(Cube { start, end, lo, hi: lo.map(|v| v + side - 1) });
            }
        };
        // Own cube, then the 6 face, 12 edge and 8 corner neighbours: nearest box first for every
        // query of the leaf alike, so no query sorts the cubes.
        for touching in 0..=3 {
            for dx in -1..=1i64 {
                for dy in -1..=1i64 {
                    for dz in -1..=1i64 {
                        if dx.abs() + dy.abs() + dz.abs() == touching {
                            push([dx, dy, dz]);
                        }
                    }
                }
            }
        }
    }

    /// For every point, `f(input index, its k nearest other points)` with the neighbours sorted by
    /// (squared distance in quanta², input index); fewer than k only when the cloud has ≤ k points.
    /// Results in input order.
    pub fn map_knn<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[Neighbour]) -> T + Sync,
    {
        self.map(k, true, f)
    }

    /// As [`Grid::map_knn`], the same k neighbours in no particular order (the same order for any thread
    /// count): for fits over the set, such as a normal's covariance, it saves the sort.
    pub fn map_knn_unordered<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[Neighbour]) -> T + Sync,
    {
        self.map(k, false, f)
    }

    /// For every point, `f(input index, the squared distances to its k nearest other points)` in no
    /// particular order (the same for any thread count), in quanta²: for statistics over the set, such
    /// as SOR's mean distance. Faster than [`Grid::map_knn_unordered`]: no indices to carry.
    pub fn map_knn_distances<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[u64]) -> T + Sync,
    {
        self.map(k, false, f)
    }

    /// The k nearest of every point, sorted or not, through `f`, in input order.
    fn map<C, T, F>(&self, k: usize, sorted: bool, f: F) -> Vec<T>
    where
        C: Candidate,
        T: Copy + Send + Sync,
        F: Fn(usize, &[C]) -> T + Sync,
    {
        let n = self.len();
        let k = k.min(n.saturating_sub(1));
        if k == 0 {
            return (0..n).map(|i| f(i, &[])).collect();
        }
        let leaves = self.leaves((LEAF_CAP * k).max(8));
        // Groups of leaves of about 4096 points: the unit of parallel work and of buffer reuse.
        let mut groups = vec![0usize];
        let mut count = 0;
        for (i, l) in leaves.iter().enumerate() {
            count += (l.end - l.start) as usize;
            if count >= 4096 {
                groups.push(i + 1);
                count = 0;
            }
        }
        if *groups.last().unwrap_or(&0) != leaves.len() {
            groups.push(leaves.len());
        }
        let sorted: Vec<Vec<T>> = groups
            .par_windows(2)
            .map(|w| {
                let mut s = Scratch::<C>::default();
                let mut res = Vec::new();
                for leaf in &leaves[w[0]..w[1]] {
                    self.leaf_knn(*leaf, k, sorted, &mut s, &mut |pos, nb| res.push(f(self.order[pos] as usize, nb)));
                }
                res
            })
            .collect();
        let sorted: Vec<T> = sorted.into_iter().flatten().collect();
        let mut rank = vec![0u32; n];
        for (pos, &i) in self.order.iter().enumerate() {
            rank[i as usize] = pos as u32;
        }
        rank.into_par_iter().map(|r| sorted[r as usize]).collect()
    }

    /// The k nearest of every point of one leaf (sorted or not), handed to `emit`.
    fn leaf_knn<C: Candidate>(
        &self,
        leaf: Leaf,
        k: usize,
        sorted: bool,
        s: &mut Scratch<C>,
        emit: &mut impl FnMut(usize, &[C]),
    ) {
        let (start, end) = (leaf.start as usize, leaf.end as usize);
        s.pending.clear();
        s.pending.extend(start..end);
        let mut found = std::mem::take(&mut s.found);
        found.clear();
        found.resize((end - start) * k, C::default());
        let mut level = leaf.level;
        while !s.pending.is_empty() {
            let side = 1i64 << (self.shift + level);
            let c = self.pts[start].map(|v| v as i64 >> (self.shift + level));
            s.cubes.clear();
            self.block(c, level, start, &mut s.cubes);
            let whole = level == BITS;
            let (lo, hi) = (c.map(|v| (v - 1) * side), c.map(|v| (v + 2) * side));
            let mut still = std::mem::take(&mut s.pending);
            still.retain(|&pos| {
                let q = self.pts[pos];
                let (best, kth) = s.nearest(self, pos, k, sorted);
                let margin = (0..3).map(|a| (q[a] as i64 - lo[a]).min(hi[a] - q[a] as i64)).min().unwrap_or(0) as u64;
                let proven = whole || kth.is_some_and(|d| d < margin.saturating_mul(margin));
                if proven {
                    let slot = (pos - start) * k;
                    found[slot..slot + k].copy_from_slice(best);
                }
                !proven
            });
            s.pending = still;
            level += 1;
        }
        for pos in start..end {
            let slot = (pos - start) * k;
            emit(pos, &found[slot..slot + k]);
        }
        s.found = found;
    }
}

/// First position of `keys` (ascending) holding a key ≥ `key`, searched outward from `near` with doubling
/// steps, then by bisection of the last step: O(log distance) reads, all near `near` when it is close.
fn gallop(keys: &[u64], near: usize, key: u64) -> usize {
    let n = keys.len();
    let first_at_or_after = |a: usize, b: usize| a + keys[a..b].partition_point(|&v| v < key);
    let near = near.min(n);
    let mut step = 1;
    if near < n && keys[near] < key {
        let mut below = near;
        loop {
            let probe = below + step;
            if probe >= n || keys[probe] >= key {
                return first_at_or_after(below + 1, probe.min(n));
            }
            below = probe;
            step *= 2;
        }
    }
    let mut above = near;
    loop {
        if above < step {
            return first_at_or_after(0, above);
        }
        let probe = above - step;
        if keys[probe] < key {
            return first_at_or_after(probe + 1, above);
        }
        above = probe;
        step *= 2;
    }
}

/// The k smallest of `c` moved to its front, that front returned (all of `c` when it has at most k).
/// With a few too many, as after a good guess, dropping the largest one by one is cheaper than a
/// general selection.
fn keep_smallest<C: Ord + Copy>(c: &mut [C], k: usize) -> &mut [C] {
    let mut len = c.len();
    if len > k + 4 {
        c.select_nth_unstable(k - 1);
        len = k;
    }
    while len > k {
        let top = (1..len).fold(0, |m, i| if c[i] > c[m] { i } else { m });
        c.swap(top, len - 1);
        len -= 1;
    }
    &mut c[..len]
}

/// One occupied cube of a leaf's block: its sorted positions and its box (inclusive integer bounds).
struct Cube {
    start: usize,
    end: usize,
    lo: [i64; 3],
    hi: [i64; 3],
}

impl Cube {
    /// Squared distance from `q` to the box: no point of the cube is nearer.
    #[inline]
    fn dist2(&self, q: [i64; 3]) -> u64 {
        (0..3).map(|a| (self.lo[a] - q[a]).max(q[a] - self.hi[a]).max(0).pow(2) as u64).sum()
    }
}

/// What a query keeps of each candidate: its squared distance and index ([`Neighbour`]) or only the
/// squared distance (`u64`). Either way the order among candidates is (distance², index), so both kinds
/// select the same k.
trait Candidate: Copy + Ord + Default + Send {
    fn dist2(self) -> u64;
    /// Writes the candidates at sorted positions `run` within `worst` of `q` to the front of `out` (at
    /// least `run.len()` long); how many.
    fn gather_run(g: &Grid, q: [i32; 3], run: std::ops::Range<usize>, worst: u64, out: &mut [Self]) -> usize;
}

impl Candidate for Neighbour {
    #[inline]
    fn dist2(self) -> u64 {
        self.0
    }
    /// Every candidate is written and kept by advancing the end: no branch on the threshold. (The
    /// AVX-512 [`sieve`] with positions compressed alongside, then paired with indices, was slower here:
    /// runs are short and every kept one needs its index looked up anyway.)
    #[inline]
    fn gather_run(g: &Grid, q: [i32; 3], run: std::ops::Range<usize>, worst: u64, out: &mut [Self]) -> usize {
        let mut m = 0;
        for (p, &id) in g.pts[run.clone()].iter().zip(&g.order[run]) {
            let d: u64 = (0..3).map(|a| (p[a] as i64 - q[a] as i64).pow(2) as u64).sum();
            out[m] = (d, id);
            m += (d <= worst) as usize;
        }
        m
    }
}

/// Distances alone: equal distances are interchangeable, so ranking by distance picks the same
/// distances as ranking by (distance, index).
impl Candidate for u64 {
    #[inline]
    fn dist2(self) -> u64 {
        self
    }
    #[inline]
    fn gather_run(g: &Grid, q: [i32; 3], run: std::ops::Range<usize>, worst: u64, out: &mut [Self]) -> usize {
        sieve(&g.pts[run], q, worst, out)
    }
}

/// Leaves hold at most this many times k points. Larger leaves share one block's cube search among more
/// queries; smaller ones let fewer far candidates into the block. Measured on 10 M dade points, k = 16,
/// grid build and search, gathering under the proven bound (before the guess and the sieve): 2k 3.95 s,
/// 3k 3.87 s, 4k 3.77 s, 6k 3.91 s, 8k 3.98 s.
const LEAF_CAP: usize = 4;

/// A query first gathers only the candidates within this many times the previous query's k-th
/// distance² (its neighbour along the curve, so mostly a close guess), falling back to the proven bound
/// when fewer than k are that near. Measured as for [`LEAF_CAP`], leaves of 4k: 1.0 3.87 s (too many fall-backs),
/// 1.08 3.34 s, 1.15 3.23 s, 1.3 3.37 s, 1.5 3.41 s, 2 3.56 s, no guess 4.09 s.
const GUESS: f64 = 1.15;

/// Per-thread buffers of [`Grid::leaf_knn`].
struct Scratch<C> {
    pending: Vec<usize>,
    cubes: Vec<Cube>,
    /// Candidates of the current query; only the first `len` are live (the buffer never shrinks, so
    /// gathering writes into it with no bounds to grow).
    best: Vec<C>,
    len: usize,
    found: Vec<C>,
    /// The last query with k candidates and its k-th distance² (see [`Scratch::bound`]).
    last: Option<([i64; 3], u64)>,
}

impl<C> Default for Scratch<C> {
    fn default() -> Self {
        Scratch { pending: Vec::new(), cubes: Vec::new(), best: Vec::new(), len: 0, found: Vec::new(), last: None }
    }
}

impl<C: Candidate> Scratch<C> {
    /// The k nearest points of the block's cubes to sorted point `pos`, other than itself, sorted or
    /// not, and the k-th distance² when there are k.
    ///
    /// Candidates are gathered under a threshold and the k smallest selected from them: a gathered
    /// candidate costs one distance and one compare with no branch (it is written either way and kept
    /// by advancing the end), where keeping a running top-k costs a mispredicted branch for most of
    /// them. The threshold is a guess near the k-th distance (see [`GUESS`]), else the proven bound;
    /// once `2k` or more are gathered the k smallest are selected and the threshold tightened to their
    /// k-th. Ties pass the threshold, so equal distances are ranked by index as in the sorted definition.
    fn nearest(&mut self, g: &Grid, pos: usize, k: usize, sorted: bool) -> (&[C], Option<u64>) {
        let q = g.pts[pos].map(|v| v as i64);
        let proven = self.bound(q);
        let guess = self.last.map_or(u64::MAX, |(_, w)| (w as f64 * GUESS) as u64).saturating_add(1).min(proven);
        if !self.gather(g, q, pos, guess, k) && guess < proven {
            self.gather(g, q, pos, proven, k);
        }
        let best = keep_smallest(&mut self.best[..self.len], k);
        if sorted {
            best.sort_unstable();
        }
        let kth = (best.len() == k).then(|| best.iter().map(|b| b.dist2()).max().unwrap_or(0));
        if let Some(w) = kth {
            self.last = Some((q, w));
        }
        (best, kth)
    }

    /// Gathers the block's candidates within `t` (squared quanta) of `q`, other than sorted position
    /// `me` (the query itself), into `best[..len]`, tightening `t` on the way; whether at least k were
    /// found.
    fn gather(&mut self, g: &Grid, q: [i64; 3], me: usize, t: u64, k: usize) -> bool {
        let mut worst = t;
        self.len = 0;
        for c in &self.cubes {
            if c.dist2(q) > worst {
                continue;
            }
            // The query's own position splits its cube in two runs.
            let (a, b) = if (c.start..c.end).contains(&me) { (me, me + 1) } else { (c.end, c.end) };
            for run in [c.start..a, b..c.end] {
                if self.best.len() < self.len + run.len() {
                    self.best.resize(self.len + run.len(), C::default());
                }
                self.len += C::gather_run(g, g.pts[me], run, worst, &mut self.best[self.len..]);
            }
            if self.len >= 2 * k {
                let kept = keep_smallest(&mut self.best[..self.len], k);
                worst = kept.iter().map(|b| b.dist2()).max().unwrap_or(0);
                self.len = k;
            }
        }
        self.len >= k
    }

    /// An upper bound of the k-th distance² from `q` to the other points of the cloud, from the last
    /// query that found k candidates (k points within √w of p are within √w + |q − p| of q, and at least
    /// k of them are not q): mostly a neighbour along the curve, so candidates beyond the bound are
    /// skipped before the first k are found. Rounded up with slack far above f64's rounding (2⁻⁵³
    /// relative per step); `u64::MAX` with no such query or when the bound does not fit.
    #[inline]
    fn bound(&self, q: [i64; 3]) -> u64 {
        let Some((p, w)) = self.last else { return u64::MAX };
        let e = (0..3).map(|a| ((q[a] - p[a]) as f64).powi(2)).sum::<f64>();
        let r = ((w as f64).sqrt() + e.sqrt()).powi(2) * (1.0 + 1e-9) + 1.0;
        if r < u64::MAX as f64 { r as u64 } else { u64::MAX }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64*, for reproducible clouds.
    struct Rng(u64);
    impl Rng {
        fn f01(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The k nearest others of every point by sorting all of them: the definition itself.
    fn brute(raw: &[[i32; 3]], k: usize) -> Vec<Vec<Neighbour>> {
        (0..raw.len())
            .map(|i| {
                let mut all: Vec<Neighbour> = (0..raw.len())
                    .filter(|&j| j != i)
                    .map(|j| ((0..3).map(|a| ((raw[i][a] - raw[j][a]) as i64).pow(2) as u64).sum(), j as u32))
                    .collect();
                all.sort_unstable();
                all.truncate(k);
                all
            })
            .collect()
    }

    /// A fingerprint of a neighbour list (FNV-1a over distances and indices, in order).
    fn print(nb: &[Neighbour]) -> (usize, u64) {
        let h = nb.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &(d, i)| {
            ((h ^ d).wrapping_mul(0x100_0000_01b3) ^ i as u64).wrapping_mul(0x100_0000_01b3)
        });
        (nb.len(), h)
    }

    fn check(raw: &[[i32; 3]], k: usize) {
        let g = Grid::from_quanta(raw, 1e-5).unwrap();
        let got = g.map_knn(k, |_, nb| print(nb));
        let truth = brute(raw, k);
        let want: Vec<(usize, u64)> = truth.iter().map(|w| print(w)).collect();
        for i in 0..raw.len() {
            assert_eq!(got[i], want[i], "point {i} of {}, k = {k}", raw.len());
        }
        // Unordered: the same neighbours once sorted.
        let unordered = g.map_knn_unordered(k, |_, nb| {
            let mut nb = nb.to_vec();
            nb.sort_unstable();
            print(&nb)
        });
        for i in 0..raw.len() {
            assert_eq!(unordered[i], want[i], "unordered, point {i} of {}, k = {k}", raw.len());
        }
        // The distances alone: the same multiset, so each sorted list fingerprints the same.
        let dist = g.map_knn_distances(k, |_, d| {
            let mut d: Vec<Neighbour> = d.iter().map(|&d| (d, 0)).collect();
            d.sort_unstable();
            print(&d)
        });
        for i in 0..raw.len() {
            let w: Vec<Neighbour> = truth[i].iter().map(|n| (n.0, 0)).collect();
            assert_eq!(dist[i], print(&w), "distances of point {i} of {}, k = {k}", raw.len());
        }
    }

    #[test]
    fn grid_knn_equals_brute_force_on_random_clustered_and_duplicated_points() {
        let mut r = Rng(42);
        // Uniform in a 3 m cube.
        let uniform: Vec<[i32; 3]> = (0..1500).map(|_| [0; 3].map(|_| (r.f01() * 3e5) as i32)).collect();
        check(&uniform, 16);
        // A scan-like cloud: dense near the scanner (radius ∝ u³), sparse far, on a plane, plus duplicates
        // and a few isolated far outliers.
        let mut scan: Vec<[i32; 3]> = (0..1500)
            .map(|_| {
                let (d, a) = (r.f01().powi(3) * 4e6, r.f01() * std::f64::consts::TAU);
                [(d * a.cos()) as i32, (d * a.sin()) as i32, (r.f01() * 200.0) as i32]
            })
            .collect();
        let dup: Vec<[i32; 3]> = scan[..40].to_vec();
        scan.extend(dup.iter().chain(dup.iter()));
        scan.extend([[9_000_000, 0, 0], [-9_000_000, 5, 5], [0, 0, 3_000_000]]);
        check(&scan, 16);
        check(&scan, 1);
        // A lattice: many exact ties, where the order of equal distances (lower index first), the box
        // reach equal to the k-th distance and the carried bound must all keep the tied candidates; in
        // shuffled input order so the curve order differs from the index order.
        let mut lattice: Vec<[i32; 3]> = (0..1000).map(|i| [i % 10, i / 10 % 10, i / 100].map(|v| v * 1000)).collect();
        for i in (1..lattice.len()).rev() {
            lattice.swap(i, (r.f01() * (i + 1) as f64) as usize);
        }
        check(&lattice, 16);
        check(&lattice, 6);
        // Everything on one spot and tiny clouds.
        check(&vec![[5, 5, 5]; 30], 8);
        check(&[[0, 0, 0], [1, 0, 0]], 5);
    }
}
