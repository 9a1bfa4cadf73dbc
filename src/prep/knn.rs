//! One k-d tree wrapper for the preparation stages: kiddo's `ImmutableKdTree` over `f32` coordinates
//! relative to a centre the caller chooses (the cloud's bounding-box centre).
//!
//! # Why f32 is enough here
//! A station or a bridge spans at most a few hundred metres around its centre; `f32` holds such offsets
//! to ≤ 15 µm (2⁻²⁴ × 256 m), below the 10 µm quantum's own rounding scale and 100× below scanner noise.
//! The tree only *selects* neighbours; every distance, normal and residual that reaches an output is
//! recomputed in `f64` from the exact coordinates. A tie broken differently by 15 µm changes nothing
//! measurable, and `f32` halves the tree's memory and makes queries faster than `f64`.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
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
        let k = NonZero::new(k.max(1)).expect("k ≥ 1");
        self.tree.query(&self.q(p)).nearest_n::<D>(k).unsorted().execute().into_iter().map(|n| n.item as usize).collect()
    }

    /// How many points lie within `radius` of `p`, counting at most `cap`.
    #[inline]
    pub fn count_within(&self, p: [f64; 3], radius: f64, cap: usize) -> usize {
        let cap = NonZero::new(cap.max(1)).expect("cap ≥ 1");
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
