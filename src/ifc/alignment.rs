//! The girder axis as a road-style alignment: a horizontal layout of straight (LINE) and circular
//! (CIRCULARARC) pieces and a piecewise-linear vertical layout (one constant gradient per girder segment),
//! fitted to the lofted girder sections.
//!
//! IFC4X3 writes it as IfcAlignment (the business layout) with its IfcCompositeCurve / IfcGradientCurve
//! geometry, and sweeps each girder segment's fitted cross-sections along it (IfcSectionedSolidHorizontal).
//! Plan: the section centroids in girder order are split greedily into the longest runs that one line
//! ([`crate::base::robust::tls_line`]) or one circle (Kåsa, then orthogonal distance:
//! [`crate::base::robust::geometric_circle`]) passes within [`PLAN_TOLERANCE`] of, a line preferred where
//! both fit. A straight girder is one LINE, a girder curved on one radius one CIRCULARARC. After the first
//! piece, each one starts at the end of the one before — tangentially where a line on its heading or the
//! tangent arc of best curvature fits, else as the best arc through that point — so the layout is
//! continuous in position (IFC allows DISCONTINUOUS only at the end of a composite curve). No transition
//! curves (clothoids) are fitted.
//! Height: the crown (highest vertex of each section), least squares over a linear spline whose knots are
//! the girder segment junctions, so each segment gets one gradient and the profile stays continuous.
//!
//! `asbuilt fit` fits it once, from the fitted girder sections ([`fit_elements`]), into the element
//! definitions ([`AlignmentDef`], world coordinates), and the IFC 4.3 writer writes that
//! ([`Alignment::from_def`]); only a file written before the definitions held it gets one fitted from the
//! modelled girder at export ([`Alignment::fit`]).

use crate::base::robust::{geometric_circle, kasa, tls_line};
use crate::element::{AlignmentDef, ElementSet, HorizontalSegment, VerticalKnot};
use crate::model::{LocalFrame, Solid};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Largest plan distance of a section centroid from its fitted piece, m. The centroids of a fitted girder
/// scatter by millimetres; 10 mm keeps a straight or single-radius girder in one piece without hiding a
/// real kink (a 0.1° bend over 20 m is 35 mm).
pub const PLAN_TOLERANCE: f64 = 0.01;

/// A circle flatter than this (radius, m) over its run is written as a line.
const STRAIGHT_RADIUS: f64 = 1.0e6;

/// One piece of the horizontal layout, in model-local coordinates (metres, radians).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PlanPiece {
    /// Plan position where the piece starts and the heading there (from the local x axis, counter-clockwise).
    pub start: [f64; 2],
    /// The heading at the start, rad (from the local x axis, counter-clockwise).
    pub heading: f64,
    /// Length along the piece.
    pub length: f64,
    /// Signed radius: positive turns left (counter-clockwise), negative right; 0 for a straight piece
    /// (the IFC convention of IfcAlignmentHorizontalSegment).
    pub radius: f64,
}

impl PlanPiece {
    fn curvature(&self) -> f64 {
        if self.radius == 0.0 { 0.0 } else { 1.0 / self.radius }
    }

    /// Heading at `t` along the piece.
    pub fn heading_at(&self, t: f64) -> f64 {
        self.heading + self.curvature() * t
    }

    /// Plan point at `t` along the piece (extended beyond its ends on the same line or circle).
    pub fn at(&self, t: f64) -> [f64; 2] {
        let (s0, c0) = self.heading.sin_cos();
        if self.radius == 0.0 {
            return [self.start[0] + t * c0, self.start[1] + t * s0];
        }
        let (s1, c1) = self.heading_at(t).sin_cos();
        [self.start[0] + self.radius * (s1 - s0), self.start[1] - self.radius * (c1 - c0)]
    }

    /// Foot of `q` on the piece: its position along and its signed offset to the left.
    pub fn project(&self, q: [f64; 2]) -> (f64, f64) {
        let (s0, c0) = self.heading.sin_cos();
        if self.radius == 0.0 {
            let v = [q[0] - self.start[0], q[1] - self.start[1]];
            return (v[0] * c0 + v[1] * s0, c0 * v[1] - s0 * v[0]);
        }
        let r = self.radius;
        let centre = [self.start[0] - r * s0, self.start[1] + r * c0];
        let v = [q[0] - centre[0], q[1] - centre[1]];
        let d = v[0].hypot(v[1]);
        let sign = r.signum();
        // On the circle p − centre = r (sin θ, −cos θ) for heading θ.
        let theta = (sign * v[0]).atan2(-sign * v[1]);
        let turn = wrap(theta - self.heading);
        (turn * r, sign * (r.abs() - d))
    }

    fn end(&self) -> ([f64; 2], f64) {
        (self.at(self.length), self.heading_at(self.length))
    }
}

/// An angle in (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// A fitted alignment in model-local coordinates (metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Alignment {
    /// The horizontal layout, first to last girder section.
    pub plan: Vec<PlanPiece>,
    /// Horizontal length, first to last girder section (the pieces' lengths summed).
    pub length: f64,
    /// Vertical layout: (distance along, crown height) at the segment junctions, first at 0, last at `length`.
    pub knots: Vec<[f64; 2]>,
    /// Largest plan distance of a section centroid from the horizontal layout, m.
    pub plan_residual: f64,
    /// Largest distance of a crown height from the vertical layout, m.
    pub height_residual: f64,
}

/// A constant-gradient piece of the vertical layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient {
    /// Distance along the plan where the piece starts, m.
    pub start: f64,
    /// Horizontal length (run) of the piece, m.
    pub length: f64,
    /// Height at the start, m (local frame).
    pub height: f64,
    /// Rise over horizontal run.
    pub gradient: f64,
}

fn centroid(ring: &[[f64; 3]]) -> [f64; 3] {
    let n = ring.len() as f64;
    let s = ring.iter().fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]]);
    s.map(|v| v / n)
}

fn crown(ring: &[[f64; 3]]) -> f64 {
    ring.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max)
}

/// The straight piece through `pts` (in travel order) and its largest offset from them.
fn fit_line(pts: &[[f64; 2]]) -> Option<(PlanPiece, f64)> {
    let line = tls_line(pts, &vec![1.0; pts.len()])?;
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    let d = if line.along(last) >= line.along(first) { line.d } else { [-line.d[0], -line.d[1]] };
    let t0 = (first[0] - line.p[0]) * d[0] + (first[1] - line.p[1]) * d[1];
    let t1 = (last[0] - line.p[0]) * d[0] + (last[1] - line.p[1]) * d[1];
    let start = [line.p[0] + t0 * d[0], line.p[1] + t0 * d[1]];
    let residual = pts.iter().map(|p| line.dist(*p).abs()).fold(0.0, f64::max);
    Some((PlanPiece { start, heading: d[1].atan2(d[0]), length: t1 - t0, radius: 0.0 }, residual))
}

/// The circular piece through `pts` (in travel order, turning less than a full circle) and its largest
/// offset from them; `None` for fewer than three points or a circle too flat to tell from a line.
fn fit_arc(pts: &[[f64; 2]]) -> Option<(PlanPiece, f64)> {
    if pts.len() < 3 {
        return None;
    }
    let circle = geometric_circle(pts, kasa(pts, &vec![1.0; pts.len()])?)?;
    arc_piece(circle.centre, circle.radius, pts)
}

/// The piece along the circle (`c`, `r`) from the foot of the first point to the last, and the largest
/// offset of `pts` from the circle.
fn arc_piece(c: [f64; 2], r: f64, pts: &[[f64; 2]]) -> Option<(PlanPiece, f64)> {
    if !(r < STRAIGHT_RADIUS) {
        return None;
    }
    let angle = |p: [f64; 2]| (p[1] - c[1]).atan2(p[0] - c[0]);
    let turn: f64 = pts.windows(2).map(|w| wrap(angle(w[1]) - angle(w[0]))).sum();
    let radius = r * turn.signum();
    let a0 = angle(pts[0]);
    let start = [c[0] + r * a0.cos(), c[1] + r * a0.sin()];
    // Counter-clockwise travel heads a quarter turn ahead of the radius, clockwise a quarter behind.
    let heading = wrap(a0 + turn.signum() * PI / 2.0);
    let residual = pts.iter().map(|p| ((p[0] - c[0]).hypot(p[1] - c[1]) - r).abs()).fold(0.0, f64::max);
    Some((PlanPiece { start, heading, length: turn.abs() * r, radius }, residual))
}

/// The circle through `start` that fits `pts` best (orthogonal distances, Gauss–Newton on the centre from
/// the algebraic circle of all of them): the arc that continues a piece from its end point when no tangent
/// continuation fits. `None` for fewer than two points.
fn arc_from(start: [f64; 2], pts: &[[f64; 2]]) -> Option<(PlanPiece, f64)> {
    if pts.len() < 2 {
        return None;
    }
    let all: Vec<[f64; 2]> = std::iter::once(start).chain(pts.iter().copied()).collect();
    let (mut c, _) = kasa(&all, &vec![1.0; all.len()])?;
    for _ in 0..30 {
        let r0 = (start[0] - c[0]).hypot(start[1] - c[1]);
        let u0 = [(c[0] - start[0]) / r0, (c[1] - start[1]) / r0];
        let (mut jtj, mut jtr) = (nalgebra::Matrix2::<f64>::zeros(), nalgebra::Vector2::<f64>::zeros());
        for p in pts {
            let d = (p[0] - c[0]).hypot(p[1] - c[1]);
            let j = nalgebra::Vector2::new((c[0] - p[0]) / d - u0[0], (c[1] - p[1]) / d - u0[1]);
            jtj += j * j.transpose();
            jtr += j * (d - r0);
        }
        let step = jtj.lu().solve(&(-jtr))?;
        c = [c[0] + step[0], c[1] + step[1]];
        if step.norm() < 1e-9 {
            break;
        }
    }
    arc_piece(c, (start[0] - c[0]).hypot(start[1] - c[1]), &all)
}

/// The straight piece from `start` on `heading` (continuing the previous piece) through `pts`.
fn continue_line(start: [f64; 2], heading: f64, pts: &[[f64; 2]]) -> (PlanPiece, f64) {
    let piece = PlanPiece { start, heading, length: 0.0, radius: 0.0 };
    fit_along(piece, pts)
}

/// The circular piece leaving `start` tangent to `heading` (continuing the previous piece) whose curvature
/// fits `pts` best: a point (a, b) in the tangent frame is on the circle of curvature κ when
/// κ (a² + b²) = 2 b, linear least squares in κ. `None` when the points need no turn.
fn continue_arc(start: [f64; 2], heading: f64, pts: &[[f64; 2]]) -> Option<(PlanPiece, f64)> {
    let (sin, cos) = heading.sin_cos();
    let (mut num, mut den) = (0.0, 0.0);
    for p in pts {
        let (x, y) = (p[0] - start[0], p[1] - start[1]);
        let (a, b) = (x * cos + y * sin, y * cos - x * sin);
        let s = a * a + b * b;
        num += 2.0 * b * s;
        den += s * s;
    }
    let curvature = num / den;
    if !(curvature.abs() * STRAIGHT_RADIUS > 1.0) {
        return None;
    }
    Some(fit_along(PlanPiece { start, heading, length: 0.0, radius: 1.0 / curvature }, pts))
}

/// `piece` ending at the foot of the last point, and the largest offset of `pts` from it.
fn fit_along(mut piece: PlanPiece, pts: &[[f64; 2]]) -> (PlanPiece, f64) {
    piece.length = piece.project(pts[pts.len() - 1]).0;
    let residual = pts.iter().map(|p| piece.project(*p).1.abs()).fold(0.0, f64::max);
    (piece, residual)
}

/// The horizontal layout through `pts`: greedily the longest run from the current point that a line
/// (preferred) or a circle fits within `tol`. The first piece is fitted freely; every later one starts at
/// the previous piece's end: tangentially if a line on its heading or a tangent arc fits (as road and rail
/// layouts are built), else as the best arc through that end point (a kink, CONTINUOUS in IFC). A run of
/// two points always has an arc through them and the end point, and the last point a line, so it advances.
fn fit_plan(pts: &[[f64; 2]], tol: f64) -> Option<Vec<PlanPiece>> {
    let mut pieces: Vec<PlanPiece> = Vec::new();
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut best = None;
        for j in i + 1..pts.len() {
            let fit = match pieces.last() {
                None => fit_line(&pts[i..=j])
                    .filter(|f| f.1 <= tol || j == i + 1)
                    .or_else(|| fit_arc(&pts[i..=j]).filter(|f| f.1 <= tol)),
                Some(prev) => {
                    let (start, heading) = prev.end();
                    let run = &pts[i + 1..=j];
                    let exact = run.len() <= 2;
                    Some(continue_line(start, heading, run))
                        .filter(|f| f.1 <= tol)
                        .or_else(|| continue_arc(start, heading, run).filter(|f| f.1 <= tol))
                        .or_else(|| arc_from(start, run).filter(|f| f.1 <= tol || exact))
                        .or_else(|| {
                            (j + 1 == pts.len() && run.len() == 1).then(|| fit_line(&[start, run[0]])).flatten()
                        })
                }
            };
            match fit {
                Some((piece, _)) if piece.length > 0.0 => best = Some((piece, j)),
                _ => break,
            }
        }
        let (piece, j) = best?;
        pieces.push(piece);
        i = j;
    }
    (!pieces.is_empty()).then_some(pieces)
}

impl Alignment {
    /// Fits the alignment to the rings of girder segments given in girder order; `None` without sections to
    /// fit to.
    pub fn fit(girder: &[&Solid]) -> Option<Alignment> {
        let segments: Vec<&[Vec<[f64; 3]>]> = girder.iter().map(|s| s.rings.as_slice()).collect();
        Self::fit_rings(&segments)
    }

    /// Fits the alignment to the section rings of girder segments (each in girder order, the segments in
    /// girder order), in a frame near them; `None` without two sections to fit to.
    pub fn fit_rings(girder: &[&[Vec<[f64; 3]>]]) -> Option<Alignment> {
        let rings: Vec<&Vec<[f64; 3]>> = girder.iter().flat_map(|s| s.iter()).collect();
        if rings.len() < 2 {
            return None;
        }
        let plan: Vec<[f64; 2]> = rings
            .iter()
            .map(|r| {
                let c = centroid(r);
                [c[0], c[1]]
            })
            .collect();
        let pieces = fit_plan(&plan, PLAN_TOLERANCE)?;
        let length = pieces.iter().map(|p| p.length).sum();
        let mut a = Alignment { plan: pieces, length, knots: Vec::new(), plan_residual: 0.0, height_residual: 0.0 };
        a.plan_residual = plan.iter().map(|p| a.locate(*p).2.abs()).fold(0.0, f64::max);
        // Knots at the junctions: the first section of every segment, and the end.
        let mut knots: Vec<f64> = girder.iter().filter_map(|s| s.first()).map(|r| a.along(centroid(r))).collect();
        knots.push(a.length);
        knots[0] = 0.0;
        knots.dedup_by(|x, y| (*x - *y).abs() < 1e-6);
        let samples: Vec<(f64, f64)> = rings.iter().map(|r| (a.along(centroid(r)), crown(r))).collect();
        let heights = spline_fit(&knots, &samples)?;
        a.knots = knots.into_iter().zip(heights).map(|(s, h)| [s, h]).collect();
        a.height_residual = samples.iter().map(|(s, h)| (a.height(*s) - h).abs()).fold(0.0, f64::max);
        Some(a)
    }

    /// The alignment of the element definitions in the model's local frame: plan positions and headings
    /// turned and shifted as the model's vertices are, heights relative to its origin.
    pub fn from_def(def: &AlignmentDef, frame: &LocalFrame) -> Alignment {
        let plan: Vec<PlanPiece> = def
            .horizontal
            .iter()
            .map(|h| {
                let l = frame.to_local([h.start[0], h.start[1], frame.origin[2]]);
                PlanPiece {
                    start: [l[0], l[1]],
                    heading: h.heading - frame.rotation,
                    length: h.length,
                    radius: h.radius,
                }
            })
            .collect();
        let length = plan.iter().map(|p| p.length).sum();
        let knots = def.vertical.iter().map(|k| [k.distance, k.height - frame.origin[2]]).collect();
        Alignment { plan, length, knots, plan_residual: def.plan_residual, height_residual: def.height_residual }
    }

    /// The definition of this alignment, fitted in a frame whose origin is `origin` (world, no rotation).
    fn to_def(&self, origin: [f64; 3]) -> AlignmentDef {
        AlignmentDef {
            horizontal: self
                .plan
                .iter()
                .map(|p| HorizontalSegment {
                    start: [p.start[0] + origin[0], p.start[1] + origin[1]],
                    heading: p.heading,
                    length: p.length,
                    radius: p.radius,
                })
                .collect(),
            vertical: self.knots.iter().map(|k| VerticalKnot { distance: k[0], height: k[1] + origin[2] }).collect(),
            plan_residual: self.plan_residual,
            height_residual: self.height_residual,
        }
    }

    /// Distance along of each piece's start.
    fn piece_starts(&self) -> Vec<f64> {
        self.plan
            .iter()
            .scan(0.0, |s, p| {
                let start = *s;
                *s += p.length;
                Some(start)
            })
            .collect()
    }

    /// The piece `q` lies beside (the one its foot falls on with the smallest offset; before the first
    /// or past the last piece, that piece extended): (piece index, distance along, offset to the left).
    fn locate(&self, q: [f64; 2]) -> (usize, f64, f64) {
        let starts = self.piece_starts();
        let feet: Vec<(f64, f64)> = self.plan.iter().map(|p| p.project(q)).collect();
        let on = |k: usize| feet[k].0 >= -1e-6 && feet[k].0 <= self.plan[k].length + 1e-6;
        let k = (0..self.plan.len())
            .filter(|&k| on(k))
            .min_by(|&a, &b| feet[a].1.abs().total_cmp(&feet[b].1.abs()))
            .unwrap_or(if feet[0].0 < 0.0 { 0 } else { self.plan.len() - 1 });
        (k, starts[k] + feet[k].0, feet[k].1)
    }

    /// The piece at distance `s` and the position along it.
    fn piece_at(&self, s: f64) -> (&PlanPiece, f64) {
        let starts = self.piece_starts();
        let k = starts.iter().rposition(|&s0| s >= s0).unwrap_or(0);
        (&self.plan[k], s - starts[k])
    }

    /// Horizontal distance along the alignment of the foot of `p`.
    pub fn along(&self, p: [f64; 3]) -> f64 {
        self.locate([p[0], p[1]]).1
    }

    /// Horizontal distance along the alignment of the foot of `p`, and `p`'s signed offset to the left.
    pub fn station_offset(&self, p: [f64; 3]) -> (f64, f64) {
        let (_, s, offset) = self.locate([p[0], p[1]]);
        (s, offset)
    }

    /// Plan unit vector to the left of the direction of travel at distance `s`.
    pub fn left(&self, s: f64) -> [f64; 2] {
        let (piece, t) = self.piece_at(s);
        let (sin, cos) = piece.heading_at(t).sin_cos();
        [-sin, cos]
    }

    /// Height of the vertical layout at distance `s` (extended by the end gradients beyond the ends).
    pub fn height(&self, s: f64) -> f64 {
        let g = self.gradients();
        let piece = g.iter().find(|g| s <= g.start + g.length).or(g.last());
        piece.map_or(0.0, |g| g.height + g.gradient * (s - g.start))
    }

    /// The point of the 3D axis at distance `s`.
    pub fn point(&self, s: f64) -> [f64; 3] {
        let (piece, t) = self.piece_at(s);
        let p = piece.at(t);
        [p[0], p[1], self.height(s)]
    }

    /// Where the plan pieces end: the last piece's end point and heading.
    pub fn end(&self) -> ([f64; 2], f64) {
        self.plan.last().map_or(([0.0; 2], 0.0), PlanPiece::end)
    }

    /// The constant-gradient pieces between consecutive knots.
    pub fn gradients(&self) -> Vec<Gradient> {
        self.knots
            .windows(2)
            .map(|w| {
                let length = w[1][0] - w[0][0];
                Gradient { start: w[0][0], length, height: w[0][1], gradient: (w[1][1] - w[0][1]) / length }
            })
            .collect()
    }

    /// A section ring as a profile: its distance along the alignment (of the centroid) and each vertex as
    /// (offset to the left, height above the axis) — the profile coordinates IfcOpenShell sweeps with.
    pub fn profile(&self, ring: &[[f64; 3]]) -> (f64, Vec<[f64; 2]>) {
        let s = self.along(centroid(ring));
        let axis = self.point(s);
        let l = self.left(s);
        let pts = ring.iter().map(|p| [(p[0] - axis[0]) * l[0] + (p[1] - axis[1]) * l[1], p[2] - axis[2]]).collect();
        (s, pts)
    }
}

/// The alignment of the girder segments of `set` (by segment index), fitted to their sections' nine
/// points: what `asbuilt fit` keeps in the element definitions. `None` without two girder sections. The
/// fit runs in a frame at the whole metre nearest the first section point, so the projected coordinates'
/// magnitude costs no precision in the circle fits.
pub fn fit_elements(set: &ElementSet) -> Option<AlignmentDef> {
    let mut girder: Vec<_> = set.elements.iter().filter_map(|e| e.geometry.girder_segment()).collect();
    girder.sort_by_key(|g| g.index);
    let origin = girder.iter().find_map(|g| g.sections.first())?.points[0].p.map(f64::round);
    let rings: Vec<Vec<Vec<[f64; 3]>>> = girder
        .iter()
        .map(|g| {
            g.sections
                .iter()
                .map(|s| {
                    s.points.iter().map(|v| [v.p[0] - origin[0], v.p[1] - origin[1], v.p[2] - origin[2]]).collect()
                })
                .collect()
        })
        .collect();
    let segments: Vec<&[Vec<[f64; 3]>]> = rings.iter().map(Vec::as_slice).collect();
    Alignment::fit_rings(&segments).map(|a| a.to_def(origin))
}

/// Least-squares heights at `knots` of the linear spline through `samples` (distance, height).
fn spline_fit(knots: &[f64], samples: &[(f64, f64)]) -> Option<Vec<f64>> {
    let (n, m) = (knots.len(), samples.len());
    if n < 2 || m < n {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(m, n);
    let b = DVector::from_iterator(m, samples.iter().map(|s| s.1));
    for (i, &(s, _)) in samples.iter().enumerate() {
        let k = knots.windows(2).position(|w| s <= w[1]).unwrap_or(n - 2);
        let t = ((s - knots[k]) / (knots[k + 1] - knots[k])).clamp(0.0, 1.0);
        a[(i, k)] = 1.0 - t;
        a[(i, k + 1)] = t;
    }
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    x.iter().all(|v| v.is_finite()).then(|| x.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(rings: Vec<Vec<[f64; 3]>>) -> Solid {
        let model =
            crate::model::build(&crate::model::sample::small_bridge(), &crate::model::ModelOptions::default()).unwrap();
        let mut s = model.solids.into_iter().next().unwrap();
        s.rings = rings;
        s
    }

    fn ring(x: f64, y: f64, top: f64) -> Vec<[f64; 3]> {
        vec![[x, y - 1.0, top - 2.0], [x, y + 1.0, top - 2.0], [x, y + 1.0, top], [x, y - 1.0, top]]
    }

    #[test]
    fn fits_line_and_gradients_through_junctions() {
        // Along x from 10 to 50, crown 100 rising 2 % to the junction at 30, then level.
        let h = |x: f64| if x <= 30.0 { 100.0 + 0.02 * (x - 10.0) } else { 100.4 };
        let a: Vec<_> = [10.0, 15.0, 20.0, 25.0].iter().map(|&x| ring(x, 5.0, h(x))).collect();
        let b: Vec<_> = [30.0, 35.0, 40.0, 45.0, 50.0].iter().map(|&x| ring(x, 5.0, h(x))).collect();
        let (sa, sb) = (solid(a), solid(b));
        let al = Alignment::fit(&[&sa, &sb]).unwrap();
        assert_eq!(al.plan.len(), 1);
        let p = al.plan[0];
        assert!((p.start[0] - 10.0).abs() < 1e-9 && (p.start[1] - 5.0).abs() < 1e-9, "{p:?}");
        assert!(p.heading.abs() < 1e-12 && p.radius == 0.0);
        assert!((al.length - 40.0).abs() < 1e-9);
        let g = al.gradients();
        assert_eq!(g.len(), 2);
        assert!((g[0].gradient - 0.02).abs() < 1e-9 && g[1].gradient.abs() < 1e-9, "{g:?}");
        assert!(al.height_residual < 1e-9 && al.plan_residual < 1e-9);
        let (s, p) = al.profile(&ring(35.0, 5.0, h(35.0)));
        assert!((s - 25.0).abs() < 1e-9);
        assert!((p[0][0] + 1.0).abs() < 1e-9 && (p[0][1] + 2.0).abs() < 1e-9 && p[2][1].abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn reversed_sections_travel_from_first_to_last() {
        let rings: Vec<_> = [50.0, 40.0, 30.0].iter().map(|&x| ring(x, 0.0, 10.0)).collect();
        let s = solid(rings);
        let al = Alignment::fit(&[&s]).unwrap();
        let p = al.plan[0];
        assert!((p.heading.abs() - PI).abs() < 1e-12 && (p.start[0] - 50.0).abs() < 1e-9, "{p:?}");
        assert!(Alignment::fit(&[&solid(vec![ring(0.0, 0.0, 1.0)])]).is_none());
    }

    /// Radial sections every 2.5 m of arc on a circle of `radius` (signed: positive turns left).
    fn arc_rings(radius: f64, from: f64, to: f64) -> Vec<Vec<[f64; 3]>> {
        let c = [0.0, radius];
        let n = ((to - from) / 2.5).round() as usize;
        (0..=n)
            .map(|k| {
                let t = from + (to - from) * k as f64 / n as f64;
                let piece = PlanPiece { start: [0.0, 0.0], heading: 0.0, length: 0.0, radius };
                let p = piece.at(t);
                let (s, cs) = piece.heading_at(t).sin_cos();
                assert!(((p[0] - c[0]).hypot(p[1] - c[1]) - radius.abs()).abs() < 1e-9);
                [-1.0, 1.0, 1.0, -1.0]
                    .iter()
                    .zip([-2.0, -2.0, 0.0, 0.0])
                    .map(|(o, z)| [p[0] - o * s, p[1] + o * cs, 20.0 + z])
                    .collect()
            })
            .collect()
    }

    #[test]
    fn fits_one_arc_to_sections_on_a_circle() {
        for radius in [300.0, -1000.0] {
            let s = solid(arc_rings(radius, 0.0, 130.0));
            let al = Alignment::fit(&[&s]).unwrap();
            assert_eq!(al.plan.len(), 1, "{:?}", al.plan);
            let p = al.plan[0];
            assert!((p.radius - radius).abs() < 1e-6 * radius.abs(), "{p:?}");
            assert!(
                (p.length - 130.0).abs() < 1e-6
                    && p.start[0].abs() < 1e-6
                    && p.start[1].abs() < 1e-6
                    && p.heading.abs() < 1e-9,
                "{p:?}"
            );
            assert!(al.plan_residual < 1e-6);
            // Every section centre is on the axis at its distance, and its profile is symmetric about it.
            for (k, r) in s.rings.iter().enumerate() {
                let (d, prof) = al.profile(r);
                assert!((d - 2.5 * k as f64).abs() < 1e-6, "{d}");
                assert!((prof[0][0] + 1.0).abs() < 1e-6 && (prof[1][0] - 1.0).abs() < 1e-6, "{prof:?}");
            }
        }
    }

    fn ifc_options() -> crate::ifc::ExportOptions {
        crate::ifc::ExportOptions {
            time_stamp: "1970-01-01T00:00:00".into(),
            concrete_class: None,
            source: "elements.json".into(),
            deviations: Default::default(),
        }
    }

    /// The IFC 4.3 text of `set` and the (length, radius) of every IfcAlignmentHorizontalSegment in it, the
    /// closing zero-length one left out.
    fn ifc43_horizontal(set: &ElementSet) -> (String, Vec<(f64, f64)>) {
        let model = crate::model::build(set, &crate::model::ModelOptions::default()).unwrap();
        let schema = crate::ifc::Schema::Ifc4x3;
        let (text, _) = crate::ifc::ifc4::document(schema, &ifc_options(), &model, "b.ifc").unwrap();
        let segments = text
            .lines()
            .filter_map(|l| l.split_once("=IFCALIGNMENTHORIZONTALSEGMENT(").map(|(_, args)| args))
            .map(|args| {
                // (StartTag, EndTag, StartPoint, StartDirection, StartRadius, EndRadius, SegmentLength, …)
                let a: Vec<&str> = args.split(',').collect();
                (a[6].parse::<f64>().unwrap(), a[4].parse::<f64>().unwrap())
            })
            .filter(|&(length, _)| length > 0.0)
            .collect();
        (text, segments)
    }

    #[test]
    fn the_fitted_alignment_survives_elements_json() {
        let mut set = crate::model::sample::small_bridge();
        let def = fit_elements(&set).unwrap();
        assert!(!def.horizontal.is_empty() && def.vertical.len() >= 2, "{def:?}");
        // World coordinates: the sample's projected eastings and northings, not a local frame's.
        assert!(def.horizontal[0].start[0] > 1e5 && def.horizontal[0].start[1] > 1e6, "{def:?}");
        set.alignment = Some(def);
        let dir = std::env::temp_dir().join(format!("asbuilt-alignment-{}", std::process::id()));
        let path = dir.join("elements.json");
        set.write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"alignment\"") && text.contains("\"horizontal\""));
        assert_eq!(ElementSet::read(&path).unwrap(), set);
        // A file without it (written before the definitions held it) still reads, without one.
        let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
        old.as_object_mut().unwrap().remove("alignment");
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        assert_eq!(ElementSet::read(&path).unwrap().alignment, None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_ifc43_alignment_is_the_one_of_the_definitions() {
        let mut set = crate::model::sample::small_bridge();
        let mut def = fit_elements(&set).unwrap();
        // Edited as a user would: the first piece made a 2 km arc turning right and 0.5 m longer, which no
        // fit to the sample's straight girder gives.
        def.horizontal[0].radius = -2000.0;
        def.horizontal[0].length += 0.5;
        let want: Vec<(f64, f64)> = def.horizontal.iter().map(|h| (h.length, h.radius)).collect();
        set.alignment = Some(def);
        let (text, got) = ifc43_horizontal(&set);
        assert_eq!(got, want);
        assert!(text.contains(".CIRCULARARC.") && !text.contains("fitted at export"));
    }

    #[test]
    fn definitions_without_an_alignment_still_get_one_fitted_at_export() {
        let set = crate::model::sample::small_bridge();
        assert!(set.alignment.is_none());
        let (text, got) = ifc43_horizontal(&set);
        assert!(!got.is_empty() && text.contains("IFCALIGNMENT(") && text.contains("fitted at export"));
        // The export-time fit to the model's rings and the fit to the sections agree on this straight girder.
        let def = fit_elements(&set).unwrap();
        assert_eq!(got.len(), def.horizontal.len());
        for ((length, radius), h) in got.iter().zip(&def.horizontal) {
            assert!((length - h.length).abs() < 1e-3 && *radius == h.radius, "{got:?} vs {def:?}");
        }
    }

    #[test]
    fn a_straight_run_then_an_arc_is_a_line_and_an_arc() {
        // Straight along x for 40 m, then turning left on 300 m: the arc's sections shifted to start at x = 40.
        let mut rings: Vec<_> = (0..16).map(|k| ring(2.5 * k as f64, 0.0, 20.0)).collect();
        rings.extend(
            arc_rings(300.0, 0.0, 60.0).into_iter().map(|r| r.into_iter().map(|p| [p[0] + 40.0, p[1], p[2]]).collect()),
        );
        let s = solid(rings);
        let al = Alignment::fit(&[&s]).unwrap();
        let kinds: Vec<bool> = al.plan.iter().map(|p| p.radius == 0.0).collect();
        assert_eq!(kinds, [true, false], "{:?}", al.plan);
        assert!((al.plan[1].radius - 300.0).abs() < 3.0 && (al.length - 100.0).abs() < 0.05, "{:?}", al.plan);
        assert!(al.plan_residual <= PLAN_TOLERANCE);
        // The arc starts where the line ends (the greedy line takes one arc section, so with a small kink).
        let (end, heading) = al.plan[0].end();
        assert!(
            (end[0] - al.plan[1].start[0]).hypot(end[1] - al.plan[1].start[1]) < 1e-9
                && (heading - al.plan[1].heading).abs() < 0.02
        );
    }
}
