//! IFC4 ADD2 TC1 (Reference View) and IFC4X3 ADD2 export of a [`Model`]: one writer, the schema a
//! parameter ([`Schema`]) where the two differ.
//!
//! IFC4X3 ([`Ifc4x3`]) has real bridge classes: IfcProject → IfcSite (terrain, IfcTriangulatedIrregularNetwork)
//! → IfcBridge GIRDER → IfcBridgePart SUPERSTRUCTURE (IfcBeam GIRDER_SEGMENT), SUBSTRUCTURE (a COMPLEX of
//! one PIER part per pier, each with its IfcColumn PIERSTEM) and FOUNDATION (IfcFooting PAD_FOOTING), the
//! three a VERTICAL division of the bridge, the piers a LONGITUDINAL one (IfcFacilityUsageEnum). The
//! girder axis is an IfcAlignment ([`super::alignment`]) aggregated to the project and referenced in the site,
//! and the girder segments are their closed tessellated bodies, one 'Body' each (why not also the sweep
//! along the alignment: [`ifc43`]). Where an
//! element was inspected, 4.3 also gets Pset_Tolerance with the acceptance tolerance.
//!
//! IFC4 has no bridge classes, so the spatial structure is the one importers expect (ifc-notes, design
//! table): IfcProject → IfcSite (terrain contained here) → IfcBuilding (the bridge, ObjectType 'Bridge') →
//! IfcBuildingStorey 'Superstructure' (girder segments, IfcBeam) and 'Substructure' (piers, IfcColumn;
//! foundations, IfcFooting). All placements are at the local origin; the projected offset and rotation are
//! written once, in IfcMapConversion to an IfcProjectedCRS — never the large coordinates twice.
//!
//! Bodies are IfcTriangulatedFaceSet ('Tessellation'), or an IfcExtrudedAreaSolid of an IfcCircleProfileDef
//! ('SweptSolid') for an exact cylinder; every mesh has passed the model checks (closed, outward, no
//! slivers or duplicates). Information: IfcMaterial 'Concrete', and each element's and the project's
//! GlobalId, class and property and quantity sets (Pset_*Common, Pset_ConcreteElementGeneral,
//! Qto_*BaseQuantities, 'Asbuilt_Fit' / 'Asbuilt_Deviation' / 'Asbuilt_Project') as the model's semantics
//! describe them ([`semantics::describe`]), the same values glTF and USD carry. [`document`] returns the
//! text together with an [`IfcReport`] of every value written, so tests can read the file back and compare.

use super::alignment::Alignment;
use super::doc::{Doc, R, Shared};
use super::entities::*;
use super::step::{Derived, Enum, Header, Id, StepError, StepFile};
use crate::element::ElementClass;
use crate::model::Exporter;
use crate::model::semantics::{
    self, DescribedSolid, ELEMENT_STATUS, ExportOptions, Property, PropertySet, PropertyValues, Quantity, QuantitySet,
    Schema, Semantics, checked_mesh,
};
use crate::model::{Body, Model, Solid};
use crate::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The IFC4 ADD2 TC1 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Ifc4 {
    /// What the file carries besides the model.
    pub options: ExportOptions,
}

/// The IFC4X3 ADD2 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Ifc4x3 {
    /// What the file carries besides the model.
    pub options: ExportOptions,
}

/// The exporter of `schema`.
pub fn exporter(schema: Schema, options: ExportOptions) -> Box<dyn Exporter> {
    match schema {
        Schema::Ifc4 => Box::new(Ifc4 { options }),
        Schema::Ifc4x3 => Box::new(Ifc4x3 { options }),
    }
}

fn export_file(schema: Schema, options: &ExportOptions, model: &Model, path: &Path) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let (text, _) = document(schema, options, model, &name)
        .map_err(|e| Error::Usage(format!("{}: cannot encode IFC: {e}", path.display())))?;
    crate::base::atomic::write_bytes(path, text.as_bytes())
}

impl Exporter for Ifc4 {
    fn export(&self, model: &Model, path: &Path) -> Result<()> {
        export_file(Schema::Ifc4, &self.options, model, path)
    }
}

impl Exporter for Ifc4x3 {
    fn export(&self, model: &Model, path: &Path) -> Result<()> {
        export_file(Schema::Ifc4x3, &self.options, model, path)
    }
}

/// Every value written per object, as IfcOpenShell reads it back.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IfcReport {
    /// FILE_SCHEMA ("IFC4", "IFC4X3_ADD2").
    pub schema: &'static str,
    /// The IfcProject, with 'Asbuilt_Project'.
    pub project: ObjectReport,
    /// Eastings, northings, orthogonal height, x axis abscissa and ordinate of IfcMapConversion.
    pub map_conversion: [f64; 5],
    /// 'Asbuilt_Project'.CoordinateReferenceSystem: `EPSG:n`, or [`NO_CRS`](super::NO_CRS).
    pub crs: String,
    /// One per solid, in model order.
    pub elements: Vec<ObjectReport>,
    /// IFC4X3: the girder alignment written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alignment: Option<AlignmentReport>,
}

/// The alignment as written (local coordinates, m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignmentReport {
    /// The IfcAlignment's GlobalId.
    pub global_id: String,
    /// Its plan pieces and gradients, as written.
    #[serde(flatten)]
    pub alignment: Alignment,
}

/// One object as written: its identity, where it is, its body and its sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectReport {
    /// The element id ("pier_1"; "project" for the project), the key of its GlobalIds; also the element's Tag.
    pub id: String,
    /// Its Name.
    pub name: String,
    /// Its entity ("IfcColumn").
    pub ifc_class: &'static str,
    /// Its GlobalId.
    pub global_id: String,
    /// Containing storey or site.
    pub container: String,
    /// Body representation type ('Tessellation', 'SweptSolid').
    pub representation: String,
    /// The solid's volume, m³ (none for terrain and the project).
    pub volume: Option<f64>,
    /// Property and quantity sets: name → property → value (enumerations as lists).
    pub property_sets: PropertyValues,
}

/// The two vertical divisions of the bridge (IFC4 storeys, IFC4X3 bridge parts).
const STRUCTURES: [&str; 2] = ["Superstructure", "Substructure"];

/// IFC4X3: the bridge part holding the footings, and the name of the part of pier `index`.
const FOUNDATION_PART: &str = "Foundation";

fn pier_part_name(index: u32) -> String {
    format!("Pier {index}")
}

/// A spatial container of elements: name, instance, placement, and the height of that placement in the
/// local frame (an IFC4 storey is placed at its elevation; its elements are placed back down by as much).
type Container = (String, Id, Id, f64);

/// Adds a spatial structure element of type `$t`: the nine attributes they all share (named, placed, an
/// ELEMENT composition unless `composition:` says otherwise, no representation), then the type's own.
macro_rules! spatial {
    ($doc:ident, $t:ident { key: $key:expr, name: $name:expr, object_type: $object_type:expr, placement: $placement:expr, composition: $composition:expr, $($extra:tt)* }) => {
        $doc.f.add($t {
            global_id: $doc.guid($key),
            owner_history: None,
            name: Some($name),
            description: None,
            object_type: $object_type,
            object_placement: Some($placement),
            representation: None,
            long_name: None,
            composition_type: Some(Enum($composition)),
            $($extra)*
        })?
    };
    ($doc:ident, $t:ident { key: $key:expr, name: $name:expr, object_type: $object_type:expr, placement: $placement:expr, $($extra:tt)* }) => {
        spatial!($doc, $t { key: $key, name: $name, object_type: $object_type, placement: $placement, composition: "ELEMENT", $($extra)* })
    };
}

/// The file text of `model` in `schema` and the report of what it holds.
pub fn document(schema: Schema, options: &ExportOptions, model: &Model, file_name: &str) -> R<(String, IfcReport)> {
    let view = match schema {
        Schema::Ifc4 => "ViewDefinition [ReferenceView_V1.2]",
        Schema::Ifc4x3 => "ViewDefinition [Alignment-basedReferenceView]",
    };
    let header = Header {
        description: vec![view.into()],
        implementation_level: "2;1".into(),
        name: file_name.into(),
        time_stamp: options.time_stamp.clone(),
        author: vec!["asbuilt".into()],
        organization: vec![String::new()],
        preprocessor_version: format!("asbuilt {}", crate::VERSION),
        originating_system: format!("asbuilt {}", crate::VERSION),
        authorization: String::new(),
        schema: vec![schema.identifier().into()],
    };
    let mut f = StepFile::new(header);
    let (context, shared, units) = write_contexts(&mut f, model, schema)?;
    let mut doc = Doc { f, model, schema, shared, alignment: None };
    let report = doc.write(&semantics::describe(model, options, schema), options, context, units)?;
    Ok((doc.f.finish(), report))
}

/// Units, the 'Model' context with its 'Body' subcontext, the georeferencing. Returns the context, the
/// shared instances and the unit assignment.
fn write_contexts(f: &mut StepFile, model: &Model, schema: Schema) -> R<(Id, Shared, Id)> {
    let unit = |f: &mut StepFile, t: &'static str, prefix: Option<&'static str>, name: &'static str| {
        f.add(IfcSIUnit { dimensions: Derived, unit_type: Enum(t), prefix: prefix.map(Enum), name: Enum(name) })
    };
    let metre = unit(f, "LENGTHUNIT", None, "METRE")?;
    let units = vec![
        metre,
        unit(f, "AREAUNIT", None, "SQUARE_METRE")?,
        unit(f, "VOLUMEUNIT", None, "CUBIC_METRE")?,
        unit(f, "PLANEANGLEUNIT", None, "RADIAN")?,
        unit(f, "MASSUNIT", Some("KILO"), "GRAM")?,
    ];
    let units = f.add(IfcUnitAssignment { units })?;
    let origin = f.add(IfcCartesianPoint { coordinates: vec![0.0, 0.0, 0.0] })?;
    let identity = f.add(IfcAxis2Placement3D { location: origin, axis: None, ref_direction: None })?;
    let (sin, cos) = model.frame.rotation.sin_cos();
    // Grid north in local coordinates (the model x axis is turned by `rotation` from grid East).
    let north = f.add(IfcDirection { direction_ratios: vec![sin, cos] })?;
    let context = f.add(IfcGeometricRepresentationContext {
        context_identifier: None,
        context_type: Some("Model".into()),
        coordinate_space_dimension: 3,
        precision: Some(1e-5),
        world_coordinate_system: identity,
        true_north: Some(north),
    })?;
    let mut subcontext = |identifier: &str| {
        f.add(IfcGeometricRepresentationSubContext {
            context_identifier: Some(identifier.into()),
            context_type: Some("Model".into()),
            coordinate_space_dimension: Derived,
            precision: Derived,
            world_coordinate_system: Derived,
            true_north: Derived,
            parent_context: context,
            target_scale: None,
            target_view: Enum("MODEL_VIEW"),
            user_defined_target_view: None,
        })
    };
    let body_context = subcontext("Body")?;
    let axis_context = if schema == Schema::Ifc4x3 { Some(subcontext("Axis")?) } else { None };
    // The projected offset and rotation, once: in IfcMapConversion when the CRS is known. Without one there
    // is no IfcMapConversion (its TargetCRS is mandatory, and a CRS named 'unknown' is of no use to anyone);
    // the site's RefElevation then carries the height and 'Asbuilt_Project' the local origin.
    if let Some(crs) = Crs::of(model.epsg) {
        let crs = f.add(IfcProjectedCRS {
            name: crs.name.clone(),
            description: Some(crs.description.clone()),
            geodetic_datum: crs.geodetic_datum.clone(),
            vertical_datum: None,
            map_projection: crs.map_projection.clone(),
            map_zone: crs.map_zone.clone(),
            map_unit: Some(metre),
        })?;
        let o = model.frame.origin;
        f.add(IfcMapConversion {
            source_crs: context,
            target_crs: crs,
            eastings: o[0],
            northings: o[1],
            orthogonal_height: o[2],
            x_axis_abscissa: Some(cos),
            x_axis_ordinate: Some(sin),
            scale: Some(1.0),
        })?;
    }
    let z = f.add(IfcDirection { direction_ratios: vec![0.0, 0.0, 1.0] })?;
    Ok((context, Shared { body_context, axis_context, identity, z, status_enum: None, styles: BTreeMap::new() }, units))
}

/// The warning for a model without a CRS (EPSG code 0): what is written instead of a georeference.
pub fn no_crs_warning() -> String {
    "warning: no coordinate reference system (project.epsg = 0 and none given): the IFC gets no IfcMapConversion; \
     the height goes into IfcSite.RefElevation and the projected origin into 'Asbuilt_Project' (set project.epsg or --epsg)"
        .into()
}

/// An IfcProjectedCRS as written: the EPSG name, and for the UTM families whose parameters follow from
/// the code alone (ETRS89 / UTM zone 28N–38N = EPSG:25828–25838, WGS 84 / UTM zone 1N–60N = 32601–32660,
/// 1S–60S = 32701–32760) the datum, projection and zone; other codes carry the name only.
#[derive(Debug, Clone, PartialEq)]
pub struct Crs {
    /// "EPSG:25832".
    pub name: String,
    /// "ETRS89 / UTM zone 32N", or a generic description for codes not decoded here.
    pub description: String,
    /// "ETRS89", "WGS 84"; `None` when not decoded.
    pub geodetic_datum: Option<String>,
    /// "UTM"; `None` when not decoded.
    pub map_projection: Option<String>,
    /// "32N"; `None` when not decoded.
    pub map_zone: Option<String>,
}

impl Crs {
    /// `None` for EPSG code 0 (not configured).
    pub fn of(epsg: u32) -> Option<Crs> {
        if epsg == 0 {
            return None;
        }
        let utm = |datum: &str, zone: u32, hemisphere: char| Crs {
            name: format!("EPSG:{epsg}"),
            description: format!("{datum} / UTM zone {zone}{hemisphere}"),
            geodetic_datum: Some(datum.into()),
            map_projection: Some("UTM".into()),
            map_zone: Some(format!("{zone}{hemisphere}")),
        };
        Some(match epsg {
            25828..=25838 => utm("ETRS89", epsg - 25800, 'N'),
            32601..=32660 => utm("WGS 84", epsg - 32600, 'N'),
            32701..=32760 => utm("WGS 84", epsg - 32700, 'S'),
            _ => Crs {
                name: format!("EPSG:{epsg}"),
                description: "Projected coordinates of the scans".into(),
                geodetic_datum: None,
                map_projection: None,
                map_zone: None,
            },
        })
    }
}

impl Doc<'_> {
    /// The storey elevation of the container `name`: the lowest point of the elements in it (local frame,
    /// m above the IfcMapConversion height, rounded to the millimetre as levels are given); 0 when empty.
    fn elevation_of(&self, name: &str) -> f64 {
        let low = self
            .model
            .solids
            .iter()
            .filter(|s| self.container_name(s) == name)
            .flat_map(|s| s.body.mesh().vertices.iter().map(|v| v[2]).collect::<Vec<_>>())
            .fold(f64::INFINITY, f64::min);
        if low.is_finite() { (low * 1e3).round() / 1e3 } else { 0.0 }
    }

    /// The document of the `described` model (with `opts`' concrete class for the material) in the
    /// context and units written before; the report of what it holds.
    fn write(&mut self, described: &Semantics, opts: &ExportOptions, context: Id, units: Id) -> R<IfcReport> {
        let model = self.model;
        let project = self.f.add(IfcProject {
            global_id: described.project.global_id.clone(),
            owner_history: None,
            name: Some(described.project.name.into()),
            description: Some("As-built model from terrestrial laser scans".into()),
            object_type: None,
            long_name: None,
            phase: Some("As built".into()),
            representation_contexts: Some(vec![context]),
            units_in_context: Some(units),
        })?;
        let site_placement = self.placement(None)?;
        let site = spatial!(
            self,
            IfcSite {
                key: "site",
                name: "Site".into(),
                object_type: None,
                placement: site_placement,
                // With a CRS the height is IfcMapConversion.OrthogonalHeight; writing it here too would let a tool
                // that adds both put the model that much too high.
                ref_latitude: None,
                ref_longitude: None,
                ref_elevation: if model.epsg > 0 { None } else { Some(model.frame.origin[2]) },
                land_title_number: None,
                site_address: None,
            }
        );
        let (facility, top_parts, containers) = match self.schema {
            Schema::Ifc4 => self.building(site_placement)?,
            Schema::Ifc4x3 => self.bridge(site_placement)?,
        };
        let mut top = vec![site];
        if let Some(alignment) = self.alignment(site, site_placement)? {
            top.push(alignment);
        }
        self.aggregate("project", project, top)?;
        self.aggregate("site", site, vec![facility])?;
        self.aggregate("building", facility, top_parts)?;

        let mut contained: BTreeMap<String, Vec<Id>> = BTreeMap::new();
        let mut concrete = Vec::new();
        let mut elements = Vec::new();
        for element in &described.elements {
            let container = self.container_name(element.solid);
            let (structure_placement, height) =
                containers.iter().find(|c| c.0 == container).map_or((site_placement, 0.0), |c| (c.2, c.3));
            let (id, mut report) = self.element(element, structure_placement, height)?;
            report.container = container.clone();
            contained.entry(container).or_default().push(id);
            if element.solid.class != ElementClass::Terrain {
                concrete.push(id);
            }
            elements.push(report);
        }
        for (name, id, _, _) in &containers {
            self.contain(name, *id, contained.remove(name).unwrap_or_default())?;
        }
        self.contain("Site", site, contained.remove("Site").unwrap_or_default())?;
        if !concrete.is_empty() {
            let material = self.f.add(IfcMaterial {
                name: "Concrete".into(),
                description: opts.concrete_class.clone(),
                category: Some("concrete".into()),
            })?;
            // The material's own look, the same style as its bodies (what a viewer shows for the material).
            let style = self.surface_style(ElementClass::Girder)?;
            let styled = self.f.add(IfcStyledItem { item: None, styles: vec![style], name: None })?;
            let representation = self.f.add(IfcStyledRepresentation {
                context_of_items: self.shared.body_context,
                representation_identifier: Some("Style".into()),
                representation_type: Some("Material".into()),
                items: vec![styled],
            })?;
            self.f.add(IfcMaterialDefinitionRepresentation {
                name: None,
                description: None,
                representations: vec![representation],
                represented_material: material,
            })?;
            self.associate_material("concrete", concrete, material)?;
        }
        let project_set = &described.project.property_set;
        self.property_set("project", project, project_set)?;
        let project_report = ObjectReport {
            id: "project".into(),
            name: described.project.name.into(),
            ifc_class: "IfcProject",
            global_id: described.project.global_id.clone(),
            container: String::new(),
            representation: String::new(),
            volume: None,
            property_sets: described.project.property_values(),
        };
        let o = model.frame.origin;
        let (sin, cos) = model.frame.rotation.sin_cos();
        let alignment = self
            .alignment
            .as_ref()
            .map(|(a, _)| AlignmentReport { global_id: self.guid("alignment"), alignment: a.clone() });
        let schema = self.schema.identifier();
        Ok(IfcReport {
            schema,
            project: project_report,
            map_conversion: [o[0], o[1], o[2], cos, sin],
            crs: semantics::crs_name(model.epsg),
            elements,
            alignment,
        })
    }

    /// The spatial structure (storey, bridge part or site) a solid is contained in, by name.
    fn container_name(&self, solid: &Solid) -> String {
        match (solid.class, self.schema) {
            (ElementClass::Girder, _) => STRUCTURES[0].into(),
            (ElementClass::Pier | ElementClass::Foundation, Schema::Ifc4) => STRUCTURES[1].into(),
            (ElementClass::Pier, Schema::Ifc4x3) => pier_part_name(solid.index),
            (ElementClass::Foundation, Schema::Ifc4x3) => FOUNDATION_PART.into(),
            (ElementClass::Terrain | ElementClass::Other, _) => "Site".into(),
        }
    }

    /// IFC4: the bridge as IfcBuilding 'Bridge' with storeys 'Superstructure' and 'Substructure'. Returns
    /// the building, the storeys it aggregates, and every container as (name, instance, placement).
    fn building(&mut self, site_placement: Id) -> R<(Id, Vec<Id>, Vec<Container>)> {
        let building_placement = self.placement(Some(site_placement))?;
        let building = spatial!(
            self,
            IfcBuilding {
                key: "building",
                name: self.model.bridge.clone(),
                object_type: Some("Bridge".into()),
                placement: building_placement,
                elevation_of_ref_height: None,
                elevation_of_terrain: None,
                building_address: None,
            }
        );
        let mut storeys = Vec::new();
        for name in STRUCTURES {
            // Placed at its elevation, so that a tool reading either the placement or Elevation gets the level.
            let elevation = self.elevation_of(name);
            let placement = self.placement_up(Some(building_placement), elevation)?;
            let id = spatial!(
                self,
                IfcBuildingStorey {
                    key: &format!("storey/{name}"),
                    name: name.into(),
                    object_type: None,
                    placement: placement,
                    elevation: Some(elevation),
                }
            );
            storeys.push((name.to_string(), id, placement, elevation));
        }
        Ok((building, storeys.iter().map(|s| s.1).collect(), storeys))
    }

    /// IFC4X3: IfcBridge GIRDER divided vertically (IfcBridgePartTypeEnum, IFC 4.3) into the SUPERSTRUCTURE
    /// (the girder segments: they carry the traffic load structurally, so no DECK part, which the standard
    /// keeps for non-structural traffic-carrying elements), the SUBSTRUCTURE, a COMPLEX of one PIER part per
    /// pier (a LONGITUDINAL division, each containing its pier stem), and, where foundations were fitted,
    /// the FOUNDATION part with the footings. Returns the bridge, the parts it aggregates, and every
    /// container as (name, instance, placement).
    fn bridge(&mut self, site_placement: Id) -> R<(Id, Vec<Id>, Vec<Container>)> {
        let bridge_placement = self.placement(Some(site_placement))?;
        let bridge = spatial!(
            self,
            IfcBridge {
                key: "building",
                name: self.model.bridge.clone(),
                object_type: None,
                placement: bridge_placement,
                predefined_type: Some(Enum("GIRDER")),
            }
        );
        let mut piers: Vec<u32> =
            self.model.solids.iter().filter(|s| s.class == ElementClass::Pier).map(|s| s.index).collect();
        piers.sort_unstable();
        piers.dedup();
        let has_foundation = self.model.solids.iter().any(|s| s.class == ElementClass::Foundation);
        let mut parts = Vec::new();
        for (name, part) in STRUCTURES.into_iter().zip(["SUPERSTRUCTURE", "SUBSTRUCTURE"]) {
            let placement = self.placement(Some(bridge_placement))?;
            let composition = if part == "SUBSTRUCTURE" && !piers.is_empty() { "COMPLEX" } else { "ELEMENT" };
            let id = spatial!(
                self,
                IfcBridgePart {
                    key: &format!("storey/{name}"),
                    name: name.into(),
                    object_type: None,
                    placement: placement,
                    composition: composition,
                    usage_type: Enum("VERTICAL"),
                    predefined_type: Some(Enum(part)),
                }
            );
            parts.push((name.to_string(), id, placement, 0.0));
        }
        let mut pier_parts = Vec::new();
        for index in piers {
            let name = pier_part_name(index);
            let placement = self.placement(Some(parts[1].2))?;
            let id = spatial!(
                self,
                IfcBridgePart {
                    key: &format!("part/pier/{index}"),
                    name: name.clone(),
                    object_type: None,
                    placement: placement,
                    usage_type: Enum("LONGITUDINAL"),
                    predefined_type: Some(Enum("PIER")),
                }
            );
            pier_parts.push((name, id, placement, 0.0));
        }
        if !pier_parts.is_empty() {
            self.aggregate("substructure", parts[1].1, pier_parts.iter().map(|p| p.1).collect())?;
        }
        if has_foundation {
            let placement = self.placement(Some(bridge_placement))?;
            let id = spatial!(
                self,
                IfcBridgePart {
                    key: "part/foundation",
                    name: FOUNDATION_PART.into(),
                    object_type: None,
                    placement: placement,
                    usage_type: Enum("VERTICAL"),
                    predefined_type: Some(Enum("FOUNDATION")),
                }
            );
            parts.push((FOUNDATION_PART.to_string(), id, placement, 0.0));
        }
        let top = parts.iter().map(|p| p.1).collect();
        parts.extend(pier_parts);
        Ok((bridge, top, parts))
    }

    /// The element with its body, placement (back at the local origin from a container placed `height` up)
    /// and property sets.
    fn element(&mut self, element: &DescribedSolid, container_placement: Id, height: f64) -> R<(Id, ObjectReport)> {
        let solid = element.solid;
        let placement = self.placement_up(Some(container_placement), -height)?;
        let (item, representation) = self.body(solid)?;
        let style = self.surface_style(solid.class)?;
        self.f.add(IfcStyledItem { item: Some(item), styles: vec![style], name: None })?;
        let rep = self.f.add(IfcShapeRepresentation {
            context_of_items: self.shared.body_context,
            representation_identifier: Some("Body".into()),
            representation_type: Some(representation.into()),
            items: vec![item],
        })?;
        // One representation: a second one, whatever its identifier, is meshed too by both IfcOpenShell 0.9
        // and web-ifc 0.0.81 (measured), so a product would be drawn twice (see ifc43.rs on the sweep).
        let representations = vec![rep];
        let shape = self.f.add(IfcProductDefinitionShape { name: None, description: None, representations })?;
        let class = element.class;
        let name = Some(element.name.to_string());
        let object_type = class.object_type.map(String::from);
        let predefined_type = Some(Enum(class.predefined_type));
        let (object_placement, representation_id, tag) = (Some(placement), Some(shape), Some(solid.id.clone()));
        macro_rules! product {
            ($t:ident) => {
                self.f.add($t {
                    global_id: element.global_id.clone(),
                    owner_history: None,
                    name,
                    description: None,
                    object_type,
                    object_placement,
                    representation: representation_id,
                    tag,
                    predefined_type,
                })?
            };
        }
        let id = match solid.class {
            ElementClass::Girder => product!(IfcBeam),
            ElementClass::Pier => product!(IfcColumn),
            ElementClass::Foundation => product!(IfcFooting),
            ElementClass::Terrain => product!(IfcGeographicElement),
            ElementClass::Other => product!(IfcBuildingElementProxy),
        };
        for set in &element.property_sets {
            self.property_set(&solid.id, id, set)?;
        }
        if let Some(set) = &element.quantity_set {
            self.quantity_set(&solid.id, id, set)?;
        }
        let report = ObjectReport {
            id: solid.id.clone(),
            name: element.name.into(),
            ifc_class: class.entity,
            global_id: element.global_id.clone(),
            container: String::new(),
            representation: representation.into(),
            volume: solid.quantities.volume,
            property_sets: element.property_values(),
        };
        Ok((id, report))
    }

    /// The body item and its representation type. Meshes are checked again here ([`checked_mesh`]): a
    /// [`Model`] can be built by hand.
    fn body(&mut self, solid: &Solid) -> R<(Id, &'static str)> {
        let mesh = checked_mesh(solid).map_err(StepError)?;
        let body = &solid.body;
        match body {
            Body::Loft(_) | Body::Surface { .. } => {
                // The terrain without edges under 2 mm or slivers under 1° (Revit drops the former).
                let coordinates = self.point_list(mesh.vertices.clone())?;
                let coord_index: Vec<[u32; 3]> = mesh.triangles.iter().map(|t| t.map(|i| i + 1)).collect();
                let closed = Some(matches!(body, Body::Loft(_)));
                let item = if self.schema == Schema::Ifc4x3 && matches!(body, Body::Surface { .. }) {
                    // Filled triangles are interpolated surface, not holes or voids: flag 0 (no breaklines).
                    let flags = vec![0; coord_index.len()];
                    self.f.add(IfcTriangulatedIrregularNetwork {
                        coordinates,
                        normals: None,
                        closed,
                        coord_index,
                        pn_index: None,
                        flags,
                    })?
                } else {
                    self.f.add(IfcTriangulatedFaceSet {
                        coordinates,
                        normals: None,
                        closed,
                        coord_index,
                        pn_index: None,
                    })?
                };
                Ok((item, "Tessellation"))
            }
            Body::Cylinder { cylinder, .. } => {
                let profile = self.f.add(IfcCircleProfileDef {
                    profile_type: Enum("AREA"),
                    profile_name: Some(format!("Circle r={:.3} m", cylinder.radius)),
                    position: None,
                    radius: cylinder.radius,
                })?;
                let base = self.f.add(IfcCartesianPoint { coordinates: cylinder.base.to_vec() })?;
                let position = self.f.add(IfcAxis2Placement3D { location: base, axis: None, ref_direction: None })?;
                let item = self.f.add(IfcExtrudedAreaSolid {
                    swept_area: profile,
                    position: Some(position),
                    extruded_direction: self.shared.z,
                    depth: cylinder.height,
                })?;
                Ok((item, "SweptSolid"))
            }
        }
    }

    /// An IfcCartesianPointList3D (4.3 adds TagList, written unset).
    fn point_list(&mut self, coord_list: Vec<[f64; 3]>) -> R<Id> {
        match self.schema {
            Schema::Ifc4 => self.f.add(IfcCartesianPointList3D { coord_list }),
            Schema::Ifc4x3 => self.f.add(IfcCartesianPointList3DX3 { coord_list, tag_list: None }),
        }
    }

    /// The IfcSurfaceStyle of a class's appearance (the glTF / USD material's colour, written as display
    /// sRGB as IFC colours are), created on first use: rendering with the surface colour, opaque; both sides
    /// for the open terrain surface, the outside for the closed solids.
    fn surface_style(&mut self, class: ElementClass) -> R<Id> {
        let (name, linear, double_sided) = crate::model::semantics::appearance(class);
        if let Some(&id) = self.shared.styles.get(name) {
            return Ok(id);
        }
        let [red, green, blue] = linear.map(crate::model::semantics::linear_to_srgb);
        let colour = self.f.add(IfcColourRgb { name: Some(name.into()), red, green, blue })?;
        let rendering = self.f.add(IfcSurfaceStyleRendering {
            surface_colour: colour,
            transparency: Some(0.0),
            diffuse_colour: None,
            transmission_colour: None,
            diffuse_transmission_colour: None,
            reflection_colour: None,
            specular_colour: None,
            specular_highlight: None,
            reflectance_method: Enum("NOTDEFINED"),
        })?;
        let side = Enum(if double_sided { "BOTH" } else { "POSITIVE" });
        let id = self.f.add(IfcSurfaceStyle { name: Some(name.into()), side, styles: vec![rendering] })?;
        self.shared.styles.insert(name, id);
        Ok(id)
    }

    fn status_enumeration(&mut self) -> R<Id> {
        if let Some(id) = self.shared.status_enum {
            return Ok(id);
        }
        let enumeration_values = ELEMENT_STATUS.iter().map(|s| Measure::Label((*s).into())).collect();
        let id = self.f.add(IfcPropertyEnumeration {
            name: "PEnum_ElementStatus".into(),
            enumeration_values,
            unit: None,
        })?;
        self.shared.status_enum = Some(id);
        Ok(id)
    }

    /// Writes `set` as an IfcPropertySet of the object `owner` (GlobalIds keyed by `owner_key`).
    fn property_set(&mut self, owner_key: &str, owner: Id, set: &PropertySet) -> R<()> {
        let mut ids = Vec::with_capacity(set.properties.len());
        for p in &set.properties {
            let id = match p {
                Property::Single(n, v) => self.f.add(IfcPropertySingleValue {
                    name: (*n).into(),
                    description: None,
                    nominal_value: Some(v.clone()),
                    unit: None,
                })?,
                Property::Status(v) => {
                    let reference = self.status_enumeration()?;
                    self.f.add(IfcPropertyEnumeratedValue {
                        name: "Status".into(),
                        description: None,
                        enumeration_values: Some(vec![Measure::Label((*v).into())]),
                        enumeration_reference: Some(reference),
                    })?
                }
            };
            ids.push(id);
        }
        let global_id = self.guid(&format!("{owner_key}/pset/{}", set.name));
        let id = self.f.add(IfcPropertySet {
            global_id,
            owner_history: None,
            name: Some(set.name.into()),
            description: None,
            has_properties: ids,
        })?;
        self.define(owner_key, owner, set.name, id)
    }

    /// Writes `set` as an IfcElementQuantity of the element `owner` (GlobalIds keyed by `owner_key`).
    fn quantity_set(&mut self, owner_key: &str, owner: Id, set: &QuantitySet) -> R<()> {
        let mut ids = Vec::with_capacity(set.quantities.len());
        for q in &set.quantities {
            let id = match *q {
                Quantity::Length(n, v) => self.f.add(IfcQuantityLength {
                    name: n.into(),
                    description: None,
                    unit: None,
                    length_value: v,
                    formula: None,
                })?,
                Quantity::Area(n, v) => self.f.add(IfcQuantityArea {
                    name: n.into(),
                    description: None,
                    unit: None,
                    area_value: v,
                    formula: None,
                })?,
                Quantity::Volume(n, v) => self.f.add(IfcQuantityVolume {
                    name: n.into(),
                    description: None,
                    unit: None,
                    volume_value: v,
                    formula: None,
                })?,
            };
            ids.push(id);
        }
        let global_id = self.guid(&format!("{owner_key}/qto/{}", set.name));
        let method_of_measurement = Some("Computed by asbuilt from the modelled solid".into());
        let id = self.f.add(IfcElementQuantity {
            global_id,
            owner_history: None,
            name: Some(set.name.into()),
            description: None,
            method_of_measurement,
            quantities: ids,
        })?;
        self.define(owner_key, owner, set.name, id)
    }
}
