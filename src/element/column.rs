//! The circular column: a circle per slice along an axis between two extents, and its validation.

use super::{Axis, Check, Extent, Vertex, check_axis, check_ends, check_stations, finite};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One horizontal slice of a circular column: the centre of its circle on the column axis and its radius.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ColumnSection {
    /// Height along the column axis from the axis start, m.
    pub station: f64,
    /// Centre of the slice's circle, world; inferred where the slice held too little of the mantle.
    pub centre: Vertex,
    /// Radius, m.
    pub radius: f64,
}

/// A circular pier column, straight or tapered: a circle per slice along its axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Column {
    /// 1-based pier number (columns and rectangular piers share one numbering).
    pub index: u32,
    /// The column's axis, pointing up through the circle centres; stations are measured along it.
    pub axis: Axis,
    /// Fitted slices at increasing stations, at least two.
    pub sections: Vec<ColumnSection>,
    /// Lower end of the solid (may lie below the fitted sections).
    pub bottom: Extent,
    /// Upper end of the solid, above `bottom` (may lie above the fitted sections).
    pub top: Extent,
}

impl Column {
    /// A usable axis, at least two sections at increasing stations, the top above the bottom, every radius
    /// positive and every centre finite.
    pub(super) fn validate(&self) -> Check {
        check_axis(&self.axis)?;
        check_stations(self.sections.iter().map(|x| x.station), "sections")?;
        check_ends(&self.bottom, &self.top)?;
        if let Some(k) = self.sections.iter().position(|x| !(x.radius > 0.0) || !finite(&x.centre.p)) {
            return Err((format!("geometry.sections[{k}]"), "radius must be positive and centre finite".into()));
        }
        Ok(())
    }
}
