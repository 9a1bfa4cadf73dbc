//! Quick statistics of a cloud for `asbuilt info` and for choosing parameters.

use super::PointCloud;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::Serialize;
use std::num::NonZero;

/// Nearest-neighbour spacing estimated from an evenly spread sample of the points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spacing {
    /// Mean distance from a point to its nearest other point, m.
    pub mean: f64,
    /// Median of the same, m (robust to isolated outliers and duplicated points).
    pub median: f64,
    /// How many points the estimate rests on.
    pub sample: usize,
}

/// Estimates point spacing from up to `max_sample` points taken at even index steps (deterministic);
/// `None` for fewer than two points.
pub fn spacing(cloud: &PointCloud, max_sample: usize) -> Option<Spacing> {
    if cloud.len() < 2 {
        return None;
    }
    let pts = cloud.local_f32();
    let tree: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(&pts).ok()?;
    let step = cloud.len().div_ceil(max_sample.max(1)).max(1);
    let queries: Vec<[f32; 3]> = pts.iter().step_by(step).copied().collect();
    let two = NonZero::<usize>::MIN.saturating_add(1);
    let mut d: Vec<f64> = queries
        .iter()
        .map(|q| {
            let r = tree.query(q).nearest_n::<SquaredEuclidean<f32>>(two).execute();
            r.last().map_or(0.0, |n| (n.distance as f64).sqrt())
        })
        .collect();
    d.sort_by(f64::total_cmp);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    Some(Spacing { mean, median: d[d.len() / 2], sample: d.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_spacing_is_measured() {
        let mut pts = Vec::new();
        for i in 0..100 {
            for j in 0..100 {
                pts.push([500000.0 + i as f64 * 0.02, 6600000.0 + j as f64 * 0.02, 100.0]);
            }
        }
        let c = PointCloud::from_world(&pts).unwrap();
        let s = spacing(&c, 500).unwrap();
        assert!((s.median - 0.02).abs() < 1e-5, "{s:?}");
        assert!((s.mean - 0.02).abs() < 1e-5, "{s:?}");
    }
}
