//! Rectangular spread footing: a vertical prism over a plan rectangle. Its four side faces are vertical
//! planes, so all the points of its mantle (below the top face) are fitted at once in plan: orientation
//! from the footprint, four robust face lines (the pier's section machinery), corners from their
//! intersections. The top is the flat top face where the scan saw it (the densest height among the points
//! well inside the rectangle, as for the cylindrical footing), the bottom the lowest points (where the
//! footing meets the ground).

use super::footing::densest_height;
use super::pier::{Frame2, initial_rectangle};
use super::section::{polygon, refine};
use super::{Points, params};
use crate::base::robust;
use crate::config::FoundationFit;
use crate::element::*;

/// Points this close to a footing corner stay out of the face fits, m (vertical edge roundings).
const CORNER: f64 = 0.2;
/// Points of the top face are those at least this far inside every side face (clear of the top edge's
/// rounding and its mixed pixels), m.
const INSIDE: f64 = 0.1;

/// Fits a rectangular footing to its points.
pub(super) fn fit(pts: &Points, index: u32, cfg: &FoundationFit) -> std::result::Result<Vec<ElementDef>, String> {
    let mut z: Vec<f64> = pts.xyz.iter().map(|p| p[2]).collect();
    let (lo, hi) = (robust::quantile(&mut z, 0.0005), robust::quantile(&mut z, 0.9995));
    let xy = pts.xyz.iter().map(|p| [p[0], p[1]]);
    let (o, d) = robust::footprint_direction(xy.clone(), 0.05).ok_or("no footing orientation in the footprint")?;
    let frame = Frame2 { o, d };
    let uv: Vec<_> = pts.xyz.iter().map(|&p| frame.to_uv(p)).collect();
    let start = initial_rectangle(&uv).ok_or_else(|| format!("too few points for a footing ({})", uv.len()))?;
    let (lines, fits) = refine(&uv, start, CORNER).ok_or("the footing's faces do not meet")?;
    let measured: [bool; 4] = std::array::from_fn(|k| fits[k].is_some());
    let lines: [_; 4] = std::array::from_fn(|k| if measured[k] { lines[k] } else { start[k] });
    let poly = polygon(&lines).ok_or("the footing's faces do not meet")?;
    let corners = poly.map(|q| {
        let w = frame.to_xy(q);
        [pts.origin[0] + w[0], pts.origin[1] + w[1]]
    });
    let used: u64 = fits.iter().flatten().map(|f| f.inliers as u64).sum();
    let ss: f64 = fits.iter().flatten().map(|f| f.rms * f.rms * f.inliers as f64).sum();
    let rms = if used > 0 { (ss / used as f64).sqrt() } else { 0.0 };
    let mut top_face: Vec<f64> = pts
        .xyz
        .iter()
        .zip(&uv)
        .filter(|(_, q)| lines.iter().all(|l| l.dist(**q).abs() > INSIDE) && robust::inside_convex(&poly, **q))
        .map(|(p, _)| p[2])
        .collect();
    let top = densest_height(&mut top_face, (4.0 * rms).max(1e-3)).unwrap_or(hi);
    let corner_status = std::array::from_fn(|j| {
        if measured[(j + 3) % 4] && measured[j] { VertexStatus::Measured } else { VertexStatus::Inferred }
    });
    let hidden = measured.iter().filter(|m| !**m).count();
    let mut warnings = Vec::new();
    if hidden > 0 {
        warnings.push(format!("{hidden} of 4 side faces without enough points: taken from the points' envelope"));
    }
    let inferred = corner_status.iter().filter(|s| **s == VertexStatus::Inferred).count();
    let (z_min, z_max) = (pts.world([0.0, 0.0, lo])[2], pts.world([0.0, 0.0, top])[2]);
    Ok(vec![ElementDef {
        id: format!("footing_{index}"),
        name: format!("Footing {index}"),
        geometry: Geometry::PadFooting(PadFooting { index, corners, corner_status, z_min, z_max }),
        quality: FitQuality {
            points_used: used,
            residual_rms: rms,
            slices_total: 1,
            slices_used: 1,
            dropped: Vec::new(),
            inferred_share: inferred as f64 / 4.0,
            warnings,
        },
        provenance: Provenance {
            sources: Vec::new(),
            method: "rectangular footing: 4 robust vertical face lines over the mantle".into(),
            parameters: params(cfg),
        },
    }])
}
