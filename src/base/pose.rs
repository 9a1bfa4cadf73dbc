//! Rigid station poses: the transform from a station file's coordinates to the world frame.
//!
//! Shared by registration ([`crate::prep`], which takes and refines them) and the synthetic scanner (which
//! writes them to stations.json), so it belongs to neither.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

type V3 = Vector3<f64>;

/// A rigid transform: `world = rotation · p + translation`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Row-major 3×3 rotation.
    pub rotation: [[f64; 3]; 3],
    /// World position of the station frame's origin, m.
    pub translation: [f64; 3],
}

impl Pose {
    pub(crate) fn new(r: &Matrix3<f64>, t: V3) -> Pose {
        Pose { rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]), translation: [t.x, t.y, t.z] }
    }
    /// The rotation as a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        let r = self.rotation;
        Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
    }
    /// The transform applied: this pose's frame → world.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let w = self.matrix() * V3::from(p) + V3::from(self.translation);
        [w.x, w.y, w.z]
    }
    /// The inverse transform applied: world → this pose's frame.
    pub fn apply_inverse(&self, w: [f64; 3]) -> [f64; 3] {
        let p = self.matrix().transpose() * (V3::from(w) - V3::from(self.translation));
        [p.x, p.y, p.z]
    }
}
