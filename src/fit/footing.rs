//! Cylindrical footing: one circle per horizontal slice — RANSAC consensus, Kåsa's algebraic fit on it,
//! then an orthogonal-distance (geometric) refinement with Tukey weights that rejects the outliers —
//! with centre, radius and residual per slice, and the height range of the points on the cylinder.

use super::{Fitter, Points};
use crate::base::robust::{self, P2, Rng};
use crate::config::FoundationFit;
use crate::element::*;

/// The [`Fitter`] of footings: drums (a circle per slice) and rectangular pads.
pub struct FootingFitter<'a> {
    /// The `[fit.foundation]` options.
    pub cfg: &'a FoundationFit,
}

/// Distance from a candidate circle within which points count for its consensus, m.
const CONSENSUS: f64 = 0.02;
/// Fewest points for a slice circle.
const MIN_POINTS: usize = 20;

impl Fitter for FootingFitter<'_> {
    fn fit(&self, pts: &Points, index: u32) -> std::result::Result<Vec<ElementDef>, String> {
        let sp = self.cfg.slice_spacing;
        let mut z: Vec<f64> = pts.xyz.iter().map(|p| p[2]).collect();
        if z.len() < MIN_POINTS {
            return Err(format!("a footing needs at least {MIN_POINTS} points, the cloud has {}", z.len()));
        }
        let (lo, hi) = (robust::quantile(&mut z, 0.0), robust::quantile(&mut z, 1.0));
        // Whole slices over the height; the top few millimetres of noise join the last one.
        let n = ((hi - lo) / sp).round().max(1.0) as usize;
        if n > 100_000 {
            return Err(format!("the points span {:.0} m in height: not one footing", hi - lo));
        }
        let mut slabs: Vec<Vec<P2>> = vec![Vec::new(); n];
        for p in &pts.xyz {
            slabs[(((p[2] - lo) / sp) as usize).min(n - 1)].push([p[0], p[1]]);
        }
        if !super::column::is_round(&slabs, 11) {
            return super::pad_footing::fit(pts, index, self.cfg);
        }
        let mut rng = Rng::new(11);
        let (mut circles, mut dropped) = (Vec::new(), Vec::new());
        for (k, s) in slabs.iter().enumerate() {
            let zc = lo + (k as f64 + 0.5) * sp;
            let fit = if s.len() >= MIN_POINTS { robust::robust_circle(s, CONSENSUS, &mut rng) } else { None };
            match fit.filter(|f| f.inliers >= MIN_POINTS) {
                Some(f) => circles.push(Circle {
                    z: pts.world([0.0, 0.0, zc])[2],
                    centre: [pts.origin[0] + f.centre[0], pts.origin[1] + f.centre[1]],
                    radius: f.radius,
                    residual_rms: f.rms,
                    points: f.inliers as u64,
                }),
                None => dropped.push(DroppedSlice {
                    station: pts.world([0.0, 0.0, zc])[2],
                    reason: format!("no circle in {} points", s.len()),
                }),
            }
        }
        drop_off_drum(&mut circles, &mut dropped, self.cfg.cylinder_tolerance);
        if circles.is_empty() {
            return Err(format!("no circle could be fitted in any of {n} slices"));
        }
        let (z_min, z_max) = z_extent(pts, &circles);
        let mut warnings = Vec::new();
        let (rmin, rmax) =
            circles.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.radius), b.max(c.radius)));
        if rmax - rmin > self.cfg.cylinder_tolerance {
            warnings.push(format!("radius varies by {:.1} mm over the height", (rmax - rmin) * 1000.0));
        }
        if !dropped.is_empty() {
            warnings.push(format!("{} slices dropped (no circle, or one off the drum)", dropped.len()));
        }
        let used: u64 = circles.iter().map(|c| c.points).sum();
        let ss: f64 = circles.iter().map(|c| c.residual_rms.powi(2) * c.points as f64).sum();
        let quality = FitQuality {
            points_used: used,
            residual_rms: (ss / used.max(1) as f64).sqrt(),
            slices_total: n as u32,
            slices_used: circles.len() as u32,
            dropped,
            inferred_share: 0.0,
            warnings,
        };
        Ok(vec![ElementDef {
            id: format!("footing_{index}"),
            name: format!("Footing {index}"),
            geometry: Geometry::DrumFooting(DrumFooting { index, circles, z_min, z_max }),
            quality,
            provenance: Provenance {
                sources: Vec::new(),
                method: "cylindrical footing: RANSAC, Kåsa, geometric circle per slice".into(),
                parameters: super::params(self.cfg),
            },
        }])
    }
}

/// Slice circles far off the drum the others agree on are no part of it, and are dropped with a reason.
///
/// A slice holding only a short arc of the mantle (a sparse scan's top slice where the footing meets the
/// ground, or clutter against it) admits a circle of any radius through that arc: on foreign p4 from the
/// raw stations, the top slice's circle came out at r = 10.9 km beside six at 5.436 m, and its sliver
/// facets stopped the model. A slice is off the drum when its circle lies farther from the median circle
/// (radius difference plus centre distance) than both ten cylinder tolerances and five robust sigmas of
/// that distance over the slices: a drum's slices agree to millimetres, a wrong arc misses by metres.
fn drop_off_drum(circles: &mut Vec<Circle>, dropped: &mut Vec<DroppedSlice>, cylinder_tolerance: f64) {
    if circles.len() < 3 {
        return;
    }
    let med = |f: &dyn Fn(&Circle) -> f64| robust::median(&mut circles.iter().map(f).collect::<Vec<_>>());
    let (r, cx, cy) = (med(&|c| c.radius), med(&|c| c.centre[0]), med(&|c| c.centre[1]));
    let off: Vec<f64> =
        circles.iter().map(|c| (c.radius - r).abs() + (c.centre[0] - cx).hypot(c.centre[1] - cy)).collect();
    let limit = (10.0 * cylinder_tolerance).max(5.0 * robust::mad_sigma(&off));
    let mut k = 0;
    circles.retain(|c| {
        let d = off[k];
        k += 1;
        if d <= limit {
            return true;
        }
        dropped.push(DroppedSlice {
            station: c.z,
            reason: format!("circle r {:.3} m lies {d:.3} m off the drum's median circle (r {r:.3} m)", c.radius),
        });
        false
    });
}

/// Height range of the points on or inside the cylinder of the median circle (its mantle and top face),
/// so ground and clutter around it do not stretch it.
///
/// The top is the footing's flat top face where the scan saw it: the densest height among the points
/// well inside the circle (within 0.9 of its radius, clear of any rounding of the top edge), the median
/// of those within a window of four times the circles' residual RMS (the scan's noise as the mantle
/// shows it) around that height. A high quantile of all points instead lets a few returns from
/// vegetation or a person on the top raise it by centimetres (32 mm on the p1 foreign scan, whose top
/// holds 192 points). Without points on the top face the high quantile stands.
fn z_extent(pts: &Points, circles: &[Circle]) -> (f64, f64) {
    let mut r: Vec<f64> = circles.iter().map(|c| c.radius).collect();
    let mut cx: Vec<f64> = circles.iter().map(|c| c.centre[0] - pts.origin[0]).collect();
    let mut cy: Vec<f64> = circles.iter().map(|c| c.centre[1] - pts.origin[1]).collect();
    let (r, cx, cy) = (robust::median(&mut r), robust::median(&mut cx), robust::median(&mut cy));
    let mut z: Vec<f64> =
        pts.xyz.iter().filter(|p| (p[0] - cx).hypot(p[1] - cy) <= r + CONSENSUS).map(|p| p[2]).collect();
    let (lo, mut hi) = (robust::quantile(&mut z, 0.0005), robust::quantile(&mut z, 0.9995));
    let mut rms: Vec<f64> = circles.iter().map(|c| c.residual_rms).collect();
    let window = (4.0 * robust::median(&mut rms)).max(1e-3);
    let mut top: Vec<f64> = pts.xyz.iter().filter(|p| (p[0] - cx).hypot(p[1] - cy) <= 0.9 * r).map(|p| p[2]).collect();
    if let Some(face) = densest_height(&mut top, window) {
        hi = face;
    }
    let (a, b) = (pts.world([0.0, 0.0, lo])[2], pts.world([0.0, 0.0, hi])[2]);
    if b > a { (a, b) } else { (a, a + 1e-3) }
}

/// The median of the heights in the `window`-wide band holding most of them, when that band holds at
/// least [`MIN_POINTS`] (a face, not a few stray returns). Reorders `z`.
pub(super) fn densest_height(z: &mut [f64], window: f64) -> Option<f64> {
    z.sort_by(f64::total_cmp);
    let (mut best, mut at, mut j) = (0usize, 0usize, 0usize);
    for i in 0..z.len() {
        while z[i] - z[j] > window {
            j += 1;
        }
        if i + 1 - j > best {
            (best, at) = (i + 1 - j, j);
        }
    }
    (best >= MIN_POINTS).then(|| z[at + best / 2])
}

/// How far outside a footing's outline the ground it stands in is looked up, m.
const GROUND_RING: f64 = 0.3;
/// Farthest a footing's bottom is taken down to the ground around it, m (as far as a pier's foot is,
/// [`super::pier::attach_extents`]).
const GROUND_REACH: f64 = 1.5;

/// Takes each footing's bottom down to the lowest terrain just outside its outline, where its points stop
/// above that ground, and says so in its warnings.
///
/// Why: a footing stands on or in the ground, but the last decimetres of its mantle are the part a scan
/// loses first: bushes and the slope round it hide them, and the ground filter takes what returns from
/// there for terrain. The bottom of its points is then no bottom of the footing, and the mantle between it
/// and the ground shows as a gap in the model. On foreign p1 from the raw stations the drum's points
/// stopped 0.23 m above the ground (the evaluator's largest footing error, 245 mm there; 18 mm from the
/// hand-segmented cloud, which keeps those returns). A footing whose points reach the ground is left as it
/// is, and one buried deeper than it shows is not guessed at.
pub fn reach_ground(elements: &mut [ElementDef]) {
    let terrains: Vec<Terrain> = elements
        .iter()
        .filter_map(|e| match &e.geometry {
            Geometry::Terrain(t) => Some(t.clone()),
            _ => None,
        })
        .collect();
    if terrains.is_empty() {
        return;
    }
    let ground = |ring: Vec<[f64; 2]>| {
        ring.into_iter().filter_map(|p| terrains.iter().find_map(|t| super::terrain::height_at(t, p))).reduce(f64::min)
    };
    for e in elements.iter_mut() {
        let (ring, z_min, z_max) = match &mut e.geometry {
            Geometry::DrumFooting(f) => {
                let Some(c) = f.circles.first() else { continue };
                let r = c.radius + GROUND_RING;
                let ring = (0..16)
                    .map(|k| {
                        let a = k as f64 * std::f64::consts::TAU / 16.0;
                        [c.centre[0] + r * a.cos(), c.centre[1] + r * a.sin()]
                    })
                    .collect();
                (ring, &mut f.z_min, f.z_max)
            }
            Geometry::PadFooting(f) => {
                let m = [0, 1].map(|k| f.corners.iter().map(|c| c[k]).sum::<f64>() / 4.0);
                let ring = f
                    .corners
                    .iter()
                    .map(|c| {
                        let (dx, dy) = (c[0] - m[0], c[1] - m[1]);
                        let l = dx.hypot(dy).max(1e-9);
                        [c[0] + GROUND_RING * dx / l, c[1] + GROUND_RING * dy / l]
                    })
                    .collect();
                (ring, &mut f.z_min, f.z_max)
            }
            Geometry::GirderSegment(_) | Geometry::Pier(_) | Geometry::Column(_) | Geometry::Terrain(_) => continue,
        };
        if let Some(g) = ground(ring)
            && g < *z_min
            && *z_min - g <= GROUND_REACH
            && g < z_max
        {
            e.quality.warnings.push(format!(
                "bottom taken down {:.3} m to the ground around it: its points stop above that ground",
                *z_min - g
            ));
            *z_min = g;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(z: f64, radius: f64, dx: f64) -> Circle {
        Circle { z, centre: [500_000.0 + dx, 6_600_000.0], radius, residual_rms: 0.001, points: 100 }
    }

    /// A drum of radius 5 m whose points stop at 101.0 m, in ground sloping 1 % from 100.5 m at its
    /// centre: its bottom goes down to the lowest ground 0.3 m outside it, with a warning. Ground above its
    /// bottom (a buried drum) or 2 m below it (beyond the reach) leaves it as it is.
    #[test]
    fn a_footing_bottom_is_taken_down_to_the_ground_around_it() {
        let (e0, n0) = (500_000.0, 6_600_000.0);
        let drum = ElementDef {
            id: "footing_1".into(),
            name: "Footing 1".into(),
            geometry: Geometry::DrumFooting(DrumFooting {
                index: 1,
                circles: vec![circle(101.5, 5.0, 0.0), circle(102.5, 5.0, 0.0)],
                z_min: 101.0,
                z_max: 103.0,
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        };
        let ground = |z0: f64| ElementDef {
            id: "terrain_1".into(),
            name: "Terrain 1".into(),
            geometry: Geometry::Terrain(Terrain {
                vertices: [[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]]
                    .map(|[x, y]| [e0 + x, n0 + y, z0 + 0.01 * x])
                    .to_vec(),
                triangles: vec![[0, 1, 2], [0, 2, 3]],
                filled: vec![false, false],
                contours: Vec::new(),
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        };
        let bottom = |z0: f64| {
            let mut els = vec![drum.clone(), ground(z0)];
            reach_ground(&mut els);
            let Geometry::DrumFooting(f) = &els[0].geometry else { panic!("a drum") };
            (f.z_min, els[0].quality.warnings.clone())
        };
        let (z, warnings) = bottom(100.5);
        assert!((z - (100.5 - 0.01 * 5.3)).abs() < 1e-9, "bottom {z}");
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("taken down 0.553 m"), "{}", warnings[0]);
        assert_eq!(bottom(101.5), (101.0, Vec::new()));
        assert_eq!(bottom(99.0), (101.0, Vec::new()));
    }

    #[test]
    fn a_slice_circle_through_a_short_arc_is_dropped_and_the_drum_kept() {
        // Foreign p4 from the raw stations: six slices on the drum, the top one a 10.9 km circle.
        let mut c: Vec<Circle> =
            (0..6).map(|k| circle(k as f64 * 0.5, 5.436 + 0.001 * (k % 3) as f64, 0.002)).collect();
        c.push(circle(3.0, 10_924.0, 10_900.0));
        let mut dropped = Vec::new();
        drop_off_drum(&mut c, &mut dropped, 0.01);
        assert_eq!(c.len(), 6);
        assert_eq!(dropped.len(), 1);
        assert_eq!(dropped[0].station, 3.0);
        assert!(dropped[0].reason.contains("off the drum"), "{}", dropped[0].reason);
        // A drum whose slices scatter by millimetres, or one bulging by 5 cm over a slice, keeps them all.
        let mut c: Vec<Circle> =
            (0..8).map(|k| circle(k as f64 * 0.5, 5.0 + 0.003 * ((k * 7) % 5) as f64, 0.0)).collect();
        c[3].radius += 0.05;
        drop_off_drum(&mut c, &mut dropped, 0.01);
        assert_eq!((c.len(), dropped.len()), (8, 1));
    }
}
