//! 2D compare: the deviations of the points within a thin slab around a cross-section plane (a station
//! along the girder, a height on a pier), with the largest gaps and where they are — the reference
//! workflow's "2D Compare" that located the 141.5 mm gap at a rounded girder corner.

use super::report::{Gap, SectionReport};
use super::{Deviations, Reference, primary, stats};
use crate::cloud::PointCloud;
use crate::element::{ElementClass, ElementSet, Geometry};
use serde::{Deserialize, Serialize};

/// Largest gaps listed per section.
pub const GAPS: usize = 10;

/// A cross-section plane in world coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    pub name: String,
    /// World E, N, H of a point on the plane.
    pub origin: [f64; 3],
    /// Normal (normalised on use).
    pub normal: [f64; 3],
    pub half_width: f64,
    /// Only points attributed to these classes (all when empty).
    pub classes: Vec<ElementClass>,
}

impl Slab {
    /// The girder cross-section at `station` m along the first girder segment's axis (horizontal normal).
    pub fn girder_station(set: &ElementSet, station: f64, half_width: f64) -> Option<Slab> {
        let axis = set.elements.iter().find_map(|e| match &e.geometry {
            Geometry::GirderSegment(g) if g.index == 1 => Some(g.axis),
            _ => None,
        })?;
        let h = axis.direction[0].hypot(axis.direction[1]);
        if h == 0.0 {
            return None;
        }
        let dir = [axis.direction[0] / h, axis.direction[1] / h, 0.0];
        let origin = [0, 1, 2].map(|k| axis.origin[k] + station * axis.direction[k]);
        Some(Slab { name: format!("girder station {station:.3} m"), origin, normal: dir, half_width, classes: vec![ElementClass::Girder] })
    }

    /// The horizontal section of the piers at world height `h`.
    pub fn pier_height(h: f64, half_width: f64) -> Slab {
        Slab { name: format!("piers at H {h:.3} m"), origin: [0.0, 0.0, h], normal: [0.0, 0.0, 1.0], half_width, classes: vec![ElementClass::Pier] }
    }
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|c| c / n) } else { [0.0, 0.0, 1.0] }
}

/// The 2D compare of one slab; `tol` holds each element's tolerance, m.
pub fn compare(slab: &Slab, reference: &Reference, cloud: &PointCloud, d: &Deviations, structural: Option<&[bool]>, tol: &[f64]) -> SectionReport {
    let frame = &reference.frame;
    let o = frame.to_local(slab.origin);
    let nrm = unit(frame.dir_to_local(unit(slab.normal)));
    // In-plane axes: "right" horizontal (up × normal, or local x for a horizontal plane) and "up".
    let right = if nrm[2].abs() > 0.999 { [1.0, 0.0, 0.0] } else { unit([nrm[1], -nrm[0], 0.0]) };
    let up = [right[1] * nrm[2] - right[2] * nrm[1], right[2] * nrm[0] - right[0] * nrm[2], right[0] * nrm[1] - right[1] * nrm[0]];
    let dotp = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let wanted = |i: usize| {
        let e = &reference.elements[d.element[i] as usize];
        slab.classes.is_empty() || slab.classes.contains(&e.class)
    };
    let mut inside: Vec<(usize, [f64; 3])> = (0..cloud.len())
        .filter(|&i| primary(d, structural, i) && wanted(i))
        .filter_map(|i| {
            let p = reference.local_of(cloud, i);
            let rel = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
            (dotp(rel, nrm).abs() <= slab.half_width).then_some((i, rel))
        })
        .collect();
    let stats_of = |pts: &[(usize, [f64; 3])]| stats::compute(&pts.iter().map(|&(i, _)| (d.distance[i], tol[d.element[i] as usize])).collect::<Vec<_>>());
    let mut elements = Vec::new();
    for (k, e) in reference.elements.iter().enumerate() {
        let mine: Vec<(usize, [f64; 3])> = inside.iter().copied().filter(|&(i, _)| d.element[i] as usize == k).collect();
        if let Some(s) = stats_of(&mine) {
            elements.push((e.id.clone(), s));
        }
    }
    let stats = stats_of(&inside);
    inside.sort_by(|a, b| d.distance[b.0].abs().total_cmp(&d.distance[a.0].abs()));
    let largest_gaps = inside
        .iter()
        .take(GAPS)
        .map(|&(i, rel)| Gap {
            element: reference.elements[d.element[i] as usize].id.clone(),
            deviation_mm: d.distance[i] * 1e3,
            at: frame.to_world([o[0] + rel[0], o[1] + rel[1], o[2] + rel[2]]),
            offset_m: dotp(rel, right),
            height_m: dotp(rel, up),
        })
        .collect();
    SectionReport {
        name: slab.name.clone(),
        origin: slab.origin,
        normal: unit(slab.normal),
        half_width_m: slab.half_width,
        classes: slab.classes.clone(),
        stats,
        elements,
        largest_gaps,
    }
}
