//! Railing gaps: stretches of a deck edge where the railing is missing.
//!
//! Deck furniture is clutter to the surface comparison, never a deviation finding, yet a missing stretch
//! of railing is a defect an inspector must hear of (and a hazard to report at once). With labels
//! (segmentation's or the scan's own), the railing returns (code 64, and the tall-furniture returns,
//! code 65, on the railing's line: segmentation gives a lamp post's neighbourhood the lamp's code) are
//! taken to the bridge axis: chainage and offset to its left; each side of the axis is one railing.
//! Along it, returns follow one another at the scan's spacing; a stretch without one is a gap when it is
//! longer than `findings.railing_min_gap_m` and [`SPACING_FACTOR`] times longer than the chance gaps of
//! that railing's returns (the widest spacing around it, the [`SPACING_QUANTILE`] along the railing).
//! A few stray returns inside a gap (a mixed pixel, a bolt of a lamp post's base) do not close it: a
//! run of returns counts as railing only with [`MIN_RUN_RETURNS`] returns over [`MIN_RUN_LENGTH`].
//!
//! A gap in the returns is a gap in the railing only where the scanner would have seen the railing:
//! where it saw the deck edge under it (girder returns in a band across the railing line, below it). A
//! station that sees the outer face of the deck edge sees what stands on it. Where the edge is seen along
//! [`SEEN_FRACTION`] of the gap, the gap is a finding; where not, the stretch is listed as unseen, not
//! judged; so is a gap where returns of another label stand where the railing would (a railing that
//! segmentation took for the girder, say). A railing that stops short of the bridge's ends (or starts on
//! the embankment) has no gap: only stretches between railing returns are looked at. Longest gaps first.

use super::report::RailingGap;
use super::{Reference, findings::bridge_axis};
use crate::base::{label, robust};
use crate::cloud::PointCloud;
use crate::element::ElementClass;
use crate::ifc::alignment::Alignment;
use rayon::prelude::*;

/// Fewest returns a run of railing returns needs to count as railing.
pub const MIN_RUN_RETURNS: usize = 3;
/// Shortest run of railing returns that counts as railing, m (a post is wider than this).
pub const MIN_RUN_LENGTH: f64 = 0.05;
/// Share of a gap's length along which the deck edge under it must have been seen for the gap to be judged.
pub const SEEN_FRACTION: f64 = 0.8;
/// Half width, across the railing line, of the band in which girder returns show the deck edge was seen, m.
const EDGE_BAND: f64 = 0.6;
/// How far below the railing's foot girder returns still show the deck edge, m (a deep fascia).
const EDGE_DEPTH: f64 = 2.5;

/// Railing gaps found, and stretches without railing returns that are not judged.
#[derive(Default)]
pub struct Gaps {
    pub gaps: Vec<RailingGap>,
    pub unseen: Vec<RailingGap>,
}

/// One railing return or girder return near a deck edge, on the bridge axis.
#[derive(Clone, Copy)]
struct OnAxis {
    s: f64,
    offset: f64,
    z: f64,
}

/// Where the railing runs along a gap: its line's offset from the axis and its foot's height at both
/// ends, from the railing returns within [`CONTEXT`] of each end (the deck may rise or curve).
struct Line {
    a: f64,
    b: f64,
    offset: f64,
    foot: [f64; 2],
}

/// Stretch of railing on each side of a gap that gives the railing's line and foot there, m.
const CONTEXT: f64 = 5.0;
/// Height band above the railing's foot that a railing fills, m: returns of another label there (a
/// railing segmentation took for the girder) mean the railing may stand there.
const RAILING_BAND: [f64; 2] = [0.2, 1.0];
/// Half width across the railing line of that band, m.
const RAILING_HALF_WIDTH: f64 = 0.3;
/// Share of a gap's length along which returns of another label in the railing band leave it unjudged.
const OTHER_FRACTION: f64 = 0.2;

impl Line {
    fn foot_at(&self, s: f64) -> f64 {
        let t = if self.b > self.a { ((s - self.a) / (self.b - self.a)).clamp(0.0, 1.0) } else { 0.5 };
        self.foot[0] + t * (self.foot[1] - self.foot[0])
    }
    /// Whether `p` lies on the outer face of the deck edge under the railing.
    fn on_edge(&self, p: &OnAxis) -> bool {
        let foot = self.foot_at(p.s);
        (p.offset - self.offset).abs() <= EDGE_BAND && p.z <= foot + 0.1 && p.z >= foot - EDGE_DEPTH
    }
    /// Whether `p` lies where the railing would stand.
    fn in_railing(&self, p: &OnAxis) -> bool {
        let h = p.z - self.foot_at(p.s);
        (p.offset - self.offset).abs() <= RAILING_HALF_WIDTH && (RAILING_BAND[0]..=RAILING_BAND[1]).contains(&h)
    }
}

/// The railing gaps of a labelled scan, along the bridge axis of `reference`; none without labels,
/// girder or railing returns.
pub fn find(reference: &Reference, cloud: &PointCloud, min_gap: f64) -> Gaps {
    let mut out = Gaps::default();
    let Some(labels) = cloud.label() else { return out };
    if !reference.elements.iter().any(|e| e.class == ElementClass::Girder) {
        return out;
    }
    let axis = bridge_axis(reference);
    let on_axis = |i: usize| {
        let p = reference.local_of(cloud, i);
        let (s, offset) = axis.station_offset(p);
        OnAxis { s, offset, z: p[2] }
    };
    let furniture = |l: u8| l == label::RAILING || l == label::LAMP;
    let returns = |code: u8| -> Vec<OnAxis> { (0..labels.len()).filter(|&i| labels[i] == code).map(on_axis).collect() };
    let (railing, lamp) = (returns(label::RAILING), returns(label::LAMP));
    let mut lines: Vec<(bool, Line)> = Vec::new();
    for left in [true, false] {
        let side = |v: &[OnAxis]| -> Vec<OnAxis> { v.iter().filter(|p| (p.offset > 0.0) == left).copied().collect() };
        let mut rail = side(&railing);
        if rail.is_empty() {
            continue;
        }
        // Segmentation labels all furniture around a lamp post as the lamp's: what of it stands on the
        // railing line is railing too (or the post, which stands in for it there).
        let line = robust::median(&mut rail.iter().map(|p| p.offset).collect::<Vec<_>>());
        rail.extend(side(&lamp).into_iter().filter(|p| (p.offset - line).abs() <= RAILING_HALF_WIDTH));
        rail.sort_by(|a, b| a.s.total_cmp(&b.s));
        for (a, b) in gaps(&rail, min_gap) {
            let near = |lo: f64, hi: f64| rail.iter().filter(move |p| p.s >= lo && p.s <= hi);
            let foot = |lo: f64, hi: f64| robust::quantile(&mut near(lo, hi).map(|p| p.z).collect::<Vec<_>>(), 0.05);
            let mut offsets: Vec<f64> = near(a - CONTEXT, a).chain(near(b, b + CONTEXT)).map(|p| p.offset).collect();
            let offset = robust::median(&mut offsets);
            lines.push((left, Line { a, b, offset, foot: [foot(a - CONTEXT, a), foot(b, b + CONTEXT)] }));
        }
    }
    if lines.is_empty() {
        return out;
    }
    // One pass over the other returns: the deck edge under each gap, and anything standing in its railing.
    let hits: Vec<(usize, f64, bool)> = (0..labels.len())
        .into_par_iter()
        .filter(|&i| !furniture(labels[i]))
        .flat_map_iter(|i| {
            let p = on_axis(i);
            let girder = labels[i] == label::GIRDER;
            lines.iter().enumerate().filter_map(move |(k, (left, line))| {
                if p.s < line.a || p.s > line.b || (p.offset > 0.0) != *left {
                    return None;
                }
                // (gap, chainage, on the deck edge rather than in the railing)
                if girder && line.on_edge(&p) {
                    Some((k, p.s, true))
                } else {
                    line.in_railing(&p).then_some((k, p.s, false))
                }
            })
        })
        .collect();
    let (mut edge, mut other) = (vec![Vec::new(); lines.len()], vec![Vec::new(); lines.len()]);
    for (k, s, on_edge) in hits {
        if on_edge { edge[k].push(s) } else { other[k].push(s) }
    }
    for (k, (left, line)) in lines.iter().enumerate() {
        let seen = seen_fraction(&edge[k], line.a, line.b);
        let gap = describe(reference, &axis, *left, line, seen);
        if seen >= SEEN_FRACTION && seen_fraction(&other[k], line.a, line.b) < OTHER_FRACTION {
            out.gaps.push(gap)
        } else {
            out.unseen.push(gap)
        }
    }
    out.gaps.sort_by(|a, b| b.length_m.total_cmp(&a.length_m).then(a.from_chainage.total_cmp(&b.from_chainage)));
    out
}

/// How many times the widest spacing of railing returns within [`CONTEXT`] on either side (and the
/// [`SPACING_QUANTILE`] of the spacings along the whole railing) a gap must be: where the railing's thin
/// bars are caught only now and then (a sparse scan, a far station), stretches of a metre or two without
/// a return are chance, not a missing railing (foreign p4, a quarter of the reference density: 1.6 m).
pub const SPACING_FACTOR: f64 = 3.0;
/// Quantile of the spacings between consecutive railing returns along one railing that stands for its
/// chance gaps.
pub const SPACING_QUANTILE: f64 = 0.99;

/// Stretches `(from, to)` of chainage between runs of railing returns (sorted by chainage) longer than
/// `min_gap` and than [`SPACING_FACTOR`] times the widest spacing of the returns around them and the
/// railing's chance gaps; runs too small to be railing are passed over.
fn gaps(rail: &[OnAxis], min_gap: f64) -> Vec<(f64, f64)> {
    // Runs: returns closer than the smallest gap to their neighbour.
    let mut runs: Vec<(f64, f64, usize)> = Vec::new();
    for p in rail {
        match runs.last_mut() {
            Some(r) if p.s - r.1 < min_gap => {
                r.1 = p.s;
                r.2 += 1;
            }
            _ => runs.push((p.s, p.s, 1)),
        }
    }
    let railing: Vec<(f64, f64)> = runs
        .into_iter()
        .filter(|&(a, b, n)| n >= MIN_RUN_RETURNS && b - a >= MIN_RUN_LENGTH)
        .map(|(a, b, _)| (a, b))
        .collect();
    // The widest spacing between consecutive returns inside lo..=hi.
    let widest = |lo: f64, hi: f64| -> f64 {
        let i = rail.partition_point(|p| p.s < lo);
        let j = rail.partition_point(|p| p.s <= hi);
        rail[i..j].windows(2).map(|w| w[1].s - w[0].s).fold(0.0, f64::max)
    };
    // Along the whole railing, the spacing only one in a hundred exceeds (the gap itself left out): the
    // longest chance gaps of a sparse scan are the tail of this distribution, longer than any within a
    // few metres.
    let mut spacings: Vec<f64> = rail.windows(2).map(|w| w[1].s - w[0].s).collect();
    spacings.sort_by(f64::total_cmp);
    let tail_without = |g: f64| -> f64 {
        let n = spacings.len().saturating_sub(1);
        if n == 0 {
            return 0.0;
        }
        let k = ((SPACING_QUANTILE * (n - 1) as f64).round() as usize).min(n - 1);
        let removed = spacings.partition_point(|&d| d < g);
        spacings[if removed <= k { k + 1 } else { k }]
    };
    railing
        .windows(2)
        .map(|w| (w[0].1, w[1].0))
        .filter(|&(a, b)| {
            let around = widest(a - CONTEXT, a).max(widest(b, b + CONTEXT)).max(tail_without(b - a));
            b - a >= min_gap.max(SPACING_FACTOR * around)
        })
        .collect()
}

/// Share of the chainage stretch `a`–`b` within half a bin of a deck-edge return (bins of a tenth of the
/// stretch, at most 0.5 m).
fn seen_fraction(edge: &[f64], a: f64, b: f64) -> f64 {
    let bins = (((b - a) / 0.5).ceil() as usize).max(10);
    let w = (b - a) / bins as f64;
    let mut hit = vec![false; bins];
    for &s in edge {
        if s >= a && s < b {
            hit[(((s - a) / w) as usize).min(bins - 1)] = true;
        }
    }
    hit.iter().filter(|&&h| h).count() as f64 / bins as f64
}

fn describe(reference: &Reference, axis: &Alignment, left: bool, line: &Line, seen: f64) -> RailingGap {
    let side = if left { "left" } else { "right" };
    let at = |s: f64| {
        let p = axis.point(s);
        let l = axis.left(s);
        reference.frame.to_world([p[0] + line.offset * l[0], p[1] + line.offset * l[1], line.foot_at(s)])
    };
    let (a, b) = (line.a, line.b);
    RailingGap {
        side: side.into(),
        region: format!("{side} railing, chainage {a:.1}–{b:.1} m"),
        from_chainage: a,
        to_chainage: b,
        length_m: b - a,
        deck_edge_seen_pct: 100.0 * seen,
        from: at(a),
        to: at(b),
        centre: at(0.5 * (a + b)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: &[f64]) -> Vec<OnAxis> {
        s.iter().map(|&s| OnAxis { s, offset: 5.0, z: 1.0 }).collect()
    }

    #[test]
    fn a_gap_is_a_stretch_between_runs_and_stray_returns_do_not_close_it() {
        let mut s: Vec<f64> = (0..100).map(|k| 0.1 * k as f64).collect(); // 0–9.9 m
        s.extend([12.0, 12.01]); // two strays in the gap
        s.extend((0..50).map(|k| 15.0 + 0.1 * k as f64)); // 15–19.9 m
        let g = gaps(&at(&s), 1.0);
        assert_eq!(g.len(), 1);
        assert!((g[0].0 - 9.9).abs() < 1e-9 && (g[0].1 - 15.0).abs() < 1e-9, "{g:?}");
        // Every return 0.5 m apart: no gap at a 1 m threshold, every space one at 0.4 m (but runs of one
        // return are no railing).
        let sparse: Vec<f64> = (0..40).map(|k| 0.5 * k as f64).collect();
        assert!(gaps(&at(&sparse), 1.0).is_empty());
        assert!(gaps(&at(&sparse), 0.4).is_empty());
        // Returns 0.5 m apart around a 1.4 m stretch: chance; a 1.6 m stretch: a gap.
        for (stretch, found) in [(1.4, false), (1.6, true)] {
            let mut s: Vec<f64> = (0..20).map(|k| 0.5 * k as f64).collect(); // 0–9.5 m
            s.extend((0..20).map(|k| 9.5 + stretch + 0.5 * k as f64));
            assert_eq!(gaps(&at(&s), 1.0).len(), found as usize, "{stretch} m");
        }
    }

    #[test]
    fn the_deck_edge_must_be_seen_along_the_gap() {
        let edge: Vec<f64> = (0..50).map(|k| 10.0 + 0.1 * k as f64).collect(); // 10–14.9 m
        assert!((seen_fraction(&edge, 10.0, 15.0) - 1.0).abs() < 1e-9);
        assert!((seen_fraction(&edge, 10.0, 20.0) - 0.5).abs() < 1e-9);
        assert_eq!(seen_fraction(&[], 10.0, 20.0), 0.0);
    }
}
