//! Triangle meshes and the checks they must pass before anything is written.
//!
//! Importers are unforgiving in silent ways (ifc-notes §7): IfcOpenShell reports 0 m³ for a shell of mixed
//! orientation and drops triangles with a repeated index; Revit breaks on triangles with angles under ~0.3°.
//! So every solid is checked closed, manifold, outward, free of degenerate, duplicate and sliver triangles
//! and of duplicate points, and a terrain surface the same minus closedness and outwardness.

use std::collections::HashMap;

/// Smallest triangle angle a mesh may have, degrees (Revit breaks on triangles under ~0.3°).
pub const MIN_ANGLE_DEG: f64 = 0.3;

/// Smallest angle, degrees, a girder section may make with its widest face from a neighbouring section
/// (the tangent of it times the section's widest edge is their least distance apart): twice
/// [`MIN_ANGLE_DEG`], so the loft's side triangles between them stay clear of slivers. The fitter spaces
/// the sections it adds at kinks so, and the model keeps every section that far from a segment junction.
pub const MIN_SECTION_ANGLE_DEG: f64 = 2.0 * MIN_ANGLE_DEG;

/// Vertices closer than this (in every coordinate) count as the same point, m.
pub const DUPLICATE_DISTANCE: f64 = 1e-6;

/// An indexed triangle mesh in model-local coordinates (metres, near the origin).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside (solids) or from above (terrain).
    pub triangles: Vec<[u32; 3]>,
}

/// What a mesh must be, topologically: a closed solid or an open surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    /// A closed solid: every edge shared by exactly two triangles in opposite directions, positive volume.
    Solid,
    /// An open surface (terrain): every edge in at most two triangles, consistently oriented, normals up.
    Surface,
}

/// Height at plan point `xy` of the triangle `a b c` (any orientation), if `xy` lies in its plan
/// projection (with a 1e-9 barycentric tolerance, so a point on a shared edge finds either triangle);
/// `None` outside or for a triangle degenerate in plan.
pub fn height_in_triangle(a: [f64; 3], b: [f64; 3], c: [f64; 3], xy: [f64; 2]) -> Option<f64> {
    let det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    if det.abs() < 1e-12 {
        return None;
    }
    let l1 = ((b[1] - c[1]) * (xy[0] - c[0]) + (c[0] - b[0]) * (xy[1] - c[1])) / det;
    let l2 = ((c[1] - a[1]) * (xy[0] - c[0]) + (a[0] - c[0]) * (xy[1] - c[1])) / det;
    let l3 = 1.0 - l1 - l2;
    (l1 >= -1e-9 && l2 >= -1e-9 && l3 >= -1e-9).then(|| l1 * a[2] + l2 * b[2] + l3 * c[2])
}

/// `a − b`.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `a + b`.
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// `s · a`.
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// Dot product `a · b`.
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// Cross product `a × b` (right-handed).
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
/// Euclidean length of `a`.
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// `a + s · b`.
pub fn add_scaled(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}

/// Which part of a triangle a closest point lies on: a signed distance needs the feature's pseudo-normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Inside the face.
    Face,
    /// Edge `k` runs from corner `k` to corner `(k + 1) % 3`.
    Edge(u8),
    /// Corner `k`.
    Vertex(u8),
}

/// The closest point of triangle `abc` to `p`, and the feature it lies on (Ericson, *Real-Time Collision
/// Detection* §5.1.5): exact, closed form. Inspection measures scan points with it, the terrain cleaning
/// ([`crate::model::tin`]) how far a cleaned TIN lies from the fitted one.
pub fn closest_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> ([f64; 3], Feature) {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (add_scaled(a, ab, d1 / (d1 - d3)), Feature::Edge(0));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (add_scaled(a, ac, d2 / (d2 - d6)), Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (add_scaled(b, sub(c, b), w), Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (add_scaled(add_scaled(a, ab, v), ac, w), Feature::Face)
}

/// Newell's normal of a closed polygon: its direction follows the winding, its length is twice the area.
/// Robust for slightly non-planar polygons such as fitted sections.
pub fn newell_normal(ring: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for (i, a) in ring.iter().enumerate() {
        let b = ring[(i + 1) % ring.len()];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    n
}

/// Area of a (nearly planar) polygon, m².
pub fn polygon_area(ring: &[[f64; 3]]) -> f64 {
    norm(newell_normal(ring)) / 2.0
}

/// The smallest interior angle of a triangle, degrees (0 for a degenerate one).
pub fn min_angle_deg(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let angle = |p: [f64; 3], q: [f64; 3], r: [f64; 3]| {
        let (u, v) = (sub(q, p), sub(r, p));
        norm(cross(u, v)).atan2(dot(u, v))
    };
    let (x, y) = (angle(a, b, c), angle(b, c, a));
    let z = std::f64::consts::PI - x - y;
    x.min(y).min(z).to_degrees()
}

impl Mesh {
    /// Removes sliver triangles (smallest angle under [`MIN_ANGLE_DEG`]) from an open surface, with the
    /// matching entries of `flags`; returns how many went.
    ///
    /// Importers break on slivers (Revit below ~0.3°). In a TIN they come from nearly collinear points —
    /// along the hull, and where decimation or hole filling left long edges — and have next to no area, so
    /// leaving them out changes the surface by a crack of negligible width. Solids are never treated so:
    /// [`Mesh::check`] refuses their slivers.
    pub fn drop_slivers(&mut self, flags: &mut Vec<bool>) -> usize {
        let drop: Vec<bool> = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                !(min_angle_deg(a, b, c) >= MIN_ANGLE_DEG)
            })
            .collect();
        let mut keep = drop.iter().map(|d| !d);
        self.triangles.retain(|_| keep.next().unwrap_or(true));
        let mut keep = drop.iter().map(|d| !d);
        flags.retain(|_| keep.next().unwrap_or(true));
        drop.iter().filter(|&&d| d).count()
    }

    fn corners(&self, t: &[u32; 3]) -> [[f64; 3]; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    /// Signed volume by the divergence theorem, m³ (positive for an outward closed mesh).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Total triangle area, m².
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                norm(cross(sub(b, a), sub(c, a))) / 2.0
            })
            .sum()
    }

    /// The smallest triangle angle of the mesh, degrees.
    pub fn min_angle(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                min_angle_deg(a, b, c)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Reverses every triangle (turns an inward mesh outward).
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// Checks the mesh is fit to be written; the error says what is wrong and where.
    pub fn check(&self, kind: Topology) -> std::result::Result<(), String> {
        if self.triangles.is_empty() {
            return Err("mesh has no triangles".into());
        }
        let n = self.vertices.len() as u32;
        if let Some((k, _)) = self.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i >= n)) {
            return Err(format!("triangle {k} has a vertex index out of range"));
        }
        if let Some(i) = self.vertices.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(format!("vertex {i} is not finite"));
        }
        self.check_duplicate_points()?;
        self.check_triangles()?;
        self.check_edges(kind)?;
        match kind {
            Topology::Solid if self.volume() <= 0.0 => {
                Err(format!("solid is inside out (volume {:.6} m³)", self.volume()))
            }
            Topology::Surface => self.check_upward(),
            _ => Ok(()),
        }
    }

    fn check_duplicate_points(&self) -> std::result::Result<(), String> {
        let mut seen: HashMap<[i64; 3], usize> = HashMap::with_capacity(self.vertices.len());
        for (i, v) in self.vertices.iter().enumerate() {
            let key = v.map(|c| (c / DUPLICATE_DISTANCE).round() as i64);
            if let Some(j) = seen.insert(key, i) {
                return Err(format!("vertices {j} and {i} are the same point {v:?}"));
            }
        }
        Ok(())
    }

    fn check_triangles(&self) -> std::result::Result<(), String> {
        let mut seen = HashMap::with_capacity(self.triangles.len());
        for (k, t) in self.triangles.iter().enumerate() {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(format!("triangle {k} repeats a vertex {t:?}"));
            }
            let [a, b, c] = self.corners(t);
            let angle = min_angle_deg(a, b, c);
            if !(angle >= MIN_ANGLE_DEG) {
                return Err(format!("triangle {k} is a sliver (smallest angle {angle:.3}° < {MIN_ANGLE_DEG}°)"));
            }
            let mut key = *t;
            key.sort_unstable();
            if let Some(j) = seen.insert(key, k) {
                return Err(format!("triangles {j} and {k} are the same"));
            }
        }
        Ok(())
    }

    /// Every directed edge at most once (consistent orientation, manifold); for a solid every edge also in
    /// the opposite direction (closed).
    fn check_edges(&self, kind: Topology) -> std::result::Result<(), String> {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::with_capacity(self.triangles.len() * 3);
        for (k, t) in self.triangles.iter().enumerate() {
            for e in 0..3 {
                let edge = (t[e], t[(e + 1) % 3]);
                if let Some(j) = directed.insert(edge, k) {
                    return Err(format!(
                        "edge {}–{} is used twice in the same direction (triangles {j} and {k}): not manifold or not consistently oriented",
                        edge.0, edge.1
                    ));
                }
            }
        }
        if kind == Topology::Solid
            && let Some(((a, b), k)) = directed.iter().find(|(e, _)| !directed.contains_key(&(e.1, e.0)))
        {
            return Err(format!("edge {a}–{b} of triangle {k} is on an open boundary: the solid is not closed"));
        }
        Ok(())
    }

    fn check_upward(&self) -> std::result::Result<(), String> {
        for (k, t) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.corners(t);
            if cross(sub(b, a), sub(c, a))[2] <= 0.0 {
                return Err(format!("surface triangle {k} faces down (must be counter-clockwise seen from above)"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit-ish box 2 × 3 × 4 as 12 outward triangles.
    pub fn cuboid() -> Mesh {
        let (x, y, z) = (2.0, 3.0, 4.0);
        let vertices = vec![
            [0.0, 0.0, 0.0],
            [x, 0.0, 0.0],
            [x, y, 0.0],
            [0.0, y, 0.0],
            [0.0, 0.0, z],
            [x, 0.0, z],
            [x, y, z],
            [0.0, y, z],
        ];
        let quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        Mesh { vertices, triangles }
    }

    #[test]
    fn cuboid_volume_area_and_checks() {
        let m = cuboid();
        assert!((m.volume() - 24.0).abs() < 1e-12);
        assert!((m.area() - 2.0 * (6.0 + 8.0 + 12.0)).abs() < 1e-12);
        assert_eq!(m.check(Topology::Solid), Ok(()));
    }

    #[test]
    fn defects_are_named() {
        let mut m = cuboid();
        m.flip();
        assert!(m.check(Topology::Solid).unwrap_err().starts_with("solid is inside out"));
        let mut m = cuboid();
        m.triangles[0].swap(1, 2);
        assert!(m.check(Topology::Solid).unwrap_err().contains("not consistently oriented"));
        let mut m = cuboid();
        m.triangles.pop();
        assert!(m.check(Topology::Solid).unwrap_err().contains("the solid is not closed"));
        let mut m = cuboid();
        m.vertices.push([2.0, 3.0, 4.0]);
        assert_eq!(m.check(Topology::Solid).unwrap_err(), "vertices 6 and 8 are the same point [2.0, 3.0, 4.0]");
        let mut m = cuboid();
        m.triangles[0] = [0, 0, 2];
        assert_eq!(m.check(Topology::Solid).unwrap_err(), "triangle 0 repeats a vertex [0, 0, 2]");
        let mut m = cuboid();
        let t = m.triangles[0];
        m.triangles.push([t[1], t[2], t[0]]);
        assert!(m.check(Topology::Solid).unwrap_err().contains("triangles 0 and 12 are the same"));
    }

    #[test]
    fn slivers_are_dropped_from_surfaces() {
        // A unit square split in two, plus a needle on its lower edge (an almost collinear boundary point).
        let mut m = Mesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.5, -0.001, 0.0]],
            triangles: vec![[0, 1, 2], [0, 2, 3], [0, 4, 1]],
        };
        let mut flags = vec![false, false, true];
        assert_eq!(m.drop_slivers(&mut flags), 1);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(flags, vec![false, false]);
        assert_eq!(m.drop_slivers(&mut flags), 0);
    }

    #[test]
    fn slivers_are_refused() {
        let m =
            Mesh { vertices: vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [5.0, 0.02, 0.0]], triangles: vec![[0, 1, 2]] };
        let e = m.check(Topology::Surface).unwrap_err();
        assert!(e.starts_with("triangle 0 is a sliver (smallest angle 0.229°"), "{e}");
        let ok =
            Mesh { vertices: vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [5.0, 0.05, 0.0]], triangles: vec![[0, 1, 2]] };
        assert_eq!(ok.check(Topology::Surface), Ok(()));
        let mut down = ok.clone();
        down.flip();
        assert!(down.check(Topology::Surface).unwrap_err().contains("faces down"));
    }

    #[test]
    fn polygon_area_of_a_tilted_square() {
        let s = 0.5f64.sqrt();
        let ring = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, s, s], [0.0, s, s]];
        assert!((polygon_area(&ring) - 1.0).abs() < 1e-12);
    }
}
