//! Lofting: consecutive sections (rings of corresponding vertices) into one closed triangle mesh with caps.
//!
//! Vertex `j` of ring `i` is joined to vertex `j` of ring `i + 1`; each side quad is split along the
//! diagonal that gives the larger smallest angle, caps are triangulated by ear clipping (the girder section
//! is not convex: IP2 and IP8 are reflex) or as a fan around the centroid (circles, where ear clipping would
//! give needle triangles). The winding is made consistent by construction and outward by the sign of the
//! volume, so no later step has to guess.

use super::mesh::{self, Mesh, cross, dot, min_angle_deg, newell_normal, norm, scale, sub};

/// How the two end faces are triangulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cap {
    /// Ear clipping of the polygon (any simple polygon).
    EarClip,
    /// A fan around an added centroid vertex (convex rings with many vertices).
    Fan,
}

/// A closed, outward mesh through `rings` (at least two, all with the same vertex count ≥ 3).
pub fn loft(rings: &[Vec<[f64; 3]>], cap: Cap) -> Result<Mesh, String> {
    let n = rings.first().map_or(0, |r| r.len());
    if rings.len() < 2 || n < 3 {
        return Err(format!("a loft needs at least 2 rings of 3 vertices (have {} rings of {n})", rings.len()));
    }
    if let Some(i) = rings.iter().position(|r| r.len() != n) {
        return Err(format!("ring {i} has {} vertices, ring 0 has {n}", rings[i].len()));
    }
    let mut m = Mesh { vertices: rings.iter().flatten().copied().collect(), triangles: Vec::new() };
    let id = |i: usize, j: usize| (i * n + j % n) as u32;
    for i in 0..rings.len() - 1 {
        for j in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            m.triangles.extend(split_quad(&m.vertices, a, b, c, d));
        }
    }
    let last = rings.len() - 1;
    let start = cap_triangles(&mut m.vertices, &rings[0], 0, cap)?;
    let end = cap_triangles(&mut m.vertices, &rings[last], (last * n) as u32, cap)?;
    m.triangles.extend(start);
    m.triangles.extend(end.into_iter().map(|t| [t[0], t[2], t[1]]));
    if m.volume() < 0.0 {
        m.flip();
    }
    Ok(m)
}

/// Quad `a b c d` (a, d on one ring, b, c on the next) as two triangles keeping the quad's winding.
fn split_quad(v: &[[f64; 3]], a: u32, b: u32, c: u32, d: u32) -> [[u32; 3]; 2] {
    let p = |i: u32| v[i as usize];
    let worst =
        |t: [[u32; 3]; 2]| t.iter().map(|t| min_angle_deg(p(t[0]), p(t[1]), p(t[2]))).fold(f64::INFINITY, f64::min);
    let ac = [[a, b, c], [a, c, d]];
    let bd = [[a, b, d], [d, b, c]];
    if worst(bd) > worst(ac) { bd } else { ac }
}

/// Triangles of a cap with the winding of the ring (vertex indices offset by `base`).
fn cap_triangles(
    vertices: &mut Vec<[f64; 3]>,
    ring: &[[f64; 3]],
    base: u32,
    cap: Cap,
) -> Result<Vec<[u32; 3]>, String> {
    match cap {
        Cap::EarClip => Ok(ear_clip(ring)?.into_iter().map(|t| t.map(|i| base + i as u32)).collect()),
        Cap::Fan => {
            let c = scale(ring.iter().fold([0.0; 3], |s, p| mesh::add(s, *p)), 1.0 / ring.len() as f64);
            let centre = vertices.len() as u32;
            vertices.push(c);
            let n = ring.len() as u32;
            Ok((0..n).map(|j| [centre, base + j, base + (j + 1) % n]).collect())
        }
    }
}

/// Ear clipping of a simple polygon in its own plane, always cutting the ear with the largest smallest angle
/// (keeps slivers out of the cap). Triangles follow the ring's winding.
pub fn ear_clip(ring: &[[f64; 3]]) -> Result<Vec<[usize; 3]>, String> {
    let pts = project(ring)?;
    let mut idx: Vec<usize> = (0..ring.len()).collect();
    let mut out = Vec::with_capacity(ring.len() - 2);
    while idx.len() > 3 {
        let m = idx.len();
        let best = (0..m)
            .filter(|&k| is_ear(&pts, &idx, k))
            .map(|k| {
                let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
                (k, min_angle_deg(ring[a], ring[b], ring[c]))
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let Some((k, _)) = best else {
            return Err("section polygon intersects itself (no ear to cut)".into());
        };
        out.push([idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]]);
        idx.remove(k);
    }
    out.push([idx[0], idx[1], idx[2]]);
    improve_by_flips(&pts, &mut out);
    Ok(out)
}

/// Lawson flips: an inner diagonal is flipped where its quad is convex and the flip raises the smaller
/// smallest angle of the two triangles. Ear clipping alone can hang a cluster of short edges (fillet arcs,
/// the cantilever edge face) on a far vertex as needles; the flips turn it into the max-min-angle
/// (constrained Delaunay) triangulation of the polygon.
fn improve_by_flips(pts: &[[f64; 2]], tris: &mut [[usize; 3]]) {
    let angle = |t: [usize; 3]| {
        let p = t.map(|i| [pts[i][0], pts[i][1], 0.0]);
        min_angle_deg(p[0], p[1], p[2])
    };
    for _ in 0..4 * tris.len() {
        let mut flipped = false;
        for i in 0..tris.len() {
            for e in 0..3 {
                let (a, b, c) = (tris[i][e], tris[i][(e + 1) % 3], tris[i][(e + 2) % 3]);
                let Some((j, d)) = tris
                    .iter()
                    .enumerate()
                    .find_map(|(j, t)| (0..3).find(|&f| t[f] == b && t[(f + 1) % 3] == a).map(|f| (j, t[(f + 2) % 3])))
                else {
                    continue;
                };
                // Quad a d b c (counter-clockwise); the new diagonal c–d must lie inside it.
                let convex = cross2(pts[c], pts[a], pts[d]) > 0.0 && cross2(pts[d], pts[b], pts[c]) > 0.0;
                let (new1, new2) = ([c, a, d], [d, b, c]);
                if convex && angle(new1).min(angle(new2)) > angle(tris[i]).min(angle(tris[j])) + 1e-9 {
                    tris[i] = new1;
                    tris[j] = new2;
                    flipped = true;
                }
            }
        }
        if !flipped {
            break;
        }
    }
}

/// The ring in 2D coordinates of its plane, counter-clockwise.
fn project(ring: &[[f64; 3]]) -> Result<Vec<[f64; 2]>, String> {
    let n = newell_normal(ring);
    let len = norm(n);
    if !(len > 0.0) {
        return Err("section polygon has no area".into());
    }
    let n = scale(n, 1.0 / len);
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let e1 = cross(helper, n);
    let e1 = scale(e1, 1.0 / norm(e1));
    let e2 = cross(n, e1);
    Ok(ring.iter().map(|p| [dot(*p, e1), dot(*p, e2)]).collect())
}

/// Whether a ring is a simple polygon in its plane ([`super::robust::is_simple_polygon`]).
pub fn is_simple(ring: &[[f64; 3]]) -> bool {
    project(ring).is_ok_and(|p| super::robust::is_simple_polygon(&p))
}

fn cross2(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn is_ear(pts: &[[f64; 2]], idx: &[usize], k: usize) -> bool {
    let m = idx.len();
    let (a, b, c) = (pts[idx[(k + m - 1) % m]], pts[idx[k]], pts[idx[(k + 1) % m]]);
    if cross2(a, b, c) <= 0.0 {
        return false;
    }
    idx.iter().enumerate().filter(|&(q, _)| q != k && q != (k + m - 1) % m && q != (k + 1) % m).all(|(_, &i)| {
        let p = pts[i];
        !(cross2(a, b, p) >= 0.0 && cross2(b, c, p) >= 0.0 && cross2(c, a, p) >= 0.0)
    })
}

/// Replaces corner `j` by a circular arc of `pieces[j]` pieces (0: keep the sharp corner) with radius
/// `radii[j]`, tangent to both edges (fillets of the fitted radii, as extra polygon vertices). The tangent
/// length is capped at 45 % of the shorter adjacent edge so neighbouring fillets never overlap.
pub fn fillet_ring(ring: &[[f64; 3]], radii: &[f64], pieces: &[usize]) -> Vec<[f64; 3]> {
    let n = ring.len();
    let mut out = Vec::with_capacity(n + pieces.iter().sum::<usize>());
    for j in 0..n {
        if pieces[j] == 0 {
            out.push(ring[j]);
            continue;
        }
        let (p, a, b) = (ring[j], ring[(j + n - 1) % n], ring[(j + 1) % n]);
        let (la, lb) = (norm(sub(a, p)), norm(sub(b, p)));
        let (u, v) = (scale(sub(a, p), 1.0 / la), scale(sub(b, p), 1.0 / lb));
        let half = dot(u, v).clamp(-1.0, 1.0).acos() / 2.0;
        let d = (radii[j] / half.tan()).min(0.45 * la.min(lb));
        let r = d * half.tan();
        let w = mesh::add(u, v);
        let centre = mesh::add(p, scale(w, r / half.sin() / norm(w)));
        let (t1, t2) = (sub(mesh::add(p, scale(u, d)), centre), sub(mesh::add(p, scale(v, d)), centre));
        let omega = std::f64::consts::PI - 2.0 * half;
        for k in 0..=pieces[j] {
            let t = k as f64 / pieces[j] as f64;
            let q = mesh::add(scale(t1, ((1.0 - t) * omega).sin()), scale(t2, (t * omega).sin()));
            out.push(mesh::add(centre, scale(q, 1.0 / omega.sin())));
        }
    }
    out
}

/// The turn of the polygon boundary at corner `j` (π minus the interior angle), radians.
pub fn corner_turn(ring: &[[f64; 3]], j: usize) -> f64 {
    let n = ring.len();
    let (p, a, b) = (ring[j], ring[(j + n - 1) % n], ring[(j + 1) % n]);
    let (u, v) = (sub(a, p), sub(b, p));
    std::f64::consts::PI - norm(cross(u, v)).atan2(dot(u, v))
}

/// Whether a corner can carry a fillet: a positive radius and a real corner (not nearly straight, where the
/// arc would collapse into duplicate points).
pub fn can_fillet(ring: &[[f64; 3]], j: usize, radius: f64) -> bool {
    let n = ring.len();
    let (p, a, b) = (ring[j], ring[(j + n - 1) % n], ring[(j + 1) % n]);
    let (u, v) = (sub(a, p), sub(b, p));
    let angle = norm(cross(u, v)).atan2(dot(u, v)).to_degrees();
    radius > 1e-4 && angle < 170.0 && angle > 10.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::mesh::{Topology, polygon_area};

    fn square(z: f64, a: f64) -> Vec<[f64; 3]> {
        vec![[0.0, 0.0, z], [a, 0.0, z], [a, a, z], [0.0, a, z]]
    }

    #[test]
    fn box_loft_is_exact_and_clean() {
        let m = loft(&[square(0.0, 2.0), square(1.5, 2.0), square(4.0, 2.0)], Cap::EarClip).unwrap();
        assert_eq!(m.check(Topology::Solid), Ok(()));
        assert!((m.volume() - 16.0).abs() < 1e-12);
        assert!((m.area() - (2.0 * 4.0 + 4.0 * 8.0)).abs() < 1e-12);
        // Reversed ring order gives the same outward solid.
        let r = loft(&[square(4.0, 2.0), square(0.0, 2.0)], Cap::EarClip).unwrap();
        assert!((r.volume() - 16.0).abs() < 1e-12);
    }

    #[test]
    fn ear_clipping_handles_reflex_vertices() {
        // An L shape: one reflex corner, area 3.
        let l =
            vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 2.0, 0.0]];
        let tris = ear_clip(&l).unwrap();
        let area: f64 = tris.iter().map(|t| polygon_area(&[l[t[0]], l[t[1]], l[t[2]]])).sum();
        assert_eq!(tris.len(), 4);
        assert!((area - 3.0).abs() < 1e-12);
        let bow = vec![[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(ear_clip(&bow).is_err());
    }

    #[test]
    fn right_angle_fillets_remove_the_corner_area() {
        let (a, r, seg) = (2.0, 0.3, 8);
        let ring = square(0.0, a);
        let f = fillet_ring(&ring, &[r; 4], &[seg; 4]);
        assert_eq!(f.len(), 4 * (seg + 1));
        // Exact area of the inscribed arc polygon: square minus 4 corner squares plus 4 fans of isoceles triangles.
        let step = std::f64::consts::FRAC_PI_2 / seg as f64;
        let fan = seg as f64 * 0.5 * r * r * step.sin();
        let expect = a * a - 4.0 * r * r + 4.0 * fan;
        assert!((polygon_area(&f) - expect).abs() < 1e-12, "{} vs {expect}", polygon_area(&f));
        for (k, &v) in f.iter().enumerate().take(seg + 1) {
            let d = norm(sub(v, [r, r, 0.0]));
            assert!((d - r).abs() < 1e-12, "arc point {k} at {d} from the centre");
        }
    }

    #[test]
    fn mismatched_rings_are_refused() {
        let e = loft(&[square(0.0, 1.0), square(1.0, 1.0)[..3].to_vec()], Cap::EarClip).unwrap_err();
        assert_eq!(e, "ring 1 has 3 vertices, ring 0 has 4");
    }
}
