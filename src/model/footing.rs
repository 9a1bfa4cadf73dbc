//! A drum footing's solid: an exact cylinder when its circles agree, else the loft of its circles.

use super::circle::{Cylinder, circle_ring, circle_vertices, exact_cylinder};
use super::section::{Section, median_spacing, sections_between};
use super::solid::{beam_quantities, lofted_solid, solid_of};
use super::{LocalFrame, ModelOptions, Solid};
use crate::base::loft::Cap;
use crate::base::mesh::polygon_area;
use crate::element::{DrumFooting, ElementDef};

/// A drum footing: [`constant_circle`]'s exact cylinder, else its circles (in height order, each with the
/// vertex count that keeps the widest within the sagitta) lofted from `z_min` to `z_max`.
pub(super) fn solid(e: &ElementDef, f: &DrumFooting, frame: &LocalFrame, opts: &ModelOptions) -> Result<Solid, String> {
    let r_max = f.circles.iter().map(|c| c.radius).fold(0.0, f64::max);
    let n = circle_vertices(r_max, opts.circle_sagitta);
    let centre = |c: &crate::element::Circle| frame.to_local([c.centre[0], c.centre[1], c.z]);
    let ring = |c: [f64; 3], r: f64| circle_ring(c, r, n);
    let height = f.z_max - f.z_min;
    let mut solid = match constant_circle(f, frame, opts.cylinder_tolerance) {
        Some((c, r)) => {
            let base = [c[0], c[1], f.z_min - frame.origin[2]];
            let (body, quantities) = exact_cylinder(Cylinder { base, radius: r, height }, opts.circle_sagitta)?;
            solid_of(e, f.index, body, quantities)
        }
        None => {
            // Slices in height order (the elements file does not require it).
            let mut fitted: Vec<Section> =
                f.circles.iter().map(|c| Section { s: c.z, ring: ring(centre(c), c.radius) }).collect();
            fitted.sort_by(|a, b| a.s.total_cmp(&b.s));
            let secs = sections_between(&fitted, f.z_min, f.z_max);
            lofted_solid(e, f.index, &secs, Cap::Fan, |m, secs| {
                let mut q = beam_quantities(m, secs, height);
                q.length = 2.0 * r_max;
                q.width = Some(2.0 * r_max);
                q.height = Some(height);
                q.cross_section_area = secs.first().map(|s| polygon_area(&s.ring));
                q
            })?
        }
    };
    solid.slice_spacing = median_spacing(f.circles.iter().map(|c| c.z));
    Ok(solid)
}

/// Mean centre (local) and radius when every circle lies within `tol` of them.
fn constant_circle(f: &DrumFooting, frame: &LocalFrame, tol: f64) -> Option<([f64; 3], f64)> {
    let n = f.circles.len() as f64;
    let r = f.circles.iter().map(|c| c.radius).sum::<f64>() / n;
    let cx = f.circles.iter().map(|c| c.centre[0]).sum::<f64>() / n;
    let cy = f.circles.iter().map(|c| c.centre[1]).sum::<f64>() / n;
    let ok = f.circles.iter().all(|c| (c.radius - r).abs() <= tol && (c.centre[0] - cx).hypot(c.centre[1] - cy) <= tol);
    ok.then(|| (frame.to_local([cx, cy, frame.origin[2]]), r))
}
