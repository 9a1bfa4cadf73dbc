//! Registration targets: 145 mm spheres placed as a surveyor would tie the stations together.
//!
//! Stations on the deck see the ground stations' surfaces only on lamp posts and railing posts, and stations
//! on opposite sides of a bridge share mostly the girder soffit and pier ends: cloud-to-cloud ICP leaves
//! those ties undetermined or biased by centimetres (see `prep::register`). A survey that has to register
//! such set-ups places shared targets (the reference thesis, section 2.1: "3–5 shared targets between a
//! scan … and its neighbouring scan"), and so does `asbuilt synth --misregister`:
//! - on both railings, on stems above the top rail, seen from the deck stations and the ground stations of
//!   that side;
//! - on tripods on the ground under the bridge, in the spans between supports, seen from both sides.
//!
//! Each station fine-scans the targets it sees (`scanner::scan_targets`), as real scanners do after the
//! overview scan. Stems and tripods are not modelled: a sphere floats where its stem would hold it.

use super::bridge::BridgeParams;
use super::mesh::{Mesh, V3};
use std::collections::HashMap;

/// Sphere radius, m (145 mm spheres, a common size for scans up to ~50 m).
pub const RADIUS: f64 = 0.0725;
/// Height of a railing target's centre above the top rail, and of a tripod target's above the ground, m.
const STEM: f64 = 0.25;
const TRIPOD: f64 = 1.5;
/// Railing targets per side: one every this many metres, at least three.
const RAILING_SPACING: f64 = 20.0;
/// Tripod targets in a span: one every this many metres, spans shorter than the minimum get none.
const SPAN_SPACING: f64 = 25.0;
const MIN_SPAN: f64 = 10.0;

/// Target centres in the local (bent) bridge frame, in a fixed order: railing targets side by side, then
/// tripod targets along the axis.
pub fn place(p: &BridgeParams) -> Vec<V3> {
    let s = &p.section;
    let mut out = Vec::new();
    let n = ((p.length / RAILING_SPACING).round() as usize).max(3);
    for side in [1.0, -1.0] {
        let y = side * (s.half_width - 0.25);
        let z = s.deck_top(y) - 0.05 + p.clutter.rail_height + STEM;
        out.extend((0..n).map(|k| V3::new(p.length * (k as f64 + 0.5) / n as f64, y, z)));
    }
    let mut supports: Vec<f64> = p.piers.iter().map(|q| q.station()).chain([0.0, p.length]).collect();
    supports.sort_by(f64::total_cmp);
    supports.dedup();
    for w in supports.windows(2) {
        let span = w[1] - w[0];
        if span < MIN_SPAN {
            continue;
        }
        let m = (span / SPAN_SPACING).ceil() as usize;
        for k in 0..m {
            let x = w[0] + span * (k as f64 + 0.5) / m as f64;
            let clear = p.footings.iter().all(|f| (x - f.station()).hypot(f.offset()) > f.plan_radius() + 0.5);
            if clear {
                out.push(V3::new(x, 0.0, p.terrain.height(x, 0.0) + TRIPOD));
            }
        }
    }
    out.into_iter().map(|c| p.plan().bend(c)).collect()
}

/// The targets' surfaces: one icosphere each, fine enough that facets stay within 0.05 mm of the sphere.
pub fn mesh(centres: &[V3]) -> Mesh {
    let unit = icosphere(LEVELS);
    let mut m = Mesh::default();
    for c in centres {
        m.append(&unit.map(|v| c + v * RADIUS));
    }
    m
}

/// Subdivisions of the targets' icospheres: 20 480 faces, no face centre more than 0.05 mm (7·10⁻⁴ of
/// the radius) inside the sphere (tested).
const LEVELS: usize = 5;

/// A unit icosphere: an icosahedron whose faces are split in four `levels` times, vertices pushed onto
/// the sphere.
fn icosphere(levels: usize) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<V3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|v| V3::from(*v).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut split = |a: u32, b: u32, vertices: &mut Vec<V3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                vertices.push(((vertices[a as usize] + vertices[b as usize]) / 2.0).normalize());
                (vertices.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let (ab, bc, ca) = (split(a, b, &mut vertices), split(b, c, &mut vertices), split(c, a, &mut vertices));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    let mut m = Mesh { vertices, triangles };
    m.orient_outward();
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_is_closed_round_and_encloses_the_sphere_volume() {
        let m = icosphere(LEVELS);
        assert_eq!(m.triangles.len(), 20 * 4usize.pow(LEVELS as u32));
        assert!(m.vertices.iter().all(|v| (v.norm() - 1.0).abs() < 1e-12));
        // The deepest point of a facet is near its centre: within 0.05 mm of a 72.5 mm sphere.
        let deepest = m
            .triangles
            .iter()
            .map(|t| 1.0 - t.iter().map(|&i| m.vertices[i as usize]).sum::<V3>().norm() / 3.0)
            .fold(0.0, f64::max);
        assert!(deepest * RADIUS < 5e-5, "{deepest}");
        // An inscribed polyhedron: a little under 4/3 π, within the facets' chord error.
        let v = m.signed_volume();
        let sphere = 4.0 / 3.0 * std::f64::consts::PI;
        assert!(v < sphere && v > sphere * (1.0 - 3.0 * deepest), "{v}");
    }

    #[test]
    fn every_preset_gets_railing_and_span_targets_clear_of_each_other() {
        for p in [BridgeParams::small(), BridgeParams::dade()] {
            let t = place(&p);
            let railing = t.iter().filter(|c| c.y.abs() > 1.0).count();
            assert!(railing >= 6 && t.len() > railing, "{} targets, {railing} on railings", t.len());
            for (i, a) in t.iter().enumerate() {
                for b in &t[i + 1..] {
                    assert!((a - b).norm() > 2.0, "{a:?} {b:?}");
                }
            }
        }
    }
}
