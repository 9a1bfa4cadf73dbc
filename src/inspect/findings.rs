//! Findings: the deviations an inspector acts on — surface regions, not specks.
//!
//! A raw out-of-tolerance cluster ([`super::clusters`]) is any set of touching grid cells with a few bad
//! points: on a sound bridge those are mixed pixels at edges, railing-post feet and bushes left in the
//! element clouds. A finding must be more than that, and each test below follows from what a defect is:
//!
//! 1. **Significant.** A point is a candidate when its |deviation| exceeds half the class's smallest defect
//!    of interest (`[findings.<class>] min_depth_mm`) and three robust standard deviations of its element's
//!    deviations (1.4826 × MAD: noise and fit residue of that element as measured, not assumed).
//! 2. **Consistent.** A defect displaces a patch of surface, so its neighbours deviate the same way: a
//!    candidate is kept only when at least half of the points of the element in its 3×3×3 block of cells
//!    are candidates of the same sign. The cell edge is a third of the side of the smallest finding, so a
//!    region of the minimum area spans three cells and its inner points pass; an isolated mixed pixel,
//!    surrounded by points on the surface, does not.
//! 3. **Not an edge return.** A point whose offset from its nearest surface point is more than 30° off
//!    that triangle's face normal lies beyond an edge or corner of the element (a mixed pixel between
//!    surfaces, a return grazing the edge): counted, never part of a finding.
//! 4. **A surface, not clutter.** Kept candidates connected through touching cells (per element and
//!    sign) make a region. Seen in its own plane, a displaced surface is single valued: within one cell
//!    the deviations agree to the noise. A railing post, lamp post, bush or vehicle stands off the
//!    surface, so one cell of it holds deviations that span much more than that: such a region is clutter
//!    and never a finding (with labels, clutter is excluded before all this). So is a region standing off
//!    by more than half its narrowest width (a railing bar hovering within the cut-off over the deck):
//!    concrete defects are shallow against their width.
//! 5. **Large enough.** Area (the outline of the region in its plane, grown by half the point spacing,
//!    since the outermost points lie half a spacing inside the defect's edge) at least the class's
//!    `min_area_m2`, a density of at least `min_density_per_m2`, and a depth (median |deviation|) of at
//!    least the class's `min_depth_mm` less twice the element's noise, and a narrowest width of at least
//!    the cell edge (a third of the smallest finding's side): a strip a few centimetres wide along a
//!    corner is the fillet the model does not have, not a spall.
//!
//! 6. **Not a rounded corner.** A recessed strip along one of the model's sharp corners whose depth follows
//!    the arc of a single radius, and that reaches no further from the corner than that radius, is the
//!    structure's rounded corner the model leaves sharp ([`rounded_corner`]): counted in the residue.
//!
//! Where a region lies is said in the bridge's terms: its chainage along the girder alignment and its face
//! (left or right side, start or end face, top, underside) from its normal in the alignment's directions
//! ([`bridge_axis`]), whatever the model frame's orientation.
//!
//! Regions that touch an element of another class (within a cell edge of its bounding box) are flagged: that is
//! where segmentation decides which element a point belongs to, so it may have decided wrong. Out-of-
//! tolerance points in no finding become one residue line per element. Findings rank by severity: depth
//! against the element's tolerance, then area.

use super::distance::Index;
use super::report::{Finding, Residue};
use super::{Deviations, Reference, primary};
use crate::base::sets::Sets;
use crate::cloud::PointCloud;
use crate::config::{FindingRule, Findings};
use crate::element::ElementClass;
use crate::ifc::alignment::{Alignment, PlanPiece};
use std::collections::{BTreeMap, HashMap, HashSet};

type V = [f64; 3];

/// The rule of a class.
pub fn rule(f: &Findings, class: ElementClass) -> &FindingRule {
    match class {
        ElementClass::Girder => &f.girder,
        ElementClass::Pier => &f.pier,
        ElementClass::Foundation => &f.foundation,
        ElementClass::Terrain => &f.terrain,
        ElementClass::Other => &f.other,
    }
}

/// Robust standard deviation of each element's primary deviations (1.4826 × MAD), m.
fn noise(d: &Deviations, structural: Option<&[bool]>, elements: usize) -> Vec<f64> {
    let mut by: Vec<Vec<f64>> = vec![Vec::new(); elements];
    for i in 0..d.distance.len() {
        if primary(d, structural, i) {
            by[d.element[i] as usize].push(d.distance[i]);
        }
    }
    by.into_iter()
        .map(|mut v| {
            if v.is_empty() {
                return 0.0;
            }
            let m = super::stats::percentile(&mut v, 50.0);
            let mut dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
            1.4826 * super::stats::percentile(&mut dev, 50.0)
        })
        .collect()
}

/// The bridge's axis in the model's local frame, which findings name their chainage and face along: the
/// girder's alignment when the model holds one; else a straight axis through the girder's surfaces (an IFC
/// from another tool); else the local x axis. The frame's own axes will not do: a model frame is rarely
/// turned to the bridge (asbuilt's is not unless asked), and chainage along grid East on a bridge heading
/// north-east is a third short.
pub(super) fn bridge_axis(reference: &Reference) -> Alignment {
    if let Some(def) = reference.alignment.as_ref().filter(|a| !a.horizontal.is_empty()) {
        return Alignment::from_def(def, &reference.frame);
    }
    let plan = |class: Option<ElementClass>| -> Vec<[f64; 2]> {
        reference
            .elements
            .iter()
            .filter(|o| class.is_none_or(|c| o.class == c) && o.class != ElementClass::Terrain)
            .flat_map(|o| o.mesh.vertices.iter().map(|v| [v[0], v[1]]))
            .collect()
    };
    let mut pts = plan(Some(ElementClass::Girder));
    if pts.is_empty() {
        pts = plan(None);
    }
    let straight = |start: [f64; 2], heading: f64, length: f64| Alignment {
        plan: vec![PlanPiece { start, heading, length, radius: 0.0 }],
        length,
        knots: Vec::new(),
        plan_residual: 0.0,
        height_residual: 0.0,
    };
    if pts.is_empty() {
        return straight([0.0; 2], 0.0, 0.0);
    }
    let n = pts.len() as f64;
    let m = pts.iter().fold([0.0; 2], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for p in &pts {
        let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
        cxx += dx * dx;
        cyy += dy * dy;
        cxy += dx * dy;
    }
    // The direction of largest spread, turned to point east of the north-south line in the world (north
    // on it), so that the same surfaces give the same chainage in any frame.
    let mut heading = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let world = heading + reference.frame.rotation;
    let (ws, wc) = world.sin_cos();
    if wc < -1e-12 || (wc.abs() <= 1e-12 && ws < 0.0) {
        heading += std::f64::consts::PI;
    }
    let (sn, cs) = heading.sin_cos();
    let t = |p: &[f64; 2]| (p[0] - m[0]) * cs + (p[1] - m[1]) * sn;
    let lo = pts.iter().map(t).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(t).fold(f64::NEG_INFINITY, f64::max);
    straight([m[0] + lo * cs, m[1] + lo * sn], heading, hi - lo)
}

/// Face normals of a mesh's triangles.
fn face_normal(m: &crate::base::mesh::Mesh, t: u32) -> V {
    let [a, b, c] = m.triangles[t as usize].map(|i| m.vertices[i as usize]);
    let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if l > 0.0 { n.map(|x| x / l) } else { [0.0, 0.0, 1.0] }
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cosine of the largest angle between a point's offset and its triangle's normal for a face return (30°).
const FACE_COS: f64 = 0.866;

/// A candidate point that passed the consistency and edge tests.
struct Kept {
    point: usize,
    local: V,
    normal: V,
}

/// Everything [`find`] returns.
pub struct Result {
    pub findings: Vec<Finding>,
    pub residue: Vec<Residue>,
}

/// The findings of a comparison and the residue per element. `tol` is each element's tolerance, m.
pub fn find(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    rules: &Findings,
) -> Result {
    let ne = reference.elements.len();
    let axis = bridge_axis(reference);
    let sigma = noise(d, structural, ne);
    let rule_of: Vec<&FindingRule> = reference.elements.iter().map(|e| rule(rules, e.class)).collect();
    let threshold: Vec<f64> = (0..ne).map(|e| (0.5e-3 * rule_of[e].min_depth_mm).max(3.0 * sigma[e])).collect();
    let cell: Vec<f64> = (0..ne).map(|e| rule_of[e].min_area_m2.sqrt() / 3.0).collect();
    let key = |e: usize, p: V| -> (u32, [i64; 3]) { (e as u32, p.map(|v| (v / cell[e]).floor() as i64)) };

    // Candidates and the cells around them.
    let candidates: Vec<usize> = (0..cloud.len())
        .filter(|&i| primary(d, structural, i) && d.distance[i].abs() >= threshold[d.element[i] as usize])
        .collect();
    let cand_local: Vec<V> = candidates.iter().map(|&i| reference.local_of(cloud, i)).collect();
    let mut around: HashSet<(u32, [i64; 3])> = HashSet::new();
    for (&i, &p) in candidates.iter().zip(&cand_local) {
        let (e, c) = key(d.element[i] as usize, p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    around.insert((e, [c[0] + dx, c[1] + dy, c[2] + dz]));
                }
            }
        }
    }
    // Per cell near a candidate: primary points, and candidates above / below.
    let mut counts: HashMap<(u32, [i64; 3]), [u32; 3]> = HashMap::new();
    if !candidates.is_empty() {
        for i in 0..cloud.len() {
            if !primary(d, structural, i) {
                continue;
            }
            let e = d.element[i] as usize;
            let k = key(e, reference.local_of(cloud, i));
            if around.contains(&k) {
                let c = counts.entry(k).or_default();
                c[0] += 1;
                if d.distance[i].abs() >= threshold[e] {
                    c[if d.distance[i] > 0.0 { 1 } else { 2 }] += 1;
                }
            }
        }
    }
    let consistent = |e: usize, p: V, up: bool| -> bool {
        let (e, c) = key(e, p);
        let (mut all, mut same) = (0u32, 0u32);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(n) = counts.get(&(e, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        all += n[0];
                        same += n[if up { 1 } else { 2 }];
                    }
                }
            }
        }
        2 * same >= all
    };
    let index: Option<Index> = (!candidates.is_empty()).then(|| reference.index());
    // Core points (consistent, on a face) seed the regions; other face candidates in or next to a core
    // cell of the same element and sign join them, so a region keeps its boundary points, whose blocks
    // reach past the defect's edge.
    let mut core: Vec<Kept> = Vec::new();
    let mut fringe: Vec<Kept> = Vec::new();
    let mut edge_returns = vec![0u64; ne];
    for (&i, &p) in candidates.iter().zip(&cand_local) {
        let e = d.element[i] as usize;
        let Some(index) = index.as_ref() else { continue };
        let Some((near, _)) = index.nearest(p, d.distance[i].abs() * 1.000001 + 1e-9, None) else { continue };
        let n = face_normal(&reference.elements[near.element as usize].mesh, near.triangle);
        let off = [p[0] - near.point[0], p[1] - near.point[1], p[2] - near.point[2]];
        let len = dot(off, off).sqrt();
        if len > 0.0 && dot(off, n).abs() < FACE_COS * len {
            edge_returns[e] += 1;
            continue;
        }
        let k = Kept { point: i, local: p, normal: n };
        if consistent(e, p, d.distance[i] > 0.0) { core.push(k) } else { fringe.push(k) }
    }

    // Regions: core points joined through touching cells, per element and sign.
    let mut cell_id: BTreeMap<(u32, bool, [i64; 3]), u32> = BTreeMap::new();
    for k in &core {
        let (e, c) = key(d.element[k.point] as usize, k.local);
        let n = cell_id.len() as u32;
        cell_id.entry((e, d.distance[k.point] > 0.0, c)).or_insert(n);
    }
    let touching = |e: u32, up: bool, c: [i64; 3]| -> Option<u32> {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&o) = cell_id.get(&(e, up, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        return Some(o);
                    }
                }
            }
        }
        None
    };
    let mut kept: Vec<Kept> = Vec::new();
    let mut kcell: Vec<u32> = Vec::new();
    for k in core.into_iter().chain(fringe) {
        let (e, c) = key(d.element[k.point] as usize, k.local);
        if let Some(id) = touching(e, d.distance[k.point] > 0.0, c) {
            kcell.push(id);
            kept.push(k);
        }
    }
    let mut sets = Sets::new(cell_id.len());
    for (&(e, up, c), &id) in &cell_id {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&o) = cell_id.get(&(e, up, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        sets.join(id, o);
                    }
                }
            }
        }
    }
    let mut regions: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (k, &c) in kcell.iter().enumerate() {
        regions.entry(sets.root(c)).or_default().push(k);
    }
    let mut findings = Vec::new();
    let mut in_finding: HashSet<usize> = HashSet::new();
    let mut rounded = vec![0u64; ne];
    for ks in regions.values() {
        let e = d.element[kept[ks[0]].point] as usize;
        let r = describe(reference, &axis, d, &kept, ks, e, sigma[e], tol[e], cell[e]);
        let depth_ok = r.depth_mm.abs() >= rule_of[e].min_depth_mm - 2e3 * sigma[e];
        if r.clutter
            || !depth_ok
            || r.width < cell[e]
            || r.area_m2 < rule_of[e].min_area_m2
            || r.density_per_m2 < rules.min_density_per_m2
        {
            continue;
        }
        if r.finding.depth_mm < 0.0 && rounded_corner(&reference.elements[e].mesh, d, &kept, ks, sigma[e]) {
            rounded[e] += 1;
            continue;
        }
        in_finding.extend(ks.iter().map(|&k| kept[k].point));
        findings.push(r.finding);
    }
    findings.sort_by(|a, b| {
        b.severity
            .total_cmp(&a.severity)
            .then(b.area_m2.total_cmp(&a.area_m2))
            .then(a.element.cmp(&b.element))
            .then(a.centre[0].total_cmp(&b.centre[0]))
    });
    for (k, f) in findings.iter_mut().enumerate() {
        f.rank = k + 1;
    }
    let residue = residue(reference, d, structural, tol, &in_finding, &findings, &edge_returns, &rounded);
    Result { findings, residue }
}

/// A region measured, and whether it is clutter.
struct Described {
    finding: Finding,
    depth_mm: f64,
    area_m2: f64,
    density_per_m2: f64,
    /// Narrowest in-plane width, m.
    width: f64,
    clutter: bool,
}

/// Area of the convex hull of 2D points (monotone chain), and its perimeter.
fn hull_area(mut p: Vec<[f64; 2]>) -> (f64, f64) {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return (0.0, 0.0);
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    let n = h.len();
    let (mut a, mut per) = (0.0, 0.0);
    for i in 0..n {
        let (u, v) = (h[i], h[(i + 1) % n]);
        a += u[0] * v[1] - v[0] * u[1];
        per += (v[0] - u[0]).hypot(v[1] - u[1]);
    }
    (a.abs() / 2.0, per)
}

/// The face of an element a region lies on, from its mean outward normal in the bridge's directions (x along
/// its axis, y to the left, z up).
pub(super) fn face_name(n: V) -> &'static str {
    if n[2] > 0.7 {
        "top"
    } else if n[2] < -0.7 {
        "underside"
    } else if n[1].abs() >= n[0].abs() {
        if n[1] > 0.0 { "left side" } else { "right side" }
    } else if n[0] < 0.0 {
        "start face"
    } else {
        "end face"
    }
}

#[allow(clippy::too_many_arguments)]
fn describe(
    reference: &Reference,
    axis: &Alignment,
    d: &Deviations,
    kept: &[Kept],
    ks: &[usize],
    e: usize,
    sigma: f64,
    tol: f64,
    cell: f64,
) -> Described {
    let el = &reference.elements[e];
    let n = ks.len();
    let dev: Vec<f64> = ks.iter().map(|&k| d.distance[kept[k].point]).collect();
    let mut nsum = [0.0; 3];
    let (mut lo, mut hi, mut sum) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], [0.0; 3]);
    for &k in ks {
        for a in 0..3 {
            nsum[a] += kept[k].normal[a];
            lo[a] = lo[a].min(kept[k].local[a]);
            hi[a] = hi[a].max(kept[k].local[a]);
            sum[a] += kept[k].local[a];
        }
    }
    let nl = dot(nsum, nsum).sqrt().max(1e-12);
    let normal = nsum.map(|v| v / nl);
    // The bridge's directions where the region lies: along the axis, to its left, up.
    let centre = sum.map(|v| v / n as f64);
    let s_centre = axis.along(centre);
    let left = axis.left(s_centre);
    let (along, left) = ([left[1], -left[0], 0.0], [left[0], left[1], 0.0]);
    let bridge_normal = [dot(normal, along), dot(normal, left), normal[2]];
    // In-plane axes: u along the bridge where the face allows, else across it.
    let seed = if bridge_normal[0].abs() < 0.9 { along } else { left };
    let s = dot(seed, normal);
    let u0 = [seed[0] - s * normal[0], seed[1] - s * normal[1], seed[2] - s * normal[2]];
    let ul = dot(u0, u0).sqrt();
    let u = u0.map(|v| v / ul);
    let w =
        [normal[1] * u[2] - normal[2] * u[1], normal[2] * u[0] - normal[0] * u[2], normal[0] * u[1] - normal[1] * u[0]];
    let plane: Vec<[f64; 2]> = ks.iter().map(|&k| [dot(kept[k].local, u), dot(kept[k].local, w)]).collect();
    let (hull, perimeter) = hull_area(plane.clone());
    let spacing = if n > 0 && hull > 0.0 { (hull / n as f64).sqrt() } else { cell };
    let area = hull + perimeter * spacing / 2.0 + std::f64::consts::PI * spacing * spacing / 4.0;
    // Single-valued test: deviation spread within plane cells of the consistency cell edge.
    let mut by_cell: BTreeMap<[i64; 2], (f64, f64, u32)> = BTreeMap::new();
    for (q, &v) in plane.iter().zip(&dev) {
        let c = by_cell.entry([(q[0] / cell).floor() as i64, (q[1] / cell).floor() as i64]).or_insert((
            f64::INFINITY,
            f64::NEG_INFINITY,
            0,
        ));
        c.0 = c.0.min(v);
        c.1 = c.1.max(v);
        c.2 += 1;
    }
    let mut spreads: Vec<f64> = by_cell.values().filter(|c| c.2 >= 3).map(|c| c.1 - c.0).collect();
    let mut abs: Vec<f64> = dev.iter().map(|v| v.abs()).collect();
    let depth = super::stats::percentile(&mut abs, 50.0);
    let spread = if spreads.is_empty() { 0.0 } else { super::stats::percentile(&mut spreads, 50.0) };
    // Noise alone spreads a few points of one cell over about ±3σ; a standing object over its height.
    // A concrete surface defect (spall, bulge, honeycomb) is shallow against its width; a "bulge" standing
    // proud by more than half its narrowest width is an object on the surface (a railing bar or lamp
    // base hovering within the cut-off), a "recess" that deep a hole.
    let ext = |k: usize| {
        plane.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max)
            - plane.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min)
    };
    // Narrowest width: the smaller extent, or the mean width across the longer one (a bar along the deck).
    let width = ext(0).min(ext(1)).min(hull / ext(0).max(ext(1)).max(1e-9)) + spacing;
    let clutter = spread > (8.0 * sigma).max(0.5 * depth) || depth > width / 2.0;
    let up = dev.iter().filter(|v| **v > 0.0).count() * 2 > n;
    let mean = dev.iter().sum::<f64>() / n as f64;
    let worst = ks
        .iter()
        .copied()
        .max_by(|&a, &b| d.distance[kept[a].point].abs().total_cmp(&d.distance[kept[b].point].abs()))
        .unwrap_or(ks[0]);
    let cnt = centre;
    let wld = |p: V| reference.frame.to_world(p);
    // Where: chainage along the bridge axis for the girder, height above the element's base for the others.
    let (s_lo, s_hi) = ks
        .iter()
        .map(|&k| axis.along(kept[k].local))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s), b.max(s)));
    let emin = reference
        .elements
        .iter()
        .filter(|o| o.id == el.id)
        .flat_map(|o| o.mesh.vertices.iter())
        .fold([f64::INFINITY; 3], |m, v| [m[0].min(v[0]), m[1].min(v[1]), m[2].min(v[2])]);
    let face = face_name(bridge_normal);
    let region = match el.class {
        ElementClass::Girder => format!("{face}, chainage {s_lo:.1}–{s_hi:.1} m"),
        ElementClass::Terrain => format!("x {:.1}–{:.1} m, y {:.1}–{:.1} m", lo[0], hi[0], lo[1], hi[1]),
        ElementClass::Pier | ElementClass::Foundation | ElementClass::Other => {
            format!("{face}, {:.1}–{:.1} m above its base", lo[2] - emin[2], hi[2] - emin[2])
        }
    };
    // Segmentation is unsure where the region comes within a cell of another element.
    let mut notes = Vec::new();
    for (j, other) in reference.elements.iter().enumerate() {
        // Another element of the same class is a model division (girder segments), not segmentation.
        if j == e || other.class == el.class || other.mesh.vertices.is_empty() {
            continue;
        }
        let (omin, omax) =
            other.mesh.vertices.iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(a, b), v| {
                ([a[0].min(v[0]), a[1].min(v[1]), a[2].min(v[2])], [b[0].max(v[0]), b[1].max(v[1]), b[2].max(v[2])])
            });
        if (0..3).all(|a| lo[a] <= omax[a] + cell && hi[a] >= omin[a] - cell)
            && ks
                .iter()
                .any(|&k| (0..3).all(|a| kept[k].local[a] >= omin[a] - cell && kept[k].local[a] <= omax[a] + cell))
        {
            notes.push(format!("touches {}: segmentation between the two is uncertain here", other.id));
        }
    }
    let density = if area > 0.0 { n as f64 / area } else { 0.0 };
    let confidence = if notes.is_empty() { "high" } else { "low" };
    let finding = Finding {
        rank: 0,
        element: el.id.clone(),
        class: el.class,
        face: face.into(),
        region,
        direction: if up { "bulge" } else { "recess" }.into(),
        area_m2: area,
        points: n as u64,
        density_per_m2: density,
        depth_mm: depth * 1e3 * if up { 1.0 } else { -1.0 },
        mean_mm: mean * 1e3,
        max_mm: d.distance[kept[worst].point] * 1e3,
        max_at: wld(kept[worst].local),
        tolerance_mm: tol * 1e3,
        severity: depth / tol,
        out_of_tolerance: depth > tol,
        confidence: confidence.into(),
        notes,
        centre: wld(cnt),
        min: wld(lo),
        max: wld(hi),
        extent_m: [0, 1, 2].map(|a| hi[a] - lo[a]),
    };
    Described { finding, depth_mm: depth * 1e3, area_m2: area, density_per_m2: density, width, clutter }
}

/// Cosine of the smallest turn from a point's own face to the other face of a corner (45°).
const CORNER_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Whether a recessed region is a rounded corner that the model leaves sharp, not a defect: every point
/// lies within the radius of a corner, and its depth below its face follows the arc of one radius better
/// than it does the flat floor of a spall.
///
/// On a rounded corner of radius r, a point x from the other face of the corner (measured square to that
/// face, as far as the point is from it) lies r − √(r² − (r − x)²) below its own face, from 0.29 r deep where
/// the arc is at 45° to nothing where it meets the face at x = r. A flat-floored recess along a corner is as
/// deep at every x. The radius is fitted to the region (from its largest depth up, so the deepest point lies
/// on the arc); the arc explains the region when its median residual is at most half a flat floor's, or
/// within the element's noise (a station looking at the corner's apex sees only points near 45°, where arc
/// and floor agree), and three quarters of the points lie no further from the corner than the radius; a
/// flat-floored spall that reaches further from the corner than an arc as deep could does not fit. On the
/// foreign p2's flared walls (fillet 0.10 m) the strips were 14-18 points at 30-41 mm from the corner and
/// 25-28 mm deep, with two or three fringe points 0.12-0.19 m out. Scanned rounded corners of the foreign piers (radius 0.13 m)
/// gave strips 7 cm wide and 38 mm deep at most, exactly r(1 − 1/√2).
fn rounded_corner(mesh: &crate::base::mesh::Mesh, d: &Deviations, kept: &[Kept], ks: &[usize], sigma: f64) -> bool {
    // For each point: its depth and its distance from the nearest face turned at least 45° from its own.
    // At most 256 of the points, evenly through the region: each is measured against the whole mesh.
    let step = ks.len().div_ceil(256).max(1);
    let mut pairs: Vec<(f64, f64)> = Vec::with_capacity(ks.len() / step + 1);
    for &k in ks.iter().step_by(step) {
        let (p, n) = (kept[k].local, kept[k].normal);
        let mut other = f64::INFINITY;
        for t in 0..mesh.triangles.len() {
            if dot(face_normal(mesh, t as u32), n) > CORNER_COS {
                continue;
            }
            let [a, b, c] = mesh.triangles[t].map(|i| mesh.vertices[i as usize]);
            let (q, _) = crate::base::mesh::closest_on_triangle(p, a, b, c);
            let off = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            other = other.min(dot(off, off).sqrt());
        }
        if !other.is_finite() {
            return false;
        }
        pairs.push((other, d.distance[kept[k].point].abs()));
    }
    let deepest = pairs.iter().map(|p| p.1).fold(0.0, f64::max);
    let arc = |r: f64, x: f64| if x >= r { 0.0 } else { (r - (r * r - (r - x) * (r - x)).sqrt()).min(x) };
    // Median residuals: a region's fringe can hold a few points off the corner (a speck, a mixed pixel).
    let misfit = |f: &dyn Fn(f64) -> f64| {
        let mut res: Vec<f64> = pairs.iter().map(|&(x, y)| (y - f(x)).abs()).collect();
        crate::inspect::stats::percentile(&mut res, 50.0)
    };
    let mut depths: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let floor = crate::inspect::stats::percentile(&mut depths, 50.0);
    let flat = misfit(&|_| floor);
    // Radii from the one whose 45° point is the deepest point, up to four times that, in 1 % steps.
    let r0 = deepest / (1.0 - CORNER_COS);
    let (r, fit) = (0..=140)
        .map(|k| r0 * 1.01f64.powi(k))
        .map(|r| (r, misfit(&|x| arc(r, x))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((r0, f64::INFINITY));
    let mut xs: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let reach = crate::inspect::stats::percentile(&mut xs, 75.0);
    fit <= (0.5 * flat).max(2.5 * sigma) && reach <= r + 3.0 * sigma.max(0.002)
}

/// One line per element with out-of-tolerance points outside every finding.
#[allow(clippy::too_many_arguments)]
fn residue(
    reference: &Reference,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    in_finding: &HashSet<usize>,
    findings: &[Finding],
    edge_returns: &[u64],
    rounded: &[u64],
) -> Vec<Residue> {
    let ne = reference.elements.len();
    let (mut count, mut worst) = (vec![0u64; ne], vec![0.0f64; ne]);
    for i in 0..d.distance.len() {
        if !primary(d, structural, i) || in_finding.contains(&i) {
            continue;
        }
        let e = d.element[i] as usize;
        if super::stats::verdict(d.distance[i], tol[e]) != super::stats::Verdict::In {
            count[e] += 1;
            if d.distance[i].abs() > worst[e].abs() {
                worst[e] = d.distance[i];
            }
        }
    }
    (0..ne)
        .filter(|&e| count[e] > 0 || rounded[e] > 0)
        .map(|e| {
            let id = &reference.elements[e].id;
            let n_find = findings.iter().filter(|f| &f.element == id).count();
            Residue {
                element: id.clone(),
                points: count[e],
                largest_mm: worst[e] * 1e3,
                edge_returns: edge_returns[e],
                rounded_corners: rounded[e],
                summary: format!(
                    "{id}: {} scan points out of tolerance (±{:.0} mm) outside {} finding(s), largest {:+.0} mm; {} edge returns; specks, mixed pixels or clutter, not findings{}",
                    count[e],
                    tol[e] * 1e3,
                    n_find,
                    worst[e] * 1e3,
                    edge_returns[e],
                    if rounded[e] > 0 {
                        format!("; {} strip(s) along sharp corners of the model where the structure's corners are rounded", rounded[e])
                    } else {
                        String::new()
                    }
                ),
            }
        })
        .collect()
}
