//! The terrain: a TIN with its filled-hole flags and contour lines, and its validation.

use super::{Check, World};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A terrain surface as a TIN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Terrain {
    /// TIN vertices, world.
    pub vertices: Vec<World>,
    /// Indices into `vertices`, three per triangle, counter-clockwise seen from above.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: true where it fills a hole (no scan points: under the bridge, pier shadows).
    pub filled: Vec<bool>,
    /// Contour lines: height and polyline vertices.
    #[serde(default)]
    pub contours: Vec<Contour>,
}

/// A contour line of the terrain: one polyline at one height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Contour {
    /// Height of the line, m (world).
    pub z: f64,
    /// The polyline's vertices in order along it, world.
    pub points: Vec<World>,
}

impl Terrain {
    /// Every triangle's vertex indices in range, and one filled flag per triangle.
    pub(super) fn validate(&self) -> Check {
        let n = self.vertices.len() as u32;
        if let Some(k) = self.triangles.iter().position(|tri| tri.iter().any(|&v| v >= n)) {
            return Err((format!("geometry.triangles[{k}]"), format!("vertex index out of range (have {n} vertices)")));
        }
        if self.filled.len() != self.triangles.len() {
            return Err(("geometry.filled".into(), "needs one flag per triangle".into()));
        }
        Ok(())
    }
}
