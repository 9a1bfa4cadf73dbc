//! Element definitions: the pivot between fitting and everything after it.
//!
//! Fitting produces them, modelling, export and inspection consume them, and a user can stop between the
//! two, read `elements.json`, edit it and go on. They are the "characteristic values" of the reference
//! workflow made explicit: cross-sections of intersection points along an axis, circles per slice, a TIN —
//! in world (projected) coordinates, every vertex flagged `measured` or `inferred`, every element with its
//! fit quality and provenance.
//!
//! The shapes make wrong states hard to write down: a girder section has exactly nine points, a pier section
//! exactly four, a terrain triangle three vertex indices. [`ElementSet::validate`] checks what types cannot
//! (at least two sections, stations increasing, indices in range, finite numbers) when a file is read.
//! JSON numbers are written with the shortest representation that reads back to the same `f64`, so
//! projected coordinates survive the file exactly.

mod column;
mod footing;
mod girder;
mod pad_footing;
mod pier;
mod terrain;

pub use column::{Column, ColumnSection};
pub use footing::{Circle, DrumFooting};
pub use girder::{GirderSection, GirderSegment};
pub use pad_footing::PadFooting;
pub use pier::{FaceSight, Pier, PierSection};
pub use terrain::{Contour, Terrain};

use crate::error::{Error, Location, Result};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of the `elements.json` layout; bumped on incompatible changes.
pub const SCHEMA_VERSION: u32 = 1;

/// A point in world coordinates (projected E, N, H in metres).
pub type World = [f64; 3];

/// Whether a vertex was measured from scan points or inferred where the scan had none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum VertexStatus {
    /// From face fits on points of this slice.
    Measured,
    /// Filled in (neighbouring slices, symmetry or extrapolation) because the faces had too few points.
    Inferred,
}

/// One characteristic point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Vertex {
    /// World coordinates, m.
    pub p: World,
    /// Whether the point was measured or inferred.
    pub status: VertexStatus,
}

/// How the end of an element was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ExtentSource {
    /// Where the pier meets the girder soffit.
    GirderSoffit,
    /// Where the pier meets the foundation.
    Foundation,
    /// Where the element meets the terrain.
    Terrain,
    /// The extreme of the element's own points.
    CloudExtreme,
    /// The end of the girder's points along its axis.
    GirderEnd,
}

/// One end of an element along its axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Extent {
    /// Station along the element axis, m.
    pub station: f64,
    /// What the end was found from.
    pub source: ExtentSource,
}

/// An element axis: a start point and a unit direction in world coordinates; stations are measured along it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Axis {
    /// Station 0, world.
    pub origin: World,
    /// Unit direction in which stations increase, world.
    pub direction: [f64; 3],
}

/// What an element is, with its geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    /// A segment of the box girder.
    GirderSegment(GirderSegment),
    /// A rectangular pier.
    Pier(Pier),
    /// A circular pier column.
    Column(Column),
    /// A cylindrical (drum) footing (`"kind": "footing"` in elements.json, its name before pad footings
    /// came, kept so that existing files still read).
    #[serde(rename = "footing")]
    DrumFooting(DrumFooting),
    /// A rectangular pad footing.
    PadFooting(PadFooting),
    /// The terrain surface.
    Terrain(Terrain),
}

/// The class an element belongs to, for tolerances and statistics.
// Also the class a segmented file holds (`asbuilt fit --kind`, hence `ValueEnum`), where `footing` is
// accepted for `foundation`, the name a hand-segmented folder often uses.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, JsonSchema, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum ElementClass {
    /// Girder segments.
    Girder,
    /// Piers of either section: rectangular piers and circular columns.
    Pier,
    /// Footings of either shape: drum and pad footings.
    #[value(alias = "footing")]
    Foundation,
    /// The terrain.
    Terrain,
    /// Any other element of a model another tool wrote (a railing, a bearing, a proxy): compared under its
    /// own name with the `other` tolerance. asbuilt fits and writes none.
    #[value(skip)]
    Other,
}

/// A slice left out of a fit, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct DroppedSlice {
    /// Where the slice lay, m: its station along the element axis, or its height for a slice cut by height.
    pub station: f64,
    /// Why it was left out, in words.
    pub reason: String,
}

/// How well an element was fitted.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct FitQuality {
    /// Points of the element cloud that went into face / circle / surface fits.
    pub points_used: u64,
    /// RMS distance of those points to their fitted faces, m.
    pub residual_rms: f64,
    /// Slices tried.
    pub slices_total: u32,
    /// Slices kept, of `slices_total`.
    pub slices_used: u32,
    /// Slices left out, each with its reason.
    pub dropped: Vec<DroppedSlice>,
    /// Share of vertices flagged inferred, 0–1.
    pub inferred_share: f64,
    /// What a person should look at, in words (a sparse scan, inferred slices, a varying radius).
    pub warnings: Vec<String>,
}

/// Where an element came from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct Provenance {
    /// Point-cloud files the element was fitted from.
    pub sources: Vec<PathBuf>,
    /// The fitter and the parameters it used.
    pub method: String,
    /// The fitter's parameters (its configuration), by name.
    pub parameters: serde_json::Map<String, serde_json::Value>,
}

/// One bridge element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ElementDef {
    /// Stable identity within the bridge ("girder_segment_3", "pier_2"): the key of derived GUIDs.
    pub id: String,
    /// Name people recognise ("Girder segment 3", "Pier 2").
    pub name: String,
    /// What the element is, and its shape.
    pub geometry: Geometry,
    /// How well it was fitted.
    pub quality: FitQuality,
    /// Where it came from.
    pub provenance: Provenance,
}

impl Geometry {
    /// The girder segment this geometry is, if it is one (what the girder's neighbours look up).
    pub fn girder_segment(&self) -> Option<&GirderSegment> {
        match self {
            Geometry::GirderSegment(s) => Some(s),
            Geometry::Pier(_)
            | Geometry::Column(_)
            | Geometry::DrumFooting(_)
            | Geometry::PadFooting(_)
            | Geometry::Terrain(_) => None,
        }
    }
}

impl ElementDef {
    /// The class of the element's kind, which its tolerances, statistics, IFC class and group follow.
    pub fn class(&self) -> ElementClass {
        match self.geometry {
            Geometry::GirderSegment(_) => ElementClass::Girder,
            Geometry::Pier(_) | Geometry::Column(_) => ElementClass::Pier,
            Geometry::DrumFooting(_) | Geometry::PadFooting(_) => ElementClass::Foundation,
            Geometry::Terrain(_) => ElementClass::Terrain,
        }
    }
}

/// One piece of the girder's horizontal alignment: a straight line or a circular arc (IfcAlignmentHorizontalSegment
/// LINE / CIRCULARARC).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HorizontalSegment {
    /// World plan position (E, N) where the piece starts, m.
    pub start: [f64; 2],
    /// Direction of travel at the start, radians counter-clockwise from grid East.
    pub heading: f64,
    /// Length along the piece, m (> 0).
    pub length: f64,
    /// Signed radius, m: positive turns left (counter-clockwise), negative right, 0 straight.
    pub radius: f64,
}

/// A knot of the girder's vertical alignment: one constant gradient runs between consecutive knots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct VerticalKnot {
    /// Horizontal distance along the horizontal alignment from its start, m.
    pub distance: f64,
    /// Crown height (H), m.
    pub height: f64,
}

/// The girder's axis as a road-style alignment, fitted with the girder: lines and circular arcs through the
/// section centroids in plan, and the crown heights by one constant gradient per girder segment. The IFC 4.3
/// export writes it as IfcAlignment; editing it here changes that alignment and nothing else.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AlignmentDef {
    /// Horizontal layout, first to last girder section, each piece starting where the one before ends.
    pub horizontal: Vec<HorizontalSegment>,
    /// Vertical layout: knots at the girder segment junctions, the first at distance 0, the last at the
    /// horizontal length, distances increasing.
    pub vertical: Vec<VerticalKnot>,
    /// Largest plan distance of a section centroid from the horizontal layout when fitted, m.
    pub plan_residual: f64,
    /// Largest distance of a section's crown height from the vertical layout when fitted, m.
    pub height_residual: f64,
}

/// The content of `elements.json`: a bridge's elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ElementSet {
    /// Layout version, [`SCHEMA_VERSION`]; a file of another version is refused.
    pub schema_version: u32,
    /// Bridge name.
    pub bridge: String,
    /// EPSG code of the coordinates; 0 when unknown.
    pub epsg: u32,
    /// asbuilt version that wrote the file.
    pub tool_version: String,
    /// The elements, each id once.
    pub elements: Vec<ElementDef>,
    /// The girder alignment fitted with the elements; absent in files written before it was kept here (and
    /// without girder sections), in which case the IFC 4.3 export fits it from the modelled girder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alignment: Option<AlignmentDef>,
}

impl ElementSet {
    /// The set of `elements` of `bridge`, coordinates in EPSG `epsg` (0: unknown), stamped with this
    /// layout and tool version; without an alignment.
    pub fn new(bridge: impl Into<String>, epsg: u32, elements: Vec<ElementDef>) -> Self {
        ElementSet {
            schema_version: SCHEMA_VERSION,
            bridge: bridge.into(),
            epsg,
            tool_version: crate::VERSION.into(),
            elements,
            alignment: None,
        }
    }

    /// Reads and validates `elements.json`.
    pub fn read(path: &Path) -> Result<ElementSet> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let set: ElementSet = serde_path_to_error::deserialize(de).map_err(|e| {
            let inner = e.inner();
            Error::input(path, Location::Line(inner.line() as u64), format!("{} (at `{}`)", inner, e.path()))
        })?;
        if set.schema_version != SCHEMA_VERSION {
            return Err(Error::input(
                path,
                Location::Key("schema_version".into()),
                format!("schema version {} is not supported (this asbuilt reads {SCHEMA_VERSION})", set.schema_version),
            ));
        }
        set.validate().map_err(|(key, reason)| Error::input(path, Location::Key(key), reason))?;
        Ok(set)
    }

    /// Writes `elements.json` (pretty, stable key order, all-or-nothing).
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::internal(format!("elements: JSON serialisation: {e}")))?;
        text.push('\n');
        crate::base::atomic::write_bytes(path, text.as_bytes())
    }

    /// Checks what the types cannot: returns the dotted key of the first problem and the reason.
    pub fn validate(&self) -> std::result::Result<(), (String, String)> {
        let mut ids = std::collections::BTreeSet::new();
        for (i, e) in self.elements.iter().enumerate() {
            let key = |k: &str| format!("elements[{i}].{k}");
            if !ids.insert(e.id.as_str()) {
                return Err((key("id"), format!("duplicate element id `{}`", e.id)));
            }
            validate_geometry(&e.geometry).map_err(|(k, r)| (key(&k), r))?;
        }
        if let Some(a) = &self.alignment {
            validate_alignment(a).map_err(|(k, r)| (format!("alignment.{k}"), r))?;
        }
        Ok(())
    }
}

/// Whether every number of `p` is finite.
fn finite(p: &[f64]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The outcome of a check: the dotted key of the first problem (below the element) and the reason.
type Check = std::result::Result<(), (String, String)>;

/// The problem of a value that is not a finite number, at `key`.
fn not_finite(key: String) -> Check {
    Err((key, "not a finite number".to_string()))
}

/// At least two `what` (sections), their stations increasing.
fn check_stations(stations: impl Iterator<Item = f64>, what: &str) -> Check {
    let s: Vec<f64> = stations.collect();
    if s.len() < 2 {
        return Err((format!("geometry.{what}"), format!("needs at least 2 {what}, has {}", s.len())));
    }
    if let Some(k) = s.windows(2).position(|w| !(w[1] > w[0])) {
        return Err((format!("geometry.{what}[{}].station", k + 1), "stations must increase".into()));
    }
    Ok(())
}

/// An axis must have a finite origin and a direction of non-zero length: a zero direction cannot be
/// normalised, and the solids and quantities built along it would be invalid (a negative IfcQuantityLength).
fn check_axis(a: &Axis) -> Check {
    let len = a.direction.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !finite(&a.origin) {
        return Err(("geometry.axis.origin".into(), "not a finite number".into()));
    }
    if !(len.is_finite() && len > 0.0) {
        return Err((
            "geometry.axis.direction".into(),
            format!("the axis direction {:?} has no length: it must point along the element", a.direction),
        ));
    }
    Ok(())
}

/// An element's solid runs from its bottom extent up to its top one.
fn check_ends(bottom: &Extent, top: &Extent) -> Check {
    if !(top.station > bottom.station) {
        return Err(("geometry.top.station".into(), "top must lie above bottom".into()));
    }
    Ok(())
}

/// A prism or drum runs from its bottom height `z_min` up to its top `z_max`.
fn check_heights(z_min: f64, z_max: f64) -> Check {
    if !(z_max > z_min) {
        return Err(("geometry.z_max".into(), "z_max must exceed z_min".into()));
    }
    Ok(())
}

/// At least one horizontal piece, each of positive length, and at least two knots with increasing
/// distances; every number finite.
fn validate_alignment(a: &AlignmentDef) -> Check {
    if a.horizontal.is_empty() {
        return Err(("horizontal".into(), "no horizontal segment".into()));
    }
    for (k, h) in a.horizontal.iter().enumerate() {
        if !(finite(&h.start) && h.heading.is_finite() && h.radius.is_finite()) {
            return Err((format!("horizontal[{k}]"), "not a finite number".into()));
        }
        if !(h.length.is_finite() && h.length > 0.0) {
            return Err((format!("horizontal[{k}].length"), format!("{} is not a positive length", h.length)));
        }
    }
    if a.vertical.len() < 2 {
        return Err(("vertical".into(), format!("{} knots; a gradient needs two", a.vertical.len())));
    }
    for (k, v) in a.vertical.iter().enumerate() {
        if !(v.distance.is_finite() && v.height.is_finite()) {
            return Err((format!("vertical[{k}]"), "not a finite number".into()));
        }
        if k > 0 && !(v.distance > a.vertical[k - 1].distance) {
            return Err((format!("vertical[{k}].distance"), "distances must increase".into()));
        }
    }
    Ok(())
}

/// Each kind checks its own geometry.
fn validate_geometry(g: &Geometry) -> Check {
    match g {
        Geometry::GirderSegment(s) => s.validate(),
        Geometry::Pier(p) => p.validate(),
        Geometry::Column(c) => c.validate(),
        Geometry::DrumFooting(f) => f.validate(),
        Geometry::PadFooting(f) => f.validate(),
        Geometry::Terrain(t) => t.validate(),
    }
}

/// The JSON schema of `elements.json`.
pub fn schema() -> serde_json::Value {
    schemars::schema_for!(ElementSet).to_value()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vertex {
        Vertex { p: [x, y, z], status: VertexStatus::Measured }
    }

    fn pier() -> ElementDef {
        let sec = |s: f64| PierSection {
            station: s,
            corners: [v(512345.6789, 6612345.6789, 250.1234 + s), v(1.0, 0.0, s), v(1.0, 1.0, s), v(0.0, 1.0, s)],
        };
        ElementDef {
            id: "pier_1".into(),
            name: "Pier 1".into(),
            geometry: Geometry::Pier(Pier {
                index: 1,
                axis: Axis { origin: [0.0; 3], direction: [0.0, 0.0, 1.0] },
                sections: vec![sec(0.0), sec(0.25)],
                bottom: Extent { station: -0.5, source: ExtentSource::Terrain },
                top: Extent { station: 1.0, source: ExtentSource::GirderSoffit },
                fillet_radii: None,
                told_fillet: None,
                faces: Default::default(),
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        }
    }

    #[test]
    fn json_round_trip_is_exact() {
        let set = ElementSet::new("Test", 25832, vec![pier()]);
        let dir = std::env::temp_dir().join(format!("asbuilt-elem-{}", std::process::id()));
        let path = dir.join("elements.json");
        set.write(&path).unwrap();
        let back = ElementSet::read(&path).unwrap();
        assert_eq!(back, set);
        let Geometry::Pier(p) = &back.elements[0].geometry else { panic!("pier") };
        assert_eq!(p.sections[0].corners[0].p, [512345.6789, 6612345.6789, 250.1234]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn invalid_sets_name_the_key() {
        let mut e = pier();
        if let Geometry::Pier(p) = &mut e.geometry {
            p.sections[1].station = 0.0;
        }
        let set = ElementSet::new("T", 0, vec![e.clone(), pier()]);
        assert_eq!(set.validate().unwrap_err().0, "elements[0].geometry.sections[1].station");
        let set = ElementSet::new("T", 0, vec![pier(), pier()]);
        assert_eq!(set.validate().unwrap_err(), ("elements[1].id".into(), "duplicate element id `pier_1`".into()));
    }

    #[test]
    fn malformed_file_names_line_and_path() {
        let dir = std::env::temp_dir().join(format!("asbuilt-elem-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("e.json");
        std::fs::write(&path, "{\n \"schema_version\": 1,\n \"bridge\": 3\n}").unwrap();
        let e = ElementSet::read(&path).unwrap_err().to_string();
        assert!(e.contains("e.json:3: invalid type: integer `3`, expected a string"), "{e}");
        assert!(e.ends_with("(at `bridge`)"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
