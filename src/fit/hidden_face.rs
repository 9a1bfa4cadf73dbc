//! A pier face that no station saw (the side turned to an abutment, or to the twin column of an end
//! support): where is it?
//!
//! Only its two neighbouring faces tell: they run up to it, and each ends in the rounded corner it
//! shares with the hidden face. A face's straight points stop a fillet radius short of the sharp corner
//! and its arc bends away from the line, so "where the side points end" misses the face by roughly the
//! radius (≈ 90 mm on the reference-scale synthetic bridge). Instead, per slice, the hidden face's
//! offset from the opposite face is the one whose two rounded corners — arcs of the pier's own fillet
//! radius, measured at the corners that were seen — fit the side points best (residuals capped, so
//! mixed pixels trailing off the silhouette and bushes at the foot cannot steer it). A face nobody saw
//! can only be inferred as the simplest shape its neighbours allow, so the per-slice offsets are then
//! replaced by one robust straight line over the pier's height (a plane, tapering if the data says so):
//! slices polluted by vegetation fall out as outliers instead of bending the face. Where most slices are
//! too sparse to show an arc of their own, their points are pooled over the height and the line is
//! shifted to the corners they show together ([`OffsetModel::reaching`]).

use super::fillet::{TELLS, corner_radius, fits_as_well, rounded_distance};
use super::section::{SliceFit, polygon};
use crate::base::robust::{self, Line2, P2};

/// Residual cap of the rounded-corner fit, m: about eight times the range noise of a survey scanner.
const CAP: f64 = 0.01;
/// Largest fillet radius looked for, m.
const R_MAX: f64 = 0.3;
/// Points this close to a face line count as on its straight part, m (a few times the range noise).
const STRAIGHT: f64 = 0.003;
/// Search step of the offset, m (then refined by golden section).
const STEP: f64 = 0.002;

fn unit(a: P2) -> Option<P2> {
    let n = a[0].hypot(a[1]);
    (n > 1e-12).then(|| [a[0] / n, a[1] / n])
}

/// Corner fillet radii of a pier: per corner, the median of the radii fitted in the kept slices where
/// both of its faces were measured; a corner never seen whole takes the median over the other corners
/// (one formwork made them all). Where no slice holds enough points at any corner for a fit of its own
/// (a sparse scan: a few points a face per slice), each corner's points are pooled over the slices
/// that saw it whole, in the corner's own frame, and fitted once. `None` when no corner was seen whole.
pub fn corner_radii<'a>(kept: &[&SliceFit<4>], slice_points: impl Fn(f64) -> Option<&'a [P2]>) -> Option<[f64; 4]> {
    let mut per: [Vec<f64>; 4] = Default::default();
    let mut pooled: [Vec<(P2, f64)>; 4] = Default::default();
    for f in kept {
        let (Some(poly), Some(pts)) = (polygon(&f.lines), slice_points(f.station)) else { continue };
        for j in (0..4).filter(|&j| f.measured((j + 3) % 4) && f.measured(j)) {
            let (prev, v, next) = (poly[(j + 3) % 4], poly[j], poly[(j + 1) % 4]);
            per[j].extend(corner_radius(pts, prev, v, next, R_MAX));
            pooled[j].extend(in_corner_frame(pts, prev, v, next));
        }
    }
    let mut all: Vec<f64> = per.iter().flatten().copied().collect();
    if all.is_empty() {
        for (j, corner) in pooled.iter().enumerate() {
            per[j].extend(pooled_radius(corner));
        }
        all = per.iter().flatten().copied().collect();
    }
    if all.is_empty() {
        return None;
    }
    let overall = robust::median(&mut all);
    Some(per.map(|mut r| if r.is_empty() { overall } else { robust::median(&mut r) }))
}

/// The points of a slice in the frame of its corner `v`: the face towards `prev` along +x, the other face
/// on the +y side, each with the corner's angle, so that the corners of many slices overlay.
fn in_corner_frame(pts: &[P2], prev: P2, v: P2, next: P2) -> Vec<(P2, f64)> {
    let (Some(x), Some(n)) = (unit([prev[0] - v[0], prev[1] - v[1]]), unit([next[0] - v[0], next[1] - v[1]])) else {
        return Vec::new();
    };
    let side = (x[0] * n[1] - x[1] * n[0]).signum();
    let y = [-x[1] * side, x[0] * side];
    let angle = (x[0] * n[0] + x[1] * n[1]).clamp(-1.0, 1.0).acos();
    pts.iter()
        .map(|q| {
            let w = [q[0] - v[0], q[1] - v[1]];
            ([w[0] * x[0] + w[1] * x[1], w[0] * y[0] + w[1] * y[1]], angle)
        })
        .collect()
}

/// The fillet radius of one corner from its points pooled over slices ([`in_corner_frame`]), at the
/// median corner angle.
fn pooled_radius(corner: &[(P2, f64)]) -> Option<f64> {
    if corner.is_empty() {
        return None;
    }
    let mut angles: Vec<f64> = corner.iter().map(|c| c.1).collect();
    let angle = robust::median(&mut angles);
    let pts: Vec<P2> = corner.iter().map(|c| c.0).collect();
    corner_radius(&pts, [1.0, 0.0], [0.0, 0.0], [angle.cos(), angle.sin()], R_MAX)
}

/// The radius a hidden corner is fitted with: the median of the pier's corner radii (0 without any).
pub fn hidden_corner_radius(radii: Option<[f64; 4]>) -> f64 {
    radii.map_or(0.0, |mut r| robust::median(&mut r))
}

/// The face opposite face `k` and the unit normal from it towards face `k`.
fn opposite(lines: &[Line2; 4], k: usize) -> (Line2, P2) {
    let opp = lines[(k + 2) % 4];
    let side = opp.dist(lines[k].p).signum();
    (opp, [-opp.d[1] * side, opp.d[0] * side])
}

/// The line of face `k` at offset `a` from the opposite face, towards face `k`.
fn shifted(opp: &Line2, normal: P2, a: f64) -> Line2 {
    Line2 { p: [opp.p[0] + normal[0] * a, opp.p[1] + normal[1] * a], d: opp.d }
}

/// Offset of hidden face `k` from its opposite face in one slice (`lines` from the slice's fit, face
/// `k`'s own line only a placeholder), from the rounded corners at the ends of the two side faces (a
/// radius beyond their straight points where too few points show them). `None` when the side faces
/// show too little of their far ends.
pub fn slice_offset(pts: &[P2], lines: &[Line2; 4], k: usize, radius: f64) -> Option<(f64, Placed)> {
    let (opp, normal) = opposite(lines, k);
    let sides = [lines[(k + 3) % 4], lines[(k + 1) % 4]];
    let reach = |q: P2| (q[0] - opp.p[0]) * normal[0] + (q[1] - opp.p[1]) * normal[1];
    // The side faces' points from where they end back to a radius and 0.5 m before it, straight or
    // bending away from their line towards the hidden face.
    let far = reach_extent(pts, &sides, 0.02, reach)?;
    let near = corner_points(pts, &sides, reach, far - radius - 0.5, f64::INFINITY, radius);
    // Where the side faces show no arc (seen at grazing angles, sparsely), their straight points end at
    // the tangent point: the face lies a radius beyond. That is also the prior of the fit below, so weak
    // (a centimetre from it costs a tenth of one point off its arc) that any arc seen outweighs it.
    let prior = reach_extent(pts, &sides, STRAIGHT, reach).unwrap_or(far) + radius;
    if near.len() < 12 {
        return Some((prior, Placed::BeyondStraightEnd));
    }
    let arcs = |a: f64| arc_cost(&near, &opp, normal, &sides, a, radius);
    // The face lies at or beyond the dense end of the side points, by up to a radius and a bit.
    let (lo, hi) = (far - 0.03, far + radius + 0.05);
    let n = ((hi - lo) / STEP).ceil() as usize;
    let cost = |a: f64| arcs(a) + 0.1 * (CAP * (a - prior) / 0.01).powi(2);
    let best = (0..=n).map(|i| lo + i as f64 * STEP).min_by(|&a, &b| cost(a).total_cmp(&cost(b)))?;
    let best = robust::golden_min(cost, best - STEP, best + STEP, 30);
    let placed = if bounded_outward(arcs, best, hi) { Placed::FromArcs } else { Placed::BeyondStraightEnd };
    Some((best, placed))
}

/// Whether the points' arc cost bounds a hidden face placed at `best` from outside: every offset more
/// than [`TELLS`] beyond it, up to `hi`, fits worse ([`fits_as_well`]). Side points that stop
/// short of their corners fit a face anywhere beyond them alike, however many there are (a scan's
/// columns dense up the face, the last one 0.27 m before the corner on a foreign p4 end pier): such a
/// placement is only a lower bound.
fn bounded_outward(arcs: impl Fn(f64) -> f64, best: f64, hi: f64) -> bool {
    let farther = std::iter::successors(Some(best + TELLS), |a| Some(a + STEP)).take_while(|&a| a <= hi);
    !fits_as_well(arcs, best, farther)
}

/// The points of a slice that can lie on its side faces' ends or the rounded corners there: within a
/// radius and a bit of a side line, and reaching from `from` to `to` towards the hidden face.
fn corner_points(
    pts: &[P2],
    sides: &[Line2; 2],
    reach: impl Fn(P2) -> f64,
    from: f64,
    to: f64,
    radius: f64,
) -> Vec<P2> {
    pts.iter()
        .copied()
        .filter(|&q| (from..to).contains(&reach(q)) && sides.iter().any(|l| l.dist(q).abs() <= radius + 0.03))
        .collect()
}

/// How badly the side points `near` miss the two rounded corners (radius `radius`) that face `k` makes
/// with its side faces `sides` when it lies at offset `a` from its opposite face `opp` (unit `normal`
/// towards it): the sum of squared distances, each capped at [`CAP`] so strays cannot steer it.
fn arc_cost(near: &[P2], opp: &Line2, normal: P2, sides: &[Line2; 2], a: f64, radius: f64) -> f64 {
    let line = shifted(opp, normal, a);
    let corner = |j: usize| {
        let v = sides[j].intersect(&line)?;
        let foot = sides[j].intersect(opp)?;
        let back = unit([foot[0] - v[0], foot[1] - v[1]])?;
        let other = sides[1 - j].intersect(&line)?;
        let across = unit([other[0] - v[0], other[1] - v[1]])?;
        let half = (back[0] * across[0] + back[1] * across[1]).clamp(-1.0, 1.0).acos() / 2.0;
        Some((v, back, across, half))
    };
    let (Some(c0), Some(c1)) = (corner(0), corner(1)) else { return f64::INFINITY };
    // Each point is measured against the corner of its nearer side only: seen from the other corner, the
    // hidden face runs on as an unbounded ray, right through this corner's arc, and points caught on the
    // arc (a silhouette's tangent points, 1–2 cm in from the side) would fit a face placed through them.
    near.iter()
        .map(|&q| {
            let (v, u1, u2, half) = if sides[0].dist(q).abs() <= sides[1].dist(q).abs() { c0 } else { c1 };
            rounded_distance(q, v, u1, u2, half, radius).min(CAP).powi(2)
        })
        .sum::<f64>()
}

/// How a slice placed its hidden face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placed {
    /// From the rounded corners its side points show: an estimate either way.
    FromArcs,
    /// A radius beyond where its straight side points end, which show no arc that bounds it from
    /// outside (too few, or stopping short of the corner): a lower bound, short wherever they stop
    /// before the corner ([`OffsetModel::reaching`]).
    BeyondStraightEnd,
}

/// Where the side faces' points within `band` of their lines end, towards the hidden face ([`dense_end`]).
fn reach_extent(pts: &[P2], sides: &[Line2; 2], band: f64, reach: impl Fn(P2) -> f64) -> Option<f64> {
    dense_end(pts.iter().filter(|&&q| sides.iter().any(|l| l.dist(q).abs() < band)).map(|&q| reach(q)).collect())
}

/// The far end of a run of positions: the last whose 2 cm neighbourhood still holds a third of the typical
/// density (mixed pixels behind the silhouette run on sparsely). `None` for fewer than 8.
fn dense_end(mut r: Vec<f64>) -> Option<f64> {
    if r.len() < 8 {
        return None;
    }
    r.sort_by(f64::total_cmp);
    let density: Vec<usize> = (0..r.len()).map(|i| i + 1 - r.partition_point(|&t| t < r[i] - 0.02)).collect();
    let mut d: Vec<f64> = density.iter().map(|&c| c as f64).collect();
    let typical = robust::median(&mut d);
    let end = (0..r.len()).rev().find(|&i| density[i] as f64 >= 0.3 * typical)?;
    Some(r[end])
}

/// One kept slice as the hidden-face model sees it: its height, its points, and its four face lines (the
/// faces it measured, the others carried over from neighbouring slices; the hidden face's a placeholder).
pub type SliceLines<'a> = (f64, &'a [P2], [Line2; 4]);

/// The hidden face's offset over the pier's height: a robust straight line through the per-slice
/// offsets, or their median when fewer than three slices gave one (or the line is not a function of
/// height).
#[derive(Debug, Clone, Copy)]
pub struct OffsetModel {
    line: Option<Line2>,
    median: f64,
}

/// A slice as [`OffsetModel::reaching`] pools it: the model's offset `a` at its height, its opposite
/// face, the unit normal from that face towards the hidden one, and the two side faces.
struct SliceFrame {
    a: f64,
    opp: Line2,
    normal: P2,
    sides: [Line2; 2],
}

impl SliceFrame {
    /// How far `q` lies from the opposite face, towards the hidden one.
    fn reach(&self, q: P2) -> f64 {
        (q[0] - self.opp.p[0]) * self.normal[0] + (q[1] - self.opp.p[1]) * self.normal[1]
    }
}

impl OffsetModel {
    /// From `(height, offset)` samples; `None` without any.
    pub fn fit(samples: &[(f64, f64)]) -> Option<OffsetModel> {
        if samples.is_empty() {
            return None;
        }
        let mut a: Vec<f64> = samples.iter().map(|s| s.1).collect();
        let median = robust::median(&mut a);
        let line = if samples.len() >= 3 {
            let pts: Vec<P2> = samples.iter().map(|&(z, a)| [z, a]).collect();
            robust::robust_line(&pts, Line2::through([0.0, median], [1.0, median]))
                .map(|f| f.line)
                .filter(|l| l.d[0].abs() > 0.99)
        } else {
            None
        };
        Some(OffsetModel { line, median })
    }

    /// From `(height, offset)` samples that are each only a lower bound (slices [`Placed::BeyondStraightEnd`]):
    /// a constant offset, their median, for [`OffsetModel::reaching`] to shift out to where the pooled
    /// side points end. The face's lean cannot be told from such bounds: a slice's side points end at
    /// the last scan column it caught, and in a sparse scan that falls anywhere along the side's last
    /// stretch. On foreign p4 from the raw stations one end pier's slices ended 1.77, 2.03, 2.20 or
    /// 2.42 m from its far face in no order over its height, the line through them leant 0.35 m over
    /// 7 m, and, shifted out to the pooled ends, put the hidden face 0.3 m out at the foot (the line
    /// through each few slices' largest bound fared no better where one slice's bound ran 0.3 m long).
    /// The simplest shape the evidence allows is the one kept: as thick across the hidden face all the
    /// way up as at the median slice, the hidden face following the opposite one.
    pub fn fit_lower_bounds(samples: &[(f64, f64)]) -> Option<OffsetModel> {
        let mut a: Vec<f64> = samples.iter().map(|s| s.1).collect();
        (!a.is_empty()).then(|| OffsetModel { line: None, median: robust::median(&mut a) })
    }

    pub fn at(&self, z: f64) -> f64 {
        self.line.and_then(|l| l.y_at(z)).unwrap_or(self.median)
    }

    /// The model shifted to where the corners pooled over `slices` put it: the slices that placed the face
    /// [`Placed::BeyondStraightEnd`], each too sparse to show an arc of its own. Such a slice's offset, a
    /// radius beyond where its straight side points end, is biased both ways. It falls short where the side
    /// points stop before the corner, as they do in a sparse scan (a few points a side face per slice, one
    /// side or none in many): each slice's far end falls somewhere along the last stretch, and the line
    /// through them runs through its middle. It runs long where the arc's first millimetres still lie in
    /// the straight band: an arc of radius r stays within δ of its tangent line for √(2rδ), 24 mm at
    /// r = 0.1 m and δ = 3 mm, which put the abutment faces of the foreign p1 end piers 17 mm out (and their
    /// twins with them). Pooled, in each slice's own frame, the points show the arc wherever some slices
    /// caught part of it, and the straight points past the model's tangent where it falls short; the shift
    /// is fitted to them with the arc cost of [`slice_offset`] and the same weak pull towards the slices'
    /// own placement, which decides only where the pooled points show neither.
    ///
    /// Also says whether the pooled points bound the shifted face from outside ([`bounded_outward`]);
    /// where they do not, it is still a lower bound.
    pub fn reaching(self, slices: &[SliceLines], k: usize, radius: f64) -> (OffsetModel, bool) {
        let frames: Vec<SliceFrame> = slices
            .iter()
            .map(|(z, _, lines)| {
                let (opp, normal) = opposite(lines, k);
                SliceFrame { a: self.at(*z), opp, normal, sides: [lines[(k + 3) % 4], lines[(k + 1) % 4]] }
            })
            .collect();
        // How far the pooled straight points run past the model: the search reaches that far out.
        let straight_excess: Vec<f64> = slices
            .iter()
            .zip(&frames)
            .flat_map(|((_, pts, _), f)| {
                pts.iter()
                    .filter(|&&q| f.sides.iter().any(|l| l.dist(q).abs() < STRAIGHT))
                    .map(move |&q| f.reach(q) + radius - f.a)
            })
            .collect();
        let out = dense_end(straight_excess).unwrap_or(0.0).max(0.0);
        let pooled: Vec<(&SliceFrame, Vec<P2>)> = slices
            .iter()
            .zip(&frames)
            .map(|((_, pts, _), f)| {
                let (from, to) = (f.a - 2.0 * radius - 0.5, f.a + out + radius + 0.05);
                (f, corner_points(pts, &f.sides, |q| f.reach(q), from, to, radius))
            })
            .collect();
        if pooled.iter().all(|p| p.1.is_empty()) {
            return (self, false);
        }
        let arcs = |e: f64| {
            pooled.iter().map(|(f, near)| arc_cost(near, &f.opp, f.normal, &f.sides, f.a + e, radius)).sum::<f64>()
        };
        // The weak pull of [`slice_offset`], towards a radius beyond where the pooled straight points end
        // (never inside the slices' own placement): it decides only where the points show no arc.
        let cost = |e: f64| arcs(e) + 0.1 * (CAP * (e - out) / 0.01).powi(2);
        let (lo, hi) = (-radius - 0.03, out + radius + 0.05);
        let n = ((hi - lo) / STEP).ceil() as usize;
        let Some(best) = (0..=n).map(|i| lo + i as f64 * STEP).min_by(|&a, &b| cost(a).total_cmp(&cost(b))) else {
            return (self, false);
        };
        let e = robust::golden_min(cost, best - STEP, best + STEP, 30);
        let shifted =
            OffsetModel { line: self.line.map(|l| Line2 { p: [l.p[0], l.p[1] + e], d: l.d }), median: self.median + e };
        (shifted, bounded_outward(arcs, e, hi))
    }
}

/// The line of hidden face `k` at `offset` from the opposite face of `lines`.
pub fn line_at(lines: &[Line2; 4], k: usize, offset: f64) -> Line2 {
    let (opp, normal) = opposite(lines, k);
    shifted(&opp, normal, offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 1 m rectangle section with corners rounded at `r`, sampled every 2 mm, seen from below
    /// and the left only: the right face (k = 1 of bottom, right, top, left) is hidden.
    fn section(r: f64) -> (Vec<P2>, [Line2; 4]) {
        let (w, h) = (2.0, 1.0);
        let mut pts = Vec::new();
        let mut t = r;
        while t <= w - r {
            pts.push([t, 0.0]); // bottom
            pts.push([t, h]); // top
            t += 0.002;
        }
        let mut t = r;
        while t <= h - r {
            pts.push([0.0, t]); // left
            t += 0.002;
        }
        // The arcs at the right end of the bottom and top faces, as far as they turn (the half facing away
        // from the scanner stays unseen).
        for i in 0..30 {
            let a = std::f64::consts::FRAC_PI_4 * i as f64 / 30.0;
            pts.push([w - r + r * a.sin(), r - r * a.cos()]);
            pts.push([w - r + r * a.sin(), h - r + r * a.cos()]);
        }
        let lines = [
            Line2 { p: [0.0, 0.0], d: [1.0, 0.0] },
            Line2 { p: [1.5, 0.0], d: [0.0, 1.0] }, // wrong placeholder
            Line2 { p: [w, h], d: [-1.0, 0.0] },
            Line2 { p: [0.0, h], d: [0.0, -1.0] },
        ];
        (pts, lines)
    }

    #[test]
    fn a_hidden_face_is_placed_from_the_rounded_corners_of_its_neighbours() {
        for r in [0.05, 0.1, 0.2] {
            let (pts, lines) = section(r);
            let (a, placed) = slice_offset(&pts, &lines, 1, r).unwrap();
            assert_eq!(placed, Placed::FromArcs);
            // Offset from the left face (x = 0) to the right face (x = 2).
            assert!((a - 2.0).abs() < 0.002, "r {r}: offset {a}");
            // Where the straight points end is a radius short: the error this module exists to remove.
            let end = pts.iter().filter(|q| q[1].abs() < 0.002).map(|q| q[0]).fold(0.0, f64::max);
            assert!(2.0 - end > 0.5 * r, "r {r}: straight points end at {end}");
        }
    }

    #[test]
    fn sparse_side_faces_without_an_arc_put_the_face_a_radius_beyond_their_ends() {
        // Side faces seen at grazing angles: a point every 65 mm up to a tangent point, no arc.
        let r = 0.05;
        let (mut pts, lines) = section(r);
        pts.retain(|q| (q[1].abs() < 1e-9 || (q[1] - 1.0).abs() < 1e-9) && q[0] <= 2.0 - r);
        pts = pts.into_iter().enumerate().filter(|(i, _)| i % 66 == 0).map(|(_, q)| q).collect();
        let (a, placed) = slice_offset(&pts, &lines, 1, r).unwrap();
        assert_eq!(placed, Placed::BeyondStraightEnd);
        assert!((a - 2.0).abs() < 0.07, "offset {a}");
        let end = pts.iter().map(|q| q[0]).fold(0.0, f64::max);
        assert!(a > end + 0.5 * r, "offset {a}, points end at {end}");
    }

    #[test]
    fn dense_side_faces_that_stop_short_of_their_corners_give_a_lower_bound() {
        // A point every 2 mm along both side faces, ending 0.27 m before the tangent points: however
        // many, they fit a face anywhere beyond them alike, so the placement is only a lower bound.
        let r = 0.09;
        let (mut pts, lines) = section(r);
        pts.retain(|q| (q[1].abs() < 1e-9 || (q[1] - 1.0).abs() < 1e-9) && q[0] <= 2.0 - r - 0.27);
        let (a, placed) = slice_offset(&pts, &lines, 1, r).unwrap();
        assert_eq!(placed, Placed::BeyondStraightEnd, "offset {a}");
        assert!((a - (2.0 - 0.27)).abs() < 0.01, "offset {a}");
    }

    #[test]
    fn the_offset_line_over_the_height_ignores_polluted_slices() {
        let mut s: Vec<(f64, f64)> =
            (0..40).map(|i| (i as f64 * 0.25, 5.9 + 0.001 * ((i * 7 % 5) as f64 - 2.0))).collect();
        s[3].1 += 0.6; // a bush
        s[4].1 += 0.4;
        let m = OffsetModel::fit(&s).unwrap();
        assert!((m.at(0.75) - 5.9).abs() < 0.003 && (m.at(9.0) - 5.9).abs() < 0.003, "{} {}", m.at(0.75), m.at(9.0));
    }
    #[test]
    fn lower_bounds_scattered_over_the_height_give_an_upright_face() {
        // Twenty sparse slices of the hidden-face section: each side shows a point every 132 mm, ending at
        // whichever column it caught last (0, 0.1, 0.25 or 0.4 m before its tangent point), the short
        // ends gathered towards the top. The face stands at 2 m all the way up.
        let r = 0.1;
        let (_, lines) = section(r);
        let short =
            [0.0, 0.0, 0.1, 0.0, 0.0, 0.25, 0.0, 0.1, 0.0, 0.25, 0.1, 0.4, 0.0, 0.25, 0.4, 0.1, 0.4, 0.25, 0.0, 0.4];
        let slices: Vec<(f64, Vec<P2>)> = short
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let end = 2.0 - r - c;
                let pts =
                    (0..10).flat_map(|j| [[end - 0.132 * j as f64, 0.0], [end - 0.132 * j as f64, 1.0]]).collect();
                (i as f64 * 0.25, pts)
            })
            .collect();
        let views: Vec<SliceLines> = slices.iter().map(|(z, p)| (*z, &p[..], lines)).collect();
        let samples: Vec<(f64, f64)> = views
            .iter()
            .map(|(z, p, l)| {
                let (a, placed) = slice_offset(p, l, 1, r).unwrap();
                assert_eq!(placed, Placed::BeyondStraightEnd);
                (*z, a)
            })
            .collect();
        let (bottom, top) = (0.0, 4.75);
        let upright = OffsetModel::fit_lower_bounds(&samples).unwrap().reaching(&views, 1, r).0;
        for z in [bottom, top] {
            assert!((upright.at(z) - 2.0).abs() < 0.005, "at {z}: {:.3}", upright.at(z));
        }
        // The line through the bounds' middle leans, and shifted out to the pooled ends, overshoots below.
        let leaning = OffsetModel::fit(&samples).unwrap().reaching(&views, 1, r).0;
        assert!(leaning.at(bottom) - 2.0 > 0.1, "leaning: {:.3} at the foot", leaning.at(bottom));
    }

    #[test]
    fn silhouette_points_on_a_corner_arc_place_the_face_beyond_them() {
        // A scanner sees a rounded corner only where its rays graze the arc: one tangent point a slice,
        // here 57 mm short of the hidden face and 10 mm in from the side, with the side's straight points
        // stopping well short of the corner (a sparse scan). Seen from the other corner, the hidden face
        // runs on through this one, so those points must not be taken for the face itself.
        let r = 0.1;
        let (mut pts, lines) = section(r);
        pts.retain(|q| q[0] <= 1.75);
        let a = 0.43f64.asin();
        for _ in 0..15 {
            pts.push([2.0 - r + r * a.sin(), r - r * a.cos()]);
            pts.push([2.0 - r + r * a.sin(), 1.0 - r + r * a.cos()]);
        }
        let (offset, placed) = slice_offset(&pts, &lines, 1, r).unwrap();
        assert_eq!(placed, Placed::FromArcs);
        assert!((offset - 2.0).abs() < 0.003, "offset {offset}");
    }

    #[test]
    fn pooled_slices_correct_an_arc_read_as_straight() {
        // Twenty sparse slices of a pier whose far face is hidden: each side face shows a few straight
        // points and the arc's first millimetres, which lie within the straight band and carry the
        // slices' own placement (a radius beyond where they end) 20 mm too far out; a few slices also
        // caught one tangent point on the arc. Pooled, the points put the face back.
        let r = 0.1;
        let (full, lines) = section(r);
        let sparse: Vec<P2> = full.iter().copied().enumerate().filter(|(i, _)| i % 7 == 0).map(|(_, q)| q).collect();
        let slices: Vec<(f64, Vec<P2>)> = (0..20).map(|i| (i as f64 * 0.25, sparse.clone())).collect();
        let views: Vec<SliceLines> = slices.iter().map(|(z, p)| (*z, &p[..], lines)).collect();
        let model = OffsetModel::fit(&views.iter().map(|v| (v.0, 2.02)).collect::<Vec<_>>()).unwrap();
        let placed = model.reaching(&views, 1, r).0;
        assert!((placed.at(2.0) - 2.0).abs() < 0.003, "offset {}", placed.at(2.0));
    }
}
