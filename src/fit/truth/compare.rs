//! Fitted element definitions against the truth: the error only a scene with known geometry can measure.
//!
//! Girder and pier vertices are compared with the truth's sharp-point lines: IPk of consecutive truth
//! sections (every 0.5 m) joined into a polyline, likewise each pier corner up the pier. A fitted vertex's
//! error is its distance to the nearest such polyline, so the measure does not depend on where the fitter
//! put its slices along the axis or which corner it numbered first, only on how far the characteristic
//! points are from the real ones. Circular columns compare each slice's centre with the nearest truth
//! column axis (the polyline of its circle centres) and its radius with that column's at the slice's
//! height; cylindrical footings compare centre and radius per circle with the nearest truth cylinder,
//! pad footings each corner with the nearest truth corner.
//!
//! [`truth_elements`] writes the truth itself as element definitions: what a perfect fit would give.

use super::{ColumnCircle, ElementTruth, FootingShape, FootingTruth, PierShape, PierTruth};
use crate::element::{
    Axis, Circle, Column, ColumnSection, DrumFooting, ElementClass, ElementDef, ElementSet, Extent, ExtentSource,
    FitQuality, Geometry, GirderSection, GirderSegment, PadFooting, Pier, PierSection, Provenance, Vertex,
    VertexStatus, World,
};
use serde::Serialize;

/// Error statistics of one element class, in millimetres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassError {
    /// The element class.
    pub class: ElementClass,
    /// Which vertices: `measured` or `inferred` (girder and piers), `column centre measured` / `column
    /// centre inferred` and `column radius` (circular columns), `circles` (cylinder centre and radius),
    /// `pad corners` (rectangular footings).
    pub what: String,
    /// Errors compared (vertices, circles or corners).
    pub count: usize,
    /// RMS of the errors.
    pub rms_mm: f64,
    /// Largest error.
    pub max_mm: f64,
}

/// Distance from `p` to the segment `a`–`b`.
fn point_segment(p: World, a: World, b: World) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let len2 = ab.iter().map(|v| v * v).sum::<f64>();
    let t = if len2 > 0.0 { (ap.iter().zip(&ab).map(|(x, y)| x * y).sum::<f64>() / len2).clamp(0.0, 1.0) } else { 0.0 };
    let d: f64 = (0..3).map(|k| (ap[k] - t * ab[k]).powi(2)).sum();
    d.sqrt()
}

/// Distance from `p` to a polyline.
fn polyline_distance(p: World, line: &[World]) -> f64 {
    line.windows(2).map(|w| point_segment(p, w[0], w[1])).fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the nearest of the polylines.
fn nearest_polyline(p: World, lines: &[Vec<World>]) -> f64 {
    lines.iter().map(|l| polyline_distance(p, l)).fold(f64::INFINITY, f64::min)
}

fn plan_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The polylines of every sharp point of the girder (9) and of every rectangular pier corner (4 per pier).
fn truth_lines(truth: &ElementTruth) -> (Vec<Vec<World>>, Vec<Vec<World>>) {
    let girder =
        (0..9).map(|k| truth.girder.sections.iter().filter_map(|s| s.points.get(k).copied()).collect()).collect();
    let piers = truth
        .piers
        .iter()
        .flat_map(|p| (0..4).map(move |k| p.sections.iter().filter_map(|s| s.corners.get(k).copied()).collect()))
        .collect();
    (girder, piers)
}

/// The truth column nearest a point (by distance to its axis), with that distance.
fn nearest_column(p: World, truth: &ElementTruth) -> Option<(&PierTruth, f64)> {
    let axis = |q: &PierTruth| q.circles.iter().map(|c| c.centre).collect::<Vec<World>>();
    truth
        .piers
        .iter()
        .filter(|q| q.shape == PierShape::Circle)
        .map(|q| (q, polyline_distance(p, &axis(q))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// A truth column's radius at world height `z`: linear between its slices, the end slice's beyond them.
fn radius_at(circles: &[ColumnCircle], z: f64) -> f64 {
    let above = circles.iter().position(|c| c.z >= z).unwrap_or(circles.len().saturating_sub(1));
    match (above.checked_sub(1).and_then(|i| circles.get(i)), circles.get(above)) {
        (Some(a), Some(b)) if b.z > a.z => a.radius + (b.radius - a.radius) * (z - a.z) / (b.z - a.z),
        (_, Some(b)) => b.radius,
        _ => f64::NAN,
    }
}

fn stats(class: ElementClass, what: &str, errors: &[f64]) -> Option<ClassError> {
    if errors.is_empty() {
        return None;
    }
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let max = errors.iter().copied().fold(0.0, f64::max);
    Some(ClassError { class, what: what.into(), count: errors.len(), rms_mm: rms * 1e3, max_mm: max * 1e3 })
}

/// Error of fitted elements against the truth, per class and vertex status.
pub fn errors(set: &ElementSet, truth: &ElementTruth) -> Vec<ClassError> {
    let (girder_lines, pier_lines) = truth_lines(truth);
    let footings = truth.all_footings();
    let cylinders: Vec<([f64; 2], f64)> = footings
        .iter()
        .filter_map(|f| match f.shape {
            FootingShape::Cylinder { centre, radius } => Some((centre, radius)),
            FootingShape::Rectangle { .. } => None,
        })
        .collect();
    let pad_corners: Vec<[f64; 2]> = footings
        .iter()
        .flat_map(|f| match f.shape {
            FootingShape::Rectangle { corners } => corners.to_vec(),
            FootingShape::Cylinder { .. } => Vec::new(),
        })
        .collect();
    let mut by: std::collections::BTreeMap<(ElementClass, &str), Vec<f64>> = Default::default();
    let status = |s: VertexStatus| if s == VertexStatus::Measured { "measured" } else { "inferred" };
    for e in &set.elements {
        match &e.geometry {
            Geometry::GirderSegment(g) => {
                for v in g.sections.iter().flat_map(|s| s.points.iter()) {
                    by.entry((ElementClass::Girder, status(v.status)))
                        .or_default()
                        .push(nearest_polyline(v.p, &girder_lines));
                }
            }
            Geometry::Pier(p) => {
                for v in p.sections.iter().flat_map(|s| s.corners.iter()) {
                    by.entry((ElementClass::Pier, status(v.status)))
                        .or_default()
                        .push(nearest_polyline(v.p, &pier_lines));
                }
            }
            Geometry::Column(c) => {
                for s in &c.sections {
                    let Some((column, d)) = nearest_column(s.centre.p, truth) else { continue };
                    let what = match s.centre.status {
                        VertexStatus::Measured => "column centre measured",
                        VertexStatus::Inferred => "column centre inferred",
                    };
                    by.entry((ElementClass::Pier, what)).or_default().push(d);
                    let radius = radius_at(&column.circles, s.centre.p[2]);
                    by.entry((ElementClass::Pier, "column radius")).or_default().push((s.radius - radius).abs());
                }
            }
            Geometry::DrumFooting(f) => {
                let list = by.entry((ElementClass::Foundation, "circles")).or_default();
                for c in &f.circles {
                    let nearest = cylinders
                        .iter()
                        .min_by(|a, b| plan_distance(c.centre, a.0).total_cmp(&plan_distance(c.centre, b.0)));
                    if let Some(&(centre, radius)) = nearest {
                        list.push(plan_distance(c.centre, centre));
                        list.push((c.radius - radius).abs());
                    }
                }
            }
            Geometry::PadFooting(f) => {
                for c in &f.corners {
                    let d = pad_corners.iter().map(|t| plan_distance(*c, *t)).fold(f64::INFINITY, f64::min);
                    if d.is_finite() {
                        by.entry((ElementClass::Foundation, "pad corners")).or_default().push(d);
                    }
                }
            }
            Geometry::Terrain(_) => {}
        }
    }
    by.into_iter().filter_map(|((class, what), errs)| stats(class, what, &errs)).collect()
}

/// The truth as element definitions, every vertex measured: the girder as one segment, each pier as a
/// rectangular pier or a circular column (sections at the truth's slices, up to the soffit at its
/// centre), each footing as a cylinder (its bottom and top circle) or a pad.
pub fn truth_elements(truth: &ElementTruth) -> ElementSet {
    let measured = |p: World| Vertex { p, status: VertexStatus::Measured };
    let element = |id: String, name: String, geometry| ElementDef {
        id,
        name,
        geometry,
        quality: FitQuality::default(),
        provenance: Provenance::default(),
    };
    let g = &truth.girder;
    let along = [g.axis[1][0] - g.axis[0][0], g.axis[1][1] - g.axis[0][1], 0.0];
    let len = along[0].hypot(along[1]).max(f64::MIN_POSITIVE);
    let girder = GirderSegment {
        index: 1,
        axis: Axis { origin: g.axis[0], direction: [along[0] / len, along[1] / len, 0.0] },
        sections: g
            .sections
            .iter()
            .map(|s| GirderSection {
                station: s.station,
                points: std::array::from_fn(|k| measured(s.points.get(k).copied().unwrap_or_default())),
                fillet_radii: None,
            })
            .collect(),
    };
    let mut elements =
        vec![element("girder_segment_1".into(), "Girder segment 1".into(), Geometry::GirderSegment(girder))];
    for (k, p) in truth.piers.iter().enumerate() {
        let index = k as u32 + 1;
        let axis = Axis { origin: [p.centre[0], p.centre[1], p.bottom_z], direction: [0.0, 0.0, 1.0] };
        let bottom_source =
            if p.bottom_meets == "foundation" { ExtentSource::Foundation } else { ExtentSource::Terrain };
        let bottom = Extent { station: 0.0, source: bottom_source };
        let top = Extent { station: p.top_z - p.bottom_z, source: ExtentSource::GirderSoffit };
        let below_top = |z: f64| z <= p.top_z;
        let geometry = match p.shape {
            PierShape::Rectangle => Geometry::Pier(Pier {
                index,
                axis,
                sections: p
                    .sections
                    .iter()
                    .filter(|s| below_top(s.z))
                    .map(|s| PierSection {
                        station: s.z - p.bottom_z,
                        corners: std::array::from_fn(|c| measured(s.corners.get(c).copied().unwrap_or_default())),
                    })
                    .collect(),
                bottom,
                top,
                fillet_radii: None,
                told_fillet: None,
                faces: Default::default(),
            }),
            PierShape::Circle => Geometry::Column(Column {
                index,
                axis,
                sections: p
                    .circles
                    .iter()
                    .filter(|c| below_top(c.z))
                    .map(|c| ColumnSection { station: c.z - p.bottom_z, centre: measured(c.centre), radius: c.radius })
                    .collect(),
                bottom,
                top,
            }),
        };
        elements.push(element(p.name.clone(), format!("Pier {index}"), geometry));
    }
    for (k, f) in truth.all_footings().iter().enumerate() {
        elements.push(element(f.name.clone(), format!("Footing {}", k + 1), footing_geometry(k as u32 + 1, f)));
    }
    ElementSet::new("synthetic truth", 0, elements)
}

fn footing_geometry(index: u32, f: &FootingTruth) -> Geometry {
    match f.shape {
        FootingShape::Cylinder { centre, radius } => Geometry::DrumFooting(DrumFooting {
            index,
            circles: [f.bottom_z, f.top_z].map(|z| Circle { z, centre, radius, residual_rms: 0.0, points: 0 }).to_vec(),
            z_min: f.bottom_z,
            z_max: f.top_z,
        }),
        FootingShape::Rectangle { corners } => Geometry::PadFooting(PadFooting {
            index,
            corners,
            corner_status: [VertexStatus::Measured; 4],
            z_min: f.bottom_z,
            z_max: f.top_z,
        }),
    }
}

/// How many elements of each structural kind: rectangular piers, circular columns, drum footings and
/// pad footings, in that order. Segmentation and fitting must tell each kind from the points alone, so
/// the fitted counts are compared with the truth's ([`truth_kinds`]).
pub type KindCounts = [usize; 4];

/// The kind counts of a fitted element set.
pub fn fitted_kinds(set: &ElementSet) -> KindCounts {
    let mut k = [0; 4];
    for e in &set.elements {
        match &e.geometry {
            Geometry::Pier(_) => k[0] += 1,
            Geometry::Column(_) => k[1] += 1,
            Geometry::DrumFooting(_) => k[2] += 1,
            Geometry::PadFooting(_) => k[3] += 1,
            Geometry::GirderSegment(_) | Geometry::Terrain(_) => {}
        }
    }
    k
}

/// The kind counts of the truth.
pub fn truth_kinds(t: &ElementTruth) -> KindCounts {
    let footings = t.all_footings();
    [
        t.piers.iter().filter(|p| p.shape == PierShape::Rectangle).count(),
        t.piers.iter().filter(|p| p.shape == PierShape::Circle).count(),
        footings.iter().filter(|f| matches!(f.shape, FootingShape::Cylinder { .. })).count(),
        footings.iter().filter(|f| matches!(f.shape, FootingShape::Rectangle { .. })).count(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_to_polylines() {
        let lines = vec![vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]]];
        assert!((nearest_polyline([5.0, 0.003, 0.0], &lines) - 0.003).abs() < 1e-12);
        assert!((nearest_polyline([10.0, 5.0, 0.004], &lines) - 0.004).abs() < 1e-12);
        assert!((nearest_polyline([-3.0, 4.0, 0.0], &lines) - 5.0).abs() < 1e-12);
    }
}
