//! The girder's axis in plan: a straight line, or a smooth curve fitted piecewise when the bridge curves.
//!
//! The girder fit cuts sections square to this axis. It starts from the footprint's straight direction,
//! measures the centre (symmetry axis) of every fitted section, and refines the axis from those centres:
//! a straight line when they lie on one, else a cubic B-spline of their lateral offset from a base line
//! ([`Offset`], fitted robustly with one knot every [`KNOT_SPACING`] — piecewise cubic, curvature
//! continuous, so circular arcs, transition curves and straights are all followed). Stations along a curved
//! axis are arc length, and offsets are measured along its normal, so a section of a curved girder is the
//! same 9-point section as on a straight one.

use super::girder::AxisFrame;
use crate::base::robust::{self, P2};

/// An axis that bends less than this from its chord over the girder is straight: far below what a curved
/// alignment bends (a 5 mm sagitta over 130 m is a 400 km radius) and above the noise of the section
/// centres averaged over a knot span.
pub const STRAIGHT_TOLERANCE: f64 = 0.005;
/// Spacing of the spline's knots along the girder, m: several sections per piece for averaging, short
/// enough that a 100 m radius deviates from a cubic by far less than a millimetre.
pub const KNOT_SPACING: f64 = 10.0;
/// A refit that moves a curved axis by less than this has converged, m.
const CONVERGED: f64 = 2e-4;
/// Step of the arc-length table, m.
const ARC_STEP: f64 = 0.1;
/// How far the arc-length table reaches beyond the fitted centres, m: over the ragged ends and extrapolated
/// end sections of any girder cloud; beyond it stations continue along the end tangents.
const ARC_MARGIN: f64 = 30.0;

/// A plan axis in the points' local frame.
#[derive(Debug, Clone)]
pub struct Centreline {
    /// The straight base line: the whole axis when `curve` is none, else what the curve's offset is
    /// measured from.
    pub base: AxisFrame,
    curve: Option<Curve>,
}

/// Lateral offset from the base line as a uniform cubic B-spline in the base station `u`, continued beyond
/// the fitted range with its end curvature (a girder's extrapolated ends — its ragged ends were dropped —
/// keep curving as the alignment does).
#[derive(Debug, Clone)]
struct Offset {
    u0: f64,
    h: f64,
    coef: Vec<f64>,
}

/// A curved axis: its offset function and the arc length along it.
#[derive(Debug, Clone)]
struct Curve {
    offset: Offset,
    /// First base station of the arc-length table: [`ARC_MARGIN`] before the fitted range.
    a0: f64,
    /// Arc length from base station 0 at base stations `a0 + k · ARC_STEP`.
    arc: Vec<f64>,
}

/// The uniform cubic B-spline basis at `t ∈ [0, 1]`: values, first and second derivatives per unit `t`.
fn basis(t: f64) -> [[f64; 4]; 3] {
    let (t2, t3, s) = (t * t, t * t * t, 1.0 - t);
    [
        [s * s * s / 6.0, (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0, (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0, t3 / 6.0],
        [-s * s / 2.0, (3.0 * t2 - 4.0 * t) / 2.0, (-3.0 * t2 + 2.0 * t + 1.0) / 2.0, t2 / 2.0],
        [s, 3.0 * t - 2.0, 1.0 - 3.0 * t, t],
    ]
}

impl Offset {
    fn cells(&self) -> usize {
        self.coef.len() - 3
    }
    fn u1(&self) -> f64 {
        self.u0 + self.h * self.cells() as f64
    }
    /// Cell and local parameter of `u`, clamped to the fitted range.
    fn locate(&self, u: f64) -> (usize, f64) {
        let x = ((u - self.u0) / self.h).clamp(0.0, self.cells() as f64);
        let i = (x.floor() as usize).min(self.cells() - 1);
        (i, x - i as f64)
    }
    /// Offset, slope and curvature term (second derivative) at base station `u`.
    fn eval(&self, u: f64) -> [f64; 3] {
        let inside = |u: f64| {
            let (i, t) = self.locate(u);
            let b = basis(t);
            let dot = |k: usize| (0..4).map(|j| b[k][j] * self.coef[i + j]).sum::<f64>();
            [dot(0), dot(1) / self.h, dot(2) / (self.h * self.h)]
        };
        let end = if u < self.u0 {
            self.u0
        } else if u > self.u1() {
            self.u1()
        } else {
            return inside(u);
        };
        let [v, d, dd] = inside(end);
        let x = u - end;
        [v + d * x + dd * x * x / 2.0, d + dd * x, dd]
    }

    /// Robust least-squares spline through `(u, offset)` samples: Tukey re-weighting on the MAD scale, and
    /// a light third-difference penalty that keeps spans without samples well posed without biasing a
    /// constant curvature.
    fn fit(samples: &[P2], cells: usize) -> Option<Offset> {
        let (lo, hi) = samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        if samples.len() < 2 * (cells + 3) || !(hi > lo) {
            return None;
        }
        let mut off = Offset { u0: lo, h: (hi - lo) / cells as f64, coef: vec![0.0; cells + 3] };
        let mut w = vec![1.0; samples.len()];
        for _ in 0..8 {
            let n = off.coef.len();
            let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
            let mut b = nalgebra::DVector::<f64>::zeros(n);
            for (p, &wi) in samples.iter().zip(&w) {
                let (i, t) = off.locate(p[0]);
                let bs = basis(t)[0];
                for j in 0..4 {
                    b[i + j] += wi * bs[j] * p[1];
                    for k in 0..4 {
                        a[(i + j, i + k)] += wi * bs[j] * bs[k];
                    }
                }
            }
            let lambda = 1e-7 * w.iter().sum::<f64>() / n as f64;
            for i in 0..n.saturating_sub(3) {
                let d = [-1.0, 3.0, -3.0, 1.0];
                for j in 0..4 {
                    for k in 0..4 {
                        a[(i + j, i + k)] += lambda * d[j] * d[k];
                    }
                }
            }
            let next = a.cholesky()?.solve(&b);
            let moved = next.iter().zip(&off.coef).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            off.coef = next.iter().copied().collect();
            let r: Vec<f64> = samples.iter().map(|p| p[1] - off.eval(p[0])[0]).collect();
            let sigma = robust::mad_sigma(&r).max(5e-4);
            w = r.iter().map(|&ri| robust::tukey(ri, 4.685 * sigma)).collect();
            if moved < 1e-6 {
                break;
            }
        }
        off.coef.iter().all(|c| c.is_finite()).then_some(off)
    }
}

impl Curve {
    fn new(offset: Offset) -> Curve {
        let a0 = offset.u0 - ARC_MARGIN;
        let steps = ((offset.u1() + ARC_MARGIN - a0) / ARC_STEP).ceil() as usize;
        let speed = |u: f64| offset.eval(u)[1].hypot(1.0);
        let mut arc = Vec::with_capacity(steps + 1);
        let mut s = 0.0;
        arc.push(0.0);
        for k in 0..steps {
            let u = a0 + k as f64 * ARC_STEP;
            // Simpson's rule per step: the integrand is smooth, so this is exact to far below a micrometre.
            s += ARC_STEP / 6.0 * (speed(u) + 4.0 * speed(u + ARC_STEP / 2.0) + speed(u + ARC_STEP));
            arc.push(s);
        }
        let mut c = Curve { offset, a0, arc };
        let at_zero = c.arc_length(0.0);
        c.arc.iter_mut().for_each(|s| *s -= at_zero);
        c
    }
    /// Arc length from base station 0 to base station `u`.
    fn arc_length(&self, u: f64) -> f64 {
        let last = self.arc.len() - 1;
        let x = (u - self.a0) / ARC_STEP;
        if x <= 0.0 || x >= last as f64 {
            let (end_u, end_s) =
                if x <= 0.0 { (self.a0, self.arc[0]) } else { (self.a0 + last as f64 * ARC_STEP, self.arc[last]) };
            return end_s + (u - end_u) * self.offset.eval(end_u)[1].hypot(1.0);
        }
        let k = x.floor() as usize;
        let f = x - k as f64;
        self.arc[k] + f * (self.arc[k + 1] - self.arc[k])
    }
    /// Base station at arc length `s`: bisection in the table, then Newton steps.
    fn base_station(&self, s: f64) -> f64 {
        let k = self.arc.partition_point(|&a| a < s).clamp(1, self.arc.len() - 1);
        let (a, b) = (self.arc[k - 1], self.arc[k]);
        let mut u = self.a0 + ((k - 1) as f64 + ((s - a) / (b - a)).clamp(-1e6, 1e6)) * ARC_STEP;
        for _ in 0..3 {
            u -= (self.arc_length(u) - s) / self.offset.eval(u)[1].hypot(1.0);
        }
        u
    }
    /// Base station of the foot of the perpendicular from base-frame point `(u, v)` onto the curve.
    fn foot(&self, u: f64, v: f64) -> f64 {
        let mut x = u;
        for _ in 0..12 {
            let [c, d, dd] = self.offset.eval(x);
            let f = (x - u) + (c - v) * d;
            let df = 1.0 + d * d + (c - v) * dd;
            let step = f / df.max(0.1);
            x -= step;
            if step.abs() < 1e-9 {
                break;
            }
        }
        x
    }
}

impl Centreline {
    /// The straight axis `base`.
    pub fn straight(base: AxisFrame) -> Centreline {
        Centreline { base, curve: None }
    }

    /// Whether the axis curves in plan (a spline offset from the base line).
    pub fn is_curved(&self) -> bool {
        self.curve.is_some()
    }

    /// Station along the axis, offset to its left and height of a local point.
    pub fn to_section(&self, p: [f64; 3]) -> [f64; 3] {
        let [u, v, z] = self.base.to_section(p);
        let Some(c) = &self.curve else { return [u, v, z] };
        let x = c.foot(u, v);
        let [o, d, _] = c.offset.eval(x);
        let y = (v - o - (u - x) * d) / d.hypot(1.0);
        [c.arc_length(x), y, z]
    }

    /// The local point at station `s`, offset `y`, height `z`.
    pub fn to_local(&self, s: f64, y: f64, z: f64) -> [f64; 3] {
        let Some(c) = &self.curve else { return self.base.to_local(s, y, z) };
        let u = c.base_station(s);
        let [o, d, _] = c.offset.eval(u);
        let k = d.hypot(1.0);
        self.base.to_local(u - y * d / k, o + y / k, z)
    }

    /// Unit horizontal direction from the axis point at station `s0` to the one at `s1` (the base direction
    /// on a straight axis).
    pub fn chord(&self, s0: f64, s1: f64) -> P2 {
        if self.curve.is_none() || s1 <= s0 {
            return self.base.d;
        }
        let (a, b) = (self.to_local(s0, 0.0, 0.0), self.to_local(s1, 0.0, 0.0));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let n = dx.hypot(dy);
        [dx / n, dy / n]
    }

    /// The axis through section centres `(station, offset)` measured in this axis's frame, or none when it
    /// already runs through them: a straight line while the centres lie within [`STRAIGHT_TOLERANCE`] of
    /// one, else a spline over the base line.
    pub fn refined(&self, centres: &[P2]) -> Option<Centreline> {
        if centres.len() < 3 {
            return None;
        }
        let l = robust::robust_line(centres, None)?.line;
        if l.d[0].abs() <= 0.5 {
            return None;
        }
        let (offset, slope) = (l.y_at(0.0).unwrap_or(0.0), l.d[1] / l.d[0]);
        let bends = self.curve.is_some() || self.bends(centres, offset, slope);
        if !bends {
            let moved = slope.abs() > 1e-5 || offset.abs() > 1e-3;
            return moved.then(|| Centreline::straight(self.base.shifted(offset, slope)));
        }
        // The centres in the base frame, and a spline through them.
        let base: Vec<P2> = centres
            .iter()
            .map(|&[s, y]| {
                let p = self.to_local(s, y, 0.0);
                let q = self.base.to_section(p);
                [q[0], q[1]]
            })
            .collect();
        let span = base.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let cells = (((span.1 - span.0) / KNOT_SPACING).round() as usize).clamp(1, 40);
        let offset = Offset::fit(&base, cells)?;
        // Settled when the refit moves the axis by less than CONVERGED anywhere over the centres (the
        // centres themselves scatter by their noise; the spline averages it).
        let moved = match &self.curve {
            None => f64::INFINITY,
            Some(c) => base.iter().map(|p| (offset.eval(p[0])[0] - c.offset.eval(p[0])[0]).abs()).fold(0.0, f64::max),
        };
        (moved > CONVERGED).then(|| Centreline { base: self.base, curve: Some(Curve::new(offset)) })
    }

    /// Whether the centres depart from the line `offset + slope · s` by more than the straight tolerance
    /// anywhere: judged on a spline through them, so single noisy sections do not count.
    fn bends(&self, centres: &[P2], offset: f64, slope: f64) -> bool {
        let r: Vec<P2> = centres.iter().map(|&[s, y]| [s, y - offset - slope * s]).collect();
        let span = r.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let cells = (((span.1 - span.0) / KNOT_SPACING).round() as usize).clamp(1, 40);
        let Some(spline) = Offset::fit(&r, cells) else { return false };
        let steps = ((span.1 - span.0) / 1.0).ceil().max(1.0) as usize;
        (0..=steps)
            .any(|k| spline.eval(span.0 + (span.1 - span.0) * k as f64 / steps as f64)[0].abs() > STRAIGHT_TOLERANCE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> AxisFrame {
        AxisFrame { o: [10.0, -4.0], d: [0.6, 0.8] }
    }

    /// Centres measured from a straight frame on an arc of radius `r` starting at the base origin.
    fn arc_centres(r: f64, len: f64) -> Vec<P2> {
        (0..=(len as usize * 2))
            .map(|k| {
                let s = k as f64 * 0.5;
                let th = s / r;
                [r * th.sin(), r * (1.0 - th.cos())]
            })
            .collect()
    }

    #[test]
    fn straight_centres_keep_a_straight_axis() {
        let c = Centreline::straight(base());
        let cs: Vec<P2> = (0..100).map(|k| [k as f64, 0.002 * ((k * 7919) % 13) as f64 / 13.0]).collect();
        let next = c.refined(&cs).map_or(c, |n| n);
        assert!(!next.is_curved());
    }

    #[test]
    fn an_arc_is_followed_with_arc_length_stations_and_normal_offsets() {
        let r = 150.0;
        let mut c = Centreline::straight(base());
        for _ in 0..3 {
            let cs: Vec<P2> = arc_centres(r, 60.0)
                .iter()
                .map(|&[u, v]| {
                    let p = base().to_local(u, v, 0.0);
                    let q = c.to_section(p);
                    [q[0], q[1]]
                })
                .collect();
            match c.refined(&cs) {
                Some(n) => c = n,
                None => break,
            }
        }
        assert!(c.is_curved());
        // A point 12 m left of the arc at arc length 40 m maps to station 40, offset 12, and back.
        let th = 40.0 / r;
        let p = base().to_local((r - 12.0) * th.sin(), r - (r - 12.0) * th.cos(), 3.0);
        let [s, y, z] = c.to_section(p);
        assert!((s - 40.0).abs() < 2e-4 && (y - 12.0).abs() < 2e-4 && z == 3.0, "{s} {y}");
        let q = c.to_local(s, y, z);
        assert!((q[0] - p[0]).abs() < 1e-6 && (q[1] - p[1]).abs() < 1e-6);
        // The chord of a short piece points along the arc's tangent at its middle.
        let d = c.chord(20.0, 30.0);
        let tm = 25.0 / r;
        let want = [0.6 * tm.cos() - 0.8 * tm.sin(), 0.8 * tm.cos() + 0.6 * tm.sin()];
        assert!((d[0] - want[0]).abs() < 1e-4 && (d[1] - want[1]).abs() < 1e-4, "{d:?} {want:?}");
    }

    #[test]
    fn spline_offsets_extrapolate_with_their_end_curvature() {
        let pts: Vec<P2> = (0..50).map(|k| [k as f64, 0.01 * (k as f64).powi(2)]).collect();
        let o = Offset::fit(&pts, 3).unwrap();
        let [v, d, _] = o.eval(49.0);
        assert!((v - 24.01).abs() < 1e-3 && (d - 0.98).abs() < 1e-3, "{v} {d}");
        // Beyond the samples the parabola continues with its end curvature.
        let [v2, d2, dd2] = o.eval(59.0);
        assert!(
            (v2 - 0.01 * 59.0f64.powi(2)).abs() < 1e-3 && (d2 - 1.18).abs() < 1e-3 && (dd2 - 0.02).abs() < 1e-4,
            "{v2} {d2} {dd2}"
        );
    }
}
