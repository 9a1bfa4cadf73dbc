//! Sections along an element axis, as the lofts run through them: the rings between two extents,
//! interpolated between fitted sections or extrapolated by regression beyond them.

use crate::base::mesh::{self, norm, sub};

/// Sections used for the regression that extends a solid beyond its fitted sections (the reference
/// workflow used the 5 lowest / 3 highest corner points).
pub const REGRESSION_SECTIONS: usize = 5;

/// A section nearer to a solid end than this angle allows (gap / longest section edge) is dropped, so the
/// side triangles of the last piece stay well above the sliver limit.
pub(super) const MIN_GAP_ANGLE_DEG: f64 = 1.0;

/// A section: a station along the element axis and its ring of vertices (local coordinates).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Section {
    pub(super) s: f64,
    pub(super) ring: Vec<[f64; 3]>,
}

/// Sections from `lo` to `hi`: the two end rings plus the fitted ones strictly between, leaving out any
/// nearer than [`min_gap`] to an end or to the previous section kept (slices fitted twice at one height).
pub(super) fn sections_between(sections: &[Section], lo: f64, hi: f64) -> Vec<Section> {
    let start = Section { s: lo, ring: ring_at(sections, lo) };
    let end = Section { s: hi, ring: ring_at(sections, hi) };
    let mut out = vec![start];
    for s in sections {
        let g = min_gap(&s.ring);
        let last = out[out.len() - 1].s;
        if s.s > last + g && s.s < hi - g {
            out.push(s.clone());
        }
    }
    out.push(end);
    out
}

/// The ring at station `s`: interpolated between the neighbouring sections, or extrapolated by a
/// least-squares line per vertex coordinate over the nearest [`REGRESSION_SECTIONS`] sections.
fn ring_at(sections: &[Section], s: f64) -> Vec<[f64; 3]> {
    let (first, last) = (&sections[0], &sections[sections.len() - 1]);
    let near: &[Section] = if s < first.s {
        &sections[..sections.len().min(REGRESSION_SECTIONS)]
    } else if s > last.s {
        &sections[sections.len().saturating_sub(REGRESSION_SECTIONS)..]
    } else {
        let k = sections.windows(2).position(|w| s <= w[1].s).unwrap_or(0);
        let (a, b) = (&sections[k], &sections[k + 1]);
        let t = if b.s > a.s { (s - a.s) / (b.s - a.s) } else { 0.0 };
        return a.ring.iter().zip(&b.ring).map(|(p, q)| [0, 1, 2].map(|c| p[c] + t * (q[c] - p[c]))).collect();
    };
    (0..first.ring.len())
        .map(|j| {
            [0, 1, 2].map(|c| {
                let (a, b) = line_fit(near.iter().map(|x| (x.s, x.ring[j][c])));
                a + b * s
            })
        })
        .collect()
}

/// Smallest distance between two lofted sections that keeps side triangles above [`MIN_GAP_ANGLE_DEG`].
pub(super) fn min_gap(ring: &[[f64; 3]]) -> f64 {
    longest_edge(ring) * MIN_GAP_ANGLE_DEG.to_radians().tan()
}

/// The longest edge of a closed ring.
pub(super) fn longest_edge(ring: &[[f64; 3]]) -> f64 {
    (0..ring.len()).map(|j| norm(sub(ring[(j + 1) % ring.len()], ring[j]))).fold(0.0, f64::max)
}

/// Least-squares line y = a + b·x; a constant when all x coincide.
pub(super) fn line_fit(pts: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = pts.collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

/// The mean of a ring's vertices.
pub(super) fn centroid(ring: &[[f64; 3]]) -> [f64; 3] {
    mesh::scale(ring.iter().fold([0.0; 3], |s, p| mesh::add(s, *p)), 1.0 / ring.len() as f64)
}

/// The median (the upper one of an even count) of the positive gaps between consecutive stations; none
/// without one.
pub(super) fn median_spacing(stations: impl Iterator<Item = f64>) -> Option<f64> {
    let s: Vec<f64> = stations.collect();
    let mut d: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied()
}
