//! Circular column: a robust circle per horizontal slice (RANSAC, Kåsa, geometric refinement with Tukey
//! weights), the axis through the circle centres, and a straight-or-tapered law (radius and centre linear
//! in height) that stands in for slices whose circle is missing or off.
//!
//! Whether a pier cloud is a column at all is decided from its slices ([`is_round`]): a circle explains
//! most points of a column's slice and covers a real arc of it, while on a rectangular pier a circle
//! either explains few points (it crosses the faces) or is a huge circle along one flat face (it covers
//! almost none of its own circumference).

use super::Points;
use super::pier::{self, Frame2};
use crate::base::robust::{self, P2, Rng};
use crate::config::PierFit;
use crate::element::*;

/// Distance from a candidate circle within which points count for its consensus, m (the mantle of a
/// cast column is round to a few millimetres; scan noise adds one or two).
pub(super) const CONSENSUS: f64 = 0.02;
/// Fewest inliers for a slice circle.
const MIN_POINTS: usize = 20;
/// Least share of its circumference a slice circle must show to be measured: below a fifth (72°) the
/// radius of an arc is poorly defined.
const MIN_ARC: f64 = 0.2;
/// Share of a slice's points the circle must explain for the slice to look round.
const ROUND_SHARE: f64 = 0.6;

/// One slice's circle, in the plan frame of the points.
#[derive(Debug, Clone, Copy)]
struct SliceCircle {
    z: f64,
    centre: P2,
    radius: f64,
    rms: f64,
    inliers: usize,
}

/// The circle of one slice when it is measured: enough inliers on a real arc.
fn slice_circle(z: f64, pts: &[P2], rng: &mut Rng) -> Option<SliceCircle> {
    if pts.len() < MIN_POINTS {
        return None;
    }
    let f = robust::robust_circle(pts, CONSENSUS, rng)?;
    let arc = robust::arc_cover(pts, f.centre, f.radius, CONSENSUS);
    (f.inliers >= MIN_POINTS && arc >= MIN_ARC).then_some(SliceCircle {
        z,
        centre: f.centre,
        radius: f.radius,
        rms: f.rms,
        inliers: f.inliers,
    })
}

/// Whether the element whose horizontal slices are `slices` is round: at least half of up to nine slabs
/// spread over its height have a measured circle explaining [`ROUND_SHARE`] of their points. A slab is one
/// slice, or consecutive slices pooled until they hold enough points to tell ([`pooled`]), so a column
/// that its neighbours hide to a few dozen points a slice is still told round. `seed` makes the RANSAC
/// draws repeatable.
pub(super) fn is_round(slices: &[Vec<P2>], seed: u64) -> bool {
    let full = pooled(slices, 2 * MIN_POINTS);
    if full.is_empty() {
        return false;
    }
    let picks = full.len().min(9);
    let mut rng = Rng::new(seed);
    let round = (0..picks)
        .map(|k| &full[(2 * k + 1) * full.len() / (2 * picks)])
        .filter(|s| slice_circle(0.0, s, &mut rng).is_some_and(|c| c.inliers as f64 >= ROUND_SHARE * s.len() as f64))
        .count();
    2 * round >= picks
}

/// Consecutive slices joined, bottom up, until each slab holds at least `min` points; a last short slab
/// is left out. A slice that holds enough on its own, with no short slice pending below it, stays alone,
/// so a well-seen element is judged slice by slice as before.
fn pooled(slices: &[Vec<P2>], min: usize) -> Vec<Vec<P2>> {
    let mut out: Vec<Vec<P2>> = Vec::new();
    let mut open: Vec<P2> = Vec::new();
    for s in slices {
        open.extend_from_slice(s);
        if open.len() >= min {
            out.push(std::mem::take(&mut open));
        }
    }
    out
}

/// The horizontal slices of a pier cloud in its own plan coordinates (for [`is_round`]).
pub(super) fn plan_slices(pts: &Points, cfg: &PierFit) -> Vec<Vec<P2>> {
    let Some((z0, z1)) = pier::z_range(pts) else { return Vec::new() };
    let n = ((z1 - z0) / cfg.slice_spacing).floor() as usize + 1;
    pier::slices(pts, &IDENTITY, z0, n, cfg).0.into_iter().map(|s| s.1).collect()
}

/// The plan frame of the points themselves.
const IDENTITY: Frame2 = Frame2 { o: [0.0, 0.0], d: [1.0, 0.0] };

/// `v(z) = a + b z` by a robust line through `(z, v)`, or the median of `v` when the heights do not
/// spread.
fn linear_law(samples: &[(f64, f64)]) -> impl Fn(f64) -> f64 + use<> {
    let pts: Vec<P2> = samples.iter().map(|&(z, v)| [z, v]).collect();
    let line = robust::robust_line(&pts, None).map(|f| f.line).filter(|l| l.d[0].abs() > 0.9);
    let mut vs: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let m = robust::median(&mut vs);
    move |z| line.and_then(|l| l.y_at(z)).unwrap_or(m)
}

/// Fits a circular column to a pier cloud.
pub(super) fn fit(pts: &Points, index: u32, cfg: &PierFit) -> std::result::Result<Vec<ElementDef>, String> {
    let (z0, z1) = pier::z_range(pts).ok_or("the points have no height extent")?;
    let n = ((z1 - z0) / cfg.slice_spacing).floor() as usize + 1;
    let (raw, partial, half) = pier::slices(pts, &IDENTITY, z0, n, cfg);
    let mut rng = Rng::new(u64::from(index) + 17);
    let fits: Vec<Option<SliceCircle>> = raw.iter().map(|(z, p)| slice_circle(*z, p, &mut rng)).collect();
    let measured: Vec<SliceCircle> = fits.iter().flatten().copied().collect();
    if measured.len() < 2 {
        return Err(format!("only {} of {} column slices hold a circle", measured.len(), raw.len()));
    }
    let law = |f: fn(&SliceCircle) -> f64| linear_law(&measured.iter().map(|c| (c.z, f(c))).collect::<Vec<_>>());
    let (radius, cx, cy) = (law(|c| c.radius), law(|c| c.centre[0]), law(|c| c.centre[1]));
    // A circle farther from the law than its own noise allows (clutter on the mantle, a slice cut by the
    // ground) gives way to the law, flagged inferred.
    let mut off: Vec<f64> = measured.iter().map(|c| (c.radius - radius(c.z)).abs()).collect();
    let limit = 3.0 * robust::median(&mut off).max(1e-3) + 2.0 * median_rms(&measured);
    let mut sections = Vec::new();
    let mut dropped = Vec::new();
    let (mut inferred, mut used, mut ss) = (0usize, 0u64, 0.0);
    for (fit, (z, p)) in fits.iter().zip(&raw) {
        let Some(c) = fit else {
            if !p.is_empty() {
                dropped.push(DroppedSlice { station: *z, reason: format!("no circle in {} points", p.len()) });
            }
            continue;
        };
        let off_law = (c.radius - radius(c.z)).abs().max((c.centre[0] - cx(c.z)).hypot(c.centre[1] - cy(c.z)));
        let ok = off_law <= limit;
        let (centre, r) = if ok { (c.centre, c.radius) } else { ([cx(c.z), cy(c.z)], radius(c.z)) };
        inferred += usize::from(!ok);
        used += c.inliers as u64;
        ss += c.rms * c.rms * c.inliers as f64;
        let status = if ok { VertexStatus::Measured } else { VertexStatus::Inferred };
        sections.push((c.z, centre, r, status));
    }
    let world: Vec<[f64; 3]> = sections.iter().map(|&(z, c, _, _)| pts.world([c[0], c[1], z])).collect();
    let axis = pier::axis_through(&world, pts.world([0.0, 0.0, z0])[2]).ok_or("the circle centres give no axis")?;
    let station = |p: [f64; 3]| (0..3).map(|i| (p[i] - axis.origin[i]) * axis.direction[i]).sum::<f64>();
    let secs: Vec<ColumnSection> = sections
        .iter()
        .zip(&world)
        .map(|(&(_, _, radius, status), &p)| ColumnSection {
            station: station(p),
            centre: Vertex { p, status },
            radius,
        })
        .collect();
    for z in partial {
        dropped.push(DroppedSlice { station: z, reason: "the column ends inside the slice".into() });
    }
    dropped.sort_by(|a, b| a.station.total_cmp(&b.station));
    for d in &mut dropped {
        d.station = pts.world([0.0, 0.0, d.station])[2];
    }
    let mut warnings = Vec::new();
    if inferred > 0 {
        warnings.push(format!("{inferred} slice circles off the column's straight-or-tapered law, taken from it"));
    }
    if !dropped.is_empty() {
        warnings.push(format!("{} slices without a circle", dropped.len()));
    }
    if half > cfg.slice_half_width {
        warnings.push(format!("sparse scan: slices thickened to ±{:.0} mm to hold enough points", half * 1e3));
    }
    let quality = FitQuality {
        points_used: used,
        residual_rms: if used > 0 { (ss / used as f64).sqrt() } else { 0.0 },
        slices_total: raw.len() as u32,
        slices_used: secs.len() as u32,
        dropped,
        inferred_share: inferred as f64 / secs.len() as f64,
        warnings,
    };
    let [bottom, top] = pier::cloud_extents(pts, &axis, z1);
    let geometry = Geometry::Column(Column { index, axis, sections: secs, bottom, top });
    Ok(vec![pier::pier_def(index, geometry, quality, "circular column: RANSAC, Kåsa, geometric circle per slice", cfg)])
}

fn median_rms(c: &[SliceCircle]) -> f64 {
    let mut r: Vec<f64> = c.iter().map(|c| c.rms).collect();
    robust::median(&mut r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slice of `n` points on a circle of radius `r` over `arc` of its circumference, and a square's
    /// outline of side `2r`.
    fn circle(r: f64, arc: f64, n: usize) -> Vec<P2> {
        (0..n).map(|k| k as f64 / n as f64 * arc * std::f64::consts::TAU).map(|a| [r * a.cos(), r * a.sin()]).collect()
    }
    fn square(r: f64, n: usize) -> Vec<P2> {
        (0..n)
            .map(|k| {
                let t = 8.0 * r * k as f64 / n as f64;
                let (side, s) = ((t / (2.0 * r)) as usize, t % (2.0 * r) - r);
                [[s, -r], [r, s], [-s, r], [-r, -s]][side.min(3)]
            })
            .collect()
    }

    #[test]
    fn round_slices_are_told_from_rectangular_ones() {
        let col: Vec<Vec<P2>> = (0..10).map(|_| circle(0.8, 0.4, 200)).collect();
        assert!(is_round(&col, 1), "a column seen over 40% of its mantle");
        let rect: Vec<Vec<P2>> = (0..10).map(|_| square(1.5, 400)).collect();
        assert!(!is_round(&rect, 1), "a square pier");
        let face: Vec<Vec<P2>> =
            (0..10).map(|_| (0..200).map(|k| [k as f64 * 0.02, 0.0005 * (k % 3) as f64]).collect()).collect();
        assert!(!is_round(&face, 1), "one flat face");
    }

    /// A column its neighbours hide to 15 points a slice (the middle one of three, seen between the
    /// others) is still round; a square pier as thinly seen is still not.
    #[test]
    fn thinly_seen_slices_are_pooled_before_they_are_judged() {
        let col: Vec<Vec<P2>> = (0..12)
            .map(|k| circle(0.6, 0.3, 15).into_iter().map(|p| [p[0] + 1e-4 * k as f64, p[1]]).collect())
            .collect();
        assert!(is_round(&col, 1), "a thinly seen column");
        let rect: Vec<Vec<P2>> = (0..12).map(|_| square(1.0, 15)).collect();
        assert!(!is_round(&rect, 1), "a thinly seen square pier");
        assert_eq!(pooled(&col, 40).len(), 4, "15-point slices pool in threes");
    }
}
