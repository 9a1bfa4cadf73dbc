//! The rectangular pad footing: a vertical prism over a plan rectangle, and its validation.

use super::{Check, VertexStatus, check_heights, finite, not_finite};
use crate::base::robust::{is_simple_polygon, signed_area};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A rectangular spread footing: a vertical prism over a plan rectangle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PadFooting {
    /// 1-based footing number (drum and pad footings share one numbering).
    pub index: u32,
    /// Plan corners (E, N), m, counter-clockwise seen from above.
    pub corners: [[f64; 2]; 4],
    /// Per corner: measured when both of its faces were fitted on points, else inferred.
    pub corner_status: [VertexStatus; 4],
    /// Bottom height, m (world).
    pub z_min: f64,
    /// Top height, m (world), above `z_min`.
    pub z_max: f64,
}

impl PadFooting {
    /// The top above the bottom, every corner finite, and the corners a simple counter-clockwise ring (the
    /// prism's faces are built from that ring and would point inward otherwise).
    pub(super) fn validate(&self) -> Check {
        check_heights(self.z_min, self.z_max)?;
        if self.corners.iter().any(|c| !finite(c)) {
            return not_finite("geometry.corners".into());
        }
        let ring: Vec<[f64; 2]> = self.corners.to_vec();
        if !(is_simple_polygon(&ring) && signed_area(&ring) > 0.0) {
            return Err((
                "geometry.corners".into(),
                "the corners must go counter-clockwise around the footing without crossing".into(),
            ));
        }
        Ok(())
    }
}
