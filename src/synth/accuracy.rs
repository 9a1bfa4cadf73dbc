//! The model against the truth surfaces the scanner saw — the accuracy of reverse modelling, measured
//! where only a synthetic scan can measure it.
//!
//! Every truth surface (filleted, as scanned) is sampled on an even barycentric grid; a sample counts as
//! *visible* when a scan point of its own element (by truth label, so clutter never stands in for it)
//! lies within [`VISIBLE`] of it and it does not lie inside another element's truth solid (a pier head
//! reaching into the girder is no surface) — faces turned away from every station and buried parts are
//! not what a scan-based model can be held to. Each visible sample's
//! unsigned distance to the nearest model surface (the inspection's exact point-to-mesh search) is
//! its error. Samples farther than the cut-off from every element are counted as missing, never dropped.

use super::{Synthetic, label};
use crate::cloud::PointCloud;
use crate::element::ElementClass;
use crate::inspect::{Element, Reference, deviations};
use crate::model::{LocalFrame, Model};
use serde::Serialize;
use std::collections::{BTreeMap, HashSet};

/// A truth sample is visible when a scan point of its element lies this close, m.
pub const VISIBLE: f64 = 0.03;
/// Samples farther than this from every model element count as missing, m.
const CUTOFF: f64 = 0.5;

/// Model error against the visible truth surfaces of one class, in millimetres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceError {
    /// The element class.
    pub class: ElementClass,
    /// Visible truth samples compared.
    pub samples: usize,
    /// Visible samples with no model surface within the cut-off (a missing element or face).
    pub missing: usize,
    /// RMS of the unsigned errors of the samples a model surface was found for.
    pub rms_mm: f64,
    /// 99th percentile of those errors.
    pub p99_mm: f64,
    /// Largest of those errors.
    pub max_mm: f64,
    /// Where the largest error is (world coordinates of the truth sample).
    pub worst_at: [f64; 3],
}

/// Sample spacing on the truth surfaces of a class, m: fine on the structure, coarse on the terrain.
fn spacing(class: ElementClass) -> f64 {
    if class == ElementClass::Terrain { 0.5 } else { 0.1 }
}

/// Class and truth label of a truth mesh by its element name.
fn class_of(name: &str) -> Option<(ElementClass, u8)> {
    let code = label::code_of(name)?;
    let class = match code {
        label::GIRDER => ElementClass::Girder,
        label::TERRAIN => ElementClass::Terrain,
        c if label::is_footing(c) => ElementClass::Foundation,
        _ => ElementClass::Pier,
    };
    Some((class, code))
}

/// Points on every triangle of a barycentric grid with edges of about `step` (world coordinates).
fn samples(s: &Synthetic, mesh: &super::Mesh, step: f64) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
        let m = (longest / step).ceil().max(1.0) as usize;
        for i in 0..m {
            for j in 0..m - i {
                let (u, v) = ((i as f64 + 1.0 / 3.0) / m as f64, (j as f64 + 1.0 / 3.0) / m as f64);
                out.push(s.truth.placement.to_world(&(a + (b - a) * u + (c - a) * v)));
            }
        }
    }
    out
}

/// Occupied cells of edge [`VISIBLE`] of the scan points with truth label `code`, in `cloud`'s frame.
fn occupied(cloud: &PointCloud, code: u8) -> HashSet<[i64; 3]> {
    let labels = cloud.label().unwrap_or(&[]);
    (0..cloud.len())
        .filter(|&i| labels.get(i) == Some(&code))
        .map(|i| cloud.local(i).map(|v| (v / VISIBLE).floor() as i64))
        .collect()
}

/// Whether a scan point may lie within [`VISIBLE`] of `p` (local): its cell or a neighbouring one is occupied.
fn near_scan(cells: &HashSet<[i64; 3]>, p: [f64; 3]) -> bool {
    let c = p.map(|v| (v / VISIBLE).floor() as i64);
    (-1..=1).any(|dx| (-1..=1).any(|dy| (-1..=1).any(|dz| cells.contains(&[c[0] + dx, c[1] + dy, c[2] + dz]))))
}

/// The truth solids of every structural element but `name`, as a reference to test samples against.
fn other_solids(s: &Synthetic, name: &str, origin: [f64; 3]) -> Reference {
    let elements = s
        .meshes
        .iter()
        .filter(|(n, _)| n != name && class_of(n).is_some_and(|(c, _)| c != ElementClass::Terrain))
        .map(|(n, m)| {
            let vertices = m
                .vertices
                .iter()
                .map(|v| s.truth.placement.to_world(v))
                .map(|w| [0, 1, 2].map(|k| w[k] - origin[k]))
                .collect();
            let mesh = crate::base::mesh::Mesh { vertices, triangles: m.triangles.clone() };
            Element { id: n.clone(), name: n.clone(), class: class_of(n).map_or(ElementClass::Girder, |c| c.0), mesh }
        })
        .collect();
    Reference { bridge: String::new(), frame: LocalFrame { origin, rotation: 0.0 }, elements }
}

/// Whether each point lies inside one of the solids of `others`.
fn inside(others: &Reference, cloud: &PointCloud) -> Vec<bool> {
    if others.elements.is_empty() {
        return vec![false; cloud.len()];
    }
    let d = deviations(others, &others.index(), cloud, 0.25);
    (0..cloud.len()).map(|i| d.compared(i) && d.distance[i] < 0.0).collect()
}

/// The model's error against the visible truth surfaces, per class.
pub fn surface_errors(model: &Model, s: &Synthetic) -> Vec<SurfaceError> {
    let reference = Reference::from_model(model);
    let index = reference.index();
    let frame = s.merged.frame();
    // Per class: the errors of compared samples, how many were not compared, the worst error and where.
    type Tally = (Vec<f64>, usize, (f64, [f64; 3]));
    let mut by: BTreeMap<ElementClass, Tally> = BTreeMap::new();
    for (name, mesh) in &s.meshes {
        let Some((class, code)) = class_of(name) else { continue };
        let cells = occupied(&s.merged, code);
        let o = frame.origin();
        let visible: Vec<[f64; 3]> = samples(s, mesh, spacing(class))
            .into_iter()
            .filter(|w| near_scan(&cells, [w[0] - o[0], w[1] - o[1], w[2] - o[2]]))
            .collect();
        let Ok(near) = PointCloud::from_world(&visible) else { continue };
        let hidden = inside(&other_solids(s, name, o), &near);
        let visible: Vec<[f64; 3]> = visible.into_iter().zip(hidden).filter(|(_, h)| !h).map(|(w, _)| w).collect();
        let Ok(cloud) = PointCloud::from_world(&visible) else { continue };
        let d = deviations(&reference, &index, &cloud, CUTOFF);
        let entry = by.entry(class).or_default();
        for (i, &at) in visible.iter().enumerate().take(cloud.len()) {
            if !d.compared(i) {
                entry.1 += 1;
                continue;
            }
            let e = d.distance[i].abs();
            entry.0.push(e);
            if e > entry.2.0 {
                entry.2 = (e, at);
            }
        }
    }
    by.into_iter()
        .map(|(class, (mut e, missing, (_, worst_at)))| {
            e.sort_by(f64::total_cmp);
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt();
            let p99 = e.get(((e.len() as f64 * 0.99) as usize).min(e.len().saturating_sub(1))).copied().unwrap_or(0.0);
            SurfaceError {
                class,
                samples: e.len() + missing,
                missing,
                rms_mm: rms * 1e3,
                p99_mm: p99 * 1e3,
                max_mm: e.last().copied().unwrap_or(0.0) * 1e3,
                worst_at,
            }
        })
        .collect()
}
