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
//! slivers or duplicates). Information: Pset_*Common, Pset_ConcreteElementGeneral, Qto_*BaseQuantities from
//! the solids, IfcMaterial 'Concrete', and the 'Asbuilt_Fit' / 'Asbuilt_Project' sets (not `Pset_`, which
//! is reserved) with provenance and fit quality. [`Ifc4::document`] returns the text together with a
//! [`Report`] of every value written, so tests can read the file back and compare.

use super::alignment::Alignment;
use super::entities::*;
use super::guid;
use super::step::{Derived, Enum, Header, Id, StepError, StepFile};
use crate::base::mesh::Kind;
use crate::element::ElementClass;
use crate::model::Exporter;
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

impl Options {
    /// What a configuration asks the file to carry besides the model, for the model read from `source`:
    /// every command that writes IFC (`run`, `export`) builds its options here. `stamp_time` writes the
    /// current time (else `SOURCE_DATE_EPOCH` or the epoch, so the same input gives the same bytes); the
    /// deviations are empty until an inspection fills them.
    pub fn from_config(cfg: &crate::config::Config, source: impl Into<String>, stamp_time: bool) -> Options {
        Options {
            time_stamp: time_stamp(stamp_time),
            concrete_class: Some(cfg.project.concrete_class.clone()).filter(|c| !c.is_empty()),
            source: source.into(),
            deviations: BTreeMap::new(),
        }
    }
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

/// The IFC schema written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Schema {
    /// IFC4 ADD2 TC1, Reference View (the default: what every importer reads).
    #[default]
    Ifc4,
    /// IFC4X3 ADD2 (ISO 16739-1:2024), with bridge classes and the alignment.
    Ifc4x3,
}

impl Schema {
    /// The FILE_SCHEMA identifier.
    pub fn identifier(self) -> &'static str {
        match self {
            Schema::Ifc4 => "IFC4",
            Schema::Ifc4x3 => "IFC4X3_ADD2",
        }
    }
}

impl std::str::FromStr for Schema {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Schema, String> {
        match s.to_ascii_uppercase().as_str() {
            "IFC4" => Ok(Schema::Ifc4),
            "IFC4X3" | "IFC4X3_ADD2" => Ok(Schema::Ifc4x3),
            _ => Err(format!("unknown IFC schema '{s}' (use IFC4 or IFC4X3)")),
        }
    }
}

/// The IFC4 ADD2 TC1 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Ifc4 {
    pub options: Options,
}

/// The IFC4X3 ADD2 exporter.
#[derive(Debug, Clone, PartialEq)]
pub struct Ifc4x3 {
    pub options: Options,
}

/// The exporter of `schema`.
pub fn exporter(schema: Schema, options: Options) -> Box<dyn Exporter> {
    match schema {
        Schema::Ifc4 => Box::new(Ifc4 { options }),
        Schema::Ifc4x3 => Box::new(Ifc4x3 { options }),
    }
}

fn export_file(schema: Schema, options: &Options, model: &Model, path: &Path) -> Result<()> {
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
pub struct Report {
    /// FILE_SCHEMA ("IFC4", "IFC4X3_ADD2").
    pub schema: &'static str,
    pub project: ObjectReport,
    /// Eastings, northings, orthogonal height, x axis abscissa and ordinate of IfcMapConversion.
    pub map_conversion: [f64; 5],
    pub crs: String,
    pub elements: Vec<ObjectReport>,
    /// IFC4X3: the girder alignment written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alignment: Option<AlignmentReport>,
}

/// The alignment as written (local coordinates, m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlignmentReport {
    pub global_id: String,
    #[serde(flatten)]
    pub alignment: Alignment,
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

/// PEnum_ElementStatus (IFC4).
const ELEMENT_STATUS: [&str; 6] = ["NEW", "EXISTING", "DEMOLISH", "TEMPORARY", "OTHER", "NOTKNOWN"];

/// The instances every element refers to.
pub(super) struct Shared {
    pub(super) body_context: Id,
    /// IFC4X3: the 'Axis' subcontext of the alignment curves.
    pub(super) axis_context: Option<Id>,
    identity: Id,
    z: Id,
    status_enum: Option<Id>,
    /// IfcSurfaceStyle per appearance name ("Concrete", "Terrain"), created on first use.
    styles: BTreeMap<&'static str, Id>,
}

/// One document being written.
pub(super) struct Doc<'a> {
    pub(super) f: StepFile,
    pub(super) model: &'a Model,
    pub(super) schema: Schema,
    pub(super) shared: Shared,
    /// IFC4X3: the fitted girder alignment and its 3D curve (IfcGradientCurve), once written.
    pub(super) alignment: Option<(Alignment, Id)>,
}

pub(super) type R<T> = std::result::Result<T, StepError>;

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

impl Ifc4 {
    /// The file text (named `file_name` in its header) and the report of what it holds.
    pub fn document(&self, model: &Model, file_name: &str) -> R<(String, Report)> {
        document(Schema::Ifc4, &self.options, model, file_name)
    }
}

impl Ifc4x3 {
    /// The file text (named `file_name` in its header) and the report of what it holds.
    pub fn document(&self, model: &Model, file_name: &str) -> R<(String, Report)> {
        document(Schema::Ifc4x3, &self.options, model, file_name)
    }
}

/// The file text of `model` in `schema` and the report of what it holds.
pub fn document(schema: Schema, options: &Options, model: &Model, file_name: &str) -> R<(String, Report)> {
    {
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
        let report = doc.write(options, context, units)?;
        Ok((doc.f.finish(), report))
    }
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

/// The header time: SOURCE_DATE_EPOCH when set (reproducible builds), now with `--stamp-time`, else the
/// Unix epoch — outputs carry no time unless asked, so the same input always gives the same bytes.
pub fn time_stamp(now: bool) -> String {
    let secs = match std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse::<i64>().ok()) {
        Some(secs) => secs,
        None if now => {
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64)
        }
        None => 0,
    };
    iso8601(secs)
}

/// The name written for the project's CRS: `EPSG:n`, or that none is configured.
fn crs_name(epsg: u32) -> String {
    if epsg > 0 { format!("EPSG:{epsg}") } else { NO_CRS.into() }
}

/// The warning for a model without a CRS (EPSG code 0): what is written instead of a georeference.
pub fn no_crs_warning() -> String {
    "warning: no coordinate reference system (project.epsg = 0 and none given): the IFC gets no IfcMapConversion; \
     the height goes into IfcSite.RefElevation and the projected origin into 'Asbuilt_Project' (set project.epsg or --epsg)"
        .into()
}

/// What 'Asbuilt_Project'.CoordinateReferenceSystem says when `project.epsg` is 0.
pub const NO_CRS: &str = "none configured (project.epsg = 0)";

/// An IfcProjectedCRS as written: the EPSG name, and for the UTM families whose parameters follow from
/// the code alone (ETRS89 / UTM zone 28N–38N = EPSG:25828–25838, WGS 84 / UTM zone 1N–60N = 32601–32660,
/// 1S–60S = 32701–32760) the datum, projection and zone; other codes carry the name only.
#[derive(Debug, Clone, PartialEq)]
pub struct Crs {
    pub name: String,
    pub description: String,
    pub geodetic_datum: Option<String>,
    pub map_projection: Option<String>,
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

/// IFC class, predefined type and (for USERDEFINED) object type of a solid. IFC4 has no girder segment
/// or pier stem; 4.3 does. A cylindrical foundation under the piers is a PAD_FOOTING in both ("transfers
/// the load of a single column or pier"; CAISSON_FOUNDATION is deprecated in 4.3).
fn ifc_class(c: ElementClass, schema: Schema) -> (&'static str, &'static str, Option<&'static str>) {
    match (c, schema) {
        (ElementClass::Girder, Schema::Ifc4) => ("IfcBeam", "USERDEFINED", Some("GIRDER_SEGMENT")),
        (ElementClass::Girder, Schema::Ifc4x3) => ("IfcBeam", "GIRDER_SEGMENT", None),
        (ElementClass::Pier, Schema::Ifc4) => ("IfcColumn", "COLUMN", None),
        (ElementClass::Pier, Schema::Ifc4x3) => ("IfcColumn", "PIERSTEM", None),
        (ElementClass::Foundation, _) => ("IfcFooting", "PAD_FOOTING", None),
        (ElementClass::Terrain, _) => ("IfcGeographicElement", "TERRAIN", None),
    }
}

impl Doc<'_> {
    pub(super) fn guid(&self, key: &str) -> String {
        guid::derive(&self.model.bridge, key)
    }

    pub(super) fn placement(&mut self, relative_to: Option<Id>) -> R<Id> {
        let relative_placement = self.shared.identity;
        self.f.add(IfcLocalPlacement { placement_rel_to: relative_to, relative_placement })
    }

    /// A placement `dz` above (below, when negative) the one it is relative to; the identity for 0.
    fn placement_up(&mut self, relative_to: Option<Id>, dz: f64) -> R<Id> {
        if dz == 0.0 {
            return self.placement(relative_to);
        }
        let location = self.f.add(IfcCartesianPoint { coordinates: vec![0.0, 0.0, dz] })?;
        let relative_placement = self.f.add(IfcAxis2Placement3D { location, axis: None, ref_direction: None })?;
        self.f.add(IfcLocalPlacement { placement_rel_to: relative_to, relative_placement })
    }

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

    fn aggregate(&mut self, key: &str, parent: Id, children: Vec<Id>) -> R<()> {
        let global_id = self.guid(&format!("rel/aggregates/{key}"));
        self.f.add(IfcRelAggregates {
            global_id,
            owner_history: None,
            name: None,
            description: None,
            relating_object: parent,
            related_objects: children,
        })?;
        Ok(())
    }

    fn contain(&mut self, key: &str, structure: Id, elements: Vec<Id>) -> R<()> {
        if elements.is_empty() {
            return Ok(());
        }
        let global_id = self.guid(&format!("rel/contained/{key}"));
        self.f.add(IfcRelContainedInSpatialStructure {
            global_id,
            owner_history: None,
            name: None,
            description: None,
            related_elements: elements,
            relating_structure: structure,
        })?;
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
        for solid in &model.solids {
            let container = self.container_name(solid);
            let (structure_placement, height) =
                containers.iter().find(|c| c.0 == container).map_or((site_placement, 0.0), |c| (c.2, c.3));
            let (id, mut report) = self.element(solid, structure_placement, height, opts)?;
            report.container = container.clone();
            contained.entry(container).or_default().push(id);
            if solid.class != ElementClass::Terrain {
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
            let global_id = self.guid("rel/material/concrete");
            self.f.add(IfcRelAssociatesMaterial {
                global_id,
                owner_history: None,
                name: None,
                description: None,
                related_objects: concrete,
                relating_material: material,
            })?;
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
            // The local origin in projected coordinates: also in IfcMapConversion when a CRS is known, and the
            // only record of the horizontal offset when none is.
            Prop::Single("LocalOriginEastings", Measure::LengthMeasure(model.frame.origin[0])),
            Prop::Single("LocalOriginNorthings", Measure::LengthMeasure(model.frame.origin[1])),
            Prop::Single("LocalOriginHeight", Measure::LengthMeasure(model.frame.origin[2])),
            Prop::Single("LocalRotation", Measure::PlaneAngleMeasure(model.frame.rotation)),
        ];
        self.property_set("project", project, "Asbuilt_Project", project_props, &mut project_report)?;
        let o = model.frame.origin;
        let (sin, cos) = model.frame.rotation.sin_cos();
        let alignment = self
            .alignment
            .as_ref()
            .map(|(a, _)| AlignmentReport { global_id: self.guid("alignment"), alignment: a.clone() });
        let schema = self.schema.identifier();
        Ok(Report {
            schema,
            project: project_report,
            map_conversion: [o[0], o[1], o[2], cos, sin],
            crs: crs_name(model.epsg),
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
            (ElementClass::Terrain, _) => "Site".into(),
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
    fn element(
        &mut self,
        solid: &Solid,
        container_placement: Id,
        height: f64,
        opts: &Options,
    ) -> R<(Id, ObjectReport)> {
        let placement = self.placement_up(Some(container_placement), -height)?;
        let (item, representation) = self.body(&solid.id, &solid.body)?;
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
        let (class, predefined, object_type) = ifc_class(solid.class, self.schema);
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
        for (name, props) in property_sets(solid, opts, self.schema) {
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
            Body::Loft(_) | Body::Surface { .. } => {
                // The terrain without edges under 2 mm or slivers under 1° (Revit drops the former).
                let mesh = crate::model::tin::display_mesh(body);
                mesh.check(kind).map_err(|e| StepError(format!("{id}: {e}")))?;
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

    fn property_set(
        &mut self,
        owner_key: &str,
        owner: Id,
        name: &str,
        props: Vec<Prop>,
        report: &mut ObjectReport,
    ) -> R<()> {
        let mut ids = Vec::with_capacity(props.len());
        let values = report.property_sets.entry(name.into()).or_default();
        for p in props {
            let id = match p {
                Prop::Single(n, v) => {
                    values.insert(n.into(), v.json());
                    self.f.add(IfcPropertySingleValue {
                        name: n.into(),
                        description: None,
                        nominal_value: Some(v),
                        unit: None,
                    })?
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
        let set = self.f.add(IfcPropertySet {
            global_id,
            owner_history: None,
            name: Some(name.into()),
            description: None,
            has_properties: ids,
        })?;
        self.define(owner_key, owner, name, set)
    }

    fn quantity_set(
        &mut self,
        owner_key: &str,
        owner: Id,
        name: &str,
        quantities: Vec<Quantity>,
        report: &mut ObjectReport,
    ) -> R<()> {
        let mut ids = Vec::with_capacity(quantities.len());
        let values = report.property_sets.entry(name.into()).or_default();
        for q in quantities {
            let id = match q {
                Quantity::Length(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityLength {
                        name: n.into(),
                        description: None,
                        unit: None,
                        length_value: v,
                        formula: None,
                    })?
                }
                Quantity::Area(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityArea {
                        name: n.into(),
                        description: None,
                        unit: None,
                        area_value: v,
                        formula: None,
                    })?
                }
                Quantity::Volume(n, v) => {
                    values.insert(n.into(), v.into());
                    self.f.add(IfcQuantityVolume {
                        name: n.into(),
                        description: None,
                        unit: None,
                        volume_value: v,
                        formula: None,
                    })?
                }
            };
            ids.push(id);
        }
        let global_id = self.guid(&format!("{owner_key}/qto/{name}"));
        let method_of_measurement = Some("Computed by asbuilt from the modelled solid".into());
        let set = self.f.add(IfcElementQuantity {
            global_id,
            owner_history: None,
            name: Some(name.into()),
            description: None,
            method_of_measurement,
            quantities: ids,
        })?;
        self.define(owner_key, owner, name, set)
    }

    fn define(&mut self, owner_key: &str, owner: Id, name: &str, set: Id) -> R<()> {
        let global_id = self.guid(&format!("{owner_key}/rel/{name}"));
        self.f.add(IfcRelDefinesByProperties {
            global_id,
            owner_history: None,
            name: None,
            description: None,
            related_objects: vec![owner],
            relating_property_definition: set,
        })?;
        Ok(())
    }
}

/// Standard and asbuilt property sets of a solid.
fn property_sets(s: &Solid, opts: &Options, schema: Schema) -> Vec<(&'static str, Vec<Prop>)> {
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
        // The acceptance tolerance the element was judged by (Pset_Tolerance applies to IfcProduct in 4.3).
        if schema == Schema::Ifc4x3 && d.tolerance > 0.0 {
            sets.push((
                "Pset_Tolerance",
                vec![
                    Prop::Single(
                        "ToleranceDescription",
                        Measure::Text(format!(
                            "{}: \u{b1}{} mm about the model surface",
                            d.tolerance_class,
                            d.tolerance * 1e3
                        )),
                    ),
                    Prop::Single("OverallTolerance", Measure::PositiveLengthMeasure(d.tolerance)),
                ],
            ));
        }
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
