//! How far a cleaned TIN lies from the fitted one, both ways.
//!
//! Vertically first ([`Fitted::vertical`]): over the plan overlap of a new and a fitted triangle the
//! difference of their planes is linear, so it is largest at a corner of the overlap, and measuring there
//! bounds the whole surface exactly, both ways. Where that exceeds the tolerance, in space: the distance from a point to one triangle is a convex function of the point, so over a triangle T it
//! is largest at a corner: when T's three corners lie within the tolerance of one fitted triangle, all of
//! T does. [`reach`] tries that and halves T until each piece is shown near one fitted triangle, or some
//! piece's centre is farther than the tolerance from all of them. The bound holds for every point of the
//! surface, not for samples of it. Each edit is measured both ways over the plan region it changes: its
//! new triangles against the fitted surface ([`Fitted::shift`]), and the fitted surface there against the
//! new triangles and their neighbours ([`Fitted::covered`]) — so that a bump or a ridge the edit would
//! take away is seen too. Measured against the fitted TIN, not the TIN as edited so far, changes never add
//! up.
//!
//! In space as well as vertically: a vertical distance bounds the distance in space, and on level ground
//! the two agree, but on a near-vertical face of the TIN (a step
//! a scan resolves to a millimetre in plan, at a footing's edge) a tenth of a millimetre sideways is
//! centimetres vertically, and the vertical bound alone would
//! forbid every edit there.

use crate::base::mesh::{Mesh, closest_on_triangle, norm, sub};
use std::collections::BTreeMap;

/// A triangle by its corners.
pub(super) type Tri = [[f64; 3]; 3];

/// Twice the signed plan area of a, b, c (positive = counter-clockwise from above).
pub(super) fn plan_area2(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Relative tolerance of the plan predicates: an overlap smaller than `PLAN_EPS` of a triangle's area is
/// a touch (coordinates are local, near the origin, so rounding is far below).
const PLAN_EPS: f64 = 1e-9;

/// Halvings [`reach`] may make: pieces down to 1/32 of a triangle's size.
const DEPTH: u32 = 5;

/// The height of `t`'s plane over plan point `q` (`None` when `t` is degenerate in plan).
fn height(t: Tri, q: [f64; 2]) -> Option<f64> {
    let d = plan_area2(t[0], t[1], t[2]);
    if d.abs() < 1e-300 {
        return None;
    }
    let q = [q[0], q[1], 0.0];
    let w = [plan_area2(q, t[1], t[2]), plan_area2(t[0], q, t[2]), plan_area2(t[0], t[1], q)];
    Some((w[0] * t[0][2] + w[1] * t[1][2] + w[2] * t[2][2]) / d)
}

/// Whether plan point `q` lies in the counter-clockwise plan triangle `t` (its edges included).
fn covers(t: Tri, q: [f64; 3]) -> bool {
    let d = plan_area2(t[0], t[1], t[2]);
    let eps = -PLAN_EPS * d;
    d > 0.0 && plan_area2(q, t[1], t[2]) >= eps && plan_area2(t[0], q, t[2]) >= eps && plan_area2(t[0], t[1], q) >= eps
}

/// The plan polygon where counter-clockwise triangles `s` and `t` overlap: `s` clipped by each of `t`'s
/// edges (Sutherland–Hodgman).
fn overlap(s: Tri, t: Tri) -> Vec<[f64; 2]> {
    let mut poly: Vec<[f64; 2]> = s.iter().map(|p| [p[0], p[1]]).collect();
    for e in 0..3 {
        let (a, b) = (t[e], t[(e + 1) % 3]);
        let side = |p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        let mut out = Vec::with_capacity(poly.len() + 1);
        for (i, &p) in poly.iter().enumerate() {
            let q = poly[(i + 1) % poly.len()];
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let f = sp / (sp - sq);
                out.push([p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])]);
            }
        }
        poly = out;
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// Twice the plan area of a polygon.
fn area2(poly: &[[f64; 2]]) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            p[0] * q[1] - p[1] * q[0]
        })
        .sum()
}

/// The distance in space from `p` to triangle `t`.
fn distance(p: [f64; 3], t: Tri) -> f64 {
    norm(sub(p, closest_on_triangle(p, t[0], t[1], t[2]).0))
}

fn mid(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, (a[2] + b[2]) / 2.0]
}

/// An upper bound of the distance from the points of `t` to the nearest of `near` when it is at most
/// `tol`; `None` when a point of `t` is farther, or that it is not could not be shown in [`DEPTH`]
/// halvings (see the module doc).
fn reach(t: Tri, near: &[Tri], tol: f64, depth: u32) -> Option<f64> {
    let corners = |o: &Tri| t.iter().map(|&p| distance(p, *o)).fold(0.0, f64::max);
    let whole = near.iter().map(corners).fold(f64::INFINITY, f64::min);
    if whole <= tol {
        return Some(whole);
    }
    let c = [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
    if depth == 0 || near.iter().all(|o| distance(c, *o) > tol) {
        return None;
    }
    let m = [mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0])];
    [[t[0], m[0], m[2]], [m[0], t[1], m[1]], [m[2], m[1], t[2]], m]
        .into_iter()
        .try_fold(0.0, |worst: f64, piece| reach(piece, near, tol, depth - 1).map(|r| worst.max(r)))
}

/// The largest vertical distance between triangles `s` and `t` over their plan overlap: the difference of
/// two planes is linear, so largest at a corner of the overlap (0 when the overlap is no more than a touch,
/// by `s`'s area: a wall `t` overlaps nothing).
fn vertical_gap(s: Tri, t: Tri) -> f64 {
    let poly = overlap(s, t);
    if poly.len() < 3 || area2(&poly) <= PLAN_EPS * plan_area2(s[0], s[1], s[2]) {
        return 0.0;
    }
    poly.iter().filter_map(|&q| Some((height(s, q)? - height(t, q)?).abs())).fold(0.0, f64::max)
}

/// The part of `o` over the plan of `g`, as a fan of triangles on `o`'s plane.
fn part_over(o: Tri, g: Tri) -> Vec<Tri> {
    let poly = overlap(o, g);
    if poly.len() < 3 || area2(&poly) <= PLAN_EPS * plan_area2(g[0], g[1], g[2]) {
        return Vec::new();
    }
    let lifted: Vec<[f64; 3]> = poly.iter().filter_map(|q| height(o, *q).map(|z| [q[0], q[1], z])).collect();
    (1..lifted.len().saturating_sub(1)).map(|i| [lifted[0], lifted[i], lifted[i + 1]]).collect()
}

/// Triangles bucketed by their plan bounding boxes, to find those near a point or a box.
pub(super) struct Grid {
    cell: f64,
    origin: [f64; 2],
    cells: BTreeMap<(i64, i64), Vec<usize>>,
}

impl Grid {
    /// A grid over `m`'s triangles, its cells twice their mean edge length.
    pub(super) fn new(m: &Mesh) -> Grid {
        let edge = |t: &[u32; 3]| {
            let (a, b) = (m.vertices[t[0] as usize], m.vertices[t[1] as usize]);
            (a[0] - b[0]).hypot(a[1] - b[1])
        };
        let mean = m.triangles.iter().map(edge).sum::<f64>() / m.triangles.len().max(1) as f64;
        let cell = mean.max(1e-3) * 2.0;
        let origin = m.vertices.first().map_or([0.0, 0.0], |p| [p[0], p[1]]);
        let mut grid = Grid { cell, origin, cells: BTreeMap::new() };
        for (k, t) in m.triangles.iter().enumerate() {
            let (lo, hi) = grid.span(t.map(|i| m.vertices[i as usize]));
            for i in lo.0..=hi.0 {
                for j in lo.1..=hi.1 {
                    grid.cells.entry((i, j)).or_default().push(k);
                }
            }
        }
        grid
    }

    fn key(&self, x: f64, y: f64) -> (i64, i64) {
        (((x - self.origin[0]) / self.cell).floor() as i64, ((y - self.origin[1]) / self.cell).floor() as i64)
    }

    /// The cells a triangle's plan bounding box covers, lowest and highest.
    fn span(&self, p: [[f64; 3]; 3]) -> ((i64, i64), (i64, i64)) {
        let lo = |a: usize| p[0][a].min(p[1][a]).min(p[2][a]);
        let hi = |a: usize| p[0][a].max(p[1][a]).max(p[2][a]);
        (self.key(lo(0), lo(1)), self.key(hi(0), hi(1)))
    }

    /// The triangles whose boxes share a cell with the box of `p` (some more than once).
    fn near(&self, p: [[f64; 3]; 3]) -> impl Iterator<Item = usize> + '_ {
        let (lo, hi) = self.span(p);
        (lo.0..=hi.0).flat_map(move |i| self.cells.range((i, lo.1)..=(i, hi.1)).flat_map(|(_, ts)| ts.iter().copied()))
    }
}

/// The fitted TIN, what every change is measured against.
pub(super) struct Fitted<'a> {
    mesh: &'a Mesh,
    grid: Grid,
}

impl<'a> Fitted<'a> {
    pub(super) fn new(mesh: &'a Mesh) -> Fitted<'a> {
        Fitted { mesh, grid: Grid::new(mesh) }
    }

    fn corners(&self, k: usize) -> Tri {
        self.mesh.triangles[k].map(|i| self.mesh.vertices[i as usize])
    }

    /// The fitted triangles whose boxes come within `tol` of `t`'s, each once; in plan only when `tol` is
    /// `None`.
    fn near(&self, t: Tri, tol: Option<f64>) -> Vec<usize> {
        let grow = tol.unwrap_or(0.0);
        let lo = [0, 1, 2].map(|k| t[0][k].min(t[1][k]).min(t[2][k]) - grow);
        let hi = [0, 1, 2].map(|k| t[0][k].max(t[1][k]).max(t[2][k]) + grow);
        let axes = if tol.is_some() { 3 } else { 2 };
        let mut ks: Vec<usize> = self
            .grid
            .near([lo, hi, lo])
            .filter(|&k| {
                let o = self.corners(k);
                (0..axes).all(|a| o.iter().any(|p| p[a] >= lo[a]) && o.iter().any(|p| p[a] <= hi[a]))
            })
            .collect();
        ks.sort_unstable();
        ks.dedup();
        ks
    }

    /// The largest vertical distance between new triangle `t` and the fitted surface over its plan, both
    /// ways (a vertical distance is the same either way). It bounds the distance in space too.
    pub(super) fn vertical(&self, t: Tri) -> f64 {
        self.near(t, None).into_iter().map(|k| vertical_gap(t, self.corners(k))).fold(0.0, f64::max)
    }

    /// An upper bound of the distance from new triangle `t` to the fitted surface when it is at most
    /// `tol`, else `None`.
    pub(super) fn shift(&self, t: Tri, tol: f64) -> Option<f64> {
        let near: Vec<Tri> = self.near(t, Some(tol)).into_iter().map(|k| self.corners(k)).collect();
        reach(t, &near, tol, DEPTH)
    }

    /// An upper bound of the distance from the fitted surface over the plan of the triangles `region`
    /// to the triangles `by` (the new ones and their neighbours) when it is at most `tol`, else `None`. A
    /// fitted wall covers no plan area and is not measured.
    pub(super) fn covered(&self, region: &[Tri], by: &[Tri], tol: f64) -> Option<f64> {
        let mut worst: f64 = 0.0;
        for &g in region {
            for k in self.near(g, None) {
                for piece in part_over(self.corners(k), g) {
                    worst = worst.max(reach(piece, by, tol, DEPTH)?);
                }
            }
        }
        Some(worst)
    }
}

/// How far the fitted TIN's vertices lie from a cleaned one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexShift {
    /// The largest vertical distance of a covered vertex, m: to the nearest of the heights the cleaned
    /// surface has over it (on a line where the fitted surface steps, a vertex is measured on its own side).
    pub vertical: f64,
    /// The largest distance in space of a covered vertex from the cleaned triangles over it and near it, m.
    pub distance: f64,
    /// Vertices the cleaned surface does not cover: outside its plan, or on its outline without being one
    /// of its vertices (cut off with an outline sliver, or the top of a wall).
    pub uncovered: usize,
}

/// Whether plan point `q` lies strictly inside the counter-clockwise plan triangle `t`.
fn inside(t: Tri, q: [f64; 3]) -> bool {
    let eps = PLAN_EPS * plan_area2(t[0], t[1], t[2]);
    plan_area2(q, t[1], t[2]) > eps && plan_area2(t[0], q, t[2]) > eps && plan_area2(t[0], t[1], q) > eps
}

/// How far the vertices of `fitted` lie from `cleaned` where `cleaned` covers them: inside a triangle's
/// plan, on an edge two triangles share, or at a corner.
pub fn vertex_shift(fitted: &Mesh, cleaned: &Mesh) -> VertexShift {
    let grid = Grid::new(cleaned);
    let mut shift = VertexShift { vertical: 0.0, distance: 0.0, uncovered: 0 };
    for q in &fitted.vertices {
        let near: Vec<Tri> =
            grid.near([*q; 3]).map(|k| cleaned.triangles[k].map(|i| cleaned.vertices[i as usize])).collect();
        let over: Vec<&Tri> = near.iter().filter(|t| covers(**t, *q)).collect();
        let corner = over.iter().any(|t| t.contains(q));
        if !(corner || over.len() >= 2 || over.iter().any(|t| inside(**t, *q))) {
            shift.uncovered += 1;
            continue;
        }
        let vertical = over
            .iter()
            .filter_map(|t| height(**t, [q[0], q[1]]).map(|z| (z - q[2]).abs()))
            .fold(f64::INFINITY, f64::min);
        let distance = near.iter().map(|t| distance(*q, *t)).fold(f64::INFINITY, f64::min);
        shift.vertical = shift.vertical.max(vertical);
        shift.distance = shift.distance.max(distance);
    }
    shift
}

/// The plan area a mesh covers, m² (its triangles are counter-clockwise and do not overlap in plan).
pub fn plan_area(m: &Mesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| plan_area2(m.vertices[t[0] as usize], m.vertices[t[1] as usize], m.vertices[t[2] as usize]) / 2.0)
        .sum()
}
