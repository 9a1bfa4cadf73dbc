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
use crate::base::robust::{self, Line2, LineFit, P2};
use crate::config::FoundationFit;
use crate::element::*;

/// Points this close to a footing corner stay out of the face fits, m (vertical edge roundings).
const CORNER: f64 = 0.2;
/// Points of the top face are those at least this far inside every side face (clear of the top edge's
/// rounding and its mixed pixels), m.
const INSIDE: f64 = 0.1;

/// The side faces fitted in one plan frame.
struct Trial {
    frame: Frame2,
    /// The points in the frame.
    uv: Vec<P2>,
    /// The envelope rectangle the faces were refined from.
    start: [Line2; 4],
    lines: [Line2; 4],
    fits: [Option<LineFit>; 4],
}

/// The side faces fitted in the frame of each orientation estimate, the footprint's principal axis
/// and its smallest enclosing rectangle ([`robust::min_rect_direction`]), keeping the one that measures
/// more faces (the principal axis on a tie). On a nearly square pad with columns on it the principal
/// axis turned 16° off (mixed4 seeds 2 and 3), no face fitted in that frame, and the envelope put the
/// corners 1.1–1.9 m off; the rectangle's direction was within 3°.
///
/// Where only some faces were measured, the frame is then turned to the measured faces' own direction
/// (a rectangle's sides are parallel or square to each other) and the faces fitted again, so the unseen
/// sides follow the seen ones rather than the estimate (viaduct seed 3: a pad estimated 5.5° off).
fn best_trial(pts: &Points) -> std::result::Result<Trial, String> {
    let xy = || pts.xyz.iter().map(|p| [p[0], p[1]]);
    let estimates = [robust::footprint_direction(xy(), 0.05), robust::min_rect_direction(xy(), 0.05)];
    let mut best: Option<Trial> = None;
    for (o, d) in estimates.into_iter().flatten() {
        let Some(t) = trial(pts, Frame2 { o, d }) else { continue };
        if best.as_ref().is_none_or(|b| measured_count(&t) > measured_count(b)) {
            best = Some(t);
        }
    }
    let mut best = best.ok_or_else(|| format!("no footing rectangle fits its {} points", pts.xyz.len()))?;
    for _ in 0..2 {
        let Some(turn) = (measured_count(&best) < 4).then(|| measured_turn(&best)).flatten() else { break };
        let (c, s) = (turn.cos(), turn.sin());
        let d = [best.frame.d[0] * c - best.frame.d[1] * s, best.frame.d[0] * s + best.frame.d[1] * c];
        match trial(pts, Frame2 { o: best.frame.o, d }) {
            Some(t) if measured_count(&t) >= measured_count(&best) => best = t,
            _ => break,
        }
    }
    Ok(best)
}

/// The side faces fitted in `frame`, from the envelope rectangle of the points in it.
fn trial(pts: &Points, frame: Frame2) -> Option<Trial> {
    let uv: Vec<P2> = pts.xyz.iter().map(|&p| frame.to_uv(p)).collect();
    let start = initial_rectangle(&uv)?;
    let (lines, fits) = refine(&uv, start, CORNER)?;
    Some(Trial { frame, uv, start, lines, fits })
}

fn measured_count(t: &Trial) -> usize {
    t.fits.iter().flatten().count()
}

/// How far the measured faces turn from the frame, radians (their inlier-weighted mean, each face's
/// direction less its quarter turn: bottom along u, right along v, top against u, left against v);
/// `None` when no face was measured or the turn is below 0.01°.
fn measured_turn(t: &Trial) -> Option<f64> {
    let quarter = std::f64::consts::FRAC_PI_2;
    let (mut sum, mut weight) = (0.0, 0.0);
    for (k, f) in t.fits.iter().enumerate() {
        let Some(f) = f else { continue };
        let off = f.line.d[1].atan2(f.line.d[0]) - quarter * k as f64;
        // Into (−45°, 45°]: a side's direction is known up to quarter turns.
        let off = off - quarter * (off / quarter).round();
        sum += off * f.inliers as f64;
        weight += f.inliers as f64;
    }
    let turn = sum / weight;
    (weight > 0.0 && turn.abs() > 0.01_f64.to_radians()).then_some(turn)
}

/// Fits a rectangular footing to its points.
pub(super) fn fit(pts: &Points, index: u32, cfg: &FoundationFit) -> std::result::Result<Vec<ElementDef>, String> {
    let mut z: Vec<f64> = pts.xyz.iter().map(|p| p[2]).collect();
    let (lo, hi) = (robust::quantile(&mut z, 0.0005), robust::quantile(&mut z, 0.9995));
    let Trial { frame, uv, start, lines, fits } = best_trial(pts)?;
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
