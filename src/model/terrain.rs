//! The terrain's body: its TIN as an open surface in the local frame, sliver triangles peeled off.

use super::solid::solid_of;
use super::{Body, LocalFrame, Quantities, Solid};
use crate::base::mesh::{MIN_ANGLE_DEG, Mesh, Topology};
use crate::element::{ElementDef, Terrain};

/// The terrain: its TIN in the local frame, sliver triangles under the mesh check's limit peeled off the
/// outline (and said so in a warning), as an open surface.
pub(super) fn solid(e: &ElementDef, t: &Terrain, frame: &LocalFrame) -> Result<Solid, String> {
    let mut mesh =
        Mesh { vertices: t.vertices.iter().map(|p| frame.to_local(*p)).collect(), triangles: t.triangles.clone() };
    let mut filled = t.filled.clone();
    let peeled = mesh.drop_slivers(&mut filled);
    mesh.check(Topology::Surface)?;
    let area = mesh.area();
    let quantities = Quantities { outer_surface_area: area, gross_surface_area: area, ..Default::default() };
    let mut solid = solid_of(e, 1, Body::Surface { mesh, filled }, quantities);
    if peeled > 0 {
        solid
            .quality
            .warnings
            .push(format!("{peeled} sliver triangles (smallest angle < {MIN_ANGLE_DEG}°) left out of the surface"));
    }
    Ok(solid)
}
