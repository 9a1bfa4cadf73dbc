//! The document both IFC writers add to ([`super::ifc4`]: the file for either schema; [`super::ifc43`]: the
//! 4.3 alignment), and the helpers both use, written once: GlobalIds, placements and the relationships.
//!
//! Every relationship (IfcRelationship) starts with the four IfcRoot attributes — a GlobalId derived from a
//! key, no owner history, no name, no description — so [`relation!`] writes them and each helper adds
//! only what its relationship relates.

use super::alignment::Alignment;
use super::entities::*;
use super::step::{Id, StepError, StepFile};
use crate::model::Model;
use crate::model::semantics::{Schema, guid};
use std::collections::BTreeMap;

/// What the writers' functions return: an encoding error names the entity and attribute.
pub(super) type R<T> = std::result::Result<T, StepError>;

/// The instances every element refers to.
pub(super) struct Shared {
    /// The 'Body' subcontext every body representation is in.
    pub(super) body_context: Id,
    /// IFC4X3: the 'Axis' subcontext of the alignment curves.
    pub(super) axis_context: Option<Id>,
    /// The identity placement at the local origin, shared by every placement that does not move.
    pub(super) identity: Id,
    /// The +z direction (extrusions).
    pub(super) z: Id,
    /// PEnum_ElementStatus, created on first use.
    pub(super) status_enum: Option<Id>,
    /// IfcSurfaceStyle per appearance name ("Concrete", "Terrain"), created on first use.
    pub(super) styles: BTreeMap<&'static str, Id>,
}

/// One document being written.
pub(super) struct Doc<'a> {
    /// The STEP file written so far.
    pub(super) f: StepFile,
    /// The model written.
    pub(super) model: &'a Model,
    /// The schema written.
    pub(super) schema: Schema,
    /// The instances every element refers to.
    pub(super) shared: Shared,
    /// IFC4X3: the fitted girder alignment and its 3D curve (IfcGradientCurve), once written.
    pub(super) alignment: Option<(Alignment, Id)>,
}

/// Adds a relationship of type `$t` keyed `$key`: the four IfcRoot attributes (the GlobalId of the key, no
/// owner history, name or description), then the type's own.
macro_rules! relation {
    ($doc:ident, $key:expr, $t:ident { $($extra:tt)* }) => {
        $doc.f
            .add($t { global_id: $doc.guid(&$key), owner_history: None, name: None, description: None, $($extra)* })
            .map(drop)
    };
}

impl Doc<'_> {
    /// The GlobalId of the object `key` in this project ([`guid::derive`]).
    pub(super) fn guid(&self, key: &str) -> String {
        guid::derive(&self.model.bridge, key)
    }

    /// A placement at the local origin, relative to `relative_to` (absolute when `None`).
    pub(super) fn placement(&mut self, relative_to: Option<Id>) -> R<Id> {
        let relative_placement = self.shared.identity;
        self.f.add(IfcLocalPlacement { placement_rel_to: relative_to, relative_placement })
    }

    /// A placement `dz` above (below, when negative) the one it is relative to; the identity for 0.
    pub(super) fn placement_up(&mut self, relative_to: Option<Id>, dz: f64) -> R<Id> {
        if dz == 0.0 {
            return self.placement(relative_to);
        }
        let location = self.f.add(IfcCartesianPoint { coordinates: vec![0.0, 0.0, dz] })?;
        let relative_placement = self.f.add(IfcAxis2Placement3D { location, axis: None, ref_direction: None })?;
        self.f.add(IfcLocalPlacement { placement_rel_to: relative_to, relative_placement })
    }

    /// IfcRelAggregates: `related_objects` are the parts of `relating_object` (the spatial structure).
    pub(super) fn aggregate(&mut self, key: &str, relating_object: Id, related_objects: Vec<Id>) -> R<()> {
        relation!(self, format!("rel/aggregates/{key}"), IfcRelAggregates { relating_object, related_objects })
    }

    /// IfcRelNests: `related_objects` are ordered within `relating_object` (an alignment's layouts, a
    /// layout's segments).
    pub(super) fn nest(&mut self, key: &str, relating_object: Id, related_objects: Vec<Id>) -> R<()> {
        relation!(self, format!("rel/nests/{key}"), IfcRelNests { relating_object, related_objects })
    }

    /// IfcRelContainedInSpatialStructure: `related_elements` are in `relating_structure`; nothing for no
    /// elements (the relationship needs at least one).
    pub(super) fn contain(&mut self, key: &str, relating_structure: Id, related_elements: Vec<Id>) -> R<()> {
        if related_elements.is_empty() {
            return Ok(());
        }
        let key = format!("rel/contained/{key}");
        relation!(self, key, IfcRelContainedInSpatialStructure { related_elements, relating_structure })
    }

    /// IfcRelReferencedInSpatialStructure: `related_elements` are referenced in `relating_structure` without
    /// being contained there (the alignment in the site).
    pub(super) fn reference(&mut self, key: &str, relating_structure: Id, related_elements: Vec<Id>) -> R<()> {
        let key = format!("rel/referenced/{key}");
        relation!(self, key, IfcRelReferencedInSpatialStructure { related_elements, relating_structure })
    }

    /// IfcRelDefinesByProperties: the property or quantity set `set`, named `name`, describes `owner`
    /// (the object of key `owner_key`).
    pub(super) fn define(&mut self, owner_key: &str, owner: Id, name: &str, set: Id) -> R<()> {
        let (key, related_objects) = (format!("{owner_key}/rel/{name}"), vec![owner]);
        relation!(self, key, IfcRelDefinesByProperties { related_objects, relating_property_definition: set })
    }

    /// IfcRelAssociatesMaterial: `related_objects` are made of `relating_material` (named `key`).
    pub(super) fn associate_material(&mut self, key: &str, related_objects: Vec<Id>, relating_material: Id) -> R<()> {
        relation!(self, format!("rel/material/{key}"), IfcRelAssociatesMaterial { related_objects, relating_material })
    }
}
