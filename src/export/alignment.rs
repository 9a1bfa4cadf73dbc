//! The girder axis as a road-style alignment: a straight horizontal layout and a piecewise-linear vertical
//! layout (one constant gradient per girder segment), fitted to the lofted girder sections.
//!
//! IFC4X3 writes it as IfcAlignment (the business layout) with its IfcCompositeCurve / IfcGradientCurve
//! geometry, and sweeps each girder segment's fitted cross-sections along it (IfcSectionedSolidHorizontal).
//! Plan: the total-least-squares line through the section centroids ([`crate::fit::robust::tls_line`]).
//! Height: the crown (highest vertex of each section), least squares over a linear spline whose knots are
//! the girder segment junctions, so each segment gets one gradient and the profile stays continuous.
//! A curved girder in plan is not fitted by an arc yet: the largest plan residual is reported so the caller
//! can warn (the parametric solid then still follows the line, its profiles offset sideways).

use crate::fit::robust::tls_line;
use crate::model::Solid;
use nalgebra::{DMatrix, DVector};

/// A fitted alignment in model-local coordinates (metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Alignment {
    /// Plan position of distance 0 (the first girder section) and the unit direction of travel.
    pub start: [f64; 2],
    pub direction: [f64; 2],
    /// Horizontal length, first to last girder section.
    pub length: f64,
    /// Vertical layout: (distance along, crown height) at the segment junctions, first at 0, last at `length`.
    pub knots: Vec<[f64; 2]>,
    /// Largest plan distance of a section centroid from the line, m.
    pub plan_residual: f64,
    /// Largest distance of a crown height from the vertical layout, m.
    pub height_residual: f64,
}

/// A constant-gradient piece of the vertical layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient {
    pub start: f64,
    pub length: f64,
    pub height: f64,
    /// Rise over horizontal run.
    pub gradient: f64,
}

fn centroid(ring: &[[f64; 3]]) -> [f64; 3] {
    let n = ring.len() as f64;
    let s = ring.iter().fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]]);
    s.map(|v| v / n)
}

fn crown(ring: &[[f64; 3]]) -> f64 {
    ring.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max)
}

impl Alignment {
    /// Fits the alignment to girder segments given in girder order; `None` without sections to fit to.
    pub fn fit(girder: &[&Solid]) -> Option<Alignment> {
        let rings: Vec<&Vec<[f64; 3]>> = girder.iter().flat_map(|s| s.rings.iter()).collect();
        if rings.len() < 2 {
            return None;
        }
        let plan: Vec<[f64; 2]> = rings.iter().map(|r| {
            let c = centroid(r);
            [c[0], c[1]]
        }).collect();
        let line = tls_line(&plan, &vec![1.0; plan.len()])?;
        // Travel from the first section to the last.
        let forward = line.along(plan[plan.len() - 1]) > line.along(plan[0]);
        let d = if forward { line.d } else { [-line.d[0], -line.d[1]] };
        let t0 = plan.iter().map(|p| (p[0] - line.p[0]) * d[0] + (p[1] - line.p[1]) * d[1]).fold(f64::INFINITY, f64::min);
        let t1 = plan.iter().map(|p| (p[0] - line.p[0]) * d[0] + (p[1] - line.p[1]) * d[1]).fold(f64::NEG_INFINITY, f64::max);
        let start = [line.p[0] + t0 * d[0], line.p[1] + t0 * d[1]];
        let mut a = Alignment { start, direction: d, length: t1 - t0, knots: Vec::new(), plan_residual: 0.0, height_residual: 0.0 };
        a.plan_residual = plan.iter().map(|p| line.dist(*p).abs()).fold(0.0, f64::max);
        // Knots at the junctions: the first section of every segment, and the end.
        let mut knots: Vec<f64> = girder.iter().filter_map(|s| s.rings.first()).map(|r| a.along(centroid(r))).collect();
        knots.push(a.length);
        knots[0] = 0.0;
        knots.dedup_by(|x, y| (*x - *y).abs() < 1e-6);
        let samples: Vec<(f64, f64)> = rings.iter().map(|r| (a.along(centroid(r)), crown(r))).collect();
        let heights = spline_fit(&knots, &samples)?;
        a.knots = knots.into_iter().zip(heights).map(|(s, h)| [s, h]).collect();
        a.height_residual = samples.iter().map(|(s, h)| (a.height(*s) - h).abs()).fold(0.0, f64::max);
        Some(a)
    }

    /// Horizontal distance along the alignment of the foot of `p`.
    pub fn along(&self, p: [f64; 3]) -> f64 {
        (p[0] - self.start[0]) * self.direction[0] + (p[1] - self.start[1]) * self.direction[1]
    }

    /// Plan unit vector to the left of the direction of travel.
    pub fn left(&self) -> [f64; 2] {
        [-self.direction[1], self.direction[0]]
    }

    /// Height of the vertical layout at distance `s` (extended by the end gradients beyond the ends).
    pub fn height(&self, s: f64) -> f64 {
        let g = self.gradients();
        let piece = g.iter().find(|g| s <= g.start + g.length).or(g.last());
        piece.map_or(0.0, |g| g.height + g.gradient * (s - g.start))
    }

    /// The point of the 3D axis at distance `s`.
    pub fn point(&self, s: f64) -> [f64; 3] {
        [self.start[0] + s * self.direction[0], self.start[1] + s * self.direction[1], self.height(s)]
    }

    /// The constant-gradient pieces between consecutive knots.
    pub fn gradients(&self) -> Vec<Gradient> {
        self.knots
            .windows(2)
            .map(|w| {
                let length = w[1][0] - w[0][0];
                Gradient { start: w[0][0], length, height: w[0][1], gradient: (w[1][1] - w[0][1]) / length }
            })
            .collect()
    }

    /// A section ring as a profile: its distance along the alignment (of the centroid) and each vertex as
    /// (offset to the left, height above the axis) — the profile coordinates IfcOpenShell sweeps with.
    pub fn profile(&self, ring: &[[f64; 3]]) -> (f64, Vec<[f64; 2]>) {
        let s = self.along(centroid(ring));
        let axis = self.point(s);
        let l = self.left();
        let pts = ring.iter().map(|p| [(p[0] - axis[0]) * l[0] + (p[1] - axis[1]) * l[1], p[2] - axis[2]]).collect();
        (s, pts)
    }
}

/// Least-squares heights at `knots` of the linear spline through `samples` (distance, height).
fn spline_fit(knots: &[f64], samples: &[(f64, f64)]) -> Option<Vec<f64>> {
    let (n, m) = (knots.len(), samples.len());
    if n < 2 || m < n {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(m, n);
    let b = DVector::from_iterator(m, samples.iter().map(|s| s.1));
    for (i, &(s, _)) in samples.iter().enumerate() {
        let k = knots.windows(2).position(|w| s <= w[1]).unwrap_or(n - 2);
        let t = ((s - knots[k]) / (knots[k + 1] - knots[k])).clamp(0.0, 1.0);
        a[(i, k)] = 1.0 - t;
        a[(i, k + 1)] = t;
    }
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    x.iter().all(|v| v.is_finite()).then(|| x.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(rings: Vec<Vec<[f64; 3]>>) -> Solid {
        let model = crate::model::build(&crate::model::sample::small_bridge(), &crate::model::Options::default()).unwrap();
        let mut s = model.solids.into_iter().next().unwrap();
        s.rings = rings;
        s
    }

    fn ring(x: f64, y: f64, top: f64) -> Vec<[f64; 3]> {
        vec![[x, y - 1.0, top - 2.0], [x, y + 1.0, top - 2.0], [x, y + 1.0, top], [x, y - 1.0, top]]
    }

    #[test]
    fn fits_line_and_gradients_through_junctions() {
        // Along x from 10 to 50, crown 100 rising 2 % to the junction at 30, then level.
        let h = |x: f64| if x <= 30.0 { 100.0 + 0.02 * (x - 10.0) } else { 100.4 };
        let a: Vec<_> = [10.0, 15.0, 20.0, 25.0].iter().map(|&x| ring(x, 5.0, h(x))).collect();
        let b: Vec<_> = [30.0, 35.0, 40.0, 45.0, 50.0].iter().map(|&x| ring(x, 5.0, h(x))).collect();
        let (sa, sb) = (solid(a), solid(b));
        let al = Alignment::fit(&[&sa, &sb]).unwrap();
        assert!((al.start[0] - 10.0).abs() < 1e-9 && (al.start[1] - 5.0).abs() < 1e-9, "{:?}", al.start);
        assert!((al.direction[0] - 1.0).abs() < 1e-12);
        assert!((al.length - 40.0).abs() < 1e-9);
        let g = al.gradients();
        assert_eq!(g.len(), 2);
        assert!((g[0].gradient - 0.02).abs() < 1e-9 && g[1].gradient.abs() < 1e-9, "{g:?}");
        assert!(al.height_residual < 1e-9 && al.plan_residual < 1e-9);
        let (s, p) = al.profile(&ring(35.0, 5.0, h(35.0)));
        assert!((s - 25.0).abs() < 1e-9);
        assert!((p[0][0] + 1.0).abs() < 1e-9 && (p[0][1] + 2.0).abs() < 1e-9 && p[2][1].abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn reversed_sections_travel_from_first_to_last() {
        let rings: Vec<_> = [50.0, 40.0, 30.0].iter().map(|&x| ring(x, 0.0, 10.0)).collect();
        let s = solid(rings);
        let al = Alignment::fit(&[&s]).unwrap();
        assert!((al.direction[0] + 1.0).abs() < 1e-12 && (al.start[0] - 50.0).abs() < 1e-9);
        assert!(Alignment::fit(&[&solid(vec![ring(0.0, 0.0, 1.0)])]).is_none());
    }
}
