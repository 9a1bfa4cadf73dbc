//! The footing under a pier that does not reach the ground: a vertical cylinder or a rectangular pad
//! fitted to what stands around the pier's foot.
//!
//! A pier whose lowest slice ends well above the terrain stands on something; the points below that
//! height, around the pier's foot and above the ground, are the footing's mantle plus whatever clutter
//! grows around it. Two outlines are tried: a robust circle (RANSAC, then Kåsa and a geometric refinement
//! with Tukey weights — the same estimator the footing fitter uses) and a robust rectangle (orientation
//! from the footprint, each side at the median of the points near it); the one with more points on its
//! mantle wins. It is accepted only when the pier's foot lies inside it, so a bush beside a pier is never
//! taken for a footing. Points on the mantle (within a few residuals of the outline) or inside it, up to
//! the pier's foot, are the footing; the rest stay clutter.

use super::pier::Hull;
use crate::base::robust::{self, P2, Rng};

/// The plan outline of a footing.
#[derive(Debug, Clone, PartialEq)]
pub enum Outline {
    Circle {
        radius: f64,
    },
    /// A rectangle with sides along `d` (unit) and across it, `half` its half extents along and across.
    Rectangle {
        d: P2,
        half: P2,
    },
}

/// A footing found in the scan.
#[derive(Debug, Clone)]
pub struct Cylinder {
    pub centre: P2,
    pub outline: Outline,
    /// Top (local z): the lowest pier foot on it.
    pub top: f64,
    /// Distance from the outline within which points are on the mantle, m.
    pub band: f64,
}

/// RANSAC consensus distance, m: concrete mantles are round to a few millimetres, cast-in-place ones
/// to a few centimetres.
const CONSENSUS: f64 = 0.03;

/// Fits a footing to `candidates` (plan positions) under a pier foot outlined by `foot`: the circle or the
/// rectangle with more points on its mantle, if it holds the foot.
pub fn fit(candidates: &[P2], foot: &Hull, seed: u64) -> Option<Cylinder> {
    if candidates.len() < 50 {
        return None;
    }
    let mut rng = Rng::new(seed);
    let circle = robust::robust_circle(candidates, CONSENSUS, &mut rng).map(|f| Cylinder {
        centre: f.centre,
        outline: Outline::Circle { radius: f.radius },
        top: f64::NAN,
        band: (3.0 * f.rms).clamp(0.01, 0.05),
    });
    let on = |f: &Cylinder| candidates.iter().filter(|p| f.on_mantle(**p)).count();
    let best = [circle, rectangle(candidates)].into_iter().flatten().max_by_key(|f| on(f))?;
    let n_on = on(&best);
    let shown = match best.outline {
        Outline::Circle { radius } => robust::arc_cover(candidates, best.centre, radius, best.band) >= 0.2,
        Outline::Rectangle { .. } => best.sides_seen(candidates) >= 2,
    };
    (best.signed(foot.centroid()) < 0.0 && n_on >= 50 && n_on * 5 >= candidates.len() && shown).then_some(best)
}

/// Fewest points near a side of a rectangle for the side to count as seen.
const SIDE_POINTS: usize = 10;

/// Histogram bin of the face search, m: a face's points fall within a few bins of it.
const FACE_BIN: f64 = 0.02;

/// A rectangle from its faces: a vertical face gathers its points at one position across it, a sharp
/// peak in the histogram of that coordinate, while the pad's top, bushes and stray returns spread out.
/// The orientation is the one whose two histograms have the sharpest peaks (1° steps, then 0.05°), and
/// the sides are the two strongest peaks of each; a side with no peak (a face the scan did not see) is the
/// 2nd or 98th percentile of the points.
fn rectangle(pts: &[P2]) -> Option<Cylinder> {
    let c = pts.iter().fold([0.0; 2], |s, p| [s[0] + p[0], s[1] + p[1]]).map(|v| v / pts.len() as f64);
    let frame = |a: f64| {
        let d = [a.cos(), a.sin()];
        let uv: Vec<P2> = pts
            .iter()
            .map(|p| [(p[0] - c[0]) * d[0] + (p[1] - c[1]) * d[1], -(p[0] - c[0]) * d[1] + (p[1] - c[1]) * d[0]])
            .collect();
        (d, uv)
    };
    let score = |a: f64| {
        let (_, uv) = frame(a);
        (0..2).map(|k| face_peaks(&uv, k).iter().map(|p| p.1).max().unwrap_or(0)).sum::<usize>()
    };
    let coarse = (0..90).map(|k| (k as f64).to_radians()).max_by_key(|&a| score(a))?;
    let fine = (-20..=20).map(|k| coarse + (k as f64 * 0.05).to_radians()).max_by_key(|&a| score(a))?;
    let (d, uv) = frame(fine);
    let mut lo = [0.0; 2];
    let mut hi = [0.0; 2];
    let mut seen = 0;
    for k in 0..2 {
        let mut peaks = face_peaks(&uv, k);
        // The two faces are the two strongest peaks (a long mantle face gathers more points than a tree
        // trunk or the edge of a bush beyond it), in order.
        peaks.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.total_cmp(&b.0)));
        peaks.truncate(2);
        peaks.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut v: Vec<f64> = uv.iter().map(|p| p[k]).collect();
        let (q0, q1) = (robust::quantile(&mut v, 0.02), robust::quantile(&mut v, 0.98));
        let (first, last) = (peaks.first().map(|p| p.0), peaks.last().map(|p| p.0));
        lo[k] = first.filter(|_| peaks.len() >= 2 || first.is_some_and(|f| f - q0 < q1 - f)).unwrap_or(q0);
        hi[k] = last.filter(|_| peaks.len() >= 2 || last.is_some_and(|l| q1 - l < l - q0)).unwrap_or(q1);
        seen += peaks.len().min(2);
    }
    if seen < 2 || !(hi[0] - lo[0] > 0.2 && hi[1] - lo[1] > 0.2) {
        return None;
    }
    let m = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    Some(Cylinder {
        centre: [c[0] + m[0] * d[0] - m[1] * d[1], c[1] + m[0] * d[1] + m[1] * d[0]],
        outline: Outline::Rectangle { d, half: [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0] },
        top: f64::NAN,
        band: 3.0 * FACE_BIN,
    })
}

/// Faces across coordinate `k` of `uv`: (position, points) of the histogram's sharp peaks, in order. A
/// peak is a local maximum of the three-bin sums holding at least [`SIDE_POINTS`] points and five times
/// the median of the occupied sums; its position is the mean of its points.
fn face_peaks(uv: &[P2], k: usize) -> Vec<(f64, usize)> {
    let (lo, hi) = uv.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[k]), b.max(p[k])));
    let n = ((hi - lo) / FACE_BIN) as usize + 1;
    if !(hi > lo) || n > 100_000 {
        return Vec::new();
    }
    let (mut count, mut sum) = (vec![0usize; n], vec![0.0; n]);
    for p in uv {
        let b = (((p[k] - lo) / FACE_BIN) as usize).min(n - 1);
        count[b] += 1;
        sum[b] += p[k];
    }
    let three = |b: usize| (b.saturating_sub(1)..(b + 2).min(n)).map(|j| count[j]).sum::<usize>();
    let sums: Vec<usize> = (0..n).map(three).collect();
    let mut occupied: Vec<f64> = sums.iter().filter(|&&s| s > 0).map(|&s| s as f64).collect();
    let floor = (5.0 * robust::median(&mut occupied)).max(SIDE_POINTS as f64);
    let mut out: Vec<(f64, usize)> = Vec::new();
    for b in 0..n {
        let left = if b > 0 { sums[b - 1] } else { 0 };
        let right = if b + 1 < n { sums[b + 1] } else { 0 };
        if (sums[b] as f64) >= floor && sums[b] >= left && sums[b] > right {
            let js = b.saturating_sub(1)..(b + 2).min(n);
            let s: f64 = js.clone().map(|j| sum[j]).sum();
            out.push((s / sums[b] as f64, sums[b]));
        }
    }
    out
}

impl Cylinder {
    /// Signed plan distance of `p` from the outline: negative inside.
    pub fn signed(&self, p: P2) -> f64 {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        match self.outline {
            Outline::Circle { radius } => dx.hypot(dy) - radius,
            Outline::Rectangle { d, half } => {
                let (u, v) = ((dx * d[0] + dy * d[1]).abs() - half[0], (-dx * d[1] + dy * d[0]).abs() - half[1]);
                if u > 0.0 && v > 0.0 { u.hypot(v) } else { u.max(v) }
            }
        }
    }
    /// Whether a plan position is on the mantle or inside it.
    pub fn holds(&self, p: P2) -> bool {
        self.signed(p) <= self.band
    }
    /// Whether a plan position is on the mantle band.
    pub fn on_mantle(&self, p: P2) -> bool {
        self.signed(p).abs() <= self.band
    }
    /// The largest distance of the outline from its centre.
    pub fn reach(&self) -> f64 {
        match self.outline {
            Outline::Circle { radius } => radius,
            Outline::Rectangle { half, .. } => half[0].hypot(half[1]),
        }
    }
    /// The corners of a rectangle, counter-clockwise.
    pub fn corners(&self) -> Option<[P2; 4]> {
        let Outline::Rectangle { d, half } = self.outline else { return None };
        let at = |u: f64, v: f64| [self.centre[0] + u * d[0] - v * d[1], self.centre[1] + u * d[1] + v * d[0]];
        Some([at(-half[0], -half[1]), at(half[0], -half[1]), at(half[0], half[1]), at(-half[0], half[1])])
    }
    /// How many of a rectangle's sides hold [`SIDE_POINTS`] points on the mantle band.
    fn sides_seen(&self, pts: &[P2]) -> usize {
        let Outline::Rectangle { d, half } = self.outline else { return 0 };
        let mut count = [0usize; 4];
        for p in pts.iter().filter(|p| self.on_mantle(**p)) {
            let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
            let (u, v) = (dx * d[0] + dy * d[1], -dx * d[1] + dy * d[0]);
            let side = if (u.abs() - half[0]).abs() < (v.abs() - half[1]).abs() {
                usize::from(u > 0.0)
            } else {
                2 + usize::from(v > 0.0)
            };
            count[side] += 1;
        }
        count.iter().filter(|&&c| c >= SIDE_POINTS).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the outline `at(t)`, t in [0, 1), `n` of them, plus a pad top's interior points and a
    /// bush beside it.
    fn scene(outline: impl Fn(f64) -> P2, n: usize, interior: impl Fn(f64, f64) -> P2) -> Vec<P2> {
        let mut rng = Rng::new(3);
        let mut pts: Vec<P2> = (0..n).map(|k| outline(k as f64 / n as f64)).collect();
        pts.extend((0..n / 2).map(|_| interior(rng.uniform(), rng.uniform())));
        pts.extend((0..n / 10).map(|_| [9.0 + rng.uniform(), 1.0 + rng.uniform()]));
        pts
    }

    #[test]
    fn a_pad_is_a_rectangle_and_a_drum_a_circle() {
        // A 16 m × 4.3 m pad turned 8.5°, its mantle, top and a bush beside it; a column's foot on it.
        let (a, b, t) = (8.0, 2.15, 8.5f64.to_radians());
        let (c, s) = (t.cos(), t.sin());
        let rot = |u: f64, v: f64| [u * c - v * s, u * s + v * c];
        let perimeter = |x: f64| {
            let l = x * 4.0 * (a + b);
            if l < 2.0 * a {
                rot(-a + l, -b)
            } else if l < 2.0 * a + 2.0 * b {
                rot(a, -b + l - 2.0 * a)
            } else if l < 4.0 * a + 2.0 * b {
                rot(a - (l - 2.0 * a - 2.0 * b), b)
            } else {
                rot(-a, b - (l - 4.0 * a - 2.0 * b))
            }
        };
        let pts = scene(perimeter, 4000, |x, y| rot((2.0 * x - 1.0) * 0.9 * a, (2.0 * y - 1.0) * 0.9 * b));
        let foot = Hull::of((0..16).map(|k| {
            let w = k as f64 / 16.0 * std::f64::consts::TAU;
            [5.0 + 0.8 * w.cos(), 0.8 * w.sin()]
        }));
        let f = fit(&pts, &foot, 1).expect("a footing");
        let Outline::Rectangle { half, .. } = f.outline else { panic!("not a rectangle: {:?}", f.outline) };
        assert!((half[0] - a).abs() < 0.02 && (half[1] - b).abs() < 0.02, "half extents {half:?}");
        assert!(f.centre[0].hypot(f.centre[1]) < 0.02, "centre {:?}", f.centre);

        let r = 5.37;
        let pts = scene(
            |x| [r * (x * std::f64::consts::TAU).cos(), r * (x * std::f64::consts::TAU).sin()],
            4000,
            |x, y| [0.8 * r * (2.0 * x - 1.0) * 0.7, 0.8 * r * (2.0 * y - 1.0) * 0.7],
        );
        let f = fit(&pts, &foot, 1).expect("a footing");
        let Outline::Circle { radius } = f.outline else { panic!("not a circle: {:?}", f.outline) };
        assert!((radius - r).abs() < 0.01, "radius {radius}");
    }
}
