//! The bridge axis in plan: straight, or a circular arc.
//!
//! Every element is designed in a straight frame (station `x` along the axis, offset `y` to its left,
//! height `z`) and then put onto the plan curve. Elements that follow the axis (girder, deck furniture,
//! terrain) are *bent*: station and offset become arc length and radial offset, so girder sections stay
//! square to the curved axis. Compact elements (piers, the foundation, a parked van) are *carried*
//! rigidly with the axis frame at their own station, so a rectangular pier stays rectangular, as built.
//! A straight axis maps every point to itself exactly (bit for bit), so straight scenes are unchanged.

use super::mesh::{Mesh, V3};

/// Plan curvature of the axis: 0 for a straight bridge, `1 / radius` for an arc turning left (positive)
/// or right (negative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanCurve {
    curvature: f64,
}

/// `sin(x) / x`, continuous at 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 { 1.0 - x * x / 6.0 } else { x.sin() / x }
}

impl PlanCurve {
    /// The axis of a bridge whose plan radius is `radius` (none: straight).
    pub fn new(radius: Option<f64>) -> PlanCurve {
        PlanCurve { curvature: radius.map_or(0.0, |r| 1.0 / r) }
    }

    pub fn is_straight(&self) -> bool {
        self.curvature == 0.0
    }

    /// Plan point of the axis at station `s`, its unit tangent and unit left normal.
    pub fn frame(&self, s: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let theta = self.curvature * s;
        let (sin, cos) = theta.sin_cos();
        // x = sin θ / κ, y = (1 − cos θ) / κ = 2 sin²(θ/2) / κ, both written so that κ → 0 is exact.
        let half = theta / 2.0;
        let point = [s * sinc(theta), s * half.sin() * sinc(half)];
        (point, [cos, sin], [-sin, cos])
    }

    /// A point of the straight design frame bent onto the curve: station `p.x` becomes arc length,
    /// offset `p.y` the distance from the axis along its normal there.
    pub fn bend(&self, p: V3) -> V3 {
        if self.is_straight() {
            return p;
        }
        let (a, _, n) = self.frame(p.x);
        V3::new(a[0] + p.y * n[0], a[1] + p.y * n[1], p.z)
    }

    /// A point of a compact element at station `s0`, moved rigidly with the axis frame there.
    pub fn carry(&self, s0: f64, p: V3) -> V3 {
        if self.is_straight() {
            return p;
        }
        let (a, t, n) = self.frame(s0);
        let along = p.x - s0;
        V3::new(a[0] + along * t[0] + p.y * n[0], a[1] + along * t[1] + p.y * n[1], p.z)
    }

    /// The inverse of [`PlanCurve::bend`]: station, offset and height of a plan point.
    pub fn unbend(&self, p: V3) -> V3 {
        if self.is_straight() {
            return p;
        }
        let r = 1.0 / self.curvature;
        // p − centre = (r − y)(sin θ, −cos θ) with the centre at (0, r).
        let sign = r.signum();
        let theta = (p.x * sign).atan2((r - p.y) * sign);
        let q = sign * p.x.hypot(p.y - r);
        V3::new(r * theta, r - q, p.z)
    }

    pub fn bend_mesh(&self, mut m: Mesh) -> Mesh {
        if !self.is_straight() {
            m.vertices.iter_mut().for_each(|v| *v = self.bend(*v));
        }
        m
    }

    pub fn carry_mesh(&self, s0: f64, mut m: Mesh) -> Mesh {
        if !self.is_straight() {
            m.vertices.iter_mut().for_each(|v| *v = self.carry(s0, *v));
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_is_the_identity_bit_for_bit() {
        let c = PlanCurve::new(None);
        let p = V3::new(12.345678, -6.54321, 3.0);
        assert_eq!(c.bend(p), p);
        assert_eq!(c.carry(10.0, p), p);
        assert_eq!(c.unbend(p), p);
    }

    #[test]
    fn arc_points_lie_at_their_radius_and_arc_length() {
        for r in [300.0, -120.0] {
            let c = PlanCurve::new(Some(r));
            let centre = V3::new(0.0, r, 0.0);
            for (s, y) in [(0.0, 0.0), (40.0, 0.0), (65.0, 12.5), (130.0, -16.75)] {
                let b = c.bend(V3::new(s, y, 1.0));
                // Distance from the centre is |r − y|; arc length along the axis is s.
                assert!(((b - centre).xy().norm() - (r - y).abs()).abs() < 1e-9, "r {r} s {s} y {y}");
                let back = c.unbend(b);
                assert!((back.x - s).abs() < 1e-9 && (back.y - y).abs() < 1e-9 && back.z == 1.0, "{back:?}");
            }
            // Tangent at the start is +x; the normal turns to the centre side.
            let (a, t, _) = c.frame(0.0);
            assert_eq!((a, t), ([0.0, 0.0], [1.0, 0.0]));
        }
    }

    #[test]
    fn carrying_keeps_distances() {
        let c = PlanCurve::new(Some(250.0));
        let (p, q) = (V3::new(64.0, 5.0, 0.0), V3::new(66.5, 8.0, 2.0));
        let d = (c.carry(65.0, p) - c.carry(65.0, q)).norm();
        assert!((d - (p - q).norm()).abs() < 1e-12);
        // The element's own station point lands where bending puts it.
        assert!((c.carry(65.0, V3::new(65.0, 7.0, 0.0)) - c.bend(V3::new(65.0, 7.0, 0.0))).norm() < 1e-12);
    }
}
