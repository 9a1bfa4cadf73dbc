//! Robust primitives shared by the fitters: quantiles and scale, 2-D lines (total least squares with Tukey
//! re-weighting, RANSAC), circles (Kåsa, then orthogonal-distance refinement), and the principal direction
//! of a footprint.
//!
//! Scan data is never clean, so every estimator here starts from something outliers cannot move (a
//! median, a consensus set) and then down-weights points by their residual relative to a robust scale
//! (MAD), which keeps railing posts, vegetation and mixed pixels out of the result.

/// Deterministic randomness for RANSAC: fits must give the same answer on every run.
pub use super::rng::Rng;

/// The extent of the dense part of 1-D coordinates: the first and last 0.1 m bin holding at least a
/// tenth of the median bin's count, so stray points beyond an element's real ends do not stretch it.
/// The bins only find the ends; each end is then placed on the points themselves: the same density rule
/// on 10 mm bins inside the end bin (a tenth of the median density, scaled to the finer bin), and the
/// outermost point of the last such fine bin. Returning a coarse bin's edge would put an end face up to
/// 0.1 m (on average 50 mm) beyond the last point of the element.
/// `None` without spread or when more than `max_bins` bins would be needed (a wild outlier).
pub fn dense_extent(mut v: Vec<f64>, max_bins: usize) -> Option<(f64, f64)> {
    const BIN: f64 = 0.1;
    const FINE: f64 = 0.01;
    let (lo, hi) = (quantile(&mut v, 0.0), quantile(&mut v, 1.0));
    let n = ((hi - lo) / BIN).ceil() as usize + 1;
    if !(hi > lo) || n > max_bins {
        return None;
    }
    let bin = |x: f64| (((x - lo) / BIN) as usize).min(n - 1);
    let mut count = vec![0f64; n];
    for &x in &v {
        count[bin(x)] += 1.0;
    }
    let m = median(&mut count.clone()) * 0.1;
    let first = count.iter().position(|&c| c >= m)?;
    let last = count.iter().rposition(|&c| c >= m)?;
    // Fine bins over end bin `k`; `outer_low`: the end is at its low side.
    let refine = |k: usize, outer_low: bool| -> f64 {
        let b0 = lo + k as f64 * BIN;
        let nf = (BIN / FINE).round() as usize;
        let mut fine = vec![Vec::new(); nf];
        for &x in v.iter().filter(|&&x| bin(x) == k) {
            fine[(((x - b0) / FINE) as usize).min(nf - 1)].push(x);
        }
        let mf = m * FINE / BIN;
        let pick = if outer_low {
            fine.iter().find(|f| f.len() as f64 >= mf)
        } else {
            fine.iter().rev().find(|f| f.len() as f64 >= mf)
        };
        // A bin that is dense as a whole but in no 10 mm part of it: its points are spread evenly, and
        // its outermost point is the end.
        let nonempty = |f: &&Vec<f64>| !f.is_empty();
        let pts =
            pick.or_else(|| if outer_low { fine.iter().find(nonempty) } else { fine.iter().rev().find(nonempty) });
        match pts {
            Some(p) if outer_low => p.iter().copied().fold(f64::INFINITY, f64::min),
            Some(p) => p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            // Unreachable (a dense bin holds points), but the bin's edge is the answer it refines.
            None if outer_low => b0,
            None => b0 + BIN,
        }
    };
    Some((refine(first, true), refine(last, false)))
}

/// The minimum of a unimodal `f` on `[a, b]` by golden-section search, `iterations` shrinking steps.
pub fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iterations: usize) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..iterations {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if f(x1) <= f(x2) { b = x2 } else { a = x1 }
    }
    (a + b) / 2.0
}

/// The `q`-quantile (0–1) of `v` by selection; NaN for an empty slice. Reorders `v`.
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, x, _) = v.select_nth_unstable_by(k, f64::total_cmp);
    *x
}

/// The median of `v` (its 0.5-[`quantile`]); NaN for an empty slice. Reorders `v`.
pub fn median(v: &mut [f64]) -> f64 {
    quantile(v, 0.5)
}

/// Robust standard deviation of residuals around zero: 1.4826 × median |r|.
pub fn mad_sigma(r: &[f64]) -> f64 {
    let mut a: Vec<f64> = r.iter().map(|x| x.abs()).collect();
    1.4826 * median(&mut a)
}

/// Tukey biweight for residual `r` at tuning scale `c`.
pub(crate) fn tukey(r: f64, c: f64) -> f64 {
    let u = r / c;
    if u.abs() >= 1.0 { 0.0 } else { (1.0 - u * u).powi(2) }
}

/// A 2-D point or vector, m (a section plane's or the plan's coordinates).
pub type P2 = [f64; 2];

/// `a − b`.
pub(crate) fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// The dot product of two plan vectors.
pub(crate) fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// An infinite 2-D line through `p` with unit direction `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line2 {
    /// A point on the line.
    pub p: P2,
    /// Unit direction; positions along the line ([`Line2::along`]) count from `p` in this direction.
    pub d: P2,
}

impl Line2 {
    /// The line from `a` towards `b`, or `None` when the two (nearly) coincide.
    pub fn through(a: P2, b: P2) -> Option<Line2> {
        let d = sub(b, a);
        let n = d[0].hypot(d[1]);
        (n > 1e-12).then(|| Line2 { p: a, d: [d[0] / n, d[1] / n] })
    }
    /// Signed distance of `q` from the line (positive to the left of `d`).
    pub fn dist(&self, q: P2) -> f64 {
        cross(self.d, sub(q, self.p))
    }
    /// Position of the foot of `q` along the line.
    pub fn along(&self, q: P2) -> f64 {
        let v = sub(q, self.p);
        v[0] * self.d[0] + v[1] * self.d[1]
    }
    /// The point at position `t` along the line.
    pub fn at(&self, t: f64) -> P2 {
        [self.p[0] + t * self.d[0], self.p[1] + t * self.d[1]]
    }
    /// The intersection point, or None for (nearly) parallel lines.
    pub fn intersect(&self, o: &Line2) -> Option<P2> {
        let den = cross(self.d, o.d);
        if den.abs() < 1e-9 {
            return None;
        }
        let t = cross(sub(o.p, self.p), o.d) / den;
        Some(self.at(t))
    }
    /// Sine of the angle between two lines (0 for parallel).
    pub fn sin_angle(&self, o: &Line2) -> f64 {
        cross(self.d, o.d).abs()
    }
    /// Mirror image in the vertical line `x = c` (the section's symmetry axis).
    pub fn mirrored(&self, c: f64) -> Line2 {
        Line2 { p: [2.0 * c - self.p[0], self.p[1]], d: [-self.d[0], self.d[1]] }
    }
    /// The height of the line at abscissa `x` (None for a vertical line).
    pub fn y_at(&self, x: f64) -> Option<f64> {
        (self.d[0].abs() > 1e-9).then(|| self.p[1] + (x - self.p[0]) / self.d[0] * self.d[1])
    }
}

/// Weighted total-least-squares line (principal axis of the weighted scatter).
pub fn tls_line(pts: &[P2], w: &[f64]) -> Option<Line2> {
    let sw: f64 = w.iter().sum();
    if pts.len() < 2 || !(sw > 0.0) {
        return None;
    }
    let mut m = [0.0; 2];
    for (p, &wi) in pts.iter().zip(w) {
        m[0] += wi * p[0];
        m[1] += wi * p[1];
    }
    m = [m[0] / sw, m[1] / sw];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (p, &wi) in pts.iter().zip(w) {
        let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
        sxx += wi * dx * dx;
        sxy += wi * dx * dy;
        syy += wi * dy * dy;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let d = [theta.cos(), theta.sin()];
    d.iter().all(|v| v.is_finite()).then_some(Line2 { p: m, d })
}

/// A robust line fit and its statistics.
#[derive(Debug, Clone, Copy)]
pub struct LineFit {
    /// The fitted line.
    pub line: Line2,
    /// Robust scale of the residuals, m.
    pub sigma: f64,
    /// RMS of the inlier residuals, m.
    pub rms: f64,
    /// Points within 3 σ of the line.
    pub inliers: usize,
    /// Extent of the inliers along the line: first and last position.
    pub span: [f64; 2],
}

/// Smallest residual scale the re-weighting assumes, m: below the noise of any scanner, it keeps the
/// weights from collapsing onto a handful of points on exactly synthetic data.
const SIGMA_FLOOR: f64 = 5e-4;

/// IRLS with Tukey weights (c = 4.685 σ, σ from the MAD) from `init` (or the plain TLS line).
pub fn robust_line(pts: &[P2], init: Option<Line2>) -> Option<LineFit> {
    let mut line = match init {
        Some(l) => l,
        None => tls_line(pts, &vec![1.0; pts.len()])?,
    };
    let mut w = vec![1.0; pts.len()];
    let mut sigma = SIGMA_FLOOR;
    for _ in 0..8 {
        let r: Vec<f64> = pts.iter().map(|&q| line.dist(q)).collect();
        sigma = mad_sigma(&r).max(SIGMA_FLOOR);
        for (wi, ri) in w.iter_mut().zip(&r) {
            *wi = tukey(*ri, 4.685 * sigma);
        }
        let next = tls_line(pts, &w)?;
        let moved = (next.dist(line.p)).abs() + next.sin_angle(&line);
        line = next;
        if moved < 1e-7 {
            break;
        }
    }
    let cut = 3.0 * sigma;
    let (mut n, mut ss, mut lo, mut hi) = (0usize, 0.0, f64::INFINITY, f64::NEG_INFINITY);
    for &q in pts {
        let r = line.dist(q);
        if r.abs() <= cut {
            n += 1;
            ss += r * r;
            let t = line.along(q);
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    (n >= 2).then(|| LineFit { line, sigma, rms: (ss / n as f64).sqrt(), inliers: n, span: [lo, hi] })
}

/// RANSAC: the line through two sample points with most points within `tol`, refined robustly.
pub fn ransac_line(pts: &[P2], tol: f64, accept: impl Fn(&Line2) -> bool, rng: &mut Rng) -> Option<LineFit> {
    if pts.len() < 2 {
        return None;
    }
    let mut best: Option<(usize, Line2)> = None;
    for _ in 0..200 {
        let (a, b) = (pts[rng.below(pts.len())], pts[rng.below(pts.len())]);
        let Some(l) = Line2::through(a, b) else { continue };
        if !accept(&l) {
            continue;
        }
        let n = pts.iter().filter(|&&q| l.dist(q).abs() <= tol).count();
        if best.is_none_or(|(m, _)| n > m) {
            best = Some((n, l));
        }
    }
    let (_, l) = best?;
    let inl: Vec<P2> = pts.iter().copied().filter(|&q| l.dist(q).abs() <= tol).collect();
    robust_line(&inl, Some(l))
}

/// A fitted circle.
#[derive(Debug, Clone, Copy)]
pub struct CircleFit {
    /// Centre, in the coordinates of the fitted points.
    pub centre: P2,
    /// Radius, m.
    pub radius: f64,
    /// RMS of the inlier residuals (distance from the circle), m.
    pub rms: f64,
    /// Points within 3 σ of the circle.
    pub inliers: usize,
}

/// Kåsa's algebraic circle: least squares of x² + y² + D x + E y + F = 0 (weighted). Biased on short
/// arcs and pulled by outliers, so only a starting value.
pub fn kasa(pts: &[P2], w: &[f64]) -> Option<(P2, f64)> {
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    let sw: f64 = w.iter().sum();
    if !(sw > 0.0) {
        return None;
    }
    // Centre the data: the normal equations of raw projected coordinates are hopelessly ill-conditioned.
    let m = pts.iter().zip(w).fold([0.0; 2], |m, (p, &wi)| [m[0] + wi * p[0] / sw, m[1] + wi * p[1] / sw]);
    for (p, &wi) in pts.iter().zip(w) {
        let (x, y) = (p[0] - m[0], p[1] - m[1]);
        let row = nalgebra::Vector3::new(x, y, 1.0);
        a += wi * row * row.transpose();
        b += wi * row * -(x * x + y * y);
    }
    let s = a.lu().solve(&b)?;
    let c = [-s[0] / 2.0, -s[1] / 2.0];
    let r2 = c[0] * c[0] + c[1] * c[1] - s[2];
    (r2 > 0.0).then(|| ([c[0] + m[0], c[1] + m[1]], r2.sqrt()))
}

/// Orthogonal-distance circle by Gauss–Newton with Tukey re-weighting, from a starting circle.
pub fn geometric_circle(pts: &[P2], init: (P2, f64)) -> Option<CircleFit> {
    geometric_circle_within(pts, init, f64::INFINITY)
}

/// [`geometric_circle`] with the residual scale held at or below `sigma_max`. The scale is otherwise the
/// MAD of all residuals, which is right while most points lie on the circle; when they do not (a slab that
/// holds a footing's whole top face besides its mantle) it grows to the spread of the clutter, and every
/// point, a metre off, counts as an inlier of a circle that fits nothing.
fn geometric_circle_within(pts: &[P2], init: (P2, f64), sigma_max: f64) -> Option<CircleFit> {
    let (mut c, mut r) = init;
    let mut sigma = SIGMA_FLOOR;
    for _ in 0..30 {
        let res: Vec<f64> = pts.iter().map(|p| (p[0] - c[0]).hypot(p[1] - c[1]) - r).collect();
        sigma = mad_sigma(&res).clamp(SIGMA_FLOOR, sigma_max.max(SIGMA_FLOOR));
        let mut jtj = nalgebra::Matrix3::<f64>::zeros();
        let mut jtr = nalgebra::Vector3::<f64>::zeros();
        for (p, &ri) in pts.iter().zip(&res) {
            let wi = tukey(ri, 4.685 * sigma);
            let d = (p[0] - c[0]).hypot(p[1] - c[1]);
            if wi == 0.0 || d < 1e-12 {
                continue;
            }
            let j = nalgebra::Vector3::new(-(p[0] - c[0]) / d, -(p[1] - c[1]) / d, -1.0);
            jtj += wi * j * j.transpose();
            jtr += wi * j * ri;
        }
        let step = jtj.lu().solve(&(-jtr))?;
        c = [c[0] + step[0], c[1] + step[1]];
        r += step[2];
        if step.norm() < 1e-8 {
            break;
        }
    }
    let (mut n, mut ss) = (0usize, 0.0);
    for p in pts {
        let ri = (p[0] - c[0]).hypot(p[1] - c[1]) - r;
        if ri.abs() <= 3.0 * sigma {
            n += 1;
            ss += ri * ri;
        }
    }
    (n >= 3 && r > 0.0 && r.is_finite()).then(|| CircleFit {
        centre: c,
        radius: r,
        rms: (ss / n as f64).sqrt(),
        inliers: n,
    })
}

/// Points on which RANSAC counts its consensus.
const CONSENSUS_SAMPLE: usize = 2000;

/// Circle through three points.
fn circle3(a: P2, b: P2, c: P2) -> Option<(P2, f64)> {
    let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
    if d.abs() < 1e-12 {
        return None;
    }
    let (a2, b2, c2) = (a[0] * a[0] + a[1] * a[1], b[0] * b[0] + b[1] * b[1], c[0] * c[0] + c[1] * c[1]);
    let ux = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d;
    let uy = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d;
    Some(([ux, uy], (a[0] - ux).hypot(a[1] - uy)))
}

/// Robust circle: RANSAC consensus (so clutter cannot drag the start), Kåsa on the consensus set,
/// then the geometric refinement on all points.
pub fn robust_circle(pts: &[P2], tol: f64, rng: &mut Rng) -> Option<CircleFit> {
    if pts.len() < 3 {
        return None;
    }
    // Consensus is counted on a random subset: a few thousand points decide as well as all of them.
    let sample: Vec<P2> = if pts.len() > CONSENSUS_SAMPLE {
        (0..CONSENSUS_SAMPLE).map(|_| pts[rng.below(pts.len())]).collect()
    } else {
        pts.to_vec()
    };
    let mut best: Option<(usize, (P2, f64))> = None;
    for _ in 0..300 {
        let Some(c) =
            circle3(sample[rng.below(sample.len())], sample[rng.below(sample.len())], sample[rng.below(sample.len())])
        else {
            continue;
        };
        let n = sample.iter().filter(|p| ((p[0] - c.0[0]).hypot(p[1] - c.0[1]) - c.1).abs() <= tol).count();
        if best.is_none_or(|(m, _)| n > m) {
            best = Some((n, c));
        }
    }
    let (_, c0) = best?;
    let inl: Vec<P2> =
        pts.iter().copied().filter(|p| ((p[0] - c0.0[0]).hypot(p[1] - c0.0[1]) - c0.1).abs() <= tol).collect();
    let start = kasa(&inl, &vec![1.0; inl.len()]).unwrap_or(c0);
    // The consensus band bounds the scale: a circle's inliers are the points RANSAC could call so.
    geometric_circle_within(pts, start, tol)
}

/// Share of the 36 sectors of 10° around the circle (`c`, `r`) that hold a point within `band` of it: how
/// much of the circle the points show (a third for a column seen from one side, near 0 for a flat face
/// that a huge circle happens to fit).
pub fn arc_cover(pts: &[P2], c: P2, r: f64, band: f64) -> f64 {
    let mut sectors = [false; 36];
    for p in pts {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        if (dx.hypot(dy) - r).abs() <= band {
            let a = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
            sectors[((a / std::f64::consts::TAU * 36.0) as usize).min(35)] = true;
        }
    }
    sectors.iter().filter(|&&s| s).count() as f64 / 36.0
}

/// Whether `q` lies inside (or on) the convex polygon `poly`, whose corners go counter-clockwise.
pub fn inside_convex(poly: &[P2], q: P2) -> bool {
    (0..poly.len()).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0
    })
}

/// Whether the closed polygon `p` is simple: no two non-adjacent edges cross. Collinear runs (as from
/// split edges) are fine, and crossings closer than 1e-12 m² in the cross products do not count. A
/// section ring that fails this cannot be lofted or triangulated, so every stage that builds one checks.
pub fn is_simple_polygon(p: &[P2]) -> bool {
    let n = p.len();
    const EPS: f64 = 1e-12;
    let cross = |o: P2, a: P2, b: P2| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let opposite = |x: f64, y: f64| (x > EPS && y < -EPS) || (x < -EPS && y > EPS);
    let hit = |a: P2, b: P2, c: P2, d: P2| {
        opposite(cross(a, b, c), cross(a, b, d)) && opposite(cross(c, d, a), cross(c, d, b))
    };
    (0..n).all(|i| (i + 2..n).all(|j| (i == 0 && j == n - 1) || !hit(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])))
}

/// The signed area of the plan polygon `p` (shoelace formula), m²: positive when its corners go
/// counter-clockwise seen from above, negative clockwise.
pub fn signed_area(p: &[P2]) -> f64 {
    (0..p.len())
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// Convex hull (Andrew's monotone chain) of plan points, as indices, counter-clockwise; collinear and
/// repeated points are left out.
pub fn convex_hull(p: &[P2]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..p.len()).collect();
    idx.sort_by(|&a, &b| p[a][0].total_cmp(&p[b][0]).then(p[a][1].total_cmp(&p[b][1])));
    let cross = |o: usize, a: usize, b: usize| {
        (p[a][0] - p[o][0]) * (p[b][1] - p[o][1]) - (p[a][1] - p[o][1]) * (p[b][0] - p[o][0])
    };
    let mut h: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &usize>> =
            if pass == 0 { Box::new(idx.iter()) } else { Box::new(idx.iter().rev()) };
        for &i in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], i) <= 0.0 {
                h.pop();
            }
            h.push(i);
        }
        h.pop();
    }
    h
}

/// Centres of the `cell`-sized cells of a footprint that hold at least a twentieth of the 99th-percentile
/// count (stray returns, vegetation and outliers left out), sorted.
fn dense_cells(xy: impl Iterator<Item = P2>, cell: f64) -> Vec<P2> {
    let mut cells: std::collections::HashMap<(i64, i64), u32> = std::collections::HashMap::new();
    for p in xy {
        *cells.entry(((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)).or_default() += 1;
    }
    let mut counts: Vec<f64> = cells.values().map(|&c| c as f64).collect();
    let min = 0.05 * quantile(&mut counts, 0.99);
    let mut c: Vec<P2> = cells
        .into_iter()
        .filter(|&(_, n)| n as f64 >= min)
        .map(|((i, j), _)| [(i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell])
        .collect();
    c.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    c
}

/// Side direction of the smallest-area rectangle around a footprint's dense cells ([`dense_cells`]),
/// found by rotating calipers over their convex hull (one side of that rectangle lies on a hull edge),
/// with the centroid of the cells. Why beside [`footprint_direction`]: the principal axis of a nearly
/// square pad turns with whatever part of it the scan saw (columns standing on it shadow its top and
/// sides), while its outline, and so the rectangle around it, keeps the pad's own directions.
pub fn min_rect_direction(xy: impl Iterator<Item = P2>, cell: f64) -> Option<(P2, P2)> {
    let c = dense_cells(xy, cell);
    let hull: Vec<P2> = convex_hull(&c).into_iter().map(|i| c[i]).collect();
    let mut best: Option<(f64, P2)> = None;
    for (k, &a) in hull.iter().enumerate() {
        let b = hull[(k + 1) % hull.len()];
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if !(len > 0.0) {
            continue;
        }
        let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let (mut u, mut v) = ((f64::INFINITY, f64::NEG_INFINITY), (f64::INFINITY, f64::NEG_INFINITY));
        for q in &hull {
            let (s, t) = (q[0] * d[0] + q[1] * d[1], -q[0] * d[1] + q[1] * d[0]);
            (u, v) = ((u.0.min(s), u.1.max(s)), (v.0.min(t), v.1.max(t)));
        }
        let area = (u.1 - u.0) * (v.1 - v.0);
        if best.is_none_or(|(a, _)| area < a) {
            best = Some((area, d));
        }
    }
    let n = c.len() as f64;
    let centre = [c.iter().map(|q| q[0]).sum::<f64>() / n, c.iter().map(|q| q[1]).sum::<f64>() / n];
    best.map(|(_, d)| (centre, d))
}

/// Principal direction of a horizontal footprint, robust to density and clutter: points are counted in
/// `cell`-sized cells, cells holding less than a twentieth of the 99th-percentile count (stray returns,
/// vegetation, outliers) are left out, and every remaining cell counts once, so the dense deck top near
/// a scanner does not tilt the axis; a second pass trims cells far off the main band (lamp posts).
pub fn footprint_direction(xy: impl Iterator<Item = P2>, cell: f64) -> Option<(P2, P2)> {
    let c = dense_cells(xy, cell);
    let mut line = tls_line(&c, &vec![1.0; c.len()])?;
    for _ in 0..2 {
        let mut d: Vec<f64> = c.iter().map(|&q| line.dist(q).abs()).collect();
        let lim = quantile(&mut d, 0.98) + cell;
        let w: Vec<f64> = c.iter().map(|&q| if line.dist(q).abs() <= lim { 1.0 } else { 0.0 }).collect();
        line = tls_line(&c, &w)?;
    }
    Some((line.p, line.d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_rect_direction_keeps_a_pads_sides_where_a_shadow_turns_its_principal_axis() {
        // A 5 × 7 m pad at 30°, its top seen on a 1 cm grid except a shadowed corner block of 3 × 4 m.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let pts: Vec<P2> = (0..500)
            .flat_map(|i| (0..700).map(move |j| (i as f64 * 0.01, j as f64 * 0.01)))
            .filter(|&(u, v)| !(u > 2.0 && v > 3.0))
            .map(|(u, v)| [u * c - v * s, u * s + v * c])
            .collect();
        let angle = |d: P2| d[1].atan2(d[0]).to_degrees().rem_euclid(90.0);
        let (_, principal) = footprint_direction(pts.iter().copied(), 0.05).expect("an axis");
        let (_, rect) = min_rect_direction(pts.iter().copied(), 0.05).expect("a rectangle");
        assert!((angle(principal) - 30.0).abs() > 2.0, "the shadow turns the principal axis: {}", angle(principal));
        assert!((angle(rect) - 30.0).abs() < 0.5, "the rectangle keeps the sides: {}°", angle(rect));
    }

    #[test]
    fn signed_area_is_positive_counter_clockwise() {
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        assert_eq!(signed_area(&square), 2.0);
        let mut clockwise = square;
        clockwise.reverse();
        assert_eq!(signed_area(&clockwise), -2.0);
    }

    #[test]
    fn dense_extent_ends_on_the_points_not_on_a_bin_edge() {
        // Points every 2 mm over [0.037, 10.0137], an end face of 200 points at 10.0137, and stray
        // returns up to 0.6 m beyond: the ends are the points', not a 0.1 m bin's.
        let mut v: Vec<f64> = (0..4989).map(|i| 0.037 + i as f64 * 0.002).collect();
        v.extend((0..200).map(|i| 10.0137 - (i % 3) as f64 * 1e-4));
        v.extend([10.3, 10.45, 10.6, -0.4]);
        let (a, b) = dense_extent(v, 1000).expect("an extent");
        assert!((a - 0.037).abs() < 0.002, "start {a}");
        assert!((b - 10.0137).abs() < 0.002, "end {b}");
    }

    #[test]
    fn robust_line_ignores_outliers() {
        let mut rng = Rng::new(1);
        let mut pts: Vec<P2> = (0..200).map(|i| [i as f64 * 0.01, 2.0 + 0.5 * i as f64 * 0.01]).collect();
        for _ in 0..60 {
            pts.push([rng.below(200) as f64 * 0.01, 3.0 + rng.below(100) as f64 * 0.01]);
        }
        let f = robust_line(&pts, None).unwrap();
        assert!(f.line.dist([1.0, 2.5]).abs() < 1e-6, "{f:?}");
        assert!((f.line.d[1] / f.line.d[0] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn circle_fit_recovers_an_arc_with_clutter() {
        let mut rng = Rng::new(7);
        let mut pts: Vec<P2> = (0..300)
            .map(|i| (i as f64 / 300.0 * 2.0).sin_cos())
            .map(|(s, c)| [512345.0 + 5.5 * c, 6612345.0 + 5.5 * s])
            .collect();
        for _ in 0..50 {
            pts.push([512345.0 + rng.below(1000) as f64 * 0.01, 6612345.0 + rng.below(1000) as f64 * 0.01]);
        }
        let f = robust_circle(&pts, 0.02, &mut rng).unwrap();
        assert!((f.radius - 5.5).abs() < 1e-6 && (f.centre[0] - 512345.0).abs() < 1e-6, "{f:?}");
    }

    /// A slab through a footing's top holds its rim and, three times as many, the filled face inside: the
    /// circle counts only the rim as inliers, so a roundness share test sees a quarter, not everything.
    #[test]
    fn circle_inliers_stay_within_the_band_when_most_points_are_clutter() {
        let mut rng = Rng::new(3);
        let mut pts: Vec<P2> = (0..200)
            .map(|i| (i as f64 / 200.0 * std::f64::consts::TAU).sin_cos())
            .map(|(s, c)| [2.0 * c, 2.0 * s])
            .collect();
        for _ in 0..600 {
            pts.push([rng.below(3000) as f64 * 1e-3 - 1.5, rng.below(3000) as f64 * 1e-3 - 1.5]);
        }
        let f = robust_circle(&pts, 0.02, &mut rng).unwrap();
        assert!(f.inliers < 300 && f.rms < 0.03, "{f:?}");
    }

    #[test]
    fn quantiles_and_intersections() {
        let mut v = vec![5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(median(&mut v), 3.0);
        assert_eq!(quantile(&mut v, 1.0), 5.0);
        let a = Line2::through([0.0, 0.0], [1.0, 1.0]).unwrap();
        let b = Line2::through([0.0, 2.0], [2.0, 0.0]).unwrap();
        let p = a.intersect(&b).unwrap();
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
        assert!(a.intersect(&a).is_none());
    }
}
