//! The geometry other tools write, meshed by IFClite's geometry kernel (`ifc-lite-geometry`, MPL-2.0).
//!
//! asbuilt's own IFC holds two body items, which [`super::read`] reads itself to the very triangles the
//! model built. What Revit, Bonsai, Tekla, GeometryGym or the buildingSMART sample models write is the rest
//! of the IFC geometry schema: extrusions of parameterised profiles (rectangles, circles, I/T/L/U/C/Z
//! shapes, hollow sections, arbitrary closed profiles with voids, composite curves with arcs), revolved and
//! swept solids, IfcPolygonalFaceSet, faceted breps, mapped items with their transforms, boolean results,
//! openings cut from their hosts, and sections swept along IFC 4.3 alignments. That is a geometry kernel's
//! work, not a reader's: it is left to a maintained one. IFClite's was measured against IfcOpenShell 0.9
//! (the reference of the Python tests) on 50 public files (the buildingSMART IFC 4.3 sample models,
//! IfcOpenShell's and Bonsai's test files, a SketchUp export; each also converted to mm, inch and foot):
//! of the 137 products both mesh, 126 agree in volume and area to 1 % and in bounds to 1 mm, and the rest
//! differ where IfcOpenShell itself is wrong or open (a boolean it turns inside out, a sectioned solid it
//! leaves open) or on advanced B-spline breps; it meshes all 50 files in 0.03 s where IfcOpenShell takes 6 s.
//! It is pure Rust (no C++ toolchain, unlike the OpenCascade-based IfcOpenShell), and MPL-2.0 is file-level
//! copyleft, which a dependency used unmodified satisfies. The other crates.io candidates were not measured:
//! `ifc-geometry` (openbimrs) is AGPL-3.0-or-later, copyleft over the whole program; `ifc_rs` is a 0.1 alpha.
//!
//! Every product is meshed in the file's engineering frame (its placements applied, openings cut, lengths
//! in metres by the file's unit assignment), each mesh relative to its own centre so that f32 positions keep
//! their precision at projected coordinates; the map conversion is applied by the caller. Where it facets
//! more coarsely than a scan is compared (revolutions, IfcArcIndex arcs of at most 16 chords, sections swept
//! every 0.5° of a curved alignment), README "Inspecting against IFC from other tools" gives the measured error.

use crate::base::mesh::Mesh;
use ifc_lite_core::{EntityDecoder, build_entity_index};
use ifc_lite_geometry::{GeometryRouter, TessellationQuality, void_index_from_content};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The mesh of each product `ids` names, in the order given, or why the kernel could not mesh it.
/// `metres_per_unit` is the file's length unit ([`super::units::Units::length`]).
pub fn meshes(text: &str, ids: &[u32], metres_per_unit: f64) -> Vec<Result<Mesh, String>> {
    if ids.is_empty() {
        return Vec::new();
    }
    let run = || {
        let index = build_entity_index(text);
        let mut decoder = EntityDecoder::with_index(text, index);
        // Each mesh relative to its own centre (f64 origin, f32 offsets): without it IFClite keeps absolute
        // f32 positions, 0.5 m apart at the projected coordinates some files place their products at
        // (measured on buildingSMART's linear-placement-of-signal.ifc, N ≈ 4.5e6).
        let mut router = GeometryRouter::with_scale_and_local_frame(metres_per_unit, true);
        // The finest curve tessellation: a scan is compared to the millimetre, a viewer's default facets
        // an arc of a revolved or composite profile by centimetres.
        router.set_tessellation_quality(TessellationQuality::Highest);
        let voids = void_index_from_content(text, &mut decoder);
        ids.iter()
            .map(|&id| {
                let product = decoder.decode_by_id(id).map_err(|e| format!("IFClite could not decode it: {e}"))?;
                let m = router
                    .process_element_with_voids(&product, &mut decoder, &voids)
                    .map_err(|e| format!("IFClite could not mesh it: {e}"))?;
                mesh(&m)
            })
            .collect::<Vec<_>>()
    };
    // A kernel panic on a file it does not expect must not end the command: every product is then named.
    catch_unwind(AssertUnwindSafe(run))
        .unwrap_or_else(|_| ids.iter().map(|_| Err("the IFClite geometry kernel failed on this file".into())).collect())
}

/// IFClite's mesh (f32 positions relative to an f64 origin) as asbuilt's (f64 positions).
fn mesh(m: &ifc_lite_geometry::Mesh) -> Result<Mesh, String> {
    let o = m.origin;
    let vertices: Vec<[f64; 3]> = m
        .positions
        .chunks_exact(3)
        .map(|p| [o[0] + f64::from(p[0]), o[1] + f64::from(p[1]), o[2] + f64::from(p[2])])
        .collect();
    let n = vertices.len() as u32;
    let triangles: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    if triangles.iter().flatten().any(|&k| k >= n) {
        return Err("IFClite returned a triangle index past its vertices".into());
    }
    if triangles.is_empty() || vertices.iter().flatten().any(|c| !c.is_finite()) {
        return Err("IFClite meshed it to no (finite) triangle".into());
    }
    Ok(Mesh { vertices, triangles })
}
