//! 2D compare: the deviations of the points within a thin slab around a cross-section plane (a station
//! along the girder, a height on a pier), with the largest gaps and where they are — the reference
//! workflow's "2D Compare" that located the 141.5 mm gap at a rounded girder corner.

use super::report::{Gap, SectionReport};
use super::{Deviations, Reference, primary, stats};
use crate::cloud::PointCloud;
use crate::element::{ElementClass, ElementSet, GirderSegment};
use rayon::prelude::*;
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
    /// Only the points of this element (by id), when given: a pier's own section, not its twin's.
    #[serde(default)]
    pub element: Option<String>,
}

impl Slab {
    /// The half thickness of a slab unless asked otherwise (`asbuilt inspect --slab`), m.
    pub const HALF_WIDTH: f64 = 0.05;

    /// The 2D compares every report shows (`--station` and `--height` add more): each segment's
    /// cross-section at its mid-station, on the first girder of `set` (the element definitions hold the
    /// stations; an IFC model has none), and each pier's horizontal section at its mid-height, of that
    /// pier's points only. Girder segments first, in index order, then piers in model order. Their names
    /// hold no comma, so statistics.csv needs no quotes for them.
    pub fn defaults(set: Option<&ElementSet>, reference: &Reference, half_width: f64) -> Vec<Slab> {
        let mut out = Vec::new();
        if let Some(set) = set {
            for (id, g, offset) in first_girder(set) {
                let (Some(a), Some(b)) = (g.sections.first(), g.sections.last()) else { continue };
                let station = offset + (a.station + b.station) / 2.0;
                if let Some(mut slab) = Slab::girder_station(set, station, half_width) {
                    slab.name = format!("{id} at mid-station: girder station {station:.3} m");
                    out.push(slab);
                }
            }
        }
        for e in reference.elements.iter().filter(|e| e.class == ElementClass::Pier) {
            let (lo, hi) = e
                .mesh
                .vertices
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v[2]), hi.max(v[2])));
            if !(lo <= hi) {
                continue;
            }
            let h = reference.frame.to_world([0.0, 0.0, (lo + hi) / 2.0])[2];
            out.push(Slab {
                name: format!("{} at mid-height: H {h:.3} m", e.id),
                element: Some(e.id.clone()),
                ..Slab::pier_height(h, half_width)
            });
        }
        out
    }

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
            element: None,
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
            element: None,
        }
    }
}

/// Length of centre line the slab's normal is taken over, m: long enough to average the sections' noise,
/// short against any plan radius.
const TANGENT_BASE: f64 = 10.0;

/// The segments of the girder the first segment belongs to (ids `<girder>_segment_<k>`), in index order,
/// each with the station its first section is offset by (consecutive segments share their boundary
/// section, so a segment's stations continue from the previous one's last).
fn first_girder(set: &ElementSet) -> Vec<(&str, &GirderSegment, f64)> {
    let girder_of = |id: &str| id.rsplit_once("_segment_").map(|(g, _)| g.to_string());
    let mut segs: Vec<(&str, &GirderSegment)> =
        set.elements.iter().filter_map(|e| e.geometry.girder_segment().map(|g| (e.id.as_str(), g))).collect();
    let Some(first) = segs.iter().min_by_key(|(id, g)| (girder_of(id), g.index)).map(|(id, _)| girder_of(id)) else {
        return Vec::new();
    };
    segs.retain(|(id, _)| girder_of(id) == first);
    segs.sort_by_key(|(_, g)| g.index);
    let mut offset = 0.0;
    segs.into_iter()
        .map(|(id, g)| {
            let at = offset;
            offset += g.sections.last().map_or(0.0, |s| s.station);
            (id, g, at)
        })
        .collect()
}

/// (station from the girder's first section, centroid) of every section of the first girder, segment by
/// segment in index order.
fn centre_line(set: &ElementSet) -> Vec<(f64, [f64; 3])> {
    let mut line: Vec<(f64, [f64; 3])> = Vec::new();
    for (_, g, offset) in first_girder(set) {
        for s in &g.sections {
            let c = s.points.iter().fold([0.0; 3], |a, v| [0, 1, 2].map(|k| a[k] + v.p[k] / s.points.len() as f64));
            if line.last().is_none_or(|l| offset + s.station > l.0) {
                line.push((offset + s.station, c));
            }
        }
    }
    line
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|c| c / n) } else { [0.0, 0.0, 1.0] }
}

/// A section plane in the model's local frame, with its in-plane axes: "right" (horizontal, up × normal;
/// local x for a horizontal plane) and "up".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub origin: [f64; 3],
    /// Unit normal.
    pub normal: [f64; 3],
    /// Unit in-plane horizontal axis.
    pub right: [f64; 3],
    /// Unit in-plane axis square to `right`.
    pub up: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Plane {
    /// The plane through world point `origin` square to world direction `normal`.
    pub fn new(frame: &crate::model::LocalFrame, origin: [f64; 3], normal: [f64; 3]) -> Plane {
        let nrm = unit(frame.dir_to_local(unit(normal)));
        let right = if nrm[2].abs() > 0.999 { [1.0, 0.0, 0.0] } else { unit([nrm[1], -nrm[0], 0.0]) };
        let up = [
            right[1] * nrm[2] - right[2] * nrm[1],
            right[2] * nrm[0] - right[0] * nrm[2],
            right[0] * nrm[1] - right[1] * nrm[0],
        ];
        Plane { origin: frame.to_local(origin), normal: nrm, right, up }
    }

    /// Offset of local point `p` from the plane along its normal, and its (right, up) position in it, m.
    pub fn place(&self, p: [f64; 3]) -> (f64, [f64; 2]) {
        let rel = [p[0] - self.origin[0], p[1] - self.origin[1], p[2] - self.origin[2]];
        (dot(rel, self.normal), [dot(rel, self.right), dot(rel, self.up)])
    }
}

/// Whether an element's points belong in a section of `classes` (all when empty) and `element` (any when
/// `None`).
pub fn takes(classes: &[ElementClass], element: Option<&str>, e: &super::ReferenceSolid) -> bool {
    (classes.is_empty() || classes.contains(&e.class)) && element.is_none_or(|id| id == e.id)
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
    let plane = Plane::new(frame, slab.origin, slab.normal);
    let wanted = |i: usize| takes(&slab.classes, slab.element.as_deref(), &reference.elements[d.element[i] as usize]);
    let mut inside: Vec<(usize, [f64; 3])> = (0..cloud.len())
        .into_par_iter()
        .filter(|&i| primary(d, structural, i) && wanted(i))
        .filter_map(|i| {
            let p = reference.local_of(cloud, i);
            let (off, _) = plane.place(p);
            (off.abs() <= slab.half_width).then_some((i, p))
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
        .map(|&(i, p)| {
            let (_, [offset_m, height_m]) = plane.place(p);
            Gap {
                element: reference.elements[d.element[i] as usize].id.clone(),
                deviation_mm: d.distance[i] * 1e3,
                at: frame.to_world(p),
                offset_m,
                height_m,
            }
        })
        .collect();
    SectionReport {
        name: slab.name.clone(),
        origin: slab.origin,
        normal: unit(slab.normal),
        half_width_m: slab.half_width,
        classes: slab.classes.clone(),
        element: slab.element.clone(),
        stats,
        elements,
        largest_gaps,
    }
}

/// A piece of the model's outline in a section plane: the cut through one triangle, (right, up) m, and
/// the outward direction of its surface in the plane (the triangle's normal projected and normalised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// One end.
    pub a: [f64; 2],
    /// The other end.
    pub b: [f64; 2],
    /// Unit outward direction in the plane.
    pub out: [f64; 2],
}

/// The model's outline in `plane`: where the triangles of the elements `keep` takes cross it.
pub fn outline(plane: &Plane, reference: &Reference, keep: &dyn Fn(&super::ReferenceSolid) -> bool) -> Vec<Edge> {
    let mut edges = Vec::new();
    for e in reference.elements.iter().filter(|e| keep(e)) {
        let placed: Vec<(f64, [f64; 2])> = e.mesh.vertices.iter().map(|&v| plane.place(v)).collect();
        for t in &e.mesh.triangles {
            let c = t.map(|k| placed[k as usize]);
            let cuts: Vec<[f64; 2]> = (0..3)
                .filter_map(|k| {
                    let ((da, pa), (db, pb)) = (c[k], c[(k + 1) % 3]);
                    if (da < 0.0) == (db < 0.0) {
                        return None;
                    }
                    let f = da / (da - db);
                    Some([pa[0] + f * (pb[0] - pa[0]), pa[1] + f * (pb[1] - pa[1])])
                })
                .collect();
            let [a, b] = [cuts.first(), cuts.get(1)];
            let (Some(&a), Some(&b)) = (a, b) else { continue };
            let [va, vb, vc] = t.map(|k| e.mesh.vertices[k as usize]);
            let (u, w) = ([0, 1, 2].map(|k| vb[k] - va[k]), [0, 1, 2].map(|k| vc[k] - va[k]));
            let n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
            let o = [dot(n, plane.right), dot(n, plane.up)];
            let len = o[0].hypot(o[1]);
            if len > 0.0 {
                edges.push(Edge { a, b, out: [o[0] / len, o[1] / len] });
            }
        }
    }
    edges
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
