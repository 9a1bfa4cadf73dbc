//! Triangle meshes of the synthetic scene: the closed solids the scanner sees, the truth surfaces, and a
//! small binary PLY mesh writer for them.
//!
//! Solids are built as lofts through rings (one closed polygon per station along an axis), which is how
//! the reference workflow itself models bridge elements, so the truth has the same shape family as the
//! models fitted from the scan.

use crate::base::atomic;
use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::io::Write;
use std::path::Path;

pub type V3 = Vector3<f64>;

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<V3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Adds `other`'s triangles to this mesh.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// A closed solid through `rings` (each a simple planar polygon, all with the same vertex count,
    /// vertex `i` of one ring joined to vertex `i` of the next), both ends capped, faces outward.
    pub fn loft(rings: &[Vec<V3>]) -> Mesh {
        let n = rings.first().map_or(0, Vec::len);
        debug_assert!(rings.iter().all(|r| r.len() == n), "loft rings differ in length");
        let mut m = Mesh { vertices: rings.concat(), triangles: Vec::new() };
        let at = |ring: usize, i: usize| (ring * n + i % n) as u32;
        for r in 1..rings.len() {
            for i in 0..n {
                let (a0, a1, b0, b1) = (at(r - 1, i), at(r - 1, i + 1), at(r, i), at(r, i + 1));
                m.triangles.push([a0, a1, b1]);
                m.triangles.push([a0, b1, b0]);
            }
        }
        if rings.len() > 1 {
            let last = rings.len() - 1;
            for [a, b, c] in triangulate_polygon(&rings[0]) {
                m.triangles.push([at(0, c), at(0, b), at(0, a)]);
            }
            for [a, b, c] in triangulate_polygon(&rings[last]) {
                m.triangles.push([at(last, a), at(last, b), at(last, c)]);
            }
        }
        m.orient_outward();
        m
    }

    /// An axis-aligned box.
    pub fn cuboid(min: V3, max: V3) -> Mesh {
        let ring = |z: f64| {
            vec![V3::new(min.x, min.y, z), V3::new(max.x, min.y, z), V3::new(max.x, max.y, z), V3::new(min.x, max.y, z)]
        };
        Mesh::loft(&[ring(min.z), ring(max.z)])
    }

    /// A vertical cylinder approximated by `segments` sides.
    pub fn cylinder(centre: [f64; 2], radius: f64, z0: f64, z1: f64, segments: usize) -> Mesh {
        let ring = |z: f64| circle(centre, radius, z, segments);
        Mesh::loft(&[ring(z0), ring(z1)])
    }

    /// Signed volume (divergence theorem); positive when a closed mesh faces outward.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Flips every triangle of a closed mesh whose faces point inward.
    pub fn orient_outward(&mut self) {
        if self.signed_volume() < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
    }

    /// Every vertex moved by `f`.
    pub fn map(&self, f: impl Fn(&V3) -> V3) -> Mesh {
        Mesh { vertices: self.vertices.iter().map(f).collect(), triangles: self.triangles.clone() }
    }

    /// Area-weighted total surface area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                (b - a).cross(&(c - a)).norm() / 2.0
            })
            .sum()
    }
}

/// `segments` points on a horizontal circle, counter-clockwise seen from above.
pub fn circle(centre: [f64; 2], radius: f64, z: f64, segments: usize) -> Vec<V3> {
    (0..segments)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            V3::new(centre[0] + radius * a.cos(), centre[1] + radius * a.sin(), z)
        })
        .collect()
}

/// Triangles (as vertex indices) covering a simple planar polygon, by ear clipping; the polygon may be
/// non-convex (a box-girder section is), which a fan from the centroid would get wrong.
pub fn triangulate_polygon(poly: &[V3]) -> Vec<[usize; 3]> {
    // Newell normal → 2D projection dropping the dominant axis; orientation taken from the signed area.
    let n = poly.len();
    let mut normal = V3::zeros();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        normal += V3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    let (u, v) = match normal.iamax() {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let p: Vec<[f64; 2]> = poly.iter().map(|q| [q[u], q[v]]).collect();
    let sign = if normal[3 - u - v] >= 0.0 { 1.0 } else { -1.0 };
    let cross =
        |a: [f64; 2], b: [f64; 2], c: [f64; 2]| sign * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    while idx.len() > 3 {
        let m = idx.len();
        let ear = (0..m).find(|&k| {
            let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            cross(p[a], p[b], p[c]) > 0.0
                && idx.iter().all(|&o| {
                    o == a
                        || o == b
                        || o == c
                        || !(cross(p[a], p[b], p[o]) >= 0.0
                            && cross(p[b], p[c], p[o]) >= 0.0
                            && cross(p[c], p[a], p[o]) >= 0.0)
                })
        });
        // A degenerate remainder (collinear points) has no strict ear: clip the first corner anyway.
        let k = ear.unwrap_or(0);
        out.push([idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]]);
        idx.remove(k);
    }
    if idx.len() == 3 {
        out.push([idx[0], idx[1], idx[2]]);
    }
    out
}

/// Writes a mesh as binary little-endian PLY: `double x y z` per vertex (world coordinates from
/// `to_world`, so projected coordinates keep full precision) and a `uchar`/`int` index list per face.
pub fn write_ply(path: &Path, mesh: &Mesh, comment: &str, to_world: impl Fn(&V3) -> [f64; 3]) -> Result<()> {
    atomic::write_with(path, |w| {
        let io = |e| Error::io(path, "write", e);
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment {}\nelement vertex {}\nproperty double x\nproperty double y\n\
             property double z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            comment.replace('\n', " "),
            mesh.vertices.len(),
            mesh.triangles.len()
        )
        .map_err(io)?;
        for v in &mesh.vertices {
            for c in to_world(v) {
                w.write_all(&c.to_le_bytes()).map_err(io)?;
            }
        }
        for t in &mesh.triangles {
            w.write_all(&[3u8]).map_err(io)?;
            for i in t {
                w.write_all(&(*i as i32).to_le_bytes()).map_err(io)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_and_cylinder_volumes_are_exact_and_outward() {
        let b = Mesh::cuboid(V3::new(1.0, 2.0, 3.0), V3::new(3.0, 5.0, 7.0));
        assert!((b.signed_volume() - 24.0).abs() < 1e-12);
        assert_eq!(b.triangles.len(), 12);
        let c = Mesh::cylinder([10.0, -4.0], 2.0, 0.0, 3.0, 64);
        // A regular 64-gon prism: (n/2)·r²·sin(2π/n)·h.
        let want = 32.0 * 4.0 * (std::f64::consts::TAU / 64.0).sin() * 3.0;
        assert!((c.signed_volume() - want).abs() < 1e-9);
    }

    #[test]
    fn non_convex_caps_cover_exactly_the_polygon() {
        // An L-shaped prism: area 3 (a 2×2 square less a 1×1 corner), height 2.
        let l = |z: f64| {
            [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
                .map(|[x, y]| V3::new(x, y, z))
                .to_vec()
        };
        let m = Mesh::loft(&[l(0.0), l(2.0)]);
        assert!((m.signed_volume() - 6.0).abs() < 1e-12);
        // Side area 8·2 = 16 plus two caps of 3.
        assert!((m.area() - 22.0).abs() < 1e-12);
    }

    #[test]
    fn ply_mesh_layout_is_exact() {
        let dir = std::env::temp_dir().join(format!("asbuilt-mesh-{}", std::process::id()));
        let path = dir.join("box.ply");
        let m = Mesh::cuboid(V3::new(0.0, 0.0, 0.0), V3::new(1.0, 1.0, 1.0));
        write_ply(&path, &m, "unit box", |v| [v.x + 500000.25, v.y + 6600000.5, v.z]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let end = b"end_header\n";
        let h = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
        let header = std::str::from_utf8(&bytes[..h]).unwrap();
        assert!(header.contains("element vertex 8\n") && header.contains("element face 12\n"), "{header}");
        assert_eq!(bytes.len(), h + 8 * 24 + 12 * 13);
        let f = |o: usize| f64::from_le_bytes(bytes[h + o..h + o + 8].try_into().unwrap());
        assert_eq!([f(0), f(8), f(16)], [500000.25, 6600000.5, 0.0]);
        assert_eq!(bytes[h + 8 * 24], 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
