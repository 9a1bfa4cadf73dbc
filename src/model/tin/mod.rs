//! The terrain TIN as the model files carry it: no edge shorter than [`MIN_EDGE`], no triangle with an
//! angle below [`DISPLAY_MIN_ANGLE_DEG`], and the surface within [`MAX_SHIFT`] of the fitted one.
//!
//! Why: Revit drops curves shorter than its short-curve tolerance (1/32 in = 0.79 mm) on import, and a
//! fitted TIN had edges of 0.78 mm; slivers shade badly and trip the same import checks. 2 mm is 2.5 times
//! that tolerance; 1° is where a triangle's shading normal becomes unstable at float precision. The fitted
//! TIN itself ([`crate::fit`]) is left alone: this is done when the model is written, the same for IFC, glTF
//! and USD ([`display_mesh`]).
//!
//! How, without moving a vertex (the result is a piecewise-linear surface through fitted points):
//! 1. Walls go: triangles with no plan extent, the vertical steps a fitted TIN has along nearly collinear
//!    outline points ([`edit`]). They cover no plan area, so nothing is uncovered or moved.
//! 2. Rounds of edits, none two in a round sharing a vertex: an end of each edge under [`MIN_EDGE`] is
//!    taken out and its hole filled with the best triangulation of its neighbours ([`polygon`]); then each
//!    sliver gets the flip of one of its edges or the removal of one of its corners that leaves no sliver,
//!    else (on the outline) is cut off, else gets the flip or removal that improves it most.
//! 3. What no edit could fix is left out where it is narrow (see below), and the rounds go on.
//!
//! Every edit but a cut is measured against the fitted surface, both ways, before it is made, and refused
//! if any point of either surface would lie more than [`MAX_SHIFT`] from the other ([`measure`]: exact
//! vertical bounds over the plan overlay, and bounds in space where the TIN is near-vertical). The fitted
//! vertices all stay in the TIN but those an edit took out, and each of those was measured too.
//!
//! What the plan may lose ([`Cut`]): walls, and triangles no wider in plan (apex to longest edge) than sin
//! 1° of their longest edge or than [`MIN_EDGE`] — slivers in plan, and the near-vertical slivers of a
//! step — and outline corners of a removed vertex within the same bound of the chord that replaces them.
//! Why that bound: a triangle that narrow is what the 1° rule forbids (sin 1° is 1.75 % of its length), or
//! narrower than the 2 mm the written TIN resolves anyway; it holds no fitted vertex but its corners,
//! which all stay (the surface over the rest is unchanged); and nothing wider goes. On the outline the TIN
//! ends at a chord between scan points either way; inside it leaves a slit that narrow where Delaunay had
//! a sliver whose every edit would have moved the surface more than [`MAX_SHIFT`].
//!
//! The result is checked as every written mesh is (manifold, upward, no duplicates); if it failed, or an
//! edit had moved the surface too far, the fitted TIN would be written as it is.

mod edit;
mod measure;
mod polygon;

pub use measure::{VertexShift, plan_area, vertex_shift};

use crate::base::mesh::{Mesh, min_angle_deg, norm, sub};
use crate::model::Body;
pub use edit::Cut;
use edit::{Edits, Tin};
use measure::Fitted;

/// Shortest edge kept, m (see the module doc).
pub const MIN_EDGE: f64 = 0.002;
/// Smallest triangle angle kept, degrees: stricter than the mesh check's own sliver limit
/// ([`crate::base::mesh::MIN_ANGLE_DEG`]), which every body passes already.
pub const DISPLAY_MIN_ANGLE_DEG: f64 = 1.0;
/// Largest change of the surface allowed, m: vertically, or in space on a near-vertical face of the TIN
/// (see [`measure`]).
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
    /// Walls (triangles with no plan extent) taken out.
    pub walls: usize,
    /// Vertices taken out (an end of a short edge or a corner of a sliver).
    pub removed: usize,
    /// Sliver edges flipped.
    pub flipped: usize,
    /// Slivers no edit could fix, left out (a slit where they were).
    pub left_out: usize,
    /// The plan left uncovered: each wall, each sliver cut off the outline or left out, and each outline
    /// corner a removed vertex took with it.
    pub cuts: Vec<Cut>,
    /// A bound of the distance between the new surface and the fitted one over the new one's plan, m
    /// (vertical, or in space where the TIN is near-vertical).
    pub max_shift: f64,
    /// Plan area the new surface no longer covers, m².
    pub removed_area: f64,
}

/// Rounds of edits at most; each round makes every edit it can that shares no vertex with another.
const MAX_ROUNDS: usize = 32;

/// Cleans a terrain TIN (see the module doc).
pub fn clean(original: &Mesh) -> Cleaned {
    let fitted = Fitted::new(original);
    let mut tin = Tin::new(original);
    let walls = tin.drop_walls();
    let mut edits = Edits::default();
    let mut left_out = 0;
    for _round in 0..MAX_ROUNDS {
        let e = tin.round(&fitted);
        if e == Edits::default() {
            // What no edit could fix is left out, where narrow; the outline that opens may take edits.
            let n = tin.leave_out();
            if n == 0 {
                break;
            }
            left_out += n;
        }
        edits.removed += e.removed;
        edits.flipped += e.flipped;
        edits.cut += e.cut;
    }
    let max_shift = tin.max_shift();
    let mesh = compact(&original.vertices, &tin.triangles());
    // The fitted TIN as it was when the result is not a valid open surface (the model checks: manifold,
    // no duplicates) or moved too far — never a worse TIN than the fitted one.
    if max_shift > MAX_SHIFT || mesh.check(crate::base::mesh::Topology::Surface).is_err() {
        let mesh = original.clone();
        return Cleaned {
            mesh,
            walls: 0,
            removed: 0,
            flipped: 0,
            left_out: 0,
            cuts: Vec::new(),
            max_shift: 0.0,
            removed_area: 0.0,
        };
    }
    let removed_area = plan_area(original) - plan_area(&mesh);
    let Edits { removed, flipped, cut: _ } = edits;
    Cleaned { mesh, walls, removed, flipped, left_out, cuts: tin.cuts().to_vec(), max_shift, removed_area }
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

/// The shortest edge and the smallest angle (degrees) of a mesh.
pub fn quality(m: &Mesh) -> (f64, f64) {
    let mut shortest = f64::INFINITY;
    let mut smallest = f64::INFINITY;
    for t in &m.triangles {
        let p = t.map(|i| m.vertices[i as usize]);
        for e in 0..3 {
            shortest = shortest.min(norm(sub(p[e], p[(e + 1) % 3])));
        }
        smallest = smallest.min(min_angle_deg(p[0], p[1], p[2]));
    }
    (shortest, smallest)
}

/// The bounds [`clean`] keeps, as the tests check them on a fitted and a cleaned TIN: no edge under
/// [`MIN_EDGE`], no angle under [`DISPLAY_MIN_ANGLE_DEG`], every covered fitted vertex within
/// [`MAX_SHIFT`] of the cleaned surface vertically (the shift bound of the edits holds in space, see
/// [`measure`]), and every [`Cut`] within its [`Cut::bound`], their area adding up to what the plan lost.
/// The message says which bound failed and by how much.
pub fn check_bounds(fitted: &Mesh, c: &Cleaned) -> Result<(), String> {
    let (shortest, smallest) = quality(&c.mesh);
    let shift = vertex_shift(fitted, &c.mesh);
    let widest = c.cuts.iter().map(|k| k.width - k.bound()).fold(f64::NEG_INFINITY, f64::max);
    let bound: f64 = c.cuts.iter().map(Cut::area).sum();
    // Sums of thousands of triangle areas round to about 1e-12 of the whole each.
    let rounding = 1e-9 * plan_area(fitted).max(1.0);
    let checks = [
        (shortest >= MIN_EDGE, format!("an edge of {:.2} mm", shortest * 1e3)),
        (smallest >= DISPLAY_MIN_ANGLE_DEG, format!("an angle of {smallest:.3}°")),
        (c.max_shift <= MAX_SHIFT, format!("an edit moved the surface {:.3} mm", c.max_shift * 1e3)),
        (shift.vertical <= MAX_SHIFT, format!("a fitted vertex {:.3} mm off vertically", shift.vertical * 1e3)),
        (widest <= 1e-12, format!("a cut {:.3} mm wider than its bound", widest * 1e3)),
        ((c.removed_area - bound).abs() <= rounding, format!("{} m² lost, the cuts hold {bound} m²", c.removed_area)),
    ];
    match checks.into_iter().find(|(ok, _)| !ok) {
        Some((_, why)) => Err(why),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = 6;

    fn id(i: usize, j: usize) -> u32 {
        (j * N + i) as u32
    }

    fn z(x: f64, y: f64) -> f64 {
        0.02 * x + 0.01 * y
    }

    /// A 1 m grid of gently sloping terrain, 5 × 5 m.
    fn grid() -> Mesh {
        let mut vertices = Vec::new();
        for j in 0..N {
            for i in 0..N {
                let (x, y) = (i as f64, j as f64);
                vertices.push([x, y, z(x, y)]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..N - 1 {
            for i in 0..N - 1 {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Mesh { vertices, triangles }
    }

    /// The grid with interior vertex (2, 2) pulled 1 mm from (3, 2): a short edge and slivers around it.
    fn terrain() -> Mesh {
        let mut m = grid();
        m.vertices[id(2, 2) as usize] = [2.999, 2.0, z(2.999, 2.0)];
        m
    }

    /// The grid with a point 4 mm inside each edge of the bottom row, `dz` off the plane: Delaunay's caps
    /// on the outline (angles of 0.46° at the corners of the edge).
    fn hull_slivers(dz: f64) -> Mesh {
        let mut m = grid();
        for i in 0..N - 1 {
            let (x, y) = (i as f64 + 0.5, 0.004);
            let p = m.vertices.len() as u32;
            m.vertices.push([x, y, z(x, y) + dz]);
            // The grid's triangle on that edge, split at the point.
            let (a, b, c) = (id(i, 0), id(i + 1, 0), id(i + 1, 1));
            m.triangles.retain(|t| *t != [a, b, c]);
            m.triangles.extend([[a, b, p], [b, c, p], [c, a, p]]);
        }
        m
    }

    #[test]
    fn short_edges_and_slivers_go_and_the_surface_stays() {
        let m = terrain();
        assert!(quality(&m).0 < MIN_EDGE, "the test mesh has a short edge");
        let c = clean(&m);
        check_bounds(&m, &c).unwrap();
        assert!(c.removed >= 1 && c.cuts.is_empty(), "{c:?}");
        // Still an open surface with every triangle counter-clockwise from above.
        c.mesh.check(crate::base::mesh::Topology::Surface).unwrap();
    }

    #[test]
    fn a_vertex_whose_removal_would_move_the_surface_stays() {
        // The short edge's vertex is a 5 mm spike: taking it out would move the surface 5 mm.
        let mut m = terrain();
        m.vertices[id(2, 2) as usize][2] += 0.005;
        let c = clean(&m);
        assert!(vertex_shift(&m, &c.mesh).vertical <= MAX_SHIFT && c.max_shift <= MAX_SHIFT, "{c:?}");
        assert!(c.mesh.vertices.iter().any(|v| (v[0] - 2.999).abs() < 1e-12), "the spike is kept");
    }

    #[test]
    fn outline_slivers_on_the_plane_go_with_their_apex() {
        // On the plane, taking the apex out moves nothing and leaves the grid's own triangles.
        let m = hull_slivers(0.0);
        assert!(quality(&m).1 < 0.5);
        let c = clean(&m);
        check_bounds(&m, &c).unwrap();
        assert_eq!((c.removed, c.cuts.len(), c.mesh.triangles.len()), (N - 1, 0, grid().triangles.len()), "{c:?}");
    }

    #[test]
    fn outline_slivers_off_the_plane_are_cut_within_their_bound() {
        // 2 mm off the plane, the apexes must stay: the caps are cut off the outline instead, each 4 mm
        // wide on its 1 m edge (the bound: sin 1° of it, 17 mm), the apexes now on the outline.
        let m = hull_slivers(0.002);
        let c = clean(&m);
        check_bounds(&m, &c).unwrap();
        assert_eq!((c.removed, c.cuts.len()), (0, N - 1), "{c:?}");
        for k in &c.cuts {
            assert!((k.width - 0.004).abs() < 1e-9 && (k.length - 1.0).abs() < 1e-9, "{k:?}");
        }
        assert!((c.removed_area - (N - 1) as f64 * 0.002).abs() < 1e-9, "{}", c.removed_area);
        assert_eq!(vertex_shift(&m, &c.mesh).uncovered, 0, "every fitted vertex still on the surface");
    }

    #[test]
    fn a_wall_goes_and_uncovers_nothing() {
        // A vertical triangle on the outline, its apex 1e-9 m off the edge in plan and 50 mm up: no plan
        // area, so it goes whatever its height.
        let mut m = grid();
        let (a, b) = (id(3, N - 1), id(2, N - 1));
        let top = m.vertices.len() as u32;
        m.vertices.push([2.5, (N - 1) as f64 + 1e-9, z(2.5, 5.0) + 0.05]);
        m.triangles.push([b, a, top]);
        let c = clean(&m);
        check_bounds(&m, &c).unwrap();
        assert_eq!(
            (c.walls, c.mesh.triangles.len(), c.removed_area.abs() < 1e-9),
            (1, grid().triangles.len(), true),
            "{c:?}"
        );
        assert_eq!(vertex_shift(&m, &c.mesh).uncovered, 1, "the wall's top is not on the surface");
    }

    #[test]
    fn a_sliver_across_a_long_edge_is_flipped() {
        // Two triangles on a plane sharing a 2 m edge, one a cap 1 cm high: the other diagonal makes two
        // right-angled ones, and moves nothing.
        let p = |x: f64, y: f64| [x, y, z(x, y)];
        let m = Mesh {
            vertices: vec![p(-1.0, 0.0), p(1.0, 0.0), p(0.0, 0.01), p(0.0, -1.0)],
            triangles: vec![[0, 1, 2], [1, 0, 3]],
        };
        let c = clean(&m);
        check_bounds(&m, &c).unwrap();
        assert_eq!((c.flipped, c.removed, c.cuts.len()), (1, 0, 0), "{c:?}");
        assert!(quality(&c.mesh).1 > 40.0);
    }

    #[test]
    fn a_clean_mesh_is_unchanged() {
        let m = grid();
        let c = clean(&m);
        assert_eq!(c.mesh, m);
        assert_eq!((c.walls, c.removed, c.flipped, c.left_out, c.cuts.len()), (0, 0, 0, 0, 0));
    }
}
