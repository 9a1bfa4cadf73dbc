//! The property and quantity sets of the model: the standard Pset_*Common, Pset_ConcreteElementGeneral and
//! Qto_*BaseQuantities from the solids, and asbuilt's own 'Asbuilt_Fit', 'Asbuilt_Deviation' and
//! 'Asbuilt_Project' sets (not `Pset_`, which is reserved) with provenance, fit quality and the inspection's
//! results. The IFC writers write them as IfcPropertySet / IfcElementQuantity; glTF and USD carry the same
//! values ([`PropertySet::values`]), so a viewer shows what the IFC file holds.

use super::class::Schema;
use super::options::{Deviation, ExportOptions};
use crate::element::ElementClass;
use crate::model::{Body, Model, Solid};
use std::collections::BTreeMap;

/// A typed property value: the IfcValue select types the sets use, each written with its IFC type name.
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// IfcLabel: a short name or code.
    Label(String),
    /// IfcText: free text.
    Text(String),
    /// IfcIdentifier: an identifying code (the element id).
    Identifier(String),
    /// IfcBoolean.
    Boolean(bool),
    /// IfcInteger (counts).
    Integer(i64),
    /// IfcLengthMeasure, m (may be negative: deviations).
    LengthMeasure(f64),
    /// IfcPositiveLengthMeasure, m.
    PositiveLengthMeasure(f64),
    /// IfcAreaMeasure, m².
    AreaMeasure(f64),
    /// IfcRatioMeasure (shares, 0–1).
    RatioMeasure(f64),
    /// In the project's plane angle unit (radians).
    PlaneAngleMeasure(f64),
}

impl Measure {
    /// The IFC type name the value is written with (`IFCLABEL`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Measure::Label(_) => "IFCLABEL",
            Measure::Text(_) => "IFCTEXT",
            Measure::Identifier(_) => "IFCIDENTIFIER",
            Measure::Boolean(_) => "IFCBOOLEAN",
            Measure::Integer(_) => "IFCINTEGER",
            Measure::LengthMeasure(_) => "IFCLENGTHMEASURE",
            Measure::PositiveLengthMeasure(_) => "IFCPOSITIVELENGTHMEASURE",
            Measure::AreaMeasure(_) => "IFCAREAMEASURE",
            Measure::RatioMeasure(_) => "IFCRATIOMEASURE",
            Measure::PlaneAngleMeasure(_) => "IFCPLANEANGLEMEASURE",
        }
    }

    /// The value as JSON (what IfcOpenShell's `get_psets` reads back).
    pub fn json(&self) -> serde_json::Value {
        match self {
            Measure::Label(s) | Measure::Text(s) | Measure::Identifier(s) => s.clone().into(),
            Measure::Boolean(b) => (*b).into(),
            Measure::Integer(i) => (*i).into(),
            Measure::LengthMeasure(x)
            | Measure::PositiveLengthMeasure(x)
            | Measure::AreaMeasure(x)
            | Measure::RatioMeasure(x)
            | Measure::PlaneAngleMeasure(x) => (*x).into(),
        }
    }
}

/// A property of a set.
#[derive(Debug, Clone, PartialEq)]
pub enum Property {
    /// A name and one value (IfcPropertySingleValue).
    Single(&'static str, Measure),
    /// Pset_*Common.Status: one value of PEnum_ElementStatus (IfcPropertyEnumeratedValue).
    Status(&'static str),
}

/// A base quantity of a Qto_ set, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// A length, m.
    Length(&'static str, f64),
    /// An area, m².
    Area(&'static str, f64),
    /// A volume, m³.
    Volume(&'static str, f64),
}

/// A named set of properties.
#[derive(Debug, Clone, PartialEq)]
pub struct PropertySet {
    /// "Pset_BeamCommon", "Asbuilt_Fit", …
    pub name: &'static str,
    /// In the order written.
    pub properties: Vec<Property>,
}

/// A named set of base quantities.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantitySet {
    /// "Qto_BeamBaseQuantities", …
    pub name: &'static str,
    /// In the order written.
    pub quantities: Vec<Quantity>,
}

/// Property or quantity set name → property → value, as JSON (enumerations as lists): what the IFC report,
/// the glTF extras and the USD custom attributes hold.
pub type PropertyValues = BTreeMap<String, BTreeMap<String, serde_json::Value>>;

/// PEnum_ElementStatus (IFC4): the values the Status property is one of.
pub const ELEMENT_STATUS: [&str; 6] = ["NEW", "EXISTING", "DEMOLISH", "TEMPORARY", "OTHER", "NOTKNOWN"];

/// What 'Asbuilt_Project'.CoordinateReferenceSystem says when `project.epsg` is 0.
pub const NO_CRS: &str = "none configured (project.epsg = 0)";

/// The name written for the project's CRS: `EPSG:n`, or that none is configured.
pub fn crs_name(epsg: u32) -> String {
    if epsg > 0 { format!("EPSG:{epsg}") } else { NO_CRS.into() }
}

impl PropertySet {
    /// The set's values by property name, as JSON.
    pub fn values(&self) -> BTreeMap<String, serde_json::Value> {
        self.properties
            .iter()
            .map(|p| match p {
                Property::Single(n, v) => ((*n).to_string(), v.json()),
                Property::Status(v) => ("Status".to_string(), serde_json::json!([v])),
            })
            .collect()
    }
}

impl QuantitySet {
    /// The set's values by quantity name, as JSON numbers.
    pub fn values(&self) -> BTreeMap<String, serde_json::Value> {
        self.quantities
            .iter()
            .map(|q| match *q {
                Quantity::Length(n, v) | Quantity::Area(n, v) | Quantity::Volume(n, v) => (n.to_string(), v.into()),
            })
            .collect()
    }
}

/// 'Asbuilt_Project': tool version, elements file, element count and the georeference.
pub(super) fn project_set(model: &Model, opts: &ExportOptions) -> PropertySet {
    let properties = vec![
        Property::Single("ToolVersion", Measure::Label(crate::VERSION.into())),
        Property::Single("ElementsFile", Measure::Text(opts.source.clone())),
        Property::Single("ElementCount", Measure::Integer(model.solids.len() as i64)),
        Property::Single("CoordinateReferenceSystem", Measure::Label(crs_name(model.epsg))),
        // The local origin in projected coordinates: also in IfcMapConversion when a CRS is known, and the
        // only record of the horizontal offset when none is.
        Property::Single("LocalOriginEastings", Measure::LengthMeasure(model.frame.origin[0])),
        Property::Single("LocalOriginNorthings", Measure::LengthMeasure(model.frame.origin[1])),
        Property::Single("LocalOriginHeight", Measure::LengthMeasure(model.frame.origin[2])),
        Property::Single("LocalRotation", Measure::PlaneAngleMeasure(model.frame.rotation)),
    ];
    PropertySet { name: "Asbuilt_Project", properties }
}

/// Standard and asbuilt property sets of a solid, in the order written.
pub(super) fn property_sets(s: &Solid, opts: &ExportOptions, schema: Schema) -> Vec<PropertySet> {
    let common = |load_bearing: bool| {
        vec![
            Property::Single("Reference", Measure::Identifier(s.id.clone())),
            Property::Status("EXISTING"),
            Property::Single("LoadBearing", Measure::Boolean(load_bearing)),
            Property::Single("IsExternal", Measure::Boolean(true)),
        ]
    };
    let mut sets = Vec::new();
    let mut push = |name, properties| sets.push(PropertySet { name, properties });
    match s.class {
        ElementClass::Girder => push("Pset_BeamCommon", common(true)),
        ElementClass::Pier => push("Pset_ColumnCommon", common(true)),
        ElementClass::Foundation => {
            let mut c = common(true);
            c.pop(); // Pset_FootingCommon has no IsExternal
            push("Pset_FootingCommon", c);
        }
        ElementClass::Terrain | ElementClass::Other => {}
    }
    if s.class != ElementClass::Terrain
        && let Some(class) = opts.concrete_class.as_ref().filter(|c| !c.is_empty())
    {
        push("Pset_ConcreteElementGeneral", vec![Property::Single("StrengthClass", Measure::Label(class.clone()))]);
    }
    push("Asbuilt_Fit", fit_properties(s));
    if let Some(d) = opts.deviations.get(&s.id) {
        push("Asbuilt_Deviation", deviation_properties(d));
        // The acceptance tolerance the element was judged by (Pset_Tolerance applies to IfcProduct in 4.3).
        if schema == Schema::Ifc4x3 && d.tolerance > 0.0 {
            push("Pset_Tolerance", tolerance_properties(d));
        }
    }
    sets
}

/// Pset_Tolerance (IFC 4.3): the tolerance class and its ± value.
fn tolerance_properties(d: &Deviation) -> Vec<Property> {
    let description = format!("{}: \u{b1}{} mm about the model surface", d.tolerance_class, d.tolerance * 1e3);
    vec![
        Property::Single("ToleranceDescription", Measure::Text(description)),
        Property::Single("OverallTolerance", Measure::PositiveLengthMeasure(d.tolerance)),
    ]
}

/// The deviation results of an inspected element.
fn deviation_properties(d: &Deviation) -> Vec<Property> {
    vec![
        Property::Single("ToleranceClass", Measure::Label(d.tolerance_class.clone())),
        Property::Single("Tolerance", Measure::LengthMeasure(d.tolerance)),
        Property::Single("PointsCompared", Measure::Integer(d.points as i64)),
        Property::Single("MeanDeviation", Measure::LengthMeasure(d.mean)),
        Property::Single("RmsDeviation", Measure::LengthMeasure(d.rms)),
        Property::Single("StdDevDeviation", Measure::LengthMeasure(d.std_dev)),
        Property::Single("MinDeviation", Measure::LengthMeasure(d.min)),
        Property::Single("MaxDeviation", Measure::LengthMeasure(d.max)),
        Property::Single("InToleranceShare", Measure::RatioMeasure(d.in_tolerance)),
        Property::Single("OverToleranceShare", Measure::RatioMeasure(d.over_tolerance)),
        Property::Single("UnderToleranceShare", Measure::RatioMeasure(d.under_tolerance)),
    ]
}

/// Provenance and fit quality: where the element came from and how well it was fitted.
fn fit_properties(s: &Solid) -> Vec<Property> {
    let q = &s.quality;
    let sources: Vec<String> = s.provenance.sources.iter().map(|p| p.display().to_string()).collect();
    let mut props = vec![
        Property::Single("SourceFiles", Measure::Text(sources.join("; "))),
        Property::Single("FitMethod", Measure::Text(s.provenance.method.clone())),
        Property::Single("PointsUsed", Measure::Integer(q.points_used as i64)),
        Property::Single("ResidualRms", Measure::LengthMeasure(q.residual_rms)),
    ];
    if s.class != ElementClass::Terrain {
        props.extend([
            Property::Single("SlicesTotal", Measure::Integer(q.slices_total.into())),
            Property::Single("SlicesUsed", Measure::Integer(q.slices_used.into())),
            Property::Single("SlicesDropped", Measure::Integer(q.dropped.len() as i64)),
            Property::Single("InferredVertexShare", Measure::RatioMeasure(q.inferred_share)),
        ]);
    }
    if let Some(spacing) = s.slice_spacing.filter(|d| *d > 0.0) {
        props.push(Property::Single("SliceSpacing", Measure::PositiveLengthMeasure(spacing)));
    }
    if let Body::Surface { filled, .. } = &s.body {
        let share = filled.iter().filter(|f| **f).count() as f64 / filled.len().max(1) as f64;
        props.push(Property::Single("FilledTriangleShare", Measure::RatioMeasure(share)));
        props.push(Property::Single("SurfaceArea", Measure::AreaMeasure(s.quantities.gross_surface_area)));
    }
    if !q.dropped.is_empty() {
        let d: Vec<String> = q.dropped.iter().map(|d| format!("{:.3} m: {}", d.station, d.reason)).collect();
        props.push(Property::Single("DroppedSlices", Measure::Text(d.join("; "))));
    }
    if !q.warnings.is_empty() {
        props.push(Property::Single("Warnings", Measure::Text(q.warnings.join("; "))));
    }
    props
}

/// Qto_*BaseQuantities from the solid (none for terrain, nor for a body without a volume).
pub(super) fn quantity_set(s: &Solid) -> Option<QuantitySet> {
    let q = &s.quantities;
    let volume = q.volume?;
    let mut items = vec![Quantity::Length("Length", q.length)];
    let name = match s.class {
        ElementClass::Girder => "Qto_BeamBaseQuantities",
        ElementClass::Pier => "Qto_ColumnBaseQuantities",
        ElementClass::Foundation => "Qto_FootingBaseQuantities",
        ElementClass::Terrain | ElementClass::Other => return None,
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
    Some(QuantitySet { name, quantities: items })
}
