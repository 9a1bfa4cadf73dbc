//! Each solid's identity and information, computed once for every format: its GlobalId, name, IFC class
//! and property / quantity sets ([`describe`]), and the checked mesh the formats draw it with
//! ([`checked_mesh`]). The IFC writers write these; the glTF and USD scene carries the same values, so a
//! viewer's object can be matched back to the BIM model.

use super::class::{IfcClass, Schema};
use super::guid;
use super::options::ExportOptions;
use super::property::{self, PropertySet, PropertyValues, QuantitySet};
use crate::base::mesh::{Mesh, Topology};
use crate::model::{Body, Model, Solid};
use std::borrow::Cow;

/// The model described: the project and one element per solid, in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct Semantics<'a> {
    /// The project (the bridge).
    pub project: Project<'a>,
    /// One per solid of the model, in the same order.
    pub elements: Vec<DescribedSolid<'a>>,
}

/// The project: the bridge as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct Project<'a> {
    /// Its GlobalId (key "project"), which glTF and USD also carry so a scene points back to the IFC file.
    pub global_id: String,
    /// The bridge's name.
    pub name: &'a str,
    /// 'Asbuilt_Project': provenance and georeference.
    pub property_set: PropertySet,
}

/// One solid as every format names and describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct DescribedSolid<'a> {
    /// The solid described.
    pub solid: &'a Solid,
    /// Its GlobalId, derived from the project name and the element id (stable across runs and formats).
    pub global_id: String,
    /// What every format names it: IFC Name, glTF node and mesh, USD displayName.
    pub name: &'a str,
    /// Its IFC class in the schema described.
    pub class: IfcClass,
    /// Its property sets, in the order written.
    pub property_sets: Vec<PropertySet>,
    /// Its base quantities; `None` for terrain.
    pub quantity_set: Option<QuantitySet>,
}

/// Describes `model` as written in `schema` (IFC classes and Pset_Tolerance differ), with what `options`
/// add besides the model (concrete class, provenance, deviations).
pub fn describe<'a>(model: &'a Model, options: &ExportOptions, schema: Schema) -> Semantics<'a> {
    let project = Project {
        global_id: guid::derive(&model.bridge, "project"),
        name: &model.bridge,
        property_set: property::project_set(model, options),
    };
    let elements = model
        .solids
        .iter()
        .map(|solid| DescribedSolid {
            solid,
            global_id: guid::derive(&model.bridge, &solid.id),
            name: &solid.name,
            class: IfcClass::of(solid.class, schema),
            property_sets: property::property_sets(solid, options, schema),
            quantity_set: property::quantity_set(solid),
        })
        .collect();
    Semantics { project, elements }
}

impl Project<'_> {
    /// Its property set's values, as JSON.
    pub fn property_values(&self) -> PropertyValues {
        PropertyValues::from([(self.property_set.name.to_string(), self.property_set.values())])
    }
}

impl DescribedSolid<'_> {
    /// Every property and quantity set's values, as JSON.
    pub fn property_values(&self) -> PropertyValues {
        let properties = self.property_sets.iter().map(|s| (s.name.to_string(), s.values()));
        let quantities = self.quantity_set.iter().map(|s| (s.name.to_string(), s.values()));
        properties.chain(quantities).collect()
    }
}

/// The mesh every format draws `solid` with ([`crate::model::tin::display_mesh`]: the cleaned TIN for
/// terrain, the body's own mesh otherwise), once the body's mesh and, where it differs, the drawn one have
/// passed the checks (closed and outward for solids, upward for surfaces, no slivers or duplicates). The
/// error names the solid. A [`Model`] can be built by hand, and IfcOpenShell reports 0 m³ for a
/// mixed-orientation shell without any error, so no format writes a mesh unchecked.
pub fn checked_mesh(solid: &Solid) -> Result<Cow<'_, Mesh>, String> {
    let kind = if matches!(solid.body, Body::Surface { .. }) { Topology::Surface } else { Topology::Solid };
    let fail = |e: String| format!("{}: {e}", solid.id);
    solid.body.mesh().check(kind).map_err(fail)?;
    let mesh = crate::model::tin::display_mesh(&solid.body);
    if let Cow::Owned(cleaned) = &mesh {
        cleaned.check(kind).map_err(fail)?;
    }
    Ok(mesh)
}
