//! The scene the scanner sees: every element's solid with its truth label, and one BVH over all of them.

use super::bridge::{self, BridgeParams};
use super::bvh::Bvh;
use super::label;
use super::mesh::{Mesh, V3};
use super::rng::Rng;
use crate::element::ElementClass;

/// One element: a name (`girder`, `pier_3`, `railings` …), its model class and label, and its surface.
#[derive(Debug, Clone)]
pub struct Element {
    /// Element name as in the truth and the segmented files (`girder`, `pier_3`, `foundation_2`, `railings`).
    pub name: String,
    /// The model class of the element; `None` for what is not part of the bridge model (railings, lamp
    /// posts, vegetation, vehicles).
    pub class: Option<ElementClass>,
    /// Truth label code of its returns ([`crate::base::label`]).
    pub label: u8,
    /// Its surface in the bridge's local frame (filleted, as scanned).
    pub mesh: Mesh,
}

/// Everything the scanner can hit, in the bridge's local frame.
pub struct Scene {
    /// The elements: girder, piers, footings, terrain, then the clutter that has any triangles.
    pub elements: Vec<Element>,
    /// One BVH over every element's triangles, for the first-hit ray casts.
    pub bvh: Bvh,
    /// Label of every triangle, by the id the BVH reports.
    pub tri_label: Vec<u8>,
    /// Unit normal of every triangle (for the intensity model).
    pub tri_normal: Vec<V3>,
    /// Plan box `[x0, x1, y0, y1]` and height range `[z0, z1]` of everything but the terrain: what a
    /// scanner operator points the scanner at.
    pub structure_box: ([f64; 4], [f64; 2]),
}

/// Builds every element of the bridge, and registration targets at `targets` (local frame, may be none);
/// `seed` places the vegetation.
pub fn build(p: &BridgeParams, seed: u64, targets: &[V3]) -> Scene {
    let mut elements = vec![Element {
        name: "girder".into(),
        class: Some(ElementClass::Girder),
        label: label::GIRDER,
        mesh: bridge::girder_mesh(p),
    }];
    for (k, pier) in p.piers.iter().enumerate() {
        elements.push(Element {
            name: format!("pier_{}", k + 1),
            class: Some(ElementClass::Pier),
            label: label::pier(k + 1),
            mesh: bridge::pier_mesh(p, pier),
        });
    }
    for (k, f) in p.footings.iter().enumerate() {
        let code = label::footing_of(k + 1, p.footings.len());
        elements.push(Element {
            name: label::element_name(code).unwrap_or_default(),
            class: Some(ElementClass::Foundation),
            label: code,
            mesh: bridge::footing_mesh(p, f),
        });
    }
    elements.push(Element {
        name: "terrain".into(),
        class: Some(ElementClass::Terrain),
        label: label::TERRAIN,
        mesh: bridge::terrain_mesh(p),
    });
    let (rails, lamps) = bridge::deck_furniture(p);
    let mut rng = Rng::stream(seed, 0x5CE2E, 0);
    let clutter = [
        ("railings", label::RAILING, rails),
        ("lamp_posts", label::LAMP, lamps),
        ("vegetation", label::VEGETATION, bridge::vegetation(p, &mut rng)),
        ("vehicle", label::VEHICLE, if p.clutter.vehicle { bridge::vehicle(p) } else { Mesh::default() }),
        ("shrubs", label::VEGETATION, super::field::shrubs_mesh(p, seed)),
        ("van", label::VEHICLE, super::field::van_mesh(p)),
        ("targets", label::TARGET, super::targets::mesh(targets)),
    ];
    for (name, label, mesh) in clutter {
        if !mesh.triangles.is_empty() {
            elements.push(Element { name: name.into(), class: None, label, mesh });
        }
    }
    index(elements)
}

pub(crate) fn index(elements: Vec<Element>) -> Scene {
    let mut tris = Vec::new();
    let mut tri_label = Vec::new();
    let mut tri_normal = Vec::new();
    let (mut lo, mut hi) = (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY));
    for e in &elements {
        for t in &e.mesh.triangles {
            let c = t.map(|i| e.mesh.vertices[i as usize]);
            tris.push((c, tris.len() as u32));
            tri_label.push(e.label);
            tri_normal.push((c[1] - c[0]).cross(&(c[2] - c[0])).try_normalize(0.0).unwrap_or(V3::z()));
            if e.class != Some(ElementClass::Terrain) {
                for v in c {
                    lo = lo.inf(&v);
                    hi = hi.sup(&v);
                }
            }
        }
    }
    Scene {
        elements,
        bvh: Bvh::build(tris),
        tri_label,
        tri_normal,
        structure_box: ([lo.x, hi.x, lo.y, hi.y], [lo.z, hi.z]),
    }
}
