//! A circular column's solid: an exact cylinder when plumb and constant, else the loft of its circles.

use super::circle::{Cylinder, circle_ring, circle_vertices, exact_cylinder};
use super::section::{Section, median_spacing, sections_between};
use super::solid::{beam_quantities, lofted_solid, solid_of};
use super::{LocalFrame, ModelOptions, Solid};
use crate::base::loft::Cap;
use crate::element::{Column, ElementDef};

/// A circular column: an exact cylinder when it is plumb and its circles agree within the cylinder
/// tolerance over the whole height (IFC writes it as an extruded circle profile), else the loft of its
/// circles, each with the vertex count that keeps the widest within the sagitta.
pub(super) fn solid(e: &ElementDef, c: &Column, frame: &LocalFrame, opts: &ModelOptions) -> Result<Solid, String> {
    let length = c.top.station - c.bottom.station;
    let at = |s: f64| frame.to_local(std::array::from_fn(|i| c.axis.origin[i] + s * c.axis.direction[i]));
    let mut solid = match straight_column(c, opts.cylinder_tolerance) {
        Some(r) => {
            let base = at(c.bottom.station);
            let height = at(c.top.station)[2] - base[2];
            let (body, mut quantities) = exact_cylinder(Cylinder { base, radius: r, height }, opts.circle_sagitta)?;
            // A column's length runs along its axis, and a column has no separate height.
            (quantities.length, quantities.height) = (length, None);
            solid_of(e, c.index, body, quantities)
        }
        None => {
            let r_max = c.sections.iter().map(|x| x.radius).fold(0.0, f64::max);
            let n = circle_vertices(r_max, opts.circle_sagitta);
            let fitted: Vec<Section> = c
                .sections
                .iter()
                .map(|x| Section { s: x.station, ring: circle_ring(frame.to_local(x.centre.p), x.radius, n) })
                .collect();
            let secs = sections_between(&fitted, c.bottom.station, c.top.station);
            lofted_solid(e, c.index, &secs, Cap::Fan, |m, secs| {
                let mut q = beam_quantities(m, secs, length);
                q.width = Some(2.0 * r_max);
                q
            })?
        }
    };
    solid.slice_spacing = median_spacing(c.sections.iter().map(|s| s.station));
    Ok(solid)
}

/// The mean radius of a column whose axis is plumb and whose circles all lie within `tol` of one vertical
/// cylinder (centre and radius).
fn straight_column(c: &Column, tol: f64) -> Option<f64> {
    let plumb = c.axis.direction[2] / c.axis.direction.iter().map(|v| v * v).sum::<f64>().sqrt();
    let n = c.sections.len() as f64;
    let r = c.sections.iter().map(|x| x.radius).sum::<f64>() / n;
    let cx = c.sections.iter().map(|x| x.centre.p[0]).sum::<f64>() / n;
    let cy = c.sections.iter().map(|x| x.centre.p[1]).sum::<f64>() / n;
    let height = c.top.station - c.bottom.station;
    let ok = (1.0 - plumb) * height < tol
        && c.sections
            .iter()
            .all(|x| (x.radius - r).abs() <= tol && (x.centre.p[0] - cx).hypot(x.centre.p[1] - cy) <= tol);
    ok.then_some(r)
}
