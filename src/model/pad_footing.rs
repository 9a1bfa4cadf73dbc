//! A pad footing's solid: the prism of its plan rectangle between its bottom and top heights.

use super::section::Section;
use super::solid::{beam_quantities, lofted_solid};
use super::{LocalFrame, Solid};
use crate::base::loft::Cap;
use crate::base::mesh::polygon_area;
use crate::element::{ElementDef, PadFooting};

/// A rectangular spread footing: the prism of its plan rectangle from `z_min` to `z_max`.
pub(super) fn solid(e: &ElementDef, f: &PadFooting, frame: &LocalFrame) -> Result<Solid, String> {
    let ring = |z: f64| -> Vec<[f64; 3]> { f.corners.iter().map(|c| frame.to_local([c[0], c[1], z])).collect() };
    let height = f.z_max - f.z_min;
    let side =
        |k: usize| (f.corners[(k + 1) % 4][0] - f.corners[k][0]).hypot(f.corners[(k + 1) % 4][1] - f.corners[k][1]);
    let (a, b) = ((side(0) + side(2)) / 2.0, (side(1) + side(3)) / 2.0);
    let secs = [Section { s: f.z_min, ring: ring(f.z_min) }, Section { s: f.z_max, ring: ring(f.z_max) }];
    let mut solid = lofted_solid(e, f.index, &secs, Cap::EarClip, |m, secs| {
        let mut q = beam_quantities(m, secs, height);
        q.length = a.max(b);
        q.width = Some(a.min(b));
        q.height = Some(height);
        q.cross_section_area = secs.first().map(|s| polygon_area(&s.ring));
        q
    })?;
    solid.slice_spacing = None;
    Ok(solid)
}
