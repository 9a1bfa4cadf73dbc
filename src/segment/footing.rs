//! The footing under a pier that does not reach the ground: a vertical cylinder fitted to what stands
//! around the pier's foot.
//!
//! A pier whose lowest slice ends well above the terrain stands on something; the points below that
//! height, around the pier's foot and above the ground, are the footing's mantle plus whatever clutter
//! grows around it. A robust circle (RANSAC, then Kåsa and a geometric refinement with Tukey weights —
//! the same estimator the footing fitter uses) finds the mantle through the clutter, and it is accepted
//! only when the pier's foot lies inside it, so a bush beside a pier is never taken for a footing.
//! Points on the mantle (within a few residuals of the circle) or inside it, up to the pier's foot, are the
//! footing; the rest stay clutter.

use super::pier::Hull;
use crate::base::robust::{self, P2, Rng};

/// A cylindrical footing found in the scan.
#[derive(Debug, Clone)]
pub struct Cylinder {
    pub centre: P2,
    pub radius: f64,
    /// Top (local z): the lowest pier foot on it.
    pub top: f64,
    /// Distance from the circle within which points are on the mantle, m.
    pub band: f64,
}

/// RANSAC consensus distance, m: concrete mantles are round to a few millimetres, cast-in-place ones
/// to a few centimetres.
const CONSENSUS: f64 = 0.03;

/// Fits a footing to `candidates` (plan positions) under a pier foot outlined by `foot`.
pub fn fit(candidates: &[P2], foot: &Hull, seed: u64) -> Option<Cylinder> {
    if candidates.len() < 50 {
        return None;
    }
    let mut rng = Rng::new(seed);
    let f = robust::robust_circle(candidates, CONSENSUS, &mut rng)?;
    let c = foot.centroid();
    let inside = (c[0] - f.centre[0]).hypot(c[1] - f.centre[1]) < f.radius;
    let band = (3.0 * f.rms).clamp(0.01, 0.05);
    let on =
        candidates.iter().filter(|p| ((p[0] - f.centre[0]).hypot(p[1] - f.centre[1]) - f.radius).abs() <= band).count();
    let angles = robust::arc_cover(candidates, f.centre, f.radius, band);
    (inside && on >= 50 && on * 5 >= candidates.len() && angles >= 0.2).then_some(Cylinder {
        centre: f.centre,
        radius: f.radius,
        top: f64::NAN,
        band,
    })
}

impl Cylinder {
    /// Whether a plan position is on the mantle or inside it.
    pub fn holds(&self, p: P2) -> bool {
        (p[0] - self.centre[0]).hypot(p[1] - self.centre[1]) <= self.radius + self.band
    }
    /// Whether a plan position is on the mantle band.
    pub fn on_mantle(&self, p: P2) -> bool {
        ((p[0] - self.centre[0]).hypot(p[1] - self.centre[1]) - self.radius).abs() <= self.band
    }
}
