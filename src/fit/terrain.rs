//! Terrain: a TIN from the ground points by Delaunay triangulation on xy (spade, exact predicates, in
//! the points' local frame so projected coordinates lose nothing), decimated to a vertical error bound by
//! greedy insertion, with hole triangles flagged and contour lines.
//!
//! Points standing above the lowest surface around them (vegetation, vehicles) are left out first.
//! Decimation starts from the convex hull and one point per grid cell (the median height, so a stray
//! return does not become a vertex), then inserts, per triangle, the ground point farthest from it
//! vertically until every point is within `max_error`. Triangles whose centre falls in a grid cell without
//! ground points fill a hole (under the bridge, pier shadows) and are flagged.

use super::{Fitter, Points};
use crate::base::mesh::{MIN_ANGLE_DEG, min_angle_deg};
use crate::config::TerrainFit;
use crate::element::*;
use spade::{DelaunayTriangulation, HasPosition, Point2, PositionInTriangulation, Triangulation};
use std::collections::HashMap;

/// The [`Fitter`] of the terrain TIN.
pub struct TerrainFitter<'a> {
    /// The `[fit.terrain]` options.
    pub cfg: &'a TerrainFit,
    /// What the terrain meets: the region it must cover, the footings standing on it.
    pub around: &'a Surroundings,
}

/// What an element takes from the other fitted elements of the bridge: for the terrain, what it meets
/// besides its own ground points; for a pier, the fillet radius its own corners do not tell.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surroundings {
    /// The region the TIN must cover (the girder's footprint and a margin), when a girder was fitted.
    pub roi: Option<Roi>,
    /// World points where the ground meets a footing: its outline at its fitted bottom, every grid cell.
    /// A footing hides the ground beside it from every station in the shadow of its own wall, so without
    /// them the TIN bridges that ring from ground points farther out, up the valley's sides: 0.3-0.8 m
    /// above the ground at the footings of the foreign scans. Its fitted bottom is where its visible wall
    /// ends, on the ground (within 15 mm of the truth's ground level on the four foreign scans).
    pub ground_lines: Vec<World>,
    /// The corner fillet radius of the piers whose corners told one (the median over them), m. One
    /// formwork practice rounds a bridge's pier corners alike, and a sparse scan's columns often stop
    /// short of a pier's corners: on the foreign p4 scan (a quarter of the reference density) one end
    /// pier's corners fitted every radius up to 0.12 m equally well and the search returned 0, which put
    /// its hidden abutment face where its side points end, a fillet radius (87 mm) short of the truth.
    pub pier_fillet: Option<f64>,
}

impl Surroundings {
    /// From the fitted elements other than terrain: the region around the girder ([`Roi::around_girder`])
    /// and each footing's ground line (its bottom outline, a vertex every `[fit.terrain] cell`).
    pub fn of(elements: &[ElementDef], cfg: &crate::config::Fit) -> Surroundings {
        let step = cfg.terrain.cell;
        let mut ground_lines = Vec::new();
        for e in elements {
            match &e.geometry {
                Geometry::DrumFooting(f) => {
                    let Some(c) = f.circles.iter().min_by(|a, b| a.z.total_cmp(&b.z)) else { continue };
                    let n = ((std::f64::consts::TAU * c.radius / step).ceil() as usize).clamp(8, 100_000);
                    ground_lines.extend((0..n).map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        [c.centre[0] + c.radius * a.cos(), c.centre[1] + c.radius * a.sin(), f.z_min]
                    }));
                }
                Geometry::PadFooting(f) => {
                    for k in 0..4 {
                        let (a, b) = (f.corners[k], f.corners[(k + 1) % 4]);
                        let n = (((b[0] - a[0]).hypot(b[1] - a[1]) / step).ceil() as usize).clamp(1, 100_000);
                        ground_lines.extend((0..n).map(|i| {
                            let t = i as f64 / n as f64;
                            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), f.z_min]
                        }));
                    }
                }
                // What stands on the footings or spans over the ground: no ground line of its own.
                Geometry::GirderSegment(_) | Geometry::Pier(_) | Geometry::Column(_) | Geometry::Terrain(_) => {}
            }
        }
        Surroundings { roi: Roi::around_girder(elements), ground_lines, pier_fillet: pier_fillet(elements) }
    }
}

/// The median over the rectangular piers whose corners told their fillet radius ([`Pier::told_fillet`]).
fn pier_fillet(elements: &[ElementDef]) -> Option<f64> {
    let mut per: Vec<f64> = elements
        .iter()
        .filter_map(|e| match &e.geometry {
            Geometry::Pier(p) => p.told_fillet,
            _ => None,
        })
        .collect();
    (!per.is_empty()).then(|| crate::base::robust::median(&mut per))
}

/// How far beyond the deck's footprint the terrain is modelled, m: the region of interest of issue 22
/// (deck footprint + 15 m), what a surveyor crops a bridge scan to.
pub const ROI_MARGIN: f64 = 15.0;

/// A rectangle in plan, world coordinates: origin, unit direction of its long axis, and its extents
/// along (`s`) and across (`t`, to the left) that axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roi {
    /// Origin of the rectangle's axes, world E/N, m.
    pub o: [f64; 2],
    /// Unit direction of the long axis in plan.
    pub d: [f64; 2],
    /// Extent along `d` from `o`: (first, last), m.
    pub s: (f64, f64),
    /// Extent across `d` from `o`, positive to the left: (right-most, left-most), m.
    pub t: (f64, f64),
}

impl Roi {
    /// The girder's footprint (every section point of every girder segment, in the frame of the chord
    /// from the first to the last section centre) grown by [`ROI_MARGIN`]; `None` without a girder.
    pub fn around_girder(elements: &[ElementDef]) -> Option<Roi> {
        let segs: Vec<&GirderSegment> = elements.iter().filter_map(|e| e.geometry.girder_segment()).collect();
        let pts: Vec<[f64; 2]> = segs
            .iter()
            .flat_map(|g| g.sections.iter().flat_map(|s| s.points.iter().map(|v| [v.p[0], v.p[1]])))
            .collect();
        let centre = |s: &GirderSection| {
            let n = s.points.len().max(1) as f64;
            [s.points.iter().map(|v| v.p[0]).sum::<f64>() / n, s.points.iter().map(|v| v.p[1]).sum::<f64>() / n]
        };
        let (a, b) = (centre(segs.first()?.sections.first()?), centre(segs.last()?.sections.last()?));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        let d = if l > 1e-6 { [dx / l, dy / l] } else { [segs[0].axis.direction[0], segs[0].axis.direction[1]] };
        if !(d[0].hypot(d[1]) > 0.5) {
            return None;
        }
        let mut r = Roi { o: a, d, s: (f64::INFINITY, f64::NEG_INFINITY), t: (f64::INFINITY, f64::NEG_INFINITY) };
        for p in &pts {
            let (s, t) = r.to_st(*p);
            r.s = (r.s.0.min(s), r.s.1.max(s));
            r.t = (r.t.0.min(t), r.t.1.max(t));
        }
        r.s = (r.s.0 - ROI_MARGIN, r.s.1 + ROI_MARGIN);
        r.t = (r.t.0 - ROI_MARGIN, r.t.1 + ROI_MARGIN);
        (r.s.0.is_finite() && r.t.0.is_finite()).then_some(r)
    }

    fn to_st(self, p: [f64; 2]) -> (f64, f64) {
        let (x, y) = (p[0] - self.o[0], p[1] - self.o[1]);
        (x * self.d[0] + y * self.d[1], -x * self.d[1] + y * self.d[0])
    }

    fn to_xy(self, s: f64, t: f64) -> [f64; 2] {
        [self.o[0] + s * self.d[0] - t * self.d[1], self.o[1] + s * self.d[1] + t * self.d[0]]
    }

    /// Points along the rectangle's outline, corners included, at most `spacing` apart (world xy).
    pub fn outline(&self, spacing: f64) -> Vec<[f64; 2]> {
        let c = [(self.s.0, self.t.0), (self.s.1, self.t.0), (self.s.1, self.t.1), (self.s.0, self.t.1)];
        let mut out = Vec::new();
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            let n = ((len / spacing).ceil() as usize).clamp(1, 1_000_000);
            for i in 0..n {
                let f = i as f64 / n as f64;
                out.push(self.to_xy(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
        out
    }
}

/// Ground points a height outside the ground's cover is extrapolated from.
const EXTRAPOLATION_POINTS: usize = 16;

/// Vertices on the outline of `roi` (local coordinates of `p`) where it lies outside the ground points'
/// convex hull, each at the height of the least-squares plane through the [`EXTRAPOLATION_POINTS`]
/// nearest ground points (held within the band of their heights widened by its own width on either
/// side, so a plane tilted by clutter cannot run away over a long distance). With them in the TIN,
/// it covers the whole region of interest; the triangles they span have no ground points and are
/// flagged as filling a hole.
fn roi_vertices(p: &[[f64; 3]], origin: [f64; 3], roi: &Roi, cell: f64) -> Vec<[f64; 3]> {
    let xy: Vec<[f64; 2]> = p.iter().map(|q| [q[0], q[1]]).collect();
    let h: Vec<[f64; 2]> = crate::base::robust::convex_hull(&xy).into_iter().map(|i| xy[i]).collect();
    if h.len() < 3 {
        return Vec::new();
    }
    // Counter-clockwise hull: inside when left of (or on) every edge.
    let inside = |q: [f64; 2]| {
        (0..h.len()).all(|k| {
            let (a, b) = (h[k], h[(k + 1) % h.len()]);
            (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= -1e-9
        })
    };
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, q) in xy.iter().enumerate() {
        grid.entry(cell_of(*q, cell)).or_default().push(i);
    }
    let (lo, hi) = xy.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(l, h), q| {
        ([l[0].min(q[0]), l[1].min(q[1])], [h[0].max(q[0]), h[1].max(q[1])])
    });
    let reach = (((hi[0] - lo[0]).max(hi[1] - lo[1]) / cell).ceil() as i64 + 2).min(100_000);
    let mut out = Vec::new();
    for w in roi.outline(cell) {
        let q = [w[0] - origin[0], w[1] - origin[1]];
        if inside(q) {
            continue;
        }
        // Rings of cells outward from the vertex until enough points are found, and one ring more (a
        // point in the next ring may be nearer than one in a corner of this ring).
        let c = cell_of(q, cell);
        let mut near: Vec<usize> = Vec::new();
        let mut extra = None;
        for r in 0..=reach {
            for a in -r..=r {
                for b in -r..=r {
                    if a.abs() == r || b.abs() == r {
                        near.extend(grid.get(&(c.0 + a, c.1 + b)).into_iter().flatten());
                    }
                }
            }
            if extra.is_none() && near.len() >= EXTRAPOLATION_POINTS {
                extra = Some(r + 1);
            }
            if extra == Some(r) {
                break;
            }
        }
        let d2 = |i: usize| (xy[i][0] - q[0]).powi(2) + (xy[i][1] - q[1]).powi(2);
        near.sort_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)));
        near.truncate(EXTRAPOLATION_POINTS);
        if let Some(z) = plane_height(p, &near, q) {
            out.push([q[0], q[1], z]);
        }
    }
    out
}

/// Height at `q` of the least-squares plane through the points `which` of `p`, held within their height
/// band widened by its width on either side; their mean height when they do not span a plane.
fn plane_height(p: &[[f64; 3]], which: &[usize], q: [f64; 2]) -> Option<f64> {
    if which.is_empty() {
        return None;
    }
    let n = which.len() as f64;
    let m: [f64; 3] = std::array::from_fn(|k| which.iter().map(|&i| p[i][k]).sum::<f64>() / n);
    let (zl, zh) = which.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| (a.min(p[i][2]), b.max(p[i][2])));
    let (mut sxx, mut sxy, mut syy, mut sxz, mut syz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &i in which {
        let (x, y, z) = (p[i][0] - m[0], p[i][1] - m[1], p[i][2] - m[2]);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        sxz += x * z;
        syz += y * z;
    }
    let det = sxx * syy - sxy * sxy;
    let z = if det > 1e-9 * (sxx + syy).powi(2).max(1e-12) {
        let gx = (sxz * syy - syz * sxy) / det;
        let gy = (syz * sxx - sxz * sxy) / det;
        m[2] + gx * (q[0] - m[0]) + gy * (q[1] - m[1])
    } else {
        m[2]
    };
    let w = zh - zl;
    Some(z.clamp(zl - w, zh + w))
}

#[derive(Debug, Clone, Copy)]
struct V {
    x: f64,
    y: f64,
    z: f64,
}

impl HasPosition for V {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }
}

type Tin = DelaunayTriangulation<V>;

/// Rounds of greedy insertion at most (each round inserts up to one point per triangle).
const MAX_ROUNDS: usize = 40;

/// Convex hull of the points' xy, as indices.
fn hull(p: &[[f64; 3]]) -> Vec<usize> {
    let xy: Vec<[f64; 2]> = p.iter().map(|q| [q[0], q[1]]).collect();
    crate::base::robust::convex_hull(&xy)
}

/// The inner face a position falls in, if any.
fn face_of(tin: &Tin, q: Point2<f64>) -> Option<spade::handles::FixedFaceHandle<spade::handles::InnerTag>> {
    match tin.locate(q) {
        PositionInTriangulation::OnFace(f) => Some(f),
        PositionInTriangulation::OnEdge(e) => {
            let e = tin.directed_edge(e);
            e.face().as_inner().or_else(|| e.rev().face().as_inner()).map(|f| f.fix())
        }
        _ => None,
    }
}

/// Vertical distance of `p` from the TIN face it lies in (0 on a vertex or outside).
fn error_at(tin: &Tin, p: [f64; 3]) -> Option<(usize, f64)> {
    let q = Point2::new(p[0], p[1]);
    let f = tin.face(face_of(tin, q)?);
    let w = f.barycentric_interpolation(q);
    let [a, b, c] = f.vertices();
    let z = w[0] * a.data().z + w[1] * b.data().z + w[2] * c.data().z;
    Some((f.fix().index(), (p[2] - z).abs()))
}

fn cell_of(p: [f64; 2], cell: f64) -> (i64, i64) {
    ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)
}

/// Height above the local lowest surface beyond which a point is not ground, m.
const GROUND_BAND: f64 = 0.15;

/// The ground points: those within [`GROUND_BAND`] of the lowest surface around them (the lowest of the
/// 5th-percentile heights of their grid cell and its eight neighbours). Bushes, vehicles and people stand
/// on the ground, so their returns lie above it; a shallow slope costs a few centimetres of the band.
fn ground(p: &[[f64; 3]], cell: f64) -> Vec<[f64; 3]> {
    let mut cells: HashMap<(i64, i64), Vec<f64>> = HashMap::new();
    for q in p {
        cells.entry(cell_of([q[0], q[1]], cell)).or_default().push(q[2]);
    }
    let low: HashMap<(i64, i64), f64> =
        cells.into_iter().map(|(k, mut z)| (k, crate::base::robust::quantile(&mut z, 0.05))).collect();
    p.iter()
        .copied()
        .filter(|q| {
            let (i, j) = cell_of([q[0], q[1]], cell);
            let r = (-1..=1)
                .flat_map(|a| (-1..=1).map(move |b| (i + a, j + b)))
                .filter_map(|k| low.get(&k))
                .fold(f64::INFINITY, |m, &z| m.min(z));
            q[2] <= r + GROUND_BAND
        })
        .collect()
}

/// One point per occupied grid cell: the one with the median height.
fn cell_medians(p: &[[f64; 3]], cell: f64) -> Vec<usize> {
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, q) in p.iter().enumerate() {
        cells.entry(cell_of([q[0], q[1]], cell)).or_default().push(i);
    }
    let mut keys: Vec<_> = cells.keys().copied().collect();
    keys.sort();
    keys.iter()
        .map(|k| {
            let mut v = cells[k].clone();
            let m = v.len() / 2;
            v.select_nth_unstable_by(m, |&a, &b| p[a][2].total_cmp(&p[b][2]));
            v[m]
        })
        .collect()
}

fn vertex(p: [f64; 3]) -> V {
    V { x: p[0], y: p[1], z: p[2] }
}

fn insert(tin: &mut Tin, p: [f64; 3]) {
    // Only non-finite input can fail, and the reader never yields it; a failure just skips the point.
    let _ = tin.insert(vertex(p));
}

/// (point, face, vertical error) of the listed points, in parallel.
fn errors(tin: &Tin, p: &[[f64; 3]], which: &[usize]) -> Vec<(usize, usize, f64)> {
    use rayon::prelude::*;
    which
        .par_chunks(8192)
        .flat_map_iter(|c| c.iter().filter_map(|&i| error_at(tin, p[i]).map(|(f, e)| (i, f, e))).collect::<Vec<_>>())
        .collect()
}

/// Builds the decimated TIN, starting from the `fixed` vertices too (the region of interest's outline
/// where no ground reaches it); returns it with the largest vertical error left and the RMS vertical error
/// of all points.
///
/// Each round checks only the points that were within a factor two of the bound or beyond it (inserting
/// nearby vertices rarely makes a good point bad); when a round inserts nothing, every point is checked
/// once more, so the bound holds for all of them when this returns.
fn build(p: &[[f64; 3]], fixed: &[[f64; 3]], cfg: &TerrainFit) -> (Tin, f64, f64) {
    let init: Vec<V> = hull(p)
        .into_iter()
        .chain(cell_medians(p, cfg.cell))
        .map(|i| vertex(p[i]))
        .chain(fixed.iter().map(|&q| vertex(q)))
        .collect();
    let mut tin = Tin::bulk_load(init).unwrap_or_default();
    // Visit points cell by cell so each location walk starts next to the last one.
    let mut all: Vec<usize> = (0..p.len()).collect();
    let key = |q: &[f64; 3]| ((q[1] / cfg.cell).floor() as i64, (q[0] / cfg.cell).floor() as i64);
    all.sort_by_key(|&i| key(&p[i]));
    let mut candidates = all.clone();
    let mut worst_left = 0.0;
    for _ in 0..MAX_ROUNDS {
        let errs = errors(&tin, p, &candidates);
        let mut worst: HashMap<usize, (f64, usize)> = HashMap::new();
        worst_left = errs.iter().map(|e| e.2).fold(0.0, f64::max);
        for &(i, f, e) in &errs {
            if e > cfg.max_error && worst.get(&f).is_none_or(|w| e > w.0) {
                worst.insert(f, (e, i));
            }
        }
        if worst.is_empty() {
            if candidates.len() == all.len() {
                return (tin, worst_left, rms(&errs));
            }
            candidates = all.clone();
            continue;
        }
        let mut add: Vec<usize> = worst.values().map(|w| w.1).collect();
        add.sort_unstable();
        for i in add {
            insert(&mut tin, p[i]);
        }
        candidates = errs.iter().filter(|e| e.2 > cfg.max_error / 2.0).map(|e| e.0).collect();
    }
    let errs = errors(&tin, p, &all);
    (tin, errs.iter().map(|e| e.2).fold(worst_left, f64::max), rms(&errs))
}

/// Peels sliver triangles (smallest angle under the model's [`MIN_ANGLE_DEG`]) off the TIN's outline,
/// repeatedly, so that newly exposed ones go too. Delaunay triangulates the convex hull, and nearly
/// collinear ground points along a scan's edge leave needles there that importers reject; peeling only
/// from the outline keeps the surface free of cracks (interior triangles stay, however thin). Returns how
/// many were removed.
fn peel_boundary_slivers(v: &[[f64; 3]], triangles: &mut Vec<[u32; 3]>, filled: &mut Vec<bool>) -> usize {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let edges = |t: &[u32; 3]| [key(t[0], t[1]), key(t[1], t[2]), key(t[2], t[0])];
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles.iter() {
        for e in edges(t) {
            *uses.entry(e).or_default() += 1;
        }
    }
    let sliver = |t: &[u32; 3]| !(min_angle_deg(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]) >= MIN_ANGLE_DEG);
    let mut alive = vec![true; triangles.len()];
    loop {
        let mut changed = false;
        for (k, t) in triangles.iter().enumerate() {
            if alive[k] && sliver(t) && edges(t).iter().any(|e| uses[e] == 1) {
                alive[k] = false;
                changed = true;
                // Every edge of every triangle was counted above.
                for e in edges(t) {
                    if let Some(u) = uses.get_mut(&e) {
                        *u -= 1;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut keep = alive.iter();
    triangles.retain(|_| *keep.next().unwrap_or(&true));
    let mut keep = alive.iter();
    filled.retain(|_| *keep.next().unwrap_or(&true));
    alive.iter().filter(|a| !**a).count()
}

fn rms(errs: &[(usize, usize, f64)]) -> f64 {
    (errs.iter().map(|e| e.2 * e.2).sum::<f64>() / errs.len().max(1) as f64).sqrt()
}

impl Fitter for TerrainFitter<'_> {
    fn fit(&self, pts: &Points, index: u32) -> std::result::Result<Vec<ElementDef>, String> {
        let cfg = self.cfg;
        if pts.xyz.len() < 3 {
            return Err(format!("a terrain needs at least 3 points, the cloud has {}", pts.xyz.len()));
        }
        let ground = ground(&pts.xyz, cfg.cell);
        let cover = self.around.roi.map(|r| roi_vertices(&ground, pts.origin, &r, cfg.cell)).unwrap_or_default();
        let o = pts.origin;
        let meets: Vec<[f64; 3]> =
            self.around.ground_lines.iter().map(|w| [w[0] - o[0], w[1] - o[1], w[2] - o[2]]).collect();
        let fixed: Vec<[f64; 3]> = cover.iter().chain(&meets).copied().collect();
        let (tin, worst, residual) = build(&ground, &fixed, cfg);
        let occupied: std::collections::HashSet<(i64, i64)> =
            ground.iter().map(|p| cell_of([p[0], p[1]], cfg.cell)).collect();
        if tin.num_inner_faces() == 0 {
            return Err("the ground points are collinear: no surface".into());
        }
        let vertices: Vec<World> = tin.vertices().map(|v| pts.world([v.data().x, v.data().y, v.data().z])).collect();
        let (mut triangles, mut filled) = (Vec::new(), Vec::new());
        for f in tin.inner_faces() {
            let vs = f.vertices();
            let [a, b, c] = vs.map(|v| *v.data());
            let centre = [(a.x + b.x + c.x) / 3.0, (a.y + b.y + c.y) / 3.0];
            triangles.push(vs.map(|v| v.fix().index() as u32));
            // No ground point in the grid cell of its centre: it spans a hole (its corners stand on the
            // hole's rim, so points near the rim may still lie under it).
            filled.push(!occupied.contains(&cell_of(centre, cfg.cell)));
        }
        let local: Vec<[f64; 3]> = tin.vertices().map(|v| [v.data().x, v.data().y, v.data().z]).collect();
        let peeled = peel_boundary_slivers(&local, &mut triangles, &mut filled);
        let mut warnings = Vec::new();
        if peeled > 0 {
            warnings.push(format!(
                "{peeled} needle triangles peeled off the outline (nearly collinear points along the scan's edge)"
            ));
        }
        if ground.len() < pts.xyz.len() {
            warnings.push(format!(
                "{} points above the ground surface (vegetation, vehicles) left out",
                pts.xyz.len() - ground.len()
            ));
        }
        if !cover.is_empty() {
            warnings.push(format!(
                "{} vertices on the outline of the region of interest (deck footprint + {ROI_MARGIN:.0} m) beyond the ground points, heights extrapolated from the nearest ground; the triangles they span are flagged filled",
                cover.len()
            ));
        }
        if !meets.is_empty() {
            warnings.push(format!(
                "{} vertices where the ground meets the footings (their outlines at their fitted bottoms)",
                meets.len()
            ));
        }
        let n_filled = filled.iter().filter(|&&f| f).count();
        if n_filled > 0 {
            warnings.push(format!("{n_filled} triangles fill holes without ground points"));
        }
        if worst > cfg.max_error {
            warnings.push(format!("decimation stopped with a point {:.0} mm off the TIN", worst * 1000.0));
        }
        let mut t = Terrain { vertices, triangles, filled, contours: Vec::new() };
        t.contours = contours(&t, cfg.contour_interval);
        let quality = FitQuality {
            points_used: ground.len() as u64,
            residual_rms: residual,
            slices_total: 0,
            slices_used: 0,
            dropped: Vec::new(),
            inferred_share: n_filled as f64 / t.triangles.len().max(1) as f64,
            warnings,
        };
        Ok(vec![ElementDef {
            id: format!("terrain_{index}"),
            name: format!("Terrain {index}"),
            geometry: Geometry::Terrain(t),
            quality,
            provenance: Provenance {
                sources: Vec::new(),
                method: "terrain: Delaunay TIN decimated to a vertical error bound".into(),
                parameters: super::params(cfg),
            },
        }])
    }
}

/// Contour polylines every `interval` m: one segment per triangle crossing a level, chained over shared edges.
pub fn contours(t: &Terrain, interval: f64) -> Vec<Contour> {
    let vz = |i: u32| t.vertices[i as usize][2];
    let (lo, hi) = t.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v[2]), b.max(v[2])));
    if !(interval > 0.0) || !(hi > lo) || (hi - lo) / interval > 10_000.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut level = (lo / interval).ceil() * interval;
    while level <= hi {
        // A vertex exactly on the level counts as just above it, so every crossing is on an edge interior.
        let above = |i: u32| vz(i) >= level;
        let mut segs: Vec<[(u32, u32); 2]> = Vec::new();
        for tri in &t.triangles {
            let cut: Vec<(u32, u32)> = (0..3)
                .map(|k| (tri[k], tri[(k + 1) % 3]))
                .filter(|&(a, b)| above(a) != above(b))
                .map(|(a, b)| (a.min(b), a.max(b)))
                .collect();
            if let [a, b] = cut[..] {
                segs.push([a, b]);
            }
        }
        let at = |(a, b): (u32, u32)| {
            let (pa, pb) = (t.vertices[a as usize], t.vertices[b as usize]);
            let s = (level - pa[2]) / (pb[2] - pa[2]);
            [pa[0] + s * (pb[0] - pa[0]), pa[1] + s * (pb[1] - pa[1]), level]
        };
        for chain in chain_segments(&segs) {
            out.push(Contour { z: level, points: chain.into_iter().map(at).collect() });
        }
        level += interval;
    }
    out
}

/// Chains segments that share edge keys into polylines (closed ones repeat their first key at the end).
fn chain_segments(segs: &[[(u32, u32); 2]]) -> Vec<Vec<(u32, u32)>> {
    let mut by_key: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (i, s) in segs.iter().enumerate() {
        for k in s {
            by_key.entry(*k).or_default().push(i);
        }
    }
    let mut used = vec![false; segs.len()];
    let mut out = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = vec![segs[start][0], segs[start][1]];
        for forward in [true, false] {
            loop {
                let end = if forward { line[line.len() - 1] } else { line[0] };
                let next = by_key.get(&end).and_then(|v| v.iter().copied().find(|&j| !used[j]));
                let Some(j) = next else { break };
                used[j] = true;
                let other = if segs[j][0] == end { segs[j][1] } else { segs[j][0] };
                if forward { line.push(other) } else { line.insert(0, other) }
            }
        }
        out.push(line);
    }
    out
}

/// Height of the TIN at a world xy, where a triangle covers it.
pub fn height_at(t: &Terrain, xy: [f64; 2]) -> Option<f64> {
    t.triangles.iter().find_map(|tri| {
        let [a, b, c] = tri.map(|i| t.vertices.get(i as usize).copied());
        crate::base::mesh::height_in_triangle(a?, b?, c?, xy)
    })
}
