//! The cylindrical (drum) footing: horizontal circles between two heights, and its validation.

use super::{Check, check_heights, finite};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A horizontal circle of a cylindrical footing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Circle {
    /// Height of the slice, m (world).
    pub z: f64,
    /// Centre (E, N), m.
    pub centre: [f64; 2],
    /// Radius, m (> 0).
    pub radius: f64,
    /// RMS of the point-to-circle distances of the slice, m.
    pub residual_rms: f64,
    /// Points of the slice on the circle (the fit's inliers).
    pub points: u64,
}

/// A cylindrical (drum) footing: a horizontal circle per slice between two heights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct DrumFooting {
    /// 1-based footing number (drum and pad footings share one numbering).
    pub index: u32,
    /// The fitted slices, at least one; a solid of one radius when they agree within the cylinder tolerance.
    pub circles: Vec<Circle>,
    /// Bottom height, m (world).
    pub z_min: f64,
    /// Top height, m (world), above `z_min`.
    pub z_max: f64,
}

impl DrumFooting {
    /// At least one circle, the top above the bottom, every radius positive and every centre finite.
    pub(super) fn validate(&self) -> Check {
        if self.circles.is_empty() {
            return Err(("geometry.circles".into(), "needs at least 1 circle".into()));
        }
        check_heights(self.z_min, self.z_max)?;
        if let Some(k) = self.circles.iter().position(|c| !(c.radius > 0.0) || !finite(&c.centre)) {
            return Err((format!("geometry.circles[{k}]"), "radius must be positive and centre finite".into()));
        }
        Ok(())
    }
}
