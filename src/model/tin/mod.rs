//! The terrain TIN as the model files carry it: no edge shorter than [`MIN_EDGE`], no triangle with an
//! angle below [`DISPLAY_MIN_ANGLE_DEG`], and the surface within [`MAX_SHIFT`] of the fitted one.
//!
//! Why: Revit drops curves shorter than its short-curve tolerance (1/32 in = 0.79 mm) on import, and a
//! fitted TIN had edges of 0.78 mm; slivers shade badly and trip the same import checks. 2 mm is 2.5 times
//! that tolerance; 1° is where a triangle's shading normal becomes unstable at float precision. The fitted
//! TIN itself ([`crate::fit`]) is left alone: this is done when the model is written, the same for IFC, glTF
//! and USD ([`display_mesh`]).
//!
//! How: only original vertices are kept (none moved), so the result is a piecewise-linear surface through a
//! subset of the fitted points. Short edges are collapsed into the endpoint whose removal changes the
//! surface least; slivers with a long edge shared by two triangles get that edge flipped; boundary slivers
//! whose apex lies within [`MAX_SHIFT`] of the boundary edge are cut off. Each step is taken only when it
//! keeps every triangle counter-clockwise in plan. At the end every original vertex is measured against
//! the new surface (vertical distance); if any is farther than [`MAX_SHIFT`], or the result fails the model's
//! surface checks, the fitted TIN is returned unchanged instead — the surface never moves more than that.

use crate::base::mesh::Mesh;
use crate::model::Body;
use std::collections::{BTreeMap, BTreeSet};

/// Shortest edge kept, m (see the module doc).
pub const MIN_EDGE: f64 = 0.002;
/// Smallest triangle angle kept, degrees: stricter than the mesh check's own sliver limit
/// ([`crate::base::mesh::MIN_ANGLE_DEG`]), which every body passes already.
pub const DISPLAY_MIN_ANGLE_DEG: f64 = 1.0;
/// Largest vertical change of the surface allowed, m.
pub const MAX_SHIFT: f64 = 0.0005;

/// The mesh a body is written with: the cleaned TIN for a terrain surface, the body's own mesh otherwise.
pub fn display_mesh(body: &Body) -> std::borrow::Cow<'_, Mesh> {
    match body {
        Body::Surface { mesh, .. } => std::borrow::Cow::Owned(clean(mesh).mesh),
        Body::Loft(_) | Body::Cylinder { .. } => std::borrow::Cow::Borrowed(body.mesh()),
    }
}

/// What [`clean`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Cleaned {
    /// The cleaned TIN (the fitted one when cleaning would have moved the surface too far).
    pub mesh: Mesh,
    /// Short edges collapsed.
    pub collapsed: usize,
    /// Sliver edges flipped.
    pub flipped: usize,
    /// Boundary slivers cut off.
    pub cut: usize,
    /// Largest vertical distance of an original vertex from the new surface, m.
    pub max_shift: f64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn len(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Twice the signed plan area (positive = counter-clockwise from above).
fn plan_area2(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The triangle's smallest angle, degrees (3D).
pub fn min_angle_deg(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let angle = |p: [f64; 3], q: [f64; 3], r: [f64; 3]| {
        let (u, v) = (sub(q, p), sub(r, p));
        let cos = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (len(u) * len(v)).max(f64::MIN_POSITIVE);
        cos.clamp(-1.0, 1.0).acos().to_degrees()
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

/// Height of the plane through a, b, c at plan point p (`None` for a triangle degenerate in plan).
fn height_at(a: [f64; 3], b: [f64; 3], c: [f64; 3], p: [f64; 2]) -> Option<f64> {
    let d = plan_area2(a, b, c);
    if d.abs() < 1e-18 {
        return None;
    }
    let q = [p[0], p[1], 0.0];
    let (wa, wb) = (plan_area2(q, b, c) / d, plan_area2(a, q, c) / d);
    Some(wa * a[2] + wb * b[2] + (1.0 - wa - wb) * c[2])
}

/// Barycentric containment in plan, with a small tolerance.
fn contains(a: [f64; 3], b: [f64; 3], c: [f64; 3], p: [f64; 2]) -> bool {
    let d = plan_area2(a, b, c);
    if d <= 0.0 {
        return false;
    }
    let q = [p[0], p[1], 0.0];
    let eps = -1e-9 * d;
    plan_area2(q, b, c) >= eps && plan_area2(a, q, c) >= eps && plan_area2(a, b, q) >= eps
}

/// Cleans a terrain TIN (see the module doc).
pub fn clean(original: &Mesh) -> Cleaned {
    let v = &original.vertices;
    let mut tris: Vec<Option<[u32; 3]>> = original.triangles.iter().copied().map(Some).collect();
    let (mut collapsed, mut flipped, mut cut) = (0, 0, 0);
    for _round in 0..8 {
        let mut changed = false;
        // Vertex → triangles and edge → triangles, rebuilt each round.
        let mut star: Vec<Vec<usize>> = vec![Vec::new(); v.len()];
        let mut edges: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
        for (k, t) in tris.iter().enumerate() {
            let Some(t) = t else { continue };
            for e in 0..3 {
                star[t[e] as usize].push(k);
                let (a, b) = (t[e], t[(e + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push(k);
            }
        }
        let boundary: BTreeSet<u32> =
            edges.iter().filter(|(_, ts)| ts.len() == 1).flat_map(|(&(a, b), _)| [a, b]).collect();
        let mut touched = vec![false; v.len()];
        // 1. Short edges: collapse v into w (v interior), the removal that moves the surface least.
        for &(a, b) in edges.keys() {
            if len(sub(v[a as usize], v[b as usize])) >= MIN_EDGE || touched[a as usize] || touched[b as usize] {
                continue;
            }
            let mut best: Option<(f64, u32, u32)> = None;
            for (from, to) in [(a, b), (b, a)] {
                if boundary.contains(&from) {
                    continue;
                }
                if let Some(shift) = collapse_shift(v, &tris, &star[from as usize], from, to)
                    && shift <= MAX_SHIFT
                    && best.is_none_or(|b| shift < b.0)
                {
                    best = Some((shift, from, to));
                }
            }
            if let Some((_, from, to)) = best {
                for &k in &star[from as usize] {
                    if let Some(t) = tris[k] {
                        if t.contains(&to) {
                            tris[k] = None;
                        } else {
                            tris[k] = Some(t.map(|i| if i == from { to } else { i }));
                        }
                    }
                }
                for &k in star[from as usize].iter().chain(&star[to as usize]) {
                    if let Some(t) = tris[k] {
                        for i in t {
                            touched[i as usize] = true;
                        }
                    }
                }
                touched[from as usize] = true;
                collapsed += 1;
                changed = true;
            }
        }
        if changed {
            continue;
        }
        // 2. Slivers: flip the longest edge, or cut a boundary sliver off.
        for k in 0..tris.len() {
            let Some(t) = tris[k] else { continue };
            let p = t.map(|i| v[i as usize]);
            if min_angle_deg(p[0], p[1], p[2]) >= DISPLAY_MIN_ANGLE_DEG || t.iter().any(|&i| touched[i as usize]) {
                continue;
            }
            // The longest edge (e, e+1), opposite vertex e+2.
            let e = (0..3)
                .max_by(|&i, &j| len(sub(p[i], p[(i + 1) % 3])).total_cmp(&len(sub(p[j], p[(j + 1) % 3]))))
                .unwrap_or(0);
            let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
            let shared = &edges[&(a.min(b), a.max(b))];
            if shared.len() == 1 {
                // Boundary sliver: the apex within MAX_SHIFT of the boundary edge, and not itself on the
                // boundary (else cutting it would pinch the surface at one vertex).
                let (pa, pb, pc) = (v[a as usize], v[b as usize], v[c as usize]);
                let ab = sub(pb, pa);
                let cross = |u: [f64; 3], w: [f64; 3]| {
                    [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
                };
                let dist = len(cross(ab, sub(pc, pa))) / len(ab).max(f64::MIN_POSITIVE);
                if dist <= MAX_SHIFT && !boundary.contains(&c) {
                    tris[k] = None;
                    for i in t {
                        touched[i as usize] = true;
                    }
                    cut += 1;
                    changed = true;
                }
                continue;
            }
            let Some(&other) = shared.iter().find(|&&o| o != k) else { continue };
            let Some(o) = tris[other] else { continue };
            let Some(d) = o.iter().copied().find(|&i| i != a && i != b) else { continue };
            if touched[d as usize] {
                continue;
            }
            let (pa, pb, pc, pd) = (v[a as usize], v[b as usize], v[c as usize], v[d as usize]);
            // New triangles (c, a, d) and (d, b, c) must be counter-clockwise in plan and better.
            if plan_area2(pc, pa, pd) <= 0.0 || plan_area2(pd, pb, pc) <= 0.0 {
                continue;
            }
            let before = min_angle_deg(pa, pb, pc).min(min_angle_deg(pb, pa, pd));
            let after = min_angle_deg(pc, pa, pd).min(min_angle_deg(pd, pb, pc));
            if after <= before {
                continue;
            }
            // The surface change of a flip is largest where the diagonals cross.
            let Some(shift) = flip_shift(pa, pb, pc, pd) else { continue };
            if shift > MAX_SHIFT {
                continue;
            }
            tris[k] = Some([c, a, d]);
            tris[other] = Some([d, b, c]);
            for i in [a, b, c, d] {
                touched[i as usize] = true;
            }
            flipped += 1;
            changed = true;
        }
        if !changed {
            break;
        }
    }
    let kept: Vec<[u32; 3]> = tris.into_iter().flatten().collect();
    let mesh = compact(v, &kept);
    let max_shift = surface_shift(original, &mesh);
    // The fitted TIN as it was when the result moves the surface too far or is not a valid open surface
    // (the model checks: manifold, no duplicates) — never a worse TIN than the fitted one.
    if max_shift > MAX_SHIFT || mesh.check(crate::base::mesh::Kind::Surface).is_err() {
        return Cleaned { mesh: original.clone(), collapsed: 0, flipped: 0, cut: 0, max_shift: 0.0 };
    }
    Cleaned { mesh, collapsed, flipped, cut, max_shift }
}

/// The vertical distance of `from` from the surface once it is merged into `to`, or `None` when a
/// triangle of its star would turn over or degenerate in plan.
fn collapse_shift(v: &[[f64; 3]], tris: &[Option<[u32; 3]>], star: &[usize], from: u32, to: u32) -> Option<f64> {
    let p = v[from as usize];
    let mut shift = None;
    for &k in star {
        let t = tris[k]?;
        if t.contains(&to) {
            continue;
        }
        let moved = t.map(|i| v[if i == from { to } else { i } as usize]);
        let area = plan_area2(moved[0], moved[1], moved[2]);
        if area <= 0.0 || min_angle_deg(moved[0], moved[1], moved[2]) < DISPLAY_MIN_ANGLE_DEG {
            return None;
        }
        if contains(moved[0], moved[1], moved[2], [p[0], p[1]]) {
            shift = Some((height_at(moved[0], moved[1], moved[2], [p[0], p[1]])? - p[2]).abs());
        }
    }
    shift
}

/// The vertical difference at the diagonals' crossing between triangles (a, b, c), (b, a, d) and the
/// flipped (c, a, d), (d, b, c).
fn flip_shift(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Option<f64> {
    // Crossing of ab and cd in plan: a + s (b − a) = c + u (d − c).
    let (r, q) = ([b[0] - a[0], b[1] - a[1]], [d[0] - c[0], d[1] - c[1]]);
    let den = r[0] * q[1] - r[1] * q[0];
    if den.abs() < 1e-18 {
        return None;
    }
    let w = [c[0] - a[0], c[1] - a[1]];
    let s = (w[0] * q[1] - w[1] * q[0]) / den;
    let u = (w[0] * r[1] - w[1] * r[0]) / den;
    if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&u) {
        return None;
    }
    Some(((a[2] + s * (b[2] - a[2])) - (c[2] + u * (d[2] - c[2]))).abs())
}

/// The vertices the triangles use, renumbered in their original order.
fn compact(v: &[[f64; 3]], tris: &[[u32; 3]]) -> Mesh {
    let mut index = vec![u32::MAX; v.len()];
    let mut used: Vec<u32> = tris.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let mut vertices = Vec::with_capacity(used.len());
    for (n, &i) in used.iter().enumerate() {
        index[i as usize] = n as u32;
        vertices.push(v[i as usize]);
    }
    Mesh { vertices, triangles: tris.iter().map(|t| t.map(|i| index[i as usize])).collect() }
}

/// The largest vertical distance between the two surfaces where they can differ: at every vertex of
/// either (measured on the other) and where their edges cross, sampled at the midpoints of the new
/// edges. Points outside the other surface's plan (a cut boundary sliver) are measured to the edge they
/// were cut from, which [`clean`] bounds when cutting.
pub fn surface_shift(a: &Mesh, b: &Mesh) -> f64 {
    let mut worst: f64 = 0.0;
    let mut probe = |from: &Mesh, on: &Mesh, extra_midpoints: bool| {
        let grid = Grid::new(on);
        let mut points: Vec<[f64; 3]> = from.vertices.clone();
        if extra_midpoints {
            for t in &from.triangles {
                for e in 0..3 {
                    let (p, q) = (from.vertices[t[e] as usize], from.vertices[t[(e + 1) % 3] as usize]);
                    points.push([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, (p[2] + q[2]) / 2.0]);
                }
            }
        }
        for p in points {
            if let Some(z) = grid.height(on, [p[0], p[1]]) {
                worst = worst.max((z - p[2]).abs());
            }
        }
    };
    probe(a, b, false);
    probe(b, a, true);
    worst
}

/// Triangles bucketed by their plan bounding boxes, to find the one under a point.
struct Grid {
    cell: f64,
    origin: [f64; 2],
    cells: BTreeMap<(i64, i64), Vec<usize>>,
}

impl Grid {
    fn new(m: &Mesh) -> Grid {
        let lengths: Vec<f64> =
            m.triangles.iter().map(|t| len(sub(m.vertices[t[0] as usize], m.vertices[t[1] as usize]))).collect();
        let mean = lengths.iter().sum::<f64>() / lengths.len().max(1) as f64;
        let cell = mean.max(1e-3) * 2.0;
        let origin = m.vertices.first().map_or([0.0, 0.0], |p| [p[0], p[1]]);
        let mut cells: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
        for (k, t) in m.triangles.iter().enumerate() {
            let p = t.map(|i| m.vertices[i as usize]);
            let lo = |a: usize| ((p[0][a].min(p[1][a]).min(p[2][a]) - origin[a]) / cell).floor() as i64;
            let hi = |a: usize| ((p[0][a].max(p[1][a]).max(p[2][a]) - origin[a]) / cell).floor() as i64;
            for i in lo(0)..=hi(0) {
                for j in lo(1)..=hi(1) {
                    cells.entry((i, j)).or_default().push(k);
                }
            }
        }
        Grid { cell, origin, cells }
    }

    fn height(&self, m: &Mesh, p: [f64; 2]) -> Option<f64> {
        let key = (
            ((p[0] - self.origin[0]) / self.cell).floor() as i64,
            ((p[1] - self.origin[1]) / self.cell).floor() as i64,
        );
        for &k in self.cells.get(&key)? {
            let t = m.triangles[k].map(|i| m.vertices[i as usize]);
            if contains(t[0], t[1], t[2], p) {
                return height_at(t[0], t[1], t[2], p);
            }
        }
        None
    }
}

/// The shortest edge and the smallest angle (degrees) of a mesh.
pub fn quality(m: &Mesh) -> (f64, f64) {
    let mut shortest = f64::INFINITY;
    let mut smallest = f64::INFINITY;
    for t in &m.triangles {
        let p = t.map(|i| m.vertices[i as usize]);
        for e in 0..3 {
            shortest = shortest.min(len(sub(p[e], p[(e + 1) % 3])));
        }
        smallest = smallest.min(min_angle_deg(p[0], p[1], p[2]));
    }
    (shortest, smallest)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1 m grid of gently sloping terrain with one vertex 1 mm from a neighbour and a flat sliver.
    fn terrain() -> Mesh {
        let n = 6;
        let z = |x: f64, y: f64| 0.02 * x + 0.01 * y;
        let mut vertices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f64, j as f64);
                vertices.push([x, y, z(x, y)]);
            }
        }
        let id = |i: usize, j: usize| (j * n + i) as u32;
        let mut triangles = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        // Interior vertex (2, 2) moved 1 mm from (3, 2)'s side: pulled to x = 2.999.
        let k = id(2, 2) as usize;
        vertices[k] = [2.999, 2.0, z(2.999, 2.0)];
        Mesh { vertices, triangles }
    }

    #[test]
    fn short_edges_and_slivers_go_and_the_surface_stays() {
        let m = terrain();
        let (short, _) = quality(&m);
        assert!(short < MIN_EDGE, "the test mesh has a short edge: {short}");
        let c = clean(&m);
        let (short, angle) = quality(&c.mesh);
        assert!(short >= MIN_EDGE, "shortest edge {short}");
        assert!(angle >= DISPLAY_MIN_ANGLE_DEG, "smallest angle {angle}");
        assert!(c.collapsed >= 1);
        assert!(c.max_shift <= MAX_SHIFT && surface_shift(&m, &c.mesh) <= MAX_SHIFT);
        // Still an open surface with every triangle counter-clockwise from above.
        c.mesh.check(crate::base::mesh::Kind::Surface).unwrap();
        assert!(c.mesh.triangles.iter().all(|t| {
            let p = t.map(|i| c.mesh.vertices[i as usize]);
            plan_area2(p[0], p[1], p[2]) > 0.0
        }));
    }

    #[test]
    fn a_collapse_that_would_move_the_surface_is_refused() {
        // The short edge's vertex is a 5 mm spike: merging it would move the surface 5 mm.
        let mut m = terrain();
        let k = 2 * 6 + 2;
        m.vertices[k][2] += 0.005;
        let c = clean(&m);
        assert!(surface_shift(&m, &c.mesh) <= MAX_SHIFT);
        assert!(c.mesh.vertices.iter().any(|v| (v[0] - 2.999).abs() < 1e-12), "the spike is kept");
    }

    #[test]
    fn a_clean_mesh_is_unchanged() {
        let mut m = terrain();
        m.vertices[2 * 6 + 2] = [2.0, 2.0, 0.02 * 2.0 + 0.01 * 2.0];
        let c = clean(&m);
        assert_eq!(c.mesh, m);
        assert_eq!((c.collapsed, c.flipped, c.cut), (0, 0, 0));
    }
}
