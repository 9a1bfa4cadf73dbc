//! Exact signed distance from points to triangle meshes.
//!
//! A bounding-volume hierarchy over the triangles of every element, in f64 model-local coordinates (near
//! the origin, so a 10 µm scan quantum is resolved ~10⁹ times over), answers "nearest triangle within a
//! cut-off" exactly: each candidate triangle is measured with the closed-form closest point (Ericson,
//! *Real-Time Collision Detection* §5.1.5), and a subtree is skipped only when its box is provably farther
//! than the best triangle found so far. No float32, no sampling, no approximation.
//!
//! The sign comes from the angle-weighted pseudo-normal of the closest *feature* (Bærentzen & Aanæs 2005):
//! the face normal when the closest point is inside a face, the sum of the two face normals on an edge,
//! the angle-weighted sum of the incident face normals at a vertex. With these, `dot(p − closest, n)` has
//! the right sign for every point near a closed, consistently oriented mesh, including points beyond
//! edges and corners, where a plain face normal gets it wrong. For an open surface (terrain) the same rule
//! gives "above" as positive; a boundary edge keeps its single face normal.

use crate::base::mesh::add_scaled;
pub use crate::base::mesh::{Feature, closest_on_triangle};
use std::collections::HashMap;

type V = [f64; 3];

#[inline]
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalized(a: V) -> V {
    let n = dot(a, a).sqrt();
    if n > 0.0 { [a[0] / n, a[1] / n, a[2] / n] } else { a }
}

/// A mesh to index: vertices and counter-clockwise (outward / upward) triangles, local coordinates.
pub struct MeshRef<'a> {
    pub vertices: &'a [[f64; 3]],
    pub triangles: &'a [[u32; 3]],
}

/// A triangle in the index, corners copied so a query touches one cache line run.
#[derive(Debug, Clone, Copy)]
struct Tri {
    v: [V; 3],
    /// Unit normal (zero for a degenerate triangle), for the plane-distance lower bound.
    n: V,
    /// Element (position of its mesh in the build list).
    element: u32,
    /// Triangle number within the element's mesh.
    id: u32,
}

/// Pseudo-normals of one triangle's features.
#[derive(Debug, Clone, Copy)]
struct Normals {
    face: V,
    edge: [V; 3],
    vertex: [V; 3],
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: V,
    max: V,
    /// Leaf: first triangle; inner node: the left child (the right child is the next node).
    first: u32,
    /// Triangles of a leaf; 0 for an inner node.
    count: u32,
}

/// The nearest surface point of a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Signed distance, m: positive outside / above the surface, negative inside / below.
    pub distance: f64,
    pub element: u32,
    /// Triangle number within the element's mesh.
    pub triangle: u32,
    /// The closest surface point (local coordinates).
    pub point: [f64; 3],
    pub feature: Feature,
}

/// Triangles per leaf: small leaves keep the exact tests few, and the box tests are cheap.
const LEAF: usize = 4;

/// Bound (m) up to which a point always joins its run's shared candidate list.
const RUN_FLOOR: f64 = 0.05;

/// The search structure over every element mesh.
pub struct Index {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    normals: Vec<Normals>,
}

impl Index {
    /// Indexes `meshes` (element `k` = `meshes[k]`). Triangle indices must be in range (checked meshes).
    pub fn build(meshes: &[MeshRef]) -> Index {
        let mut tris = Vec::new();
        let mut normals = Vec::new();
        for (e, m) in meshes.iter().enumerate() {
            let n = pseudo_normals(m);
            for (id, (t, nn)) in m.triangles.iter().zip(n).enumerate() {
                tris.push(Tri { v: t.map(|i| m.vertices[i as usize]), n: nn.face, element: e as u32, id: id as u32 });
                normals.push(nn);
            }
        }
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let centroids: Vec<V> =
            tris.iter().map(|t| [0, 1, 2].map(|k| (t.v[0][k] + t.v[1][k] + t.v[2][k]) / 3.0)).collect();
        let mut nodes = vec![Node { min: [0.0; 3], max: [0.0; 3], first: 0, count: 0 }];
        if !tris.is_empty() {
            split(&mut nodes, 0, &mut order, 0, &tris, &centroids);
        }
        let tris_sorted: Vec<Tri> = order.iter().map(|&i| tris[i as usize]).collect();
        let normals_sorted: Vec<Normals> = order.iter().map(|&i| normals[i as usize]).collect();
        Index { nodes, tris: tris_sorted, normals: normals_sorted }
    }

    pub fn triangles(&self) -> usize {
        self.tris.len()
    }

    /// The nearest triangle to `p` no farther than `max_distance`, exactly. `hint` (a slot returned by an
    /// earlier query, e.g. for the previous point of a scan line) only speeds the search up.
    pub fn nearest(&self, p: [f64; 3], max_distance: f64, hint: Option<u32>) -> Option<(Nearest, u32)> {
        if self.tris.is_empty() {
            return None;
        }
        let mut best_d2 = max_distance * max_distance;
        let mut best: Option<(u32, V, Feature)> = None;
        let mut consider = |slot: u32, best_d2: &mut f64| {
            let t = &self.tris[slot as usize];
            if lower_bound_d2(t, p) > *best_d2 {
                return;
            }
            let (q, f) = closest_on_triangle(p, t.v[0], t.v[1], t.v[2]);
            let d = sub(p, q);
            let d2 = dot(d, d);
            if d2 < *best_d2 || (best.is_none() && d2 <= *best_d2) {
                *best_d2 = d2;
                best = Some((slot, q, f));
            }
        };
        if let Some(h) = hint.filter(|&h| (h as usize) < self.tris.len()) {
            consider(h, &mut best_d2);
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if box_d2(node, p) > best_d2 {
                continue;
            }
            if node.count > 0 {
                for slot in node.first..node.first + node.count {
                    consider(slot, &mut best_d2);
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            let (dl, dr) = (box_d2(&self.nodes[l as usize], p), box_d2(&self.nodes[r as usize], p));
            // Nearer child on top of the stack, so it is searched first and tightens the bound.
            let (near, far, dn, df) = if dl <= dr { (l, r, dl, dr) } else { (r, l, dr, dl) };
            if df <= best_d2 {
                stack[top] = far;
                top += 1;
            }
            if dn <= best_d2 {
                stack[top] = near;
                top += 1;
            }
        }
        let (slot, q, feature) = best?;
        Some((self.signed(p, slot, q, feature), slot))
    }

    /// The result for `p` whose closest point `q` lies on `feature` of the triangle in `slot`.
    fn signed(&self, p: V, slot: u32, q: V, feature: Feature) -> Nearest {
        let t = &self.tris[slot as usize];
        let n = &self.normals[slot as usize];
        let normal = match feature {
            Feature::Face => n.face,
            Feature::Edge(k) => n.edge[k as usize],
            Feature::Vertex(k) => n.vertex[k as usize],
        };
        let d = sub(p, q);
        let unsigned = dot(d, d).sqrt();
        let distance = if dot(d, normal) < 0.0 { -unsigned } else { unsigned };
        Nearest { distance, element: t.element, triangle: t.id, point: q, feature }
    }

    /// [`Index::nearest`] for a run of nearby points (consecutive on a space-filling curve), with the
    /// same results, faster: the triangle found for the previous point bounds each point's distance,
    /// one tree walk collects every triangle within the largest such bound of the run's box, and each
    /// point then tests only those (most fail the cheap box / plane bound). Points whose bound is far
    /// above the run's median (outliers, clutter) take the ordinary search, so they do not widen the
    /// walk for all. `hint` carries the last triangle found into the next run; `scratch` is reused.
    pub fn nearest_run(
        &self,
        pts: &[V],
        max_distance: f64,
        hint: &mut Option<u32>,
        scratch: &mut Vec<u32>,
    ) -> Vec<Option<(Nearest, u32)>> {
        let mut out = vec![None; pts.len()];
        if self.tris.is_empty() || pts.is_empty() {
            return out;
        }
        let cut2 = max_distance * max_distance;
        if hint.is_none_or(|h| h as usize >= self.tris.len()) {
            *hint = self.nearest(pts[0], max_distance, None).map(|r| r.1);
        }
        let Some(h) = *hint else {
            for (o, &p) in out.iter_mut().zip(pts) {
                *o = self.nearest(p, max_distance, None);
            }
            return out;
        };
        let ht = &self.tris[h as usize];
        let seeds: Vec<(f64, V, Feature)> = pts
            .iter()
            .map(|&p| {
                let (q, f) = closest_on_triangle(p, ht.v[0], ht.v[1], ht.v[2]);
                (dot(sub(p, q), sub(p, q)), q, f)
            })
            .collect();
        let mut bounds: Vec<f64> = seeds.iter().map(|s| s.0.min(cut2)).collect();
        let k = bounds.len() / 2;
        let median = *bounds.select_nth_unstable_by(k, f64::total_cmp).1;
        // Within 3× the median bound, and never below 5 cm: a run's walk then stays small.
        let limit = (9.0 * median).max(RUN_FLOOR * RUN_FLOOR);
        let in_run = |i: usize| seeds[i].0.min(cut2) <= limit;
        let (mut lo, mut hi, mut u2) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0.0f64);
        for (i, p) in pts.iter().enumerate().filter(|&(i, _)| in_run(i)) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            u2 = u2.max(seeds[i].0.min(cut2));
        }
        self.collect(lo, hi, u2, scratch);
        for (i, &p) in pts.iter().enumerate() {
            if !in_run(i) {
                out[i] = self.nearest(p, max_distance, *hint);
            } else {
                let (s2, q, f) = seeds[i];
                let (mut best_d2, mut best) = if s2 <= cut2 { (s2, Some((h, q, f))) } else { (cut2, None) };
                for &slot in scratch.iter() {
                    let t = &self.tris[slot as usize];
                    if lower_bound_d2(t, p) > best_d2 {
                        continue;
                    }
                    let (q, f) = closest_on_triangle(p, t.v[0], t.v[1], t.v[2]);
                    let d2 = dot(sub(p, q), sub(p, q));
                    if d2 < best_d2 || (best.is_none() && d2 <= best_d2) {
                        best_d2 = d2;
                        best = Some((slot, q, f));
                    }
                }
                out[i] = best.map(|(slot, q, f)| (self.signed(p, slot, q, f), slot));
            }
            if let Some((_, slot)) = out[i] {
                *hint = Some(slot);
            }
        }
        out
    }

    /// Every triangle slot of the leaves within `sqrt(r2)` of the box `lo`–`hi`, into `out`.
    fn collect(&self, lo: V, hi: V, r2: f64, out: &mut Vec<u32>) {
        out.clear();
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let mut s = 0.0;
            for k in 0..3 {
                let d = (node.min[k] - hi[k]).max(lo[k] - node.max[k]).max(0.0);
                s += d * d;
            }
            if s > r2 {
                continue;
            }
            if node.count > 0 {
                out.extend(node.first..node.first + node.count);
            } else {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
            }
        }
    }
}

/// A cheap lower bound of the squared distance from `p` to a triangle: the larger of the distances to
/// its bounding box and to its plane. Most triangles of a leaf fail against the current best on this
/// alone, so the exact closest-point test runs for few.
#[inline]
fn lower_bound_d2(t: &Tri, p: V) -> f64 {
    let mut s = 0.0;
    for (k, &pk) in p.iter().enumerate() {
        let lo = t.v[0][k].min(t.v[1][k]).min(t.v[2][k]);
        let hi = t.v[0][k].max(t.v[1][k]).max(t.v[2][k]);
        let d = (lo - pk).max(pk - hi).max(0.0);
        s += d * d;
    }
    let h = dot(sub(p, t.v[0]), t.n);
    s.max(h * h)
}

/// Squared distance from `p` to a node's box (0 inside).
#[inline]
fn box_d2(n: &Node, p: V) -> f64 {
    let mut s = 0.0;
    for (k, &pk) in p.iter().enumerate() {
        let d = (n.min[k] - pk).max(pk - n.max[k]).max(0.0);
        s += d * d;
    }
    s
}

/// Builds node `at` over `order[..]` (triangle slots starting at `offset`): median split on the longest
/// axis of the centroids, which keeps the tree balanced (depth ≈ log₂(n/4), far below the 64-deep stack).
fn split(nodes: &mut Vec<Node>, at: usize, order: &mut [u32], offset: usize, tris: &[Tri], centroids: &[V]) {
    let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let (mut cmin, mut cmax) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &i in order.iter() {
        for v in &tris[i as usize].v {
            for k in 0..3 {
                min[k] = min[k].min(v[k]);
                max[k] = max[k].max(v[k]);
            }
        }
        let c = centroids[i as usize];
        for k in 0..3 {
            cmin[k] = cmin[k].min(c[k]);
            cmax[k] = cmax[k].max(c[k]);
        }
    }
    nodes[at].min = min;
    nodes[at].max = max;
    if order.len() <= LEAF {
        nodes[at].first = offset as u32;
        nodes[at].count = order.len() as u32;
        return;
    }
    let axis = (0..3).max_by(|&a, &b| (cmax[a] - cmin[a]).total_cmp(&(cmax[b] - cmin[b]))).unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis]));
    let left = nodes.len();
    nodes.push(Node { min, max, first: 0, count: 0 });
    nodes.push(Node { min, max, first: 0, count: 0 });
    nodes[at].first = left as u32;
    nodes[at].count = 0;
    let (lo, hi) = order.split_at_mut(mid);
    split(nodes, left, lo, offset, tris, centroids);
    split(nodes, left + 1, hi, offset + mid, tris, centroids);
}

/// Face, edge and angle-weighted vertex pseudo-normals of every triangle of a mesh.
fn pseudo_normals(m: &MeshRef) -> Vec<Normals> {
    let corner = |t: &[u32; 3], k: usize| m.vertices[t[k] as usize];
    let faces: Vec<V> = m
        .triangles
        .iter()
        .map(|t| normalized(cross(sub(corner(t, 1), corner(t, 0)), sub(corner(t, 2), corner(t, 0)))))
        .collect();
    let mut vertex = vec![[0.0; 3]; m.vertices.len()];
    let mut edge: HashMap<(u32, u32), V> = HashMap::with_capacity(m.triangles.len() * 3 / 2);
    for (t, n) in m.triangles.iter().zip(&faces) {
        for k in 0..3 {
            let (a, b, c) = (corner(t, k), corner(t, (k + 1) % 3), corner(t, (k + 2) % 3));
            let (u, w) = (normalized(sub(b, a)), normalized(sub(c, a)));
            let angle = dot(cross(u, w), cross(u, w)).sqrt().atan2(dot(u, w));
            vertex[t[k] as usize] = add_scaled(vertex[t[k] as usize], *n, angle);
            let key = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            let e = edge.entry(key).or_insert([0.0; 3]);
            *e = add_scaled(*e, *n, 1.0);
        }
    }
    m.triangles
        .iter()
        .zip(&faces)
        .map(|(t, &face)| Normals {
            face,
            edge: [0, 1, 2].map(|k| normalized(edge[&(t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))])),
            vertex: [0, 1, 2].map(|k| normalized(vertex[t[k] as usize])),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube [0,1]³ as 12 outward triangles.
    pub fn cube() -> (Vec<V>, Vec<[u32; 3]>) {
        let v: Vec<V> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let t = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        (v, t)
    }

    fn signed(p: V) -> f64 {
        let (v, t) = cube();
        let idx = Index::build(&[MeshRef { vertices: &v, triangles: &t }]);
        idx.nearest(p, 10.0, None).unwrap().0.distance
    }

    #[test]
    fn cube_faces_face_outward() {
        let (v, t) = cube();
        let vol: f64 = t.iter().map(|t| dot(v[t[0] as usize], cross(v[t[1] as usize], v[t[2] as usize])) / 6.0).sum();
        assert!((vol - 1.0).abs() < 1e-12);
    }

    #[test]
    fn distances_above_below_and_beside_faces() {
        assert!((signed([0.5, 0.5, 1.25]) - 0.25).abs() < 1e-12);
        assert!((signed([0.5, 0.5, 0.9]) + 0.1).abs() < 1e-12);
        assert!((signed([-0.3, 0.4, 0.6]) - 0.3).abs() < 1e-12);
        assert!((signed([0.5, 0.5, 0.5]) + 0.5).abs() < 1e-12, "centre of the closed box is 0.5 m inside");
        assert!((signed([0.2, 0.9, 0.5]) + 0.1).abs() < 1e-12, "inside, nearest to the y = 1 face");
    }

    #[test]
    fn edges_and_corners_get_the_right_sign() {
        // Beyond an edge: the closest point is on the edge, and the face normals alone would disagree.
        let d = signed([1.3, 0.5, 1.4]);
        assert!((d - 0.5).abs() < 1e-12, "{d}");
        let d = signed([1.0 + 1e-4, 0.5, 1.0 + 1e-4]);
        assert!((d - 2f64.sqrt() * 1e-4).abs() < 1e-12, "{d}");
        // Beyond a corner, where 3 faces (6 triangles of unequal corner angles) meet.
        let d = signed([1.2, 1.2, 1.2]);
        assert!((d - 3f64.sqrt() * 0.2).abs() < 1e-12, "{d}");
        let d = signed([-0.1, -0.2, -0.2]);
        assert!((d - 0.3).abs() < 1e-12, "{d}");
        // Just inside an edge and a corner.
        assert!((signed([0.99, 0.5, 0.98]) + 0.01).abs() < 1e-12);
        assert!((signed([0.995, 0.995, 0.99]) + 0.005).abs() < 1e-12);
    }

    #[test]
    fn cut_off_and_hint() {
        let (v, t) = cube();
        let idx = Index::build(&[MeshRef { vertices: &v, triangles: &t }]);
        assert!(idx.nearest([0.5, 0.5, 1.6], 0.5, None).is_none());
        assert!(idx.nearest([0.5, 0.5, 1.5], 0.5, None).is_some(), "exactly at the cut-off is compared");
        let (a, slot) = idx.nearest([0.5, 0.5, 1.2], 1.0, None).unwrap();
        // A hint to a far triangle must not change the answer.
        for h in 0..12 {
            let (b, _) = idx.nearest([0.5, 0.5, 1.2], 1.0, Some(h)).unwrap();
            assert_eq!(a.distance, b.distance);
        }
        assert_eq!(idx.nearest([0.5, 0.5, 1.2], 1.0, Some(slot)).unwrap().0.distance, a.distance);
    }

    /// Runs of nearby points (with outliers among them) get exactly what single queries get.
    #[test]
    fn runs_match_single_queries() {
        let (v, t) = cube();
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for k in 0..20 {
            let off = [(k % 5) as f64 * 1.2, (k / 5) as f64 * 1.1, 0.0];
            let base = verts.len() as u32;
            verts.extend(v.iter().map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]]));
            tris.extend(t.iter().map(|t| t.map(|i| i + base)));
        }
        let idx = Index::build(&[MeshRef { vertices: &verts, triangles: &tris }]);
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut hint, mut scratch) = (None, Vec::new());
        for run in 0..200 {
            let c = [rnd() * 6.0 - 0.5, rnd() * 4.5 - 0.5, rnd() * 1.4 - 0.2];
            let spread = if run % 3 == 0 { 0.5 } else { 0.02 };
            let pts: Vec<V> = (0..16)
                .map(|k| {
                    let far = if k == 5 { 0.3 } else { 0.0 };
                    [c[0] + spread * (rnd() - 0.5), c[1] + spread * (rnd() - 0.5), c[2] + spread * (rnd() - 0.5) + far]
                })
                .collect();
            let got = idx.nearest_run(&pts, 0.4, &mut hint, &mut scratch);
            for (p, g) in pts.iter().zip(got) {
                let want = idx.nearest(*p, 0.4, None).map(|r| r.0.distance);
                assert_eq!(g.map(|r| r.0.distance), want, "{p:?}");
            }
        }
    }

    /// Brute force over every triangle agrees with the tree on random points around many boxes.
    #[test]
    fn tree_matches_brute_force() {
        let (v, t) = cube();
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for k in 0..40 {
            let off = [(k % 7) as f64 * 1.5, (k / 7) as f64 * 1.3, (k % 3) as f64 * 0.7];
            let base = verts.len() as u32;
            verts.extend(v.iter().map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]]));
            tris.extend(t.iter().map(|t| t.map(|i| i + base)));
        }
        let idx = Index::build(&[MeshRef { vertices: &verts, triangles: &tris }]);
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let p = [rnd() * 11.0 - 1.0, rnd() * 9.0 - 1.0, rnd() * 3.0 - 1.0];
            let brute = tris
                .iter()
                .map(|t| {
                    let (q, _) =
                        closest_on_triangle(p, verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]);
                    dot(sub(p, q), sub(p, q)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            let got = idx.nearest(p, 100.0, None).unwrap().0.distance;
            assert!((got.abs() - brute).abs() < 1e-12, "{p:?}: {got} vs {brute}");
        }
    }
}
