//! 2D compare: the deviations of the points within a thin slab around a cross-section plane (a station
//! along the girder, a height on a pier), with the largest gaps and where they are — the reference
//! workflow's "2D Compare" that located the 141.5 mm gap at a rounded girder corner.

use super::report::{Gap, SectionReport};
use super::{Deviations, Reference, primary, stats};
use crate::cloud::PointCloud;
use crate::element::{ElementClass, ElementSet};
use serde::{Deserialize, Serialize};

/// Largest gaps listed per section.
pub const GAPS: usize = 10;

/// A cross-section plane in world coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    /// What the plane cuts, for the report ("girder station 42.000 m").
    pub name: String,
    /// World E, N, H of a point on the plane.
    pub origin: [f64; 3],
    /// Normal (normalised on use).
    pub normal: [f64; 3],
    /// Points within this distance of the plane are in the slab, m.
    pub half_width: f64,
    /// Only points attributed to these classes (all when empty).
    pub classes: Vec<ElementClass>,
}

impl Slab {
    /// The girder cross-section at `station` m along the girder from its first section: stations run
    /// along the fitted sections' centre line (segment by segment, as the fit numbered them), so on a
    /// girder curved in plan the plane is square to the girder where it is cut. The normal is the
    /// horizontal direction of the centre line over [`TANGENT_BASE`] around the station.
    pub fn girder_station(set: &ElementSet, station: f64, half_width: f64) -> Option<Slab> {
        let line = centre_line(set);
        let at = |s: f64| -> Option<[f64; 3]> {
            let k = line.windows(2).position(|w| s <= w[1].0).unwrap_or(line.len().checked_sub(2)?);
            let ((s0, a), (s1, b)) = (line[k], line[k + 1]);
            let t = if s1 > s0 { (s - s0) / (s1 - s0) } else { 0.0 };
            Some([0, 1, 2].map(|c| a[c] + t * (b[c] - a[c])))
        };
        let (first, last) = (line.first()?.0, line.last()?.0);
        let (a, b) = (at((station - TANGENT_BASE / 2.0).max(first))?, at((station + TANGENT_BASE / 2.0).min(last))?);
        let h = (b[0] - a[0]).hypot(b[1] - a[1]);
        if !(h > 0.0) {
            return None;
        }
        let normal = [(b[0] - a[0]) / h, (b[1] - a[1]) / h, 0.0];
        let origin = at(station)?;
        Some(Slab {
            name: format!("girder station {station:.3} m"),
            origin,
            normal,
            half_width,
            classes: vec![ElementClass::Girder],
        })
    }

    /// The horizontal section of the piers at world height `h`.
    pub fn pier_height(h: f64, half_width: f64) -> Slab {
        Slab {
            name: format!("piers at H {h:.3} m"),
            origin: [0.0, 0.0, h],
            normal: [0.0, 0.0, 1.0],
            half_width,
            classes: vec![ElementClass::Pier],
        }
    }
}

/// Length of centre line the slab's normal is taken over, m: long enough to average the sections' noise,
/// short against any plan radius.
const TANGENT_BASE: f64 = 10.0;

/// (station from the girder's first section, centroid) of every section of the first girder, segment by
/// segment in index order (consecutive segments share their boundary section).
fn centre_line(set: &ElementSet) -> Vec<(f64, [f64; 3])> {
    // Segments of the girder the first segment belongs to: ids `<girder>_segment_<k>`.
    let girder_of = |id: &str| id.rsplit_once("_segment_").map(|(g, _)| g.to_string());
    let mut segs: Vec<(&str, &crate::element::GirderSegment)> =
        set.elements.iter().filter_map(|e| e.geometry.girder_segment().map(|g| (e.id.as_str(), g))).collect();
    let Some(first) = segs.iter().min_by_key(|(id, g)| (girder_of(id), g.index)).map(|(id, _)| girder_of(id)) else {
        return Vec::new();
    };
    segs.retain(|(id, _)| girder_of(id) == first);
    segs.sort_by_key(|(_, g)| g.index);
    let mut line = Vec::new();
    let mut offset = 0.0;
    for (_, g) in segs {
        for s in &g.sections {
            let c = s.points.iter().fold([0.0; 3], |a, v| [0, 1, 2].map(|k| a[k] + v.p[k] / s.points.len() as f64));
            if line.last().is_none_or(|l: &(f64, [f64; 3])| offset + s.station > l.0) {
                line.push((offset + s.station, c));
            }
        }
        offset += g.sections.last().map_or(0.0, |s| s.station);
    }
    line
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|c| c / n) } else { [0.0, 0.0, 1.0] }
}

/// The 2D compare of one slab; `tol` holds each element's tolerance, m.
pub fn compare(
    slab: &Slab,
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
) -> SectionReport {
    let frame = &reference.frame;
    let o = frame.to_local(slab.origin);
    let nrm = unit(frame.dir_to_local(unit(slab.normal)));
    // In-plane axes: "right" horizontal (up × normal, or local x for a horizontal plane) and "up".
    let right = if nrm[2].abs() > 0.999 { [1.0, 0.0, 0.0] } else { unit([nrm[1], -nrm[0], 0.0]) };
    let up = [
        right[1] * nrm[2] - right[2] * nrm[1],
        right[2] * nrm[0] - right[0] * nrm[2],
        right[0] * nrm[1] - right[1] * nrm[0],
    ];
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
    let stats_of = |pts: &[(usize, [f64; 3])]| {
        stats::compute(&pts.iter().map(|&(i, _)| (d.distance[i], tol[d.element[i] as usize])).collect::<Vec<_>>())
    };
    let mut elements = Vec::new();
    for (k, e) in reference.elements.iter().enumerate() {
        let mine: Vec<(usize, [f64; 3])> =
            inside.iter().copied().filter(|&(i, _)| d.element[i] as usize == k).collect();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::Geometry;
    use crate::model::sample;

    #[test]
    fn girder_stations_run_along_the_sections_of_a_straight_and_a_curved_girder() {
        let mut set = sample::small_bridge();
        let (d, l) = sample::girder_frame();
        let slab = Slab::girder_station(&set, 20.0, 0.05).unwrap();
        let start = sample::girder_point(0.0, 0.0, 0.0);
        let along = (0..2).map(|k| (slab.origin[k] - start[k]) * d[k]).sum::<f64>();
        assert!(
            (along - 20.0).abs() < 1e-6 && (slab.normal[0] - d[0]).abs() < 1e-9 && (slab.normal[1] - d[1]).abs() < 1e-9,
            "{slab:?}"
        );
        // Bent onto a 400 m radius about the girder start: at arc length 100 m the plane is square to the
        // arc there, 100/400 rad round from the start direction.
        let r = 400.0;
        for e in &mut set.elements {
            if let Geometry::GirderSegment(g) = &mut e.geometry {
                for s in &mut g.sections {
                    for v in &mut s.points {
                        let q = [v.p[0] - start[0], v.p[1] - start[1]];
                        let (u, w) = (q[0] * d[0] + q[1] * d[1], q[0] * l[0] + q[1] * l[1]);
                        let (x, y) = ((r - w) * (u / r).sin(), r - (r - w) * (u / r).cos());
                        v.p = [start[0] + x * d[0] + y * l[0], start[1] + x * d[1] + y * l[1], v.p[2]];
                    }
                }
            }
        }
        let slab = Slab::girder_station(&set, 100.0, 0.05).unwrap();
        let th = 100.0 / r;
        let want = [th.cos() * d[0] + th.sin() * l[0], th.cos() * d[1] + th.sin() * l[1]];
        let angle = (slab.normal[0] * want[1] - slab.normal[1] * want[0]).asin().to_degrees();
        assert!(angle.abs() < 0.01, "normal {angle}° off the arc's tangent");
    }
}
