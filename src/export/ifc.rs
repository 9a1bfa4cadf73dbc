//! IFC4 ADD2 TC1 (Reference View) export of a [`Model`].
//!
//! IFC4 has no bridge classes, so the spatial structure is the one importers expect (ifc-notes, design
//! table): IfcProject → IfcSite (terrain contained here) → IfcBuilding (the bridge, ObjectType 'Bridge') →
//! IfcBuildingStorey 'Superstructure' (girder segments, IfcBeam) and 'Substructure' (piers, IfcColumn;
//! foundations, IfcFooting). All placements are at the local origin; the projected offset and rotation are
//! written once, in IfcMapConversion to an IfcProjectedCRS — never the large coordinates twice.
//!
//! Bodies are IfcTriangulatedFaceSet ('Tessellation'), or an IfcExtrudedAreaSolid of an IfcCircleProfileDef
//! ('SweptSolid') for an exact cylinder; every mesh has passed the model checks (closed, outward, no
//! slivers or duplicates). Information: Pset_*Common, Pset_ConcreteElementGeneral, Qto_*BaseQuantities from
//! the solids, IfcMaterial 'Concrete', and the 'Asbuilt_Fit' / 'Asbuilt_Project' sets (not `Pset_`, which
//! is reserved) with provenance and fit quality. [`Ifc4::document`] returns the text together with a
//! [`Report`] of every value written, so tests can read the file back and compare.

use super::Exporter;
use super::entities::*;
use super::guid;
use super::step::{Derived, Enum, Header, Id, StepError, StepFile};
use crate::element::ElementClass;
use crate::model::mesh::Kind;
use crate::model::{Body, Model, Solid};
use crate::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// What goes into the file besides the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// FILE_NAME time stamp (ISO 8601); fixed by the caller so the same input gives the same bytes.
    pub time_stamp: String,
    /// Concrete strength class for Pset_ConcreteElementGeneral; `None` when not known.
    pub concrete_class: Option<String>,
    /// The elements file the model came from (project provenance).
    pub source: String,
    /// Deviation results by element id, written as 'Asbuilt_Deviation' (empty until inspected).
    pub deviations: BTreeMap<String, Deviation>,
}

/// One element's deviation of the scan from the model (`asbuilt inspect`), in metres and ratios.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deviation {
    /// Name of the tolerance class ("NPRA R762 class B").
    pub tolerance_class: String,
    /// ± tolerance, m.
    pub tolerance: f64,
    /// Points compared.
    pub points: u64,
    pub mean: f64,
    pub rms: f64,
    pub std_dev: f64,
    pub min: f64,
    pub max: f64,
    /// Shares of the compared points within, above and below the tolerance.
    pub in_tolerance: f64,
    pub over_tolerance: f64,
    pub under_tolerance: f64,
}

/// The IFC4 ADD2 TC1 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Ifc4 {
    pub options: Options,
}

impl Exporter for Ifc4 {
    fn format(&self) -> &'static str {
        "ifc4"
    }
    fn extension(&self) -> &'static str {
        "ifc"
    }
    fn export(&self, model: &Model, path: &Path) -> Result<()> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (text, _) = self.document(model, &name).map_err(|e| Error::Usage(format!("{}: cannot encode IFC: {e}", path.display())))?;
        crate::cloud::io::atomic::write_bytes(path, text.as_bytes())
    }
}

/// Every value written per object, as IfcOpenShell reads it back.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub schema: &'static str,
    pub project: ObjectReport,
    /// Eastings, northings, orthogonal height, x axis abscissa and ordinate of IfcMapConversion.
    pub map_conversion: [f64; 5],
    pub crs: String,
    pub elements: Vec<ObjectReport>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectReport {
    pub id: String,
    pub name: String,
    pub ifc_class: &'static str,
    pub global_id: String,
    /// Containing storey or site.
    pub container: String,
    /// Body representation type ('Tessellation', 'SweptSolid').
    pub representation: String,
    pub volume: Option<f64>,
    /// Property and quantity sets: name → property → value (enumerations as lists).
    pub property_sets: BTreeMap<String, BTreeMap<String, serde_json::Value>>,
}

/// A property as written.
enum Prop {
    Single(&'static str, Measure),
    /// Pset_*Common.Status: one value of PEnum_ElementStatus.
    Status(&'static str),
}

enum Quantity {
    Length(&'static str, f64),
    Area(&'static str, f64),
    Volume(&'static str, f64),
}

/// PEnum_ElementStatus (IFC4).
const ELEMENT_STATUS: [&str; 6] = ["NEW", "EXISTING", "DEMOLISH", "TEMPORARY", "OTHER", "NOTKNOWN"];

/// The instances every element refers to.
struct Shared {
    body_context: Id,
    identity: Id,
    z: Id,
    status_enum: Option<Id>,
}

/// One document being written.
struct Doc<'a> {
    f: StepFile,
    model: &'a Model,
    shared: Shared,
}

type R<T> = std::result::Result<T, StepError>;

impl Ifc4 {
    /// The file text (named `file_name` in its header) and the report of what it holds.
    pub fn document(&self, model: &Model, file_name: &str) -> R<(String, Report)> {
        let header = Header {
            description: vec!["ViewDefinition [ReferenceView_V1.2]".into()],
            implementation_level: "2;1".into(),
            name: file_name.into(),
            time_stamp: self.options.time_stamp.clone(),
            author: vec!["asbuilt".into()],
            organization: vec![String::new()],
            preprocessor_version: format!("asbuilt {}", crate::VERSION),
            originating_system: format!("asbuilt {}", crate::VERSION),
            authorization: String::new(),
            schema: vec!["IFC4".into()],
        };
        let mut f = StepFile::new(header);
        let (context, shared, units) = write_contexts(&mut f, model)?;
        let mut doc = Doc { f, model, shared };
        let report = doc.write(&self.options, context, units)?;
        Ok((doc.f.finish(), report))
    }
}

/// Units, the 'Model' context with its 'Body' subcontext, the georeferencing. Returns the context, the
/// shared instances and the unit assignment.
fn write_contexts(f: &mut StepFile, model: &Model) -> R<(Id, Shared, Id)> {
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
    let body_context = f.add(IfcGeometricRepresentationSubContext {
        context_identifier: Some("Body".into()),
        context_type: Some("Model".into()),
        coordinate_space_dimension: Derived,
        precision: Derived,
        world_coordinate_system: Derived,
        true_north: Derived,
        parent_context: context,
        target_scale: None,
        target_view: Enum("MODEL_VIEW"),
        user_defined_target_view: None,
    })?;
    let crs = f.add(IfcProjectedCRS {
        name: crs_name(model.epsg),
        description: Some(if model.epsg > 0 { "Projected coordinates of the scans".into() } else { "Projected coordinates of the scans; EPSG code not configured".into() }),
        geodetic_datum: None,
        vertical_datum: None,
        map_projection: None,
        map_zone: None,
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
    let z = f.add(IfcDirection { direction_ratios: vec![0.0, 0.0, 1.0] })?;
    Ok((context, Shared { body_context, identity, z, status_enum: None }, units))
}

/// ISO 8601 UTC date and time of a Unix time (civil-from-days, proleptic Gregorian).
pub fn iso8601(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn crs_name(epsg: u32) -> String {
    if epsg > 0 { format!("EPSG:{epsg}") } else { "unknown".into() }
}

/// IFC class, predefined type and (for USERDEFINED) object type of a solid.
fn ifc_class(c: ElementClass) -> (&'static str, &'static str, Option<&'static str>) {
    match c {
        ElementClass::Girder => ("IfcBeam", "USERDEFINED", Some("GIRDER_SEGMENT")),
        ElementClass::Pier => ("IfcColumn", "COLUMN", None),
        ElementClass::Foundation => ("IfcFooting", "PAD_FOOTING", None),
        ElementClass::Terrain => ("IfcGeographicElement", "TERRAIN", None),
    }
}

impl Doc<'_> {
    fn guid(&self, key: &str) -> String {
        guid::derive(&self.model.bridge, key)
    }

    fn placement(&mut self, relative_to: Option<Id>) -> R<Id> {
        let relative_placement = self.shared.identity;
        self.f.add(IfcLocalPlacement { placement_rel_to: relative_to, relative_placement })
    }

    fn aggregate(&mut self, key: &str, parent: Id, children: Vec<Id>) -> R<()> {
        let global_id = self.guid(&format!("rel/aggregates/{key}"));
        self.f.add(IfcRelAggregates { global_id, owner_history: None, name: None, description: None, relating_object: parent, related_objects: children })?;
        Ok(())
    }

    fn contain(&mut self, key: &str, structure: Id, elements: Vec<Id>) -> R<()> {
        if elements.is_empty() {
            return Ok(());
        }
        let global_id = self.guid(&format!("rel/contained/{key}"));
        self.f.add(IfcRelContainedInSpatialStructure { global_id, owner_history: None, name: None, description: None, related_elements: elements, relating_structure: structure })?;
        Ok(())
    }

    fn write(&mut self, opts: &Options, context: Id, units: Id) -> R<Report> {
        let model = self.model;
        let project_guid = self.guid("project");
        let project = self.f.add(IfcProject {
            global_id: project_guid.clone(),
            owner_history: None,
            name: Some(model.bridge.clone()),
            description: Some("As-built model from terrestrial laser scans".into()),
            object_type: None,
            long_name: None,
            phase: Some("As built".into()),
            representation_contexts: Some(vec![context]),
            units_in_context: Some(units),
        })?;
        let site_placement = self.placement(None)?;
        let site = self.f.add(IfcSite {
            global_id: self.guid("site"),
            owner_history: None,
            name: Some("Site".into()),
            description: None,
            object_type: None,
            object_placement: Some(site_placement),
            representation: None,
            long_name: None,
            composition_type: Some(Enum("ELEMENT")),
            ref_latitude: None,
            ref_longitude: None,
            ref_elevation: Some(model.frame.origin[2]),
            land_title_number: None,
            site_address: None,
        })?;
        let building_placement = self.placement(Some(site_placement))?;
        let building = self.f.add(IfcBuilding {
            global_id: self.guid("building"),
            owner_history: None,
            name: Some(model.bridge.clone()),
            description: None,
            object_type: Some("Bridge".into()),
            object_placement: Some(building_placement),
            representation: None,
            long_name: None,
            composition_type: Some(Enum("ELEMENT")),
            elevation_of_ref_height: None,
            elevation_of_terrain: None,
            building_address: None,
        })?;
        let mut storeys = Vec::new();
        for name in ["Superstructure", "Substructure"] {
            let placement = self.placement(Some(building_placement))?;
            let id = self.f.add(IfcBuildingStorey {
                global_id: self.guid(&format!("storey/{name}")),
                owner_history: None,
                name: Some(name.into()),
                description: None,
                object_type: None,
                object_placement: Some(placement),
                representation: None,
                long_name: None,
                composition_type: Some(Enum("ELEMENT")),
                elevation: Some(0.0),
            })?;
            storeys.push((name, id, placement));
        }
        self.aggregate("project", project, vec![site])?;
        self.aggregate("site", site, vec![building])?;
        self.aggregate("building", building, storeys.iter().map(|s| s.1).collect())?;

        let mut contained: BTreeMap<&str, Vec<Id>> = BTreeMap::new();
        let mut concrete = Vec::new();
        let mut elements = Vec::new();
        for solid in &model.solids {
            let (container, structure_placement) = match solid.class {
                ElementClass::Girder => ("Superstructure", storeys[0].2),
                ElementClass::Pier | ElementClass::Foundation => ("Substructure", storeys[1].2),
                ElementClass::Terrain => ("Site", site_placement),
            };
            let (id, mut report) = self.element(solid, structure_placement, opts)?;
            report.container = container.into();
            contained.entry(container).or_default().push(id);
            if solid.class != ElementClass::Terrain {
                concrete.push(id);
            }
            elements.push(report);
        }
        for (name, id, _) in &storeys {
            self.contain(name, *id, contained.remove(name).unwrap_or_default())?;
        }
        self.contain("Site", site, contained.remove("Site").unwrap_or_default())?;
        if !concrete.is_empty() {
            let material = self.f.add(IfcMaterial { name: "Concrete".into(), description: opts.concrete_class.clone(), category: Some("concrete".into()) })?;
            let global_id = self.guid("rel/material/concrete");
            self.f.add(IfcRelAssociatesMaterial { global_id, owner_history: None, name: None, description: None, related_objects: concrete, relating_material: material })?;
        }
        let mut project_report = ObjectReport {
            id: "project".into(),
            name: model.bridge.clone(),
            ifc_class: "IfcProject",
            global_id: project_guid,
            container: String::new(),
            representation: String::new(),
            volume: None,
            property_sets: BTreeMap::new(),
        };
        let project_props = vec![
            Prop::Single("ToolVersion", Measure::Label(crate::VERSION.into())),
            Prop::Single("ElementsFile", Measure::Text(opts.source.clone())),
            Prop::Single("ElementCount", Measure::Integer(model.solids.len() as i64)),
            Prop::Single("CoordinateReferenceSystem", Measure::Label(crs_name(model.epsg))),
        ];
        self.property_set("project", project, "Asbuilt_Project", project_props, &mut project_report)?;
        let o = model.frame.origin;
        let (sin, cos) = model.frame.rotation.sin_cos();
        Ok(Report { schema: "IFC4", project: project_report, map_conversion: [o[0], o[1], o[2], cos, sin], crs: crs_name(model.epsg), elements })
    }

    /// The element with its body, placement and property sets.
    fn element(&mut self, solid: &Solid, container_placement: Id, opts: &Options) -> R<(Id, ObjectReport)> {
        let placement = self.placement(Some(container_placement))?;
        let (item, representation) = self.body(&solid.id, &solid.body)?;
        let rep = self.f.add(IfcShapeRepresentation {
            context_of_items: self.shared.body_context,
            representation_identifier: Some("Body".into()),
            representation_type: Some(representation.into()),
            items: vec![item],
        })?;
        let shape = self.f.add(IfcProductDefinitionShape { name: None, description: None, representations: vec![rep] })?;
        let (class, predefined, object_type) = ifc_class(solid.class);
        let global_id = self.guid(&solid.id);
        let name = Some(solid.name.clone());
        let object_type = object_type.map(String::from);
        let predefined_type = Some(Enum(predefined));
        let (object_placement, representation_id, tag) = (Some(placement), Some(shape), Some(solid.id.clone()));
        macro_rules! product {
            ($t:ident) => {
                self.f.add($t {
                    global_id: global_id.clone(),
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
        };
        let mut report = ObjectReport {
            id: solid.id.clone(),
            name: solid.name.clone(),
            ifc_class: class,
            global_id,
            container: String::new(),
            representation: representation.into(),
            volume: solid.quantities.volume,
            property_sets: BTreeMap::new(),
        };
        for (name, props) in property_sets(solid, opts) {
            self.property_set(&solid.id, id, name, props, &mut report)?;
        }
        if let Some((name, quantities)) = quantity_set(solid) {
            self.quantity_set(&solid.id, id, name, quantities, &mut report)?;
        }
        Ok((id, report))
    }

    /// The body item and its representation type. Meshes are checked again here (closed and outward,
    /// no slivers or duplicates): a [`Model`] can be built by hand, and IfcOpenShell reports 0 m³ for a
    /// mixed-orientation shell without any error.
    fn body(&mut self, id: &str, body: &Body) -> R<(Id, &'static str)> {
        let kind = if matches!(body, Body::Surface { .. }) { Kind::Surface } else { Kind::Solid };
        body.mesh().check(kind).map_err(|e| StepError(format!("{id}: {e}")))?;
        match body {
            Body::Loft(mesh) | Body::Surface { mesh, .. } => {
                let coordinates = self.f.add(IfcCartesianPointList3D { coord_list: mesh.vertices.clone() })?;
                let coord_index = mesh.triangles.iter().map(|t| t.map(|i| i + 1)).collect();
                let closed = Some(matches!(body, Body::Loft(_)));
                let item = self.f.add(IfcTriangulatedFaceSet { coordinates, normals: None, closed, coord_index, pn_index: None })?;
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
                let item = self.f.add(IfcExtrudedAreaSolid { swept_area: profile, position: Some(position), extruded_direction: self.shared.z, depth: cylinder.height })?;
                Ok((item, "SweptSolid"))
            }
        }
    }

    fn status_enumeration(&mut self) -> R<Id> {
        if let Some(id) = self.shared.status_enum {
            return Ok(id);
        }
        let enumeration_values = ELEMENT_STATUS.iter().map(|s| Measure::Label((*s).into())).collect();
        let id = self.f.add(IfcPropertyEnumeration { name: "PEnum_ElementStatus".into(), enumeration_values, unit: None })?;
        self.shared.status_enum = Some(id);
        Ok(id)
    }

    fn property_set(&mut self, owner_key: &str, owner: Id, name: &str, props: Vec<Prop>, report: &mut ObjectReport) -> R<()> {
        let mut ids = Vec::with_capacity(props.len());
        let values = report.property_sets.entry(name.into()).or_default();
        for p in props {
            let id = match p {
                Prop::Single(n, v) => {
                    values.insert(n.into(), v.json());
                    self.f.add(IfcPropertySingleValue { name: n.into(), description: None, nominal_value: Some(v), unit: None })?
                }
                Prop::Status(v) => {
                    values.insert("Status".into(), serde_json::json!([v]));
                    let reference = self.status_enumeration()?;
                    self.f.add(IfcPropertyEnumeratedValue {
                        name: "Status".into(),
                        description: None,
                        enumeration_values: Some(vec![Measure::Label(v.into())]),
                        enumeration_reference: Some(reference),
                    })?
                }
            };
            ids.push(id);
        }
        let global_id = self.guid(&format!("{owner_key}/pset/{name}"));
        let set = self.f.add(IfcPropertySet { global_id, owner_history: None, name: Some(name.into()), description: None, has_properties: ids })?;
        self.define(owner_key, owner, name, set)
    }

    fn quantity_set(&mut self, owner_key: &str, owner: Id, name: &str, quantities: Vec<Quantity>, report: &mut ObjectReport) -> R<()> {
        let mut ids = Vec::with_capacity(quantities.len());
        let values = report.property_sets.entry(name.into()).or_default();
        for q in quantities {
            let id = match q {
                Quantity::Length(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityLength { name: n.into(), description: None, unit: None, length_value: v, formula: None })?
                }
                Quantity::Area(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityArea { name: n.into(), description: None, unit: None, area_value: v, formula: None })?
                }
                Quantity::Volume(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityVolume { name: n.into(), description: None, unit: None, volume_value: v, formula: None })?
                }
            };
            ids.push(id);
        }
        let global_id = self.guid(&format!("{owner_key}/qto/{name}"));
        let method_of_measurement = Some("Computed by asbuilt from the modelled solid".into());
        let set = self.f.add(IfcElementQuantity { global_id, owner_history: None, name: Some(name.into()), description: None, method_of_measurement, quantities: ids })?;
        self.define(owner_key, owner, name, set)
    }

    fn define(&mut self, owner_key: &str, owner: Id, name: &str, set: Id) -> R<()> {
        let global_id = self.guid(&format!("{owner_key}/rel/{name}"));
        self.f.add(IfcRelDefinesByProperties { global_id, owner_history: None, name: None, description: None, related_objects: vec![owner], relating_property_definition: set })?;
        Ok(())
    }
}

/// Standard and asbuilt property sets of a solid.
fn property_sets(s: &Solid, opts: &Options) -> Vec<(&'static str, Vec<Prop>)> {
    let common = |load_bearing: bool| {
        vec![
            Prop::Single("Reference", Measure::Identifier(s.id.clone())),
            Prop::Status("EXISTING"),
            Prop::Single("LoadBearing", Measure::Boolean(load_bearing)),
            Prop::Single("IsExternal", Measure::Boolean(true)),
        ]
    };
    let mut sets = Vec::new();
    match s.class {
        ElementClass::Girder => sets.push(("Pset_BeamCommon", common(true))),
        ElementClass::Pier => sets.push(("Pset_ColumnCommon", common(true))),
        ElementClass::Foundation => {
            let mut c = common(true);
            c.pop(); // Pset_FootingCommon has no IsExternal
            sets.push(("Pset_FootingCommon", c));
        }
        ElementClass::Terrain => {}
    }
    if s.class != ElementClass::Terrain
        && let Some(class) = opts.concrete_class.as_ref().filter(|c| !c.is_empty())
    {
        sets.push(("Pset_ConcreteElementGeneral", vec![Prop::Single("StrengthClass", Measure::Label(class.clone()))]));
    }
    sets.push(("Asbuilt_Fit", fit_properties(s)));
    if let Some(d) = opts.deviations.get(&s.id) {
        sets.push(("Asbuilt_Deviation", deviation_properties(d)));
    }
    sets
}

/// The deviation results of an inspected element.
fn deviation_properties(d: &Deviation) -> Vec<Prop> {
    vec![
        Prop::Single("ToleranceClass", Measure::Label(d.tolerance_class.clone())),
        Prop::Single("Tolerance", Measure::LengthMeasure(d.tolerance)),
        Prop::Single("PointsCompared", Measure::Integer(d.points as i64)),
        Prop::Single("MeanDeviation", Measure::LengthMeasure(d.mean)),
        Prop::Single("RmsDeviation", Measure::LengthMeasure(d.rms)),
        Prop::Single("StdDevDeviation", Measure::LengthMeasure(d.std_dev)),
        Prop::Single("MinDeviation", Measure::LengthMeasure(d.min)),
        Prop::Single("MaxDeviation", Measure::LengthMeasure(d.max)),
        Prop::Single("InToleranceShare", Measure::RatioMeasure(d.in_tolerance)),
        Prop::Single("OverToleranceShare", Measure::RatioMeasure(d.over_tolerance)),
        Prop::Single("UnderToleranceShare", Measure::RatioMeasure(d.under_tolerance)),
    ]
}

/// Provenance and fit quality: where the element came from and how well it was fitted.
fn fit_properties(s: &Solid) -> Vec<Prop> {
    let q = &s.quality;
    let sources: Vec<String> = s.provenance.sources.iter().map(|p| p.display().to_string()).collect();
    let mut props = vec![
        Prop::Single("SourceFiles", Measure::Text(sources.join("; "))),
        Prop::Single("FitMethod", Measure::Text(s.provenance.method.clone())),
        Prop::Single("PointsUsed", Measure::Integer(q.points_used as i64)),
        Prop::Single("ResidualRms", Measure::LengthMeasure(q.residual_rms)),
    ];
    if s.class != ElementClass::Terrain {
        props.extend([
            Prop::Single("SlicesTotal", Measure::Integer(q.slices_total.into())),
            Prop::Single("SlicesUsed", Measure::Integer(q.slices_used.into())),
            Prop::Single("SlicesDropped", Measure::Integer(q.dropped.len() as i64)),
            Prop::Single("InferredVertexShare", Measure::RatioMeasure(q.inferred_share)),
        ]);
    }
    if let Some(spacing) = s.slice_spacing.filter(|d| *d > 0.0) {
        props.push(Prop::Single("SliceSpacing", Measure::PositiveLengthMeasure(spacing)));
    }
    if let Body::Surface { filled, .. } = &s.body {
        let share = filled.iter().filter(|f| **f).count() as f64 / filled.len().max(1) as f64;
        props.push(Prop::Single("FilledTriangleShare", Measure::RatioMeasure(share)));
        props.push(Prop::Single("SurfaceArea", Measure::AreaMeasure(s.quantities.gross_surface_area)));
    }
    if !q.dropped.is_empty() {
        let d: Vec<String> = q.dropped.iter().map(|d| format!("{:.3} m: {}", d.station, d.reason)).collect();
        props.push(Prop::Single("DroppedSlices", Measure::Text(d.join("; "))));
    }
    if !q.warnings.is_empty() {
        props.push(Prop::Single("Warnings", Measure::Text(q.warnings.join("; "))));
    }
    props
}

/// Qto_*BaseQuantities from the solid (none for terrain).
fn quantity_set(s: &Solid) -> Option<(&'static str, Vec<Quantity>)> {
    let q = &s.quantities;
    let volume = q.volume?;
    let mut items = vec![Quantity::Length("Length", q.length)];
    let name = match s.class {
        ElementClass::Girder => "Qto_BeamBaseQuantities",
        ElementClass::Pier => "Qto_ColumnBaseQuantities",
        ElementClass::Foundation => "Qto_FootingBaseQuantities",
        ElementClass::Terrain => return None,
    };
    if let (Some(w), Some(h)) = (q.width, q.height) {
        items.push(Quantity::Length("Width", w));
        items.push(Quantity::Length("Height", h));
    }
    if let Some(a) = q.cross_section_area {
        items.push(Quantity::Area("CrossSectionArea", a));
    }
    items.push(Quantity::Area("OuterSurfaceArea", q.outer_surface_area));
    items.push(Quantity::Area("GrossSurfaceArea", q.gross_surface_area));
    if s.class != ElementClass::Foundation {
        items.push(Quantity::Area("NetSurfaceArea", q.gross_surface_area));
    }
    items.push(Quantity::Volume("GrossVolume", volume));
    items.push(Quantity::Volume("NetVolume", volume));
    Some((name, items))
}
