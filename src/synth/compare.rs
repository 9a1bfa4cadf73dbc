//! Fitted element definitions against the synthetic truth: the error no real job can measure.
//!
//! Girder and pier vertices are compared with the truth's sharp-point lines: IPk of consecutive truth
//! sections (every 0.5 m) joined into a polyline, likewise each pier corner up the pier. A fitted vertex's
//! error is its distance to the nearest such polyline, so the measure does not depend on where the fitter
//! put its slices along the axis or which corner it numbered first, only on how far the characteristic
//! points are from the real ones. Footings compare centre and radius per circle.

use super::truth::Truth;
use crate::element::{ElementClass, ElementSet, Geometry, VertexStatus, World};
use serde::Serialize;

/// Error statistics of one element class, in millimetres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassError {
    pub class: ElementClass,
    /// Which vertices: `measured` or `inferred` (girder and piers), `circles` (footing centre and radius).
    pub what: String,
    pub count: usize,
    pub rms_mm: f64,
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

/// Distance from `p` to the nearest of the polylines.
fn nearest_polyline(p: World, lines: &[Vec<World>]) -> f64 {
    lines.iter().flat_map(|l| l.windows(2).map(move |w| point_segment(p, w[0], w[1]))).fold(f64::INFINITY, f64::min)
}

/// The polylines of every sharp point of the girder (9) and of every pier corner (4 per pier).
fn truth_lines(truth: &Truth) -> (Vec<Vec<World>>, Vec<Vec<World>>) {
    let girder =
        (0..9).map(|k| truth.girder.sections.iter().filter_map(|s| s.points.get(k).copied()).collect()).collect();
    let piers = truth
        .piers
        .iter()
        .flat_map(|p| (0..4).map(move |k| p.sections.iter().filter_map(|s| s.corners.get(k).copied()).collect()))
        .collect();
    (girder, piers)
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
pub fn errors(set: &ElementSet, truth: &Truth) -> Vec<ClassError> {
    let (girder_lines, pier_lines) = truth_lines(truth);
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
            Geometry::Footing(f) => {
                if let Some(t) = &truth.foundation {
                    let list = by.entry((ElementClass::Foundation, "circles")).or_default();
                    for c in &f.circles {
                        let dc = ((c.centre[0] - t.centre[0]).powi(2) + (c.centre[1] - t.centre[1]).powi(2)).sqrt();
                        list.push(dc);
                        list.push((c.radius - t.radius).abs());
                    }
                }
            }
            // The synthetic bridges have no circular columns or rectangular footings yet.
            Geometry::Column(_) | Geometry::PadFooting(_) | Geometry::Terrain(_) => {}
        }
    }
    by.into_iter().filter_map(|((class, what), errs)| stats(class, what, &errs)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::element::{Axis, ElementDef, FitQuality, GirderSection, GirderSegment, Provenance, Vertex};

    /// A girder segment whose vertices are the truth's own sharp points, moved by `offset`.
    fn girder_from_truth(truth: &Truth, offset: [f64; 3]) -> ElementSet {
        let sections = truth
            .girder
            .sections
            .iter()
            .map(|s| GirderSection {
                station: s.station,
                points: std::array::from_fn(|k| Vertex {
                    p: [s.points[k][0] + offset[0], s.points[k][1] + offset[1], s.points[k][2] + offset[2]],
                    status: VertexStatus::Measured,
                }),
                fillet_radii: None,
            })
            .collect();
        let e = ElementDef {
            id: "girder_segment_1".into(),
            name: "Girder segment 1".into(),
            geometry: Geometry::GirderSegment(GirderSegment {
                index: 1,
                axis: Axis { origin: truth.girder.axis[0], direction: [1.0, 0.0, 0.0] },
                sections,
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        };
        ElementSet::new("t", 0, vec![e])
    }

    #[test]
    fn truth_against_itself_is_exact_and_an_offset_is_measured() {
        let opts = crate::synth::SynthOptions { preset: crate::synth::Preset::Small, ..Default::default() };
        let truth = crate::synth::truth::compute(&opts.bridge_params(), &opts.placement(), &[]);
        let exact = errors(&girder_from_truth(&truth, [0.0; 3]), &truth);
        assert_eq!(exact.len(), 1);
        assert!(exact[0].max_mm < 1e-6, "{exact:?}");
        let moved = errors(&girder_from_truth(&truth, [0.0, 0.0, 0.004]), &truth);
        // A vertical 4 mm shift: no sharp-point line of the section is closer than 4 mm along the
        // vertical except through the horizontal faces' neighbours, so the error is 4 mm or a bit less.
        assert!(moved[0].rms_mm > 3.0 && moved[0].rms_mm <= 4.0 + 1e-9, "{moved:?}");
    }

    #[test]
    fn distances_to_polylines() {
        let lines = vec![vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]]];
        assert!((nearest_polyline([5.0, 0.003, 0.0], &lines) - 0.003).abs() < 1e-12);
        assert!((nearest_polyline([10.0, 5.0, 0.004], &lines) - 0.004).abs() < 1e-12);
        assert!((nearest_polyline([-3.0, 4.0, 0.0], &lines) - 5.0).abs() < 1e-12);
    }
}
