//! Pier tops that stand clear of the soffit: a settled pier (or a girder lifted off it).
//!
//! A pier that sinks moves along its own faces, so the surface comparison sees nothing: the model is
//! fitted to the pier as it stands, and its faces are where the scan says. What shows is the joint. On a
//! pier built into the girder (as asbuilt models them), the pier's faces run up into the soffit, and the
//! scan's face returns go on up to the soffit's height. Under a settled pier they stop short: above the
//! pier's top lies a slot as high as the settlement, into which the beams pass to meet the soffit.
//!
//! So each pier's faces are followed up to the soffit, side by side (the sides of the pier's top outline,
//! named in the bridge's directions):
//! - the soffit: the girder model's underside over each return (a haunched soffit rises from the pier);
//!   the girder returns in a ring around the pier's top, outside it, say how far the scan's soffit lies
//!   from the model's, and that it was seen on that side;
//! - the face: the returns within a noise band of the pier's model surface, each at its height `h` under
//!   the soffit;
//! - the face's top: where the density of the face's returns up the band [`WINDOW`] under the soffit
//!   drops ([`face_gap`]), no nearer the soffit than a margin its own returns do not reach
//!   ([`PierTop::resolution_mm`] is the smallest gap it can tell).
//!
//! A density drop rather than the highest face return makes it robust to mixed pixels along the new
//! edge and to the odd return inside the slot. A drop is not a slot unless the beams reach through it:
//! a side's gap is judged only with soffit returns behind its face ([`MIN_SLOT_RETURNS`]), where a
//! pier's own concrete stands under a sound joint. Faces hidden near the top (the inner faces of twin
//! walls) thin out there too, and show no such returns. A pier is `clear` of the soffit when
//! the median over its judged sides is at least the pier rule's depth (`findings.pier.min_depth_mm`):
//! a finding of its own, a BCF topic. Sides need [`MIN_FACE_RETURNS`] in the reference band and some
//! soffit returns outside them to be measured; a pier with no side measured is listed with none.

use super::report::{Finding, PierSide, PierTop};
use super::{Deviations, Reference, findings::bridge_axis};
use crate::base::robust;
use crate::cloud::PointCloud;
use crate::element::ElementClass;
use rayon::prelude::*;

/// Height of the band under the soffit that the faces are followed in, m: its lower half gives the face's
/// density per metre of height, its upper half is where the face may stop.
pub const WINDOW: f64 = 0.2;
/// Fewest face returns in a side's reference band for the side to be measured.
pub const MIN_FACE_RETURNS: usize = 40;
/// Fewest soffit returns around a pier for its soffit plane, and outside a side for that side.
const MIN_SOFFIT_RETURNS: usize = 30;
/// Ring around the pier's top outline in which girder returns give the soffit, m (from, to).
const SOFFIT_RING: [f64; 2] = [0.05, 0.5];
/// How far below and above the pier's model top the soffit returns are looked for, m (a haunched soffit
/// rises from the pier).
const SOFFIT_REACH: [f64; 2] = [0.3, 0.3];
/// How far from the girder model's underside a return in the ring may lie to be a soffit return, m.
const SOFFIT_NEAR: f64 = 0.05;
/// Narrowest band of face returns around the model surface, m (wider when the scan is noisier).
const MIN_BAND: f64 = 0.005;
/// How far behind a face soffit returns are looked for in the slot over a settled pier, m: a beam that
/// enters a slot of height h at elevation θ meets its roof h / tan θ in.
const SLOT_DEPTH: f64 = 0.15;
/// Fewest soffit returns seen through a slot for a side's gap to be judged. A face whose returns thin out
/// under the soffit while no beam reaches the soffit behind it was hidden there (by a twin wall, say),
/// not parted from the soffit.
pub const MIN_SLOT_RETURNS: usize = 5;

/// A return near a pier's top: local position and signed distance to its nearest element.
#[derive(Clone, Copy)]
struct Near {
    p: [f64; 3],
    dist: f64,
    girder: bool,
}

/// A pier's top outline (convex, counter-clockwise) with each edge's outward unit normal.
struct Outline {
    corners: Vec<[f64; 2]>,
    normals: Vec<[f64; 2]>,
    top: f64,
}

impl Outline {
    /// The top ring of a pier mesh (vertices within 5 cm of its highest), as its plan's convex hull.
    fn of(mesh: &crate::base::mesh::Mesh) -> Option<Outline> {
        let top = mesh.vertices.iter().map(|v| v[2]).fold(f64::NEG_INFINITY, f64::max);
        let ring: Vec<[f64; 2]> = mesh.vertices.iter().filter(|v| v[2] >= top - 0.05).map(|v| [v[0], v[1]]).collect();
        let hull: Vec<[f64; 2]> = robust::convex_hull(&ring).into_iter().map(|i| ring[i]).collect();
        if hull.len() < 3 {
            return None;
        }
        let normals = (0..hull.len())
            .map(|k| {
                let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let l = dx.hypot(dy).max(1e-12);
                [dy / l, -dx / l]
            })
            .collect();
        Some(Outline { corners: hull, normals, top })
    }
    /// Signed distance outside the outline (positive outside; exact inside and off an edge's middle, a
    /// lower bound off a corner) and the edge it is taken to.
    fn outside(&self, q: [f64; 2]) -> (f64, usize) {
        (0..self.corners.len())
            .map(|k| {
                let (a, n) = (self.corners[k], self.normals[k]);
                ((q[0] - a[0]) * n[0] + (q[1] - a[1]) * n[1], k)
            })
            .fold((f64::NEG_INFINITY, 0), |m, v| if v.0 > m.0 { v } else { m })
    }
    fn bounds(&self, grow: f64) -> ([f64; 2], [f64; 2]) {
        let lo = self.corners.iter().fold([f64::INFINITY; 2], |m, c| [m[0].min(c[0]), m[1].min(c[1])]);
        let hi = self.corners.iter().fold([f64::NEG_INFINITY; 2], |m, c| [m[0].max(c[0]), m[1].max(c[1])]);
        ([lo[0] - grow, lo[1] - grow], [hi[0] + grow, hi[1] + grow])
    }
}

/// The girder's underside over one pier: its downward-facing triangles there, in plan.
struct Underside {
    triangles: Vec<[[f64; 3]; 3]>,
}

impl Underside {
    /// The girder triangles facing down (the soffit, a cantilever's underside) whose plan box meets `lo`–`hi`.
    fn over(reference: &Reference, lo: [f64; 2], hi: [f64; 2]) -> Underside {
        let mut triangles = Vec::new();
        for e in reference.elements.iter().filter(|e| e.class == ElementClass::Girder) {
            for t in &e.mesh.triangles {
                let [a, b, c] = t.map(|i| e.mesh.vertices[i as usize]);
                let nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
                let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
                let l = ((u[1] * v[2] - u[2] * v[1]).powi(2) + (u[2] * v[0] - u[0] * v[2]).powi(2) + nz * nz).sqrt();
                let inside = |k: usize| a[k].min(b[k]).min(c[k]) <= hi[k] && a[k].max(b[k]).max(c[k]) >= lo[k];
                if l > 0.0 && nz / l < -0.5 && inside(0) && inside(1) {
                    triangles.push([a, b, c]);
                }
            }
        }
        Underside { triangles }
    }
    /// Height of the lowest underside over plan point `q`.
    fn above(&self, q: [f64; 2]) -> Option<f64> {
        let mut best: Option<f64> = None;
        for [a, b, c] in &self.triangles {
            let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
            if det.abs() < 1e-12 {
                continue;
            }
            let u = ((q[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (q[1] - a[1])) / det;
            let v = ((b[0] - a[0]) * (q[1] - a[1]) - (q[0] - a[0]) * (b[1] - a[1])) / det;
            if u >= -1e-9 && v >= -1e-9 && u + v <= 1.0 + 1e-9 {
                let z = a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2]);
                best = Some(best.map_or(z, |m: f64| m.min(z)));
            }
        }
        best
    }
}

/// The face's top under the soffit from the heights `h` (m, under the soffit) of its returns: the gap
/// between them, m, no smaller than `margin`; `None` with too few returns in the reference band.
///
/// The returns from `margin` to [`WINDOW`] are taken for two runs of even density, split where the
/// likelihood of that is highest (a change point of a Poisson process). The face stops there when the
/// upper run is less than half as dense as the lower one and the split explains the returns clearly
/// better than one density ([`CHANGE_EVIDENCE`]): mixed pixels along the new edge and the odd return in
/// the slot leave the upper run sparse, not empty, and do not move the split.
pub fn face_gap(h: &[f64], margin: f64) -> Option<f64> {
    let half = WINDOW / 2.0;
    let reference = h.iter().filter(|&&v| v > half && v <= WINDOW).count();
    if reference < MIN_FACE_RETURNS || margin >= half {
        return None;
    }
    let mut v: Vec<f64> = h.iter().copied().filter(|&x| x >= margin && x <= WINDOW).collect();
    v.sort_by(f64::total_cmp);
    let ll = |n: usize, len: f64| if n == 0 || len <= 0.0 { 0.0 } else { n as f64 * (n as f64 / len).ln() };
    let whole = ll(v.len(), WINDOW - margin);
    let mut best = (f64::NEG_INFINITY, margin, 0.0, 0.0);
    // Candidate splits: every return's height up to half the window (the face's top is one of them).
    for (k, &g) in v.iter().enumerate().take_while(|(_, g)| **g <= half) {
        let (a, b) = ((g - margin).max(1e-6), WINDOW - g);
        let l = ll(k, a) + ll(v.len() - k, b);
        if l > best.0 {
            best = (l, g, k as f64 / a, (v.len() - k) as f64 / b);
        }
    }
    let (l, g, upper, lower) = best;
    let stops = upper < lower / 2.0 && 2.0 * (l - whole) >= CHANGE_EVIDENCE;
    // The lowest return of the face lies on average half its spacing in height above the face's top.
    Some(if stops { (g - 0.5 / lower).clamp(margin, half) } else { margin })
}

/// Twice the log-likelihood gain a split into two densities needs over one to say a face stops short
/// (about 3σ for a change point found by search).
pub const CHANGE_EVIDENCE: f64 = 12.0;

/// Every pier's top against the soffit, in model order (piers only). `min_gap` is the pier rule's depth, m.
pub fn measure(reference: &Reference, cloud: &PointCloud, d: &Deviations, min_gap: f64) -> Vec<PierTop> {
    let piers: Vec<(usize, Outline)> = reference
        .elements
        .iter()
        .enumerate()
        .filter(|(_, e)| e.class == ElementClass::Pier)
        .filter_map(|(k, e)| Outline::of(&e.mesh).map(|o| (k, o)))
        .collect();
    if piers.is_empty() || !reference.elements.iter().any(|e| e.class == ElementClass::Girder) {
        return Vec::new();
    }
    let girder: Vec<bool> = reference.elements.iter().map(|e| e.class == ElementClass::Girder).collect();
    let boxes: Vec<([f64; 2], [f64; 2])> = piers.iter().map(|(_, o)| o.bounds(SOFFIT_RING[1])).collect();
    // One pass over the scan: the returns near some pier's top, on a pier or the girder.
    let near: Vec<Vec<Near>> = {
        let hits: Vec<(usize, Near)> = (0..cloud.len())
            .into_par_iter()
            .filter(|&i| d.compared(i) && d.distance[i].abs() <= 0.05)
            .flat_map_iter(|i| {
                let p = reference.local_of(cloud, i);
                let e = d.element[i] as usize;
                let on_girder = girder[e];
                piers
                    .iter()
                    .zip(&boxes)
                    .enumerate()
                    .filter(move |(_, ((k, o), (lo, hi)))| {
                        (on_girder || e == *k)
                            && p[0] >= lo[0]
                            && p[0] <= hi[0]
                            && p[1] >= lo[1]
                            && p[1] <= hi[1]
                            && p[2] >= o.top - WINDOW - SOFFIT_REACH[0]
                            && p[2] <= o.top + SOFFIT_REACH[1]
                    })
                    .map(move |(j, _)| (j, Near { p, dist: d.distance[i], girder: on_girder }))
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut by = vec![Vec::new(); piers.len()];
        for (j, n) in hits {
            by[j].push(n);
        }
        by
    };
    let axis = bridge_axis(reference);
    piers.iter().zip(near).map(|((k, o), near)| one_pier(reference, &axis, *k, o, &near, min_gap)).collect()
}

/// One pier's sides against the soffit.
fn one_pier(
    reference: &Reference,
    axis: &crate::ifc::alignment::Alignment,
    k: usize,
    o: &Outline,
    near: &[Near],
    min_gap: f64,
) -> PierTop {
    let el = &reference.elements[k];
    let plan = |n: &Near| [n.p[0], n.p[1]];
    // The soffit over each return: the girder model's underside there. Its own returns around the pier
    // (within reach of it: not a web's or an end face's) say how far the scan's soffit lies from it (the
    // margin under which a face's top cannot be told).
    let underside = {
        let (lo, hi) = o.bounds(SOFFIT_RING[1]);
        Underside::over(reference, lo, hi)
    };
    let ring: Vec<(&Near, usize, f64)> = near
        .iter()
        .filter(|n| n.girder)
        .filter_map(|n| {
            let (out, edge) = o.outside(plan(n));
            let off = underside.above(plan(n)).map(|z| n.p[2] - z)?;
            ((SOFFIT_RING[0]..=SOFFIT_RING[1]).contains(&out) && off.abs() <= SOFFIT_NEAR).then_some((n, edge, off))
        })
        .collect();
    let soffit_off: Vec<f64> = ring.iter().map(|r| r.2).collect();
    let mut sides: Vec<PierSide> = Vec::new();
    let mut resolution: Option<f64> = None;
    let face: Vec<(&Near, f64)> =
        near.iter().filter(|n| !n.girder).filter_map(|n| underside.above(plan(n)).map(|z| (n, z - n.p[2]))).collect();
    let low: Vec<f64> = face.iter().filter(|(_, h)| *h > WINDOW / 2.0 && *h <= WINDOW).map(|(n, _)| n.dist).collect();
    if soffit_off.len() >= MIN_SOFFIT_RETURNS && low.len() >= MIN_FACE_RETURNS {
        let face_sigma = robust::mad_sigma(&low);
        let band = (3.0 * face_sigma).max(MIN_BAND);
        // The soffit's returns reach 3σ below it (and the model's soffit may sit off the scan's); the face's
        // top cannot be told from the soffit closer than that.
        let offset = robust::median(&mut soffit_off.clone());
        let margin = (offset.abs() + 3.0 * robust::mad_sigma(&soffit_off).max(face_sigma)).max(MIN_BAND);
        resolution = Some(margin);
        // Sides: runs of outline edges facing the same way in the bridge's directions.
        let name_of = |edge: usize| {
            let n = o.normals[edge];
            let c = o.corners[edge];
            let s = axis.along([c[0], c[1], o.top]);
            let left = axis.left(s);
            let along = [left[1], -left[0]];
            super::findings::face_name([n[0] * along[0] + n[1] * along[1], n[0] * left[0] + n[1] * left[1], 0.0])
        };
        #[derive(Default)]
        struct Side {
            face: Vec<f64>,
            soffit: usize,
            slot: usize,
        }
        let mut by_side: std::collections::BTreeMap<&'static str, Side> = Default::default();
        for (n, h) in &face {
            if n.dist.abs() <= band && (0.0..=WINDOW).contains(h) {
                by_side.entry(name_of(o.outside(plan(n)).1)).or_default().face.push(*h);
            }
        }
        for (_, edge, _) in &ring {
            by_side.entry(name_of(*edge)).or_default().soffit += 1;
        }
        // Soffit returns inside the outline, just behind a face: the slot's roof, seen through it.
        for n in near {
            let (out, edge) = o.outside(plan(n));
            if out < -SLOT_DEPTH || out > -(band + MIN_BAND) {
                continue;
            }
            if underside.above(plan(n)).is_some_and(|z| (n.p[2] - z - offset).abs() <= margin) {
                by_side.entry(name_of(edge)).or_default().slot += 1;
            }
        }
        for (name, side) in by_side {
            if side.soffit < MIN_SOFFIT_RETURNS {
                continue;
            }
            if let Some(g) = face_gap(&side.face, margin) {
                sides.push(PierSide {
                    face: name.into(),
                    gap_mm: g * 1e3,
                    face_returns: side.face.len() as u64,
                    soffit_returns: side.soffit as u64,
                    slot_returns: side.slot as u64,
                    judged: g < min_gap || side.slot >= MIN_SLOT_RETURNS,
                });
            }
        }
    }
    let mut gaps: Vec<f64> = sides.iter().filter(|s| s.judged).map(|s| s.gap_mm).collect();
    let gap_mm = if gaps.is_empty() { None } else { Some(robust::median(&mut gaps)) };
    let clear = gap_mm.zip(resolution).is_some_and(|(g, r)| g >= min_gap * 1e3 && r * 1e3 < g);
    let (lo, hi) = o.bounds(0.0);
    let top = |p: [f64; 2], dz: f64| reference.frame.to_world([p[0], p[1], o.top + dz]);
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    PierTop {
        element: el.id.clone(),
        name: el.name.clone(),
        gap_mm,
        resolution_mm: resolution.map(|r| r * 1e3),
        clear,
        sides,
        centre: top(centre, 0.0),
        min: top(lo, -WINDOW),
        max: top(hi, 0.0),
        folded_findings: 0,
    }
}

/// Folds the surface findings on a clear pier whose middle lies in the band under the soffit into its
/// pier top (counted in [`PierTop::folded_findings`]) and ranks the rest again. Beams that graze the
/// face's new top edge split between it and the slot's roof behind: their returns lie behind the face
/// and read as a recess up there. One settlement is then one finding, the gap, not a gap and a spall.
/// The band reaches [`SOFFIT_RING`]`[0]` out from the outline, where the soffit's own returns begin.
pub fn fold_findings(tops: &mut [PierTop], findings: &mut Vec<Finding>) {
    let reach = SOFFIT_RING[0];
    let before = findings.len();
    findings.retain(|f| {
        let Some(t) = tops.iter_mut().find(|t| {
            t.clear
                && t.element == f.element
                && (0..2).all(|k| f.centre[k] >= t.min[k] - reach && f.centre[k] <= t.max[k] + reach)
                && f.centre[2] >= t.min[2]
                && f.centre[2] <= t.max[2]
        }) else {
            return true;
        };
        t.folded_findings += 1;
        false
    });
    if findings.len() != before {
        for (k, f) in findings.iter_mut().enumerate() {
            f.rank = k + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finding on `element` of `rank` whose middle is at `centre` (world).
    fn finding(element: &str, rank: usize, centre: [f64; 3]) -> Finding {
        serde_json::from_value(serde_json::json!({
            "rank": rank, "element": element, "class": "pier", "face": "start face", "region": "",
            "direction": "recess", "area_m2": 0.1, "points": 20, "density_per_m2": 200.0, "depth_mm": -24.0,
            "mean_mm": -22.0, "max_mm": -36.0, "max_at": centre, "tolerance_mm": 30.0, "severity": 0.8,
            "out_of_tolerance": false, "confidence": "low", "notes": [], "centre": centre,
            "min": centre, "max": centre, "extent_m": [0.3, 0.4, 0.2]
        }))
        .unwrap()
    }

    fn top(element: &str, clear: bool) -> PierTop {
        PierTop {
            element: element.into(),
            name: element.into(),
            gap_mm: Some(if clear { 30.0 } else { 5.0 }),
            resolution_mm: Some(5.0),
            clear,
            sides: Vec::new(),
            centre: [101.0, 201.0, 10.0],
            min: [100.0, 200.0, 10.0 - WINDOW],
            max: [102.0, 202.0, 10.0],
            folded_findings: 0,
        }
    }

    #[test]
    fn findings_in_the_slot_of_a_clear_pier_fold_into_its_top_and_the_rest_rank_again() {
        let mut tops = [top("pier_1", true), top("pier_2", false)];
        let mut found = vec![
            finding("pier_1", 1, [100.02, 201.0, 9.9]), // on the face, in the band: folded
            finding("pier_1", 2, [100.02, 201.0, 9.5]), // lower down the same face: kept
            finding("pier_2", 3, [100.02, 201.0, 9.9]), // a pier that meets the soffit: kept
            finding("pier_1", 4, [99.8, 201.0, 9.9]),   // beyond the soffit ring's start: kept
            finding("girder_1", 5, [101.0, 201.0, 9.9]), // another element: kept
        ];
        fold_findings(&mut tops, &mut found);
        assert_eq!(tops.map(|t| t.folded_findings), [1, 0]);
        let kept: Vec<(usize, &str, f64)> = found.iter().map(|f| (f.rank, f.element.as_str(), f.centre[2])).collect();
        assert_eq!(kept, [(1, "pier_1", 9.5), (2, "pier_2", 9.9), (3, "pier_1", 9.9), (4, "girder_1", 9.9)]);
    }

    /// Heights under the soffit of a face sampled every `step` up to `top` (m under the soffit).
    fn face(step: f64, top: f64) -> Vec<f64> {
        let mut h = Vec::new();
        let mut v = WINDOW;
        while v >= top {
            h.push(v);
            v -= step;
        }
        h
    }

    #[test]
    fn a_face_that_stops_short_of_the_soffit_shows_its_gap() {
        // 1 mm spacing up the face; stops 30 mm under the soffit, with a few stray returns in the slot.
        let mut h = face(0.001, 0.030);
        h.extend([0.012, 0.021, 0.027]);
        let g = face_gap(&h, 0.006).unwrap();
        assert!((g - 0.030).abs() < 0.003, "{g}");
        // Running on up, the gap is the margin at most.
        assert_eq!(face_gap(&face(0.001, 0.0), 0.006), Some(0.006));
        // Too sparse for the evidence: three strays and 2 mm spacing do not tell a 30 mm gap.
        let mut sparse = face(0.002, 0.030);
        sparse.extend([0.012, 0.021, 0.027]);
        assert_eq!(face_gap(&sparse, 0.006), Some(0.006));
        // Too few returns to tell.
        assert_eq!(face_gap(&face(0.01, 0.0), 0.006), None);
    }

    #[test]
    fn the_underside_is_the_lowest_downward_face_over_a_point() {
        let reference = Reference {
            bridge: "b".into(),
            frame: crate::model::LocalFrame { origin: [0.0; 3], rotation: 0.0 },
            elements: vec![super::super::ReferenceSolid {
                id: "g".into(),
                name: "g".into(),
                class: ElementClass::Girder,
                // A soffit (facing down) at 10 m rising to 10.2 m, and a deck (facing up) over it.
                mesh: crate::base::mesh::Mesh {
                    vertices: vec![
                        [0.0, 0.0, 10.0],
                        [2.0, 0.0, 10.2],
                        [0.0, 2.0, 10.0],
                        [0.0, 0.0, 12.0],
                        [2.0, 0.0, 12.0],
                        [0.0, 2.0, 12.0],
                    ],
                    triangles: vec![[0, 2, 1], [3, 4, 5]],
                },
            }],
            alignment: None,
        };
        let u = Underside::over(&reference, [0.0, 0.0], [1.0, 1.0]);
        assert_eq!(u.triangles.len(), 1);
        assert!((u.above([1.0, 0.5]).unwrap() - 10.1).abs() < 1e-9);
        assert_eq!(u.above([3.0, 3.0]), None);
    }
}
