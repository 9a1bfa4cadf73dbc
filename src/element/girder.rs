//! The box girder: segments of nine-point cross-sections along an axis, and their validation.

use super::{Axis, Check, Vertex, check_axis, check_stations, finite, not_finite};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A girder cross-section: the nine intersection points in the reference numbering (IP1 bottom-flange/web
/// corner, IP2 web/cantilever underside, IP3 cantilever underside/edge, IP4 edge/deck top, IP5 crown, IP6–IP9
/// the mirror of IP4–IP1), going around the section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GirderSection {
    /// Distance along the girder axis from the axis start, m.
    pub station: f64,
    /// IP1–IP9, in that order.
    pub points: [Vertex; 9],
    /// Corner fillet radii in the same order as `points`, m, where fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fillet_radii: Option<[f64; 9]>,
}

/// A box-girder segment: consecutive segments share their boundary section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GirderSegment {
    /// 1-based position along the girder.
    pub index: u32,
    /// The segment's straight, horizontal axis (along its chord, at the crown); stations are measured along it.
    pub axis: Axis,
    /// Cross-sections at increasing stations, at least two.
    pub sections: Vec<GirderSection>,
}

impl GirderSegment {
    /// A usable axis, at least two sections at increasing stations, every point finite.
    pub(super) fn validate(&self) -> Check {
        check_axis(&self.axis)?;
        check_stations(self.sections.iter().map(|x| x.station), "sections")?;
        for (k, sec) in self.sections.iter().enumerate() {
            if sec.points.iter().any(|v| !finite(&v.p)) {
                return not_finite(format!("geometry.sections[{k}].points"));
            }
        }
        Ok(())
    }
}
