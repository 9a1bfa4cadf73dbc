//! The scene the viewer formats ([`super::gltf`], [`super::usd`]) share: elements grouped under the bridge,
//! each with the identity and information the IFC file gives it.
//!
//! Viewers and digital-twin platforms must be able to match an object back to the BIM model, so every
//! element carries the same IFC GlobalId, class and property / quantity sets as in the IFC file. Both take
//! them from the model's semantics (`model::semantics`; IFC4's classes, as the IFC4 file is the one every
//! importer reads), so the formats cannot drift apart and neither renders the other.

use crate::base::mesh::Mesh;
use crate::model::semantics::{self, ExportOptions, Schema};
pub use crate::model::semantics::{GROUPS, appearance, group_of, linear_to_srgb};
use crate::model::{Model, Solid};
use crate::{Error, Result};
use serde_json::{Value, json};
use std::borrow::Cow;
use std::path::Path;

/// Property or quantity set name → property → value (as in the IFC report).
pub type PropertySets = semantics::PropertyValues;

/// One element of the scene.
pub struct SceneNode<'a> {
    /// The modelled solid.
    pub solid: &'a Solid,
    /// The mesh drawn: the solid's checked display mesh (`model::semantics::checked_mesh`).
    pub mesh: Cow<'a, Mesh>,
    /// The IFC GlobalId of the element.
    pub global_id: String,
    /// The IFC entity ("IfcBeam").
    pub ifc_class: &'static str,
    /// The IFC property and quantity sets' values.
    pub property_sets: PropertySets,
}

/// A group of elements under the bridge, in model order.
pub struct Group<'a> {
    /// "Superstructure", "Substructure" or "Terrain" (the IFC storeys, and the site's terrain).
    pub name: &'static str,
    /// The group's elements, in model order.
    pub elements: Vec<SceneNode<'a>>,
}

/// The described model: groups of elements and the project's own GlobalId.
pub struct Scene<'a> {
    /// The model the scene shows.
    pub model: &'a Model,
    /// The IFC project's GlobalId, so a scene points back to its IFC file.
    pub project_global_id: String,
    /// Non-empty groups in the order Superstructure, Substructure, Terrain.
    pub groups: Vec<Group<'a>>,
}

/// Describes `model` with the IFC file's identities and property sets (`options` as for the IFC file,
/// so the concrete class and provenance are the same). `path` names the output in errors. Every mesh is
/// checked again (closed, outward, no slivers: `model::semantics::checked_mesh`), so a hand-built broken
/// model fails here as it does in IFC.
pub fn describe<'a>(model: &'a Model, options: &ExportOptions, path: &Path) -> Result<Scene<'a>> {
    let described = semantics::describe(model, options, Schema::Ifc4);
    let mut groups: Vec<Group> = GROUPS.iter().map(|&name| Group { name, elements: Vec::new() }).collect();
    for e in described.elements {
        let mesh = semantics::checked_mesh(e.solid)
            .map_err(|err| Error::Usage(format!("{}: cannot describe the model: {err}", path.display())))?;
        let property_sets = e.property_values();
        let element =
            SceneNode { solid: e.solid, mesh, global_id: e.global_id, ifc_class: e.class.entity, property_sets };
        if let Some(g) = groups.iter_mut().find(|g| g.name == group_of(e.solid.class)) {
            g.elements.push(element);
        }
    }
    groups.retain(|g| !g.elements.is_empty());
    Ok(Scene { model, project_global_id: described.project.global_id, groups })
}

impl Scene<'_> {
    /// Where the local coordinates are in the world: written once per file (glTF asset extras, USD layer
    /// data) so a consumer can put the model back into projected coordinates.
    pub fn georeference(&self) -> Value {
        let f = &self.model.frame;
        json!({
            // No CRS name is invented when none is configured: null, as the IFC file then has no IfcProjectedCRS.
            "crs": if self.model.epsg > 0 { Some(format!("EPSG:{}", self.model.epsg)) } else { None },
            "origin": f.origin,
            "rotationDegrees": f.rotation.to_degrees(),
            "note": "world = origin + Rz(rotation) * local; local axes: x east (before rotation), y north, z up, metres",
        })
    }
}

impl SceneNode<'_> {
    /// Identity and information of the element as one JSON object (glTF extras, USD custom data).
    pub fn info(&self) -> Value {
        let s = self.solid;
        json!({
            "id": s.id,
            "name": s.name,
            "class": s.class,
            "ifcClass": self.ifc_class,
            "ifcGlobalId": self.global_id,
            "volume": s.quantities.volume,
            "propertySets": self.property_sets,
        })
    }
}

/// Smallest and largest coordinate of `points` per axis; `None` for no points.
pub fn bounds<T: Copy + PartialOrd>(points: &[[T; 3]]) -> Option<([T; 3], [T; 3])> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(mut lo, mut hi), p| {
        for k in 0..3 {
            if p[k] < lo[k] {
                lo[k] = p[k];
            }
            if p[k] > hi[k] {
                hi[k] = p[k];
            }
        }
        (lo, hi)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{self, sample};

    #[test]
    fn groups_follow_the_ifc_structure_with_its_guids() {
        let m = model::build(&sample::small_bridge(), &model::ModelOptions::default()).unwrap();
        let opts = ExportOptions {
            time_stamp: String::new(),
            concrete_class: None,
            source: "x.json".into(),
            deviations: Default::default(),
        };
        let scene = describe(&m, &opts, Path::new("out.glb")).unwrap();
        let names: Vec<(&str, Vec<&str>)> =
            scene.groups.iter().map(|g| (g.name, g.elements.iter().map(|e| e.solid.id.as_str()).collect())).collect();
        assert_eq!(
            names,
            [
                ("Superstructure", vec!["girder_segment_1", "girder_segment_2", "girder_segment_3"]),
                ("Substructure", vec!["pier_1", "pier_2", "foundation_1"]),
                ("Terrain", vec!["terrain"]),
            ]
        );
        let pier = &scene.groups[1].elements[0];
        assert_eq!(pier.global_id, semantics::guid::derive(&m.bridge, "pier_1"));
        assert_eq!(pier.ifc_class, "IfcColumn");
        assert_eq!(pier.property_sets["Pset_ColumnCommon"]["LoadBearing"], json!(true));
        assert_eq!(pier.info()["ifcGlobalId"], json!(pier.global_id));
    }

    #[test]
    fn bounds_per_axis() {
        assert_eq!(bounds::<f32>(&[]), None);
        assert_eq!(
            bounds(&[[1.0, -2.0, 3.0], [0.5, 4.0, 3.0], [2.0, 0.0, -1.0]]),
            Some(([0.5, -2.0, -1.0], [2.0, 4.0, 3.0]))
        );
    }
}
