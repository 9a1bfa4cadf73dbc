//! The local frame the solids are built in: a whole-metre projected offset plus a rotation about the
//! vertical, so that f64 geometry near the origin keeps sub-micrometre precision and the IFC file can put
//! the large offset into IfcMapConversion; and the choice of that frame for an element set.

use super::ModelOptions;
use crate::base::mesh::{self, norm, sub};
use crate::element::{Axis, ElementSet, Geometry};

/// World = origin + R(rotation) · local, R turning about the vertical axis (counter-clockwise from East).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Projected E, N, H of the local origin, whole metres.
    pub origin: [f64; 3],
    /// Angle of the local x axis from grid East, radians.
    pub rotation: f64,
}

impl LocalFrame {
    /// A world point (projected E, N, H) in local coordinates.
    pub fn to_local(&self, w: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        let d = sub(w, self.origin);
        [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]
    }
    /// A local point in world coordinates: the inverse of [`to_local`](Self::to_local).
    pub fn to_world(&self, l: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        [self.origin[0] + c * l[0] - s * l[1], self.origin[1] + s * l[0] + c * l[1], self.origin[2] + l[2]]
    }
    /// A direction (no translation) into the local frame.
    pub fn dir_to_local(&self, d: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]
    }
}

/// A whole-metre origin at the centre of the elements in plan and at their lowest point in height, and the
/// rotation of the first girder segment when asked for.
pub(super) fn choose(set: &ElementSet, opts: &ModelOptions) -> LocalFrame {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for e in &set.elements {
        for p in world_points(&e.geometry) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let origin = if lo[0].is_finite() {
        [((lo[0] + hi[0]) / 2.0).round(), ((lo[1] + hi[1]) / 2.0).round(), lo[2].floor()]
    } else {
        [0.0; 3]
    };
    let rotation = if opts.align_to_girder {
        set.elements.iter().find_map(|e| girder_heading(&e.geometry)).unwrap_or(0.0)
    } else {
        0.0
    };
    LocalFrame { origin, rotation }
}

/// The plan heading of a girder segment's axis, radians counter-clockwise from grid East; none for the
/// other kinds, which do not set the frame's rotation.
fn girder_heading(g: &Geometry) -> Option<f64> {
    match g {
        Geometry::GirderSegment(s) => Some(s.axis.direction[1].atan2(s.axis.direction[0])),
        Geometry::Pier(_)
        | Geometry::Column(_)
        | Geometry::DrumFooting(_)
        | Geometry::PadFooting(_)
        | Geometry::Terrain(_) => None,
    }
}

/// The world points that span an element, for the frame's origin.
fn world_points(g: &Geometry) -> Vec<[f64; 3]> {
    match g {
        Geometry::GirderSegment(s) => s.sections.iter().flat_map(|x| x.points.iter().map(|v| v.p)).collect(),
        Geometry::Pier(p) => p.sections.iter().flat_map(|x| x.corners.iter().map(|v| v.p)).collect(),
        Geometry::Column(c) => c.sections.iter().map(|x| x.centre.p).collect(),
        Geometry::PadFooting(f) => {
            f.corners.iter().flat_map(|c| [[c[0], c[1], f.z_min], [c[0], c[1], f.z_max]]).collect()
        }
        Geometry::DrumFooting(f) => f
            .circles
            .iter()
            .flat_map(|c| [[c.centre[0], c.centre[1], f.z_min], [c.centre[0], c.centre[1], f.z_max]])
            .collect(),
        Geometry::Terrain(t) => t.vertices.clone(),
    }
}

/// An axis in the local frame, its direction normalised (vertical if it has none).
pub(super) fn local_axis(a: &Axis, frame: &LocalFrame) -> Axis {
    let d = frame.dir_to_local(a.direction);
    let len = norm(d);
    Axis {
        origin: frame.to_local(a.origin),
        direction: if len > 0.0 { mesh::scale(d, 1.0 / len) } else { [0.0, 0.0, 1.0] },
    }
}
