//! What a fit is scored against: the sharp geometry of every structural element in world coordinates (the
//! girder's intersection points, each pier's corners or circles, each footing's plan shape and heights), as a
//! synthetic scene's `truth.json` records it, and the error of fitted element definitions against it
//! ([`errors`]). `asbuilt fit --truth` reads it back from any file with these fields (others are ignored),
//! so scoring a fit needs neither the generator nor its options, only the record.

mod compare;

pub use compare::{ClassError, KindCounts, errors, fitted_kinds, truth_elements, truth_kinds};
use serde::{Deserialize, Serialize};

/// One girder cross-section: the 9 sharp intersection points (IP1…IP9) at a station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GirderSection {
    /// Distance along the axis from the girder start (m).
    pub station: f64,
    /// Crown-to-soffit depth (m).
    pub depth: f64,
    /// World (E, N, H) of IP1…IP9.
    pub points: Vec<[f64; 3]>,
}

/// The girder: its axis and its sharp cross-sections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GirderTruth {
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N, H) of the axis start and end at crown height.
    pub axis: [[f64; 3]; 2],
    /// Plan radius of the axis between them (none: straight), m; positive turns left.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_radius: Option<f64>,
    /// Radius of the rounded corners the scanner saw, m (the sections' points stay sharp).
    pub fillet_radius: f64,
    /// Sharp sections every `section_step` along the axis, first to last.
    pub sections: Vec<GirderSection>,
}

/// One pier section: the 4 sharp corners at a height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierSection {
    /// World height H of the section.
    pub z: f64,
    /// World (E, N, H) of the corners, counter-clockwise seen from above.
    pub corners: Vec<[f64; 3]>,
}

/// One pier: a rectangular wall or a circular column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierTruth {
    /// `pier_k`, 1-based along the axis.
    pub name: String,
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N) of the pier axis.
    pub centre: [f64; 2],
    /// World height of the solid's bottom, m (embedded below the ground for a pier on the terrain).
    pub bottom_z: f64,
    /// World height where it meets the ground or its footing, m.
    pub ground_z: f64,
    /// World height of the soffit at the pier's centre, m.
    pub top_z: f64,
    /// `foundation` or `terrain`.
    pub bottom_meets: String,
    /// `girder soffit`.
    pub top_meets: String,
    /// Sharp corners of the solid from its bottom to the highest soffit over it (faces show above
    /// `top_z` towards the pier ends where the soffit rises); none for a circular column.
    pub sections: Vec<PierSection>,
    /// `rectangle` (corners per slice in `sections`) or `circle` (a circular column: `circles`).
    #[serde(default, skip_serializing_if = "PierShape::is_rectangle")]
    pub shape: PierShape,
    /// A circular column's circles over the same heights as a rectangle's sections.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub circles: Vec<ColumnCircle>,
    /// 0-based index of its support in the scene's supports (`supports` of `truth.json`) (a bridge built from a layout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<usize>,
}

/// The plan shape of a pier.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PierShape {
    /// A rectangular wall or column: corners in [`PierTruth::sections`].
    #[default]
    Rectangle,
    /// A circular column: circles in [`PierTruth::circles`].
    Circle,
}

impl PierShape {
    /// Whether it is the default, `rectangle` (serde leaves it out then).
    pub fn is_rectangle(&self) -> bool {
        *self == PierShape::Rectangle
    }
}

/// One slice of a circular column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnCircle {
    /// World height H of the slice.
    pub z: f64,
    /// World (E, N, H) of the circle's centre.
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// A footing of a multi-span layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FootingTruth {
    /// `foundation` (a bridge's one footing) or `foundation_k`.
    pub name: String,
    /// Truth label code of its returns.
    pub label: u8,
    /// 0-based index of its support in the scene's supports (`supports` of `truth.json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<usize>,
    /// Its plan shape (written inline, with `kind`).
    #[serde(flatten)]
    pub shape: FootingShape,
    /// World height of its bottom, m.
    pub bottom_z: f64,
    /// World height of its top, where the piers stand, m.
    pub top_z: f64,
    /// Terrain height at the centre.
    pub ground_z: f64,
}

/// A footing's plan shape, world (E, N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FootingShape {
    /// A vertical cylinder.
    Cylinder {
        /// World (E, N) of its axis.
        centre: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// A rectangular pad.
    Rectangle {
        /// The four plan corners, counter-clockwise seen from above.
        corners: [[f64; 2]; 4],
    },
}

/// The one cylindrical footing of a reference-style bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundationTruth {
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N) of the cylinder's axis.
    pub centre: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// World height of its bottom, m.
    pub bottom_z: f64,
    /// World height of its top, m.
    pub top_z: f64,
    /// Terrain height at the centre: the visible part of the cylinder starts about here.
    pub ground_z: f64,
}

/// The sharp geometry of every structural element: the part of a scene's truth that fitted element
/// definitions are scored against. Reads from a whole `truth.json` (its other fields are ignored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElementTruth {
    /// The girder.
    pub girder: GirderTruth,
    /// Every pier, in number order.
    pub piers: Vec<PierTruth>,
    /// The footing when a bridge has exactly one and it is a cylinder (the reference's layout, as older
    /// tooling reads it); `footings` lists every footing of any kind.
    #[serde(default)]
    pub foundation: Option<FoundationTruth>,
    /// Every footing of a bridge built from a layout, support by support; none for the reference-style
    /// bridges, whose one footing is `foundation` ([`ElementTruth::all_footings`] reads either).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub footings: Vec<FootingTruth>,
}

impl ElementTruth {
    /// Every footing: `footings`, or a reference-style bridge's `foundation` cylinder.
    pub fn all_footings(&self) -> Vec<FootingTruth> {
        all_footings(&self.footings, self.foundation.as_ref())
    }
}

/// `footings`, or when there are none the one `foundation` cylinder as a footing named `foundation`.
pub fn all_footings(footings: &[FootingTruth], foundation: Option<&FoundationTruth>) -> Vec<FootingTruth> {
    if !footings.is_empty() {
        return footings.to_vec();
    }
    foundation
        .iter()
        .map(|f| FootingTruth {
            name: "foundation".into(),
            label: f.label,
            support: None,
            shape: FootingShape::Cylinder { centre: f.centre, radius: f.radius },
            bottom_z: f.bottom_z,
            top_z: f.top_z,
            ground_z: f.ground_z,
        })
        .collect()
}
