//! Corner fillet radius from the points near a corner of a fitted section: the radius whose rounded
//! corner (an arc tangent to both face lines, straight faces beyond the tangent points) fits the points
//! best, found by golden-section search with residuals capped so stray points cannot steer it.

use crate::base::robust::P2;

fn unit(a: P2) -> Option<P2> {
    let n = a[0].hypot(a[1]);
    (n > 1e-12).then(|| [a[0] / n, a[1] / n])
}

fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Distance from `p` to the rounded corner at `v` between rays `u1`, `u2` (unit), radius `r`.
pub fn rounded_distance(p: P2, v: P2, u1: P2, u2: P2, half: f64, r: f64) -> f64 {
    let t = r / half.tan();
    let b = unit([u1[0] + u2[0], u1[1] + u2[1]]).unwrap_or(u1);
    let c = [v[0] + b[0] * r / half.sin(), v[1] + b[1] * r / half.sin()];
    let (t1, t2) = ([v[0] + u1[0] * t, v[1] + u1[1] * t], [v[0] + u2[0] * t, v[1] + u2[1] * t]);
    let (a1, a2, q) = ([t1[0] - c[0], t1[1] - c[1]], [t2[0] - c[0], t2[1] - c[1]], [p[0] - c[0], p[1] - c[1]]);
    let s = cross(a1, a2).signum();
    // A sharp corner (r = 0) has no arc: only the two straight faces.
    if r > 1e-9 && cross(a1, q) * s >= 0.0 && cross(q, a2) * s >= 0.0 {
        return (q[0].hypot(q[1]) - r).abs();
    }
    // Beyond the tangent points: distance to the straight face.
    let ray = |u: P2| {
        let w = [p[0] - v[0], p[1] - v[1]];
        let along = (w[0] * u[0] + w[1] * u[1]).max(t);
        (w[0] - along * u[0]).hypot(w[1] - along * u[1])
    };
    ray(u1).min(ray(u2))
}

/// Fillet radius (m, 0 … `r_max`) of the corner `v` whose faces run towards `prev` and `next`, from the
/// section points within the corner region; None for a nearly straight corner (over 160°), too few points,
/// or points that do not tell the radius ([`determined`]).
pub fn corner_radius(pts: &[P2], prev: P2, v: P2, next: P2, r_max: f64) -> Option<f64> {
    let (u1, u2) = (unit([prev[0] - v[0], prev[1] - v[1]])?, unit([next[0] - v[0], next[1] - v[1]])?);
    let half = (u1[0] * u2[0] + u1[1] * u2[1]).clamp(-1.0, 1.0).acos() / 2.0;
    if half > 80f64.to_radians() || half < 5f64.to_radians() {
        return None;
    }
    let reach = 1.5 * r_max / half.tan();
    let near: Vec<P2> = pts.iter().copied().filter(|p| (p[0] - v[0]).hypot(p[1] - v[1]) <= reach).collect();
    if near.len() < 8 {
        return None;
    }
    let cost = |r: f64| near.iter().map(|&p| rounded_distance(p, v, u1, u2, half, r).min(0.02).powi(2)).sum::<f64>();
    let best = crate::base::robust::golden_min(cost, 0.0, r_max, 40);
    determined(cost, best, r_max)
}

/// Grid step of [`determined`]'s look round the best radius, m.
const RADIUS_STEP: f64 = 0.002;
/// How much worse than the best a radius may fit and still be as good as it: one point 5 mm (a few
/// times a survey scanner's range noise) farther off. A dip any smaller is one stray point's doing: on
/// a sparse end pier whose columns stop short of the corner, one point a few millimetres off a face line
/// made a 0.21 m arc fit 10⁻⁵ m² better than every radius from 0 to 0.18 m (the fillet is 90 mm),
/// while the corners that tell their radius on foreign p4 rise 10⁻⁴ m² or more a radius step away.
const AS_GOOD: f64 = 0.005 * 0.005;
/// Widest spread of radii that fit as well as the best for a corner to tell its radius, m.
pub(super) const TELLS: f64 = 0.02;

/// `best` if the corner's points tell its radius: no radius more than [`TELLS`] from it fits within
/// [`AS_GOOD`] of it. Points that stop short of the corner (a sparse scan's columns, one or two a face
/// near the corner) fit every radius up to where they begin equally well; the search then returns
/// whichever end it happens to converge to (0 on the foreign p4 piers, whose fillets are 87 mm), and
/// such a corner says only that the radius is at most that.
fn determined(cost: impl Fn(f64) -> f64, best: f64, r_max: f64) -> Option<f64> {
    let n = (r_max / RADIUS_STEP).ceil() as usize;
    let far = (0..=n).map(|i| (i as f64 * RADIUS_STEP).min(r_max)).filter(|&r| (r - best).abs() > TELLS);
    (!fits_as_well(cost, best, far)).then_some(best)
}

/// Whether any of `candidates` fits within [`AS_GOOD`] of `best` by `cost`: then the points do not tell
/// `best` from it (a corner's radius here, a hidden face's offset in [`super::hidden_face`]).
pub(super) fn fits_as_well(cost: impl Fn(f64) -> f64, best: f64, mut candidates: impl Iterator<Item = f64>) -> bool {
    let limit = cost(best) + AS_GOOD;
    candidates.any(|x| cost(x) <= limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_of_a_rounded_right_angle() {
        // Corner at the origin between the +x and +y faces, rounded with r = 0.1.
        let mut pts = Vec::new();
        for i in 0..200 {
            let t = i as f64 / 200.0 * 0.5;
            if t > 0.1 {
                pts.push([t, 0.0]);
                pts.push([0.0, t]);
            }
            let a = std::f64::consts::FRAC_PI_2 * i as f64 / 200.0;
            pts.push([0.1 - 0.1 * a.cos(), 0.1 - 0.1 * a.sin()]);
        }
        let r = corner_radius(&pts, [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], 0.3).unwrap();
        assert!((r - 0.1).abs() < 1e-4, "{r}");
        assert!(corner_radius(&pts, [1.0, 0.0], [0.0, 0.0], [-1.0, 0.001], 0.3).is_none());
    }

    #[test]
    fn points_that_stop_short_of_the_corner_tell_no_radius() {
        // A sparse scan's columns on both faces, none nearer the corner than 0.12 m: every radius up to
        // that fits them alike, so the corner tells none, whatever the search converges to.
        let pts: Vec<P2> =
            (0..6).flat_map(|i| [[0.12 + 0.06 * i as f64, 0.0], [0.0, 0.12 + 0.06 * i as f64]]).collect();
        assert_eq!(corner_radius(&pts, [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], 0.3), None);
        // One column on each arc tells it again.
        let mut told = pts.clone();
        let r = 0.09;
        for a in [0.3f64, 0.5, 0.7, 1.0, 1.2] {
            told.push([r - r * a.cos(), r - r * a.sin()]);
        }
        let got = corner_radius(&told, [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], 0.3).expect("told");
        assert!((got - r).abs() < 1e-3, "{got}");
    }
}
