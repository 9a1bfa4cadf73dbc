//! A bounding-volume hierarchy over triangles for first-return ray casting.
//!
//! Built once per scene (median split on the longest centroid axis: simple, and within a small factor of
//! SAH for the evenly tessellated solids of a bridge scene), then queried from many threads at once.

use super::mesh::V3;

/// One triangle prepared for Möller–Trumbore: a corner and two edges, plus the caller's id.
#[derive(Debug, Clone, Copy)]
struct Tri {
    v0: V3,
    e1: V3,
    e2: V3,
    id: u32,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: V3,
    max: V3,
    /// Leaf: first triangle; inner node: index of the left child (the right one follows the left subtree).
    first: u32,
    /// Leaf: number of triangles; inner node: 0.
    count: u32,
    /// Inner node: index of the right child.
    right: u32,
}

/// The nearest intersection along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray direction.
    pub t: f64,
    /// The id given with the triangle at build time.
    pub id: u32,
}

pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the hierarchy over `(corners, id)` triangles.
    pub fn build(triangles: Vec<([V3; 3], u32)>) -> Bvh {
        let mut tris: Vec<Tri> =
            triangles.iter().map(|&([a, b, c], id)| Tri { v0: a, e1: b - a, e2: c - a, id }).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF_SIZE + 1);
        if !tris.is_empty() {
            let n = tris.len();
            build_node(&mut nodes, &mut tris, 0, n);
        }
        Bvh { nodes, tris }
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// The first triangle hit by the ray `origin + t·dir` with `0 < t < t_max`.
    pub fn first_hit(&self, origin: V3, dir: V3, t_max: f64) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = V3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
        let mut best: Option<Hit> = None;
        let mut limit = t_max;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if slab(node, origin, inv) >= limit {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    if let Some(t) = intersect(tri, origin, dir, limit) {
                        limit = t;
                        best = Some(Hit { t, id: tri.id });
                    }
                }
            } else {
                // Push the farther child first so the nearer one is searched first and tightens `limit`.
                let (l, r) = (node.first, node.right);
                let (dl, dr) = (slab(&self.nodes[l as usize], origin, inv), slab(&self.nodes[r as usize], origin, inv));
                let (near, far, dfar) = if dl <= dr { (l, r, dr) } else { (r, l, dl) };
                if dfar < limit && top < stack.len() {
                    stack[top] = far;
                    top += 1;
                }
                if top < stack.len() {
                    stack[top] = near;
                    top += 1;
                }
            }
        }
        best
    }
}

fn build_node(nodes: &mut Vec<Node>, tris: &mut [Tri], offset: usize, len: usize) -> u32 {
    let slice = &mut tris[offset..offset + len];
    let (mut min, mut max) = (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY));
    let (mut cmin, mut cmax) = (min, max);
    for t in slice.iter() {
        for v in [t.v0, t.v0 + t.e1, t.v0 + t.e2] {
            min = min.inf(&v);
            max = max.sup(&v);
        }
        let c = centroid(t);
        cmin = cmin.inf(&c);
        cmax = cmax.sup(&c);
    }
    let index = nodes.len() as u32;
    nodes.push(Node { min, max, first: offset as u32, count: len as u32, right: 0 });
    let extent = cmax - cmin;
    let axis = extent.iamax();
    if len <= LEAF_SIZE || extent[axis] <= 0.0 {
        return index;
    }
    let mid = len / 2;
    slice.select_nth_unstable_by(mid, |a, b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
    let left = build_node(nodes, tris, offset, mid);
    let right = build_node(nodes, tris, offset + mid, len - mid);
    nodes[index as usize] = Node { min, max, first: left, count: 0, right };
    index
}

fn centroid(t: &Tri) -> V3 {
    t.v0 + (t.e1 + t.e2) / 3.0
}

/// Entry distance of the ray into the node's box, or +∞ when it misses.
#[inline]
fn slab(node: &Node, o: V3, inv: V3) -> f64 {
    // Written out per axis: the innermost loop of the scanner, and unoptimised test builds do not
    // unroll a `for` over 0..3. NaN (0·∞ for a ray in a box face plane) is ignored by min/max.
    let (ax, bx) = ((node.min.x - o.x) * inv.x, (node.max.x - o.x) * inv.x);
    let (ay, by) = ((node.min.y - o.y) * inv.y, (node.max.y - o.y) * inv.y);
    let (az, bz) = ((node.min.z - o.z) * inv.z, (node.max.z - o.z) * inv.z);
    let t0 = ax.min(bx).max(ay.min(by)).max(az.min(bz)).max(0.0);
    let t1 = ax.max(bx).min(ay.max(by)).min(az.max(bz));
    if t0 <= t1 { t0 } else { f64::INFINITY }
}

/// Möller–Trumbore, both faces (the scanner sees whichever side faces it).
#[inline]
fn intersect(tri: &Tri, o: V3, d: V3, limit: f64) -> Option<f64> {
    let p = d.cross(&tri.e2);
    let det = tri.e1.dot(&p);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri.v0;
    let u = s.dot(&p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&tri.e1);
    let v = d.dot(&q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = tri.e2.dot(&q) * inv;
    (t > 1e-9 && t < limit).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::rng::Rng;
    use crate::synth::mesh::Mesh;

    fn tris(m: &Mesh) -> Vec<([V3; 3], u32)> {
        m.triangles.iter().enumerate().map(|(i, t)| (t.map(|k| m.vertices[k as usize]), i as u32)).collect()
    }

    #[test]
    fn bvh_agrees_with_brute_force() {
        let mut m = Mesh::default();
        let mut r = Rng::new(3);
        for _ in 0..60 {
            let c = V3::new(r.range(-20.0, 20.0), r.range(-20.0, 20.0), r.range(-5.0, 5.0));
            m.append(&Mesh::cuboid(c, c + V3::new(r.range(0.2, 3.0), r.range(0.2, 3.0), r.range(0.2, 3.0))));
        }
        let all = tris(&m);
        let bvh = Bvh::build(all.clone());
        let prepared: Vec<Tri> = all.iter().map(|&([a, b, c], id)| Tri { v0: a, e1: b - a, e2: c - a, id }).collect();
        let mut hits = 0;
        for _ in 0..2000 {
            let o = V3::new(r.range(-30.0, 30.0), r.range(-30.0, 30.0), r.range(-10.0, 10.0));
            // Aim near a random box so that most rays test real hits, the rest near misses.
            let target = m.vertices[(r.next_u64() % m.vertices.len() as u64) as usize] + V3::from(r.unit_vector());
            let d = (target - o).normalize();
            let brute = prepared.iter().filter_map(|t| intersect(t, o, d, 1e9)).fold(f64::INFINITY, f64::min);
            match bvh.first_hit(o, d, 1e9) {
                Some(h) => {
                    hits += 1;
                    assert!((h.t - brute).abs() < 1e-9, "{} vs {brute}", h.t);
                }
                None => assert!(brute.is_infinite()),
            }
        }
        assert!(hits > 1000, "only {hits} hits: the test would prove little");
    }

    #[test]
    fn axis_parallel_rays_hit_boxes() {
        let m = Mesh::cuboid(V3::new(0.0, 0.0, 0.0), V3::new(1.0, 1.0, 1.0));
        let bvh = Bvh::build(tris(&m));
        let h = bvh.first_hit(V3::new(0.5, 0.5, 10.0), V3::new(0.0, 0.0, -1.0), 100.0).unwrap();
        assert!((h.t - 9.0).abs() < 1e-12);
        assert!(bvh.first_hit(V3::new(0.5, 0.5, 10.0), V3::new(0.0, 0.0, -1.0), 8.0).is_none());
    }
}
