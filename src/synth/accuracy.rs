//! The model against every exposed truth surface — the accuracy of reverse modelling as a user judges it,
//! measured where only a synthetic scan can measure it (issue 22, item 1).
//!
//! Every truth surface (filleted, as built) is sampled on an even barycentric grid. A sample is *exposed*
//! when it is above the truth ground (structure; [`BURIED`] below it is buried), not inside or on another
//! element's truth solid (a pier head in the girder, a pier foot on its footing: [`CONTACT`]), and, for the
//! terrain, inside the region of interest (deck footprint + [`ROI_MARGIN`]). An exposed sample is
//! *observed* when a scan point of its own element (by truth label, so clutter never stands in for it)
//! lies within [`OBSERVED`]; else it is *unobserved*: a face turned away from every station, a pier foot
//! in the bushes, ground under the deck. The model is held to both: unobserved surface is where inference
//! (hidden faces, pier feet taken from the ground, interpolated terrain) fails, and it is what the
//! independent evaluator of ../shared/foreign-scans scores the same way.
//!
//! Each sample's error is its unsigned distance to the nearest model surface (the inspection's exact
//! point-to-mesh search). Samples farther than [`CUTOFF`] from every element are counted as missing,
//! never dropped.

use super::field::ROI_MARGIN;
use super::{Synthetic, label};
use crate::cloud::PointCloud;
use crate::element::ElementClass;
use crate::inspect::{Reference, ReferenceSolid, deviations};
use crate::model::{LocalFrame, Model};
use crate::prep::knn::Index;
use serde::Serialize;
use std::collections::BTreeMap;

/// An exposed truth sample is observed when a scan point of its element lies this close, m (the
/// evaluator's `--obs-radius`).
pub const OBSERVED: f64 = 0.25;
/// Structure more than this below the truth ground is buried, not exposed, m.
pub const BURIED: f64 = 0.005;
/// A sample this close to (or inside) another element's truth solid is a contact face, not exposed, m.
pub const CONTACT: f64 = 0.01;
/// Half the thickest truth solid, m: a sample inside another solid is at most this far from its surface.
const DEEPEST: f64 = 5.0;
/// Samples farther than this from every model element count as missing, m: a gap this size is a missing
/// element or face, and a search radius that large keeps the distance search cheap.
pub const CUTOFF: f64 = 2.0;

/// Error statistics of a set of truth samples, in millimetres.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Samples compared (missing ones not included).
    pub samples: usize,
    /// Samples with no model surface within [`CUTOFF`].
    pub missing: usize,
    /// Root mean square of the unsigned errors, mm (0 with no sample).
    pub rms_mm: f64,
    /// 95th percentile of the unsigned errors, mm.
    pub p95_mm: f64,
    /// Largest unsigned error, mm.
    pub max_mm: f64,
    /// Where the largest error is (world coordinates of the truth sample).
    pub worst_at: [f64; 3],
}

impl Stats {
    fn of(mut errors: Vec<(f64, [f64; 3])>, missing: usize) -> Stats {
        errors.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = errors.len();
        let rms = (errors.iter().map(|e| e.0 * e.0).sum::<f64>() / n.max(1) as f64).sqrt();
        let p95 = errors.get(((n as f64 * 0.95) as usize).min(n.saturating_sub(1))).map_or(0.0, |e| e.0);
        let (max, worst_at) = errors.last().copied().unwrap_or((0.0, [0.0; 3]));
        Stats { samples: n, missing, rms_mm: rms * 1e3, p95_mm: p95 * 1e3, max_mm: max * 1e3, worst_at }
    }
}

/// The model's error against the exposed truth surfaces of one element or one class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceError {
    /// Element name (`girder`, `pier_3`, `foundation_1`, `terrain`), or the class name for a class total.
    pub name: String,
    /// The element's class, or the class the total is of.
    pub class: ElementClass,
    /// Every exposed sample.
    pub all: Stats,
    /// Exposed samples with a scan point of the element within [`OBSERVED`].
    pub observed: Stats,
    /// Exposed samples with none.
    pub unobserved: Stats,
}

/// Per element, and per class over its elements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Accuracy {
    /// One entry per class present, in class order.
    pub classes: Vec<SurfaceError>,
    /// One entry per truth element, in the order of the truth meshes.
    pub elements: Vec<SurfaceError>,
}

impl Accuracy {
    /// The class total of `class`, if the truth has that class.
    pub fn class(&self, class: ElementClass) -> Option<&SurfaceError> {
        self.classes.iter().find(|c| c.class == class)
    }
}

/// Sample spacing on the truth surfaces of a class, m: fine on the structure, coarse on the terrain.
fn spacing(class: ElementClass) -> f64 {
    if class == ElementClass::Terrain { 0.5 } else { 0.1 }
}

/// Class and truth label of a truth mesh by its element name.
/// The class of a truth element by its name (`girder`, `pier_K`, `foundation`, `foundation_K`,
/// `terrain`); `None` for clutter meshes (railings, lamp posts, vegetation, vehicles).
pub fn element_class(name: &str) -> Option<ElementClass> {
    class_of(name).map(|c| c.0)
}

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

/// About one point per `step`² of surface on every triangle (truth-local coordinates), spread evenly by
/// the R2 low-discrepancy sequence folded into the triangle: deterministic, and as dense on a long sliver
/// (a girder's loft strip) as on a compact triangle, unlike a grid along the longest edge.
fn samples(mesh: &super::Mesh, step: f64) -> Vec<super::V3> {
    // The plastic number's R2 sequence (Roberts, 2018): the best-spread 2D additive recurrence.
    const G: f64 = 1.324_717_957_244_746;
    let (a1, a2) = (1.0 / G, 1.0 / (G * G));
    let mut out = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let area = (b - a).cross(&(c - a)).norm() / 2.0;
        let n = (area / (step * step)).ceil().max(1.0) as usize;
        for k in 0..n {
            let (mut u, mut v) = ((0.5 + a1 * k as f64).fract(), (0.5 + a2 * k as f64).fract());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            out.push(a + (b - a) * u + (c - a) * v);
        }
    }
    out
}

/// The truth ground's height under a plan point, from the truth terrain mesh (truth-local frame, bent
/// with the plan as the mesh is): its triangles bucketed by plan cell.
struct Ground<'a> {
    mesh: &'a super::Mesh,
    cell: f64,
    buckets: BTreeMap<[i64; 2], Vec<u32>>,
}

impl<'a> Ground<'a> {
    /// Bucket edge, m: a few terrain cells, so a bucket holds tens of triangles.
    const CELL: f64 = 4.0;

    fn new(mesh: &'a super::Mesh) -> Ground<'a> {
        let mut buckets: BTreeMap<[i64; 2], Vec<u32>> = BTreeMap::new();
        let key = |v: f64| (v / Self::CELL).floor() as i64;
        for (k, t) in mesh.triangles.iter().enumerate() {
            let p = t.map(|i| mesh.vertices[i as usize]);
            let (x0, x1) = (p[0].x.min(p[1].x).min(p[2].x), p[0].x.max(p[1].x).max(p[2].x));
            let (y0, y1) = (p[0].y.min(p[1].y).min(p[2].y), p[0].y.max(p[1].y).max(p[2].y));
            for i in key(x0)..=key(x1) {
                for j in key(y0)..=key(y1) {
                    buckets.entry([i, j]).or_default().push(k as u32);
                }
            }
        }
        Ground { mesh, cell: Self::CELL, buckets }
    }

    /// Height at plan (x, y), or `None` off the terrain.
    fn height(&self, x: f64, y: f64) -> Option<f64> {
        let key = [(x / self.cell).floor() as i64, (y / self.cell).floor() as i64];
        self.buckets.get(&key)?.iter().find_map(|&k| {
            let [a, b, c] = self.mesh.triangles[k as usize].map(|i| self.mesh.vertices[i as usize]);
            let v = |p: super::V3| [p.x, p.y, p.z];
            crate::base::mesh::height_in_triangle(v(a), v(b), v(c), [x, y])
        })
    }
}

/// Whether a truth sample of class `class` (truth-local) is exposed as far as the ground and the region
/// of interest say: structure not buried, terrain within the deck footprint + [`ROI_MARGIN`].
fn exposed_by_site(s: &Synthetic, ground: Option<&Ground>, class: ElementClass, p: &super::V3) -> bool {
    if class == ElementClass::Terrain {
        let d = s.params.plan().unbend(*p);
        let (hw, m) = (s.params.section.half_width, ROI_MARGIN);
        return (-m..=s.params.length + m).contains(&d.x) && (-(hw + m)..=hw + m).contains(&d.y);
    }
    ground.and_then(|g| g.height(p.x, p.y)).is_none_or(|z| p.z >= z - BURIED)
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
            ReferenceSolid {
                id: n.clone(),
                name: n.clone(),
                class: class_of(n).map_or(ElementClass::Girder, |c| c.0),
                mesh,
            }
        })
        .collect();
    Reference { bridge: String::new(), frame: LocalFrame { origin, rotation: 0.0 }, elements, alignment: None }
}

/// Whether each point lies inside, or within [`CONTACT`] of, one of the solids of `others`.
fn in_contact(others: &Reference, cloud: &PointCloud) -> Vec<bool> {
    if others.elements.is_empty() {
        return vec![false; cloud.len()];
    }
    // The search reaches the middle of the thickest solid: a pier head deep in the girder is inside too.
    let d = deviations(others, &others.index(), cloud, DEEPEST);
    (0..cloud.len()).map(|i| d.compared(i) && d.distance[i] < CONTACT).collect()
}

/// Exposed samples of one element: (world point, observed).
fn exposed_samples(s: &Synthetic, ground: Option<&Ground>, name: &str, mesh: &super::Mesh) -> Vec<([f64; 3], bool)> {
    let Some((class, code)) = class_of(name) else { return Vec::new() };
    let site: Vec<[f64; 3]> = samples(mesh, spacing(class))
        .into_iter()
        .filter(|p| exposed_by_site(s, ground, class, p))
        .map(|p| s.truth.placement.to_world(&p))
        .collect();
    let Ok(cloud) = PointCloud::from_world(&site) else { return Vec::new() };
    let o = s.merged.frame().origin();
    let contact = in_contact(&other_solids(s, name, o), &cloud);
    let labels = s.merged.label().unwrap_or(&[]);
    let own: Vec<[f64; 3]> =
        (0..s.merged.len()).filter(|&i| labels.get(i) == Some(&code)).map(|i| s.merged.local(i)).collect();
    let index = Index::new(&own, [0.0; 3]);
    let r2 = (OBSERVED * OBSERVED) as f32;
    site.into_iter()
        .zip(contact)
        .filter(|(_, c)| !c)
        .map(|(w, _)| {
            let local = [w[0] - o[0], w[1] - o[1], w[2] - o[2]];
            (w, index.as_ref().is_some_and(|t| t.nearest(local).1 <= r2))
        })
        .collect()
}

/// The model's error against the exposed truth surfaces, per element and per class, each split into
/// observed and unobserved.
pub fn surface_errors(model: &Model, s: &Synthetic) -> Accuracy {
    let reference = Reference::from_model(model);
    let index = reference.index();
    let ground = s.meshes.iter().find(|(n, _)| n == "terrain").map(|(_, m)| Ground::new(m));
    let mut per: Vec<(String, Tally)> = Vec::new();
    for (name, mesh) in &s.meshes {
        let Some((class, _)) = class_of(name) else { continue };
        let exposed = exposed_samples(s, ground.as_ref(), name, mesh);
        let world: Vec<[f64; 3]> = exposed.iter().map(|e| e.0).collect();
        let Ok(cloud) = PointCloud::from_world(&world) else { continue };
        let d = deviations(&reference, &index, &cloud, CUTOFF);
        let mut tally = Tally { class, errors: Vec::new(), missing: [0, 0] };
        for (i, &(w, observed)) in exposed.iter().enumerate() {
            if d.compared(i) {
                tally.errors.push((d.distance[i].abs(), w, observed));
            } else {
                tally.missing[usize::from(!observed)] += 1;
            }
        }
        per.push((name.clone(), tally));
    }
    let mut by_class: BTreeMap<ElementClass, Tally> = BTreeMap::new();
    for (_, t) in &per {
        let e =
            by_class.entry(t.class).or_insert_with(|| Tally { class: t.class, errors: Vec::new(), missing: [0, 0] });
        e.errors.extend_from_slice(&t.errors);
        e.missing = [e.missing[0] + t.missing[0], e.missing[1] + t.missing[1]];
    }
    Accuracy {
        classes: by_class.into_values().map(|t| t.score(format!("{:?}", t.class).to_lowercase())).collect(),
        elements: per.into_iter().map(|(name, t)| t.score(name)).collect(),
    }
}

/// The compared samples of an element or class: (error m, world point, observed), and how many were
/// missing among the observed and the unobserved ones.
struct Tally {
    class: ElementClass,
    errors: Vec<(f64, [f64; 3], bool)>,
    missing: [usize; 2],
}

impl Tally {
    fn score(&self, name: String) -> SurfaceError {
        let part = |keep: Option<bool>| {
            self.errors.iter().filter(|e| keep.is_none_or(|k| e.2 == k)).map(|e| (e.0, e.1)).collect::<Vec<_>>()
        };
        SurfaceError {
            name,
            class: self.class,
            all: Stats::of(part(None), self.missing[0] + self.missing[1]),
            observed: Stats::of(part(Some(true)), self.missing[0]),
            unobserved: Stats::of(part(Some(false)), self.missing[1]),
        }
    }
}
