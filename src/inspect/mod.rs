//! Deviation analysis of the scan against the model (`asbuilt inspect`): signed distances, statistics per
//! element and class, tolerance checks, 2D compares, out-of-tolerance clusters, reports.
//!
//! - [`distance`]: exact signed point-to-mesh distance over a BVH in f64 model-local coordinates.
//! - [`deviations`]: every scan point's signed distance to its nearest element, or "not compared" beyond
//!   the cut-off (railings, clutter) — counted, never dropped.
//! - [`analyse`]: the figures of the reference report (Geomagic "3D Compare") per element, per class and
//!   for the whole bridge, structural points and clutter apart where the scan has labels; histograms,
//!   2D compares ([`section`]) and clusters ([`clusters`]).
//! - [`findings`]: the regions an inspector acts on (area, depth, consistency, no clutter or edge
//!   returns), ranked by severity; the rest of the out-of-tolerance points as one line per element.
//! - [`output`]: report.json, report.html, statistics.csv, and the scan coloured by deviation (PLY with `scalar_deviation`,
//!   LAS with the extra bytes field `deviation`).
//!
//! Sign: positive where the scan lies outside (in front of) the model surface, negative inside / behind.

pub mod bcf;
pub(crate) mod clusters;
pub(crate) mod csv;
pub(crate) mod distance;
pub(crate) mod findings;
pub mod html;
pub mod output;
pub(crate) mod pier_tops;
pub(crate) mod railings;
pub mod report;
pub(crate) mod section;
pub mod stats;

use crate::cloud::PointCloud;
use crate::config::{Findings, Tolerances};
use crate::element::ElementClass;
pub use crate::model::reference::{Reference, ReferenceSolid};
use distance::{Index, MeshRef};
use rayon::prelude::*;
pub use report::{InspectReport, schema};
pub use section::Slab;

/// The BVH over a [`Reference`] belongs to inspection, the type to the model (see [`crate::model::reference`]).
impl Reference {
    /// The search structure over every element.
    pub fn index(&self) -> Index {
        let meshes: Vec<MeshRef> = self
            .elements
            .iter()
            .map(|e| MeshRef { vertices: &e.mesh.vertices, triangles: &e.mesh.triangles })
            .collect();
        Index::build(&meshes)
    }
}

/// Analysis options.
#[derive(Debug, Clone, PartialEq)]
pub struct InspectOptions {
    /// Points farther than this from every element are not compared, m.
    pub cutoff: f64,
    /// Tolerance per class (`[tolerances]`).
    pub tolerances: Tolerances,
    /// Split structural points from clutter by the scan's labels (when it has asbuilt / ASPRS labels).
    pub use_labels: bool,
    /// Bins of each class histogram (over a range that follows the data: [`stats::histogram`]).
    pub histogram_bins: usize,
    /// Cell edge of the out-of-tolerance clustering grid, m.
    pub cluster_cell: f64,
    /// Fewest points a listed cluster has; smaller ones count as scattered.
    pub cluster_min_points: usize,
    /// Most clusters listed (largest gaps first); the rest are counted.
    pub max_clusters: usize,
    /// 2D compares.
    pub slabs: Vec<Slab>,
    /// What makes a region a finding.
    pub findings: Findings,
}

impl Default for InspectOptions {
    fn default() -> Self {
        InspectOptions {
            cutoff: 0.5,
            tolerances: Tolerances::default(),
            use_labels: true,
            histogram_bins: 40,
            cluster_cell: 0.25,
            cluster_min_points: 10,
            max_clusters: 200,
            slabs: Vec::new(),
            findings: Findings::default(),
        }
    }
}

/// Tolerance of a class, m.
pub fn tolerance(t: &Tolerances, class: ElementClass) -> f64 {
    1e-3 * match class {
        ElementClass::Girder => t.girder_mm,
        ElementClass::Pier => t.pier_mm,
        ElementClass::Foundation => t.foundation_mm,
        ElementClass::Terrain => t.terrain_mm,
        ElementClass::Other => t.other_mm,
    }
}

/// "No element": the point is farther than the cut-off from every element.
pub const NONE: u32 = u32::MAX;

/// Per-point results.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deviations {
    /// Signed distance to the nearest element, m; NaN when not compared.
    pub distance: Vec<f64>,
    /// The nearest element (position in [`Reference::elements`]), or [`NONE`].
    pub element: Vec<u32>,
}

impl Deviations {
    /// Whether point `i` was within the cut-off of some element.
    pub fn compared(&self, i: usize) -> bool {
        self.element[i] != NONE
    }
}

/// Points per parallel work unit: each unit walks its points in space-filling-curve order and seeds
/// every search with the previous point's triangle, so most searches start with a tight bound.
const CHUNK: usize = 2048;

/// Points that share one candidate collection ([`Index::nearest_run`]).
const RUN: usize = 16;

/// Signed distance of every point of `cloud` to the nearest element within `cutoff`.
pub fn deviations(reference: &Reference, index: &Index, cloud: &PointCloud, cutoff: f64) -> Deviations {
    let n = cloud.len();
    let local: Vec<[f64; 3]> = (0..n).into_par_iter().map(|i| reference.local_of(cloud, i)).collect();
    let order = morton_order(&local);
    let bar = crate::progress::bar(n as u64, "comparing with the model", false);
    let sorted: Vec<(f64, u32)> = order
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let (mut hint, mut scratch) = (None, Vec::new());
            let mut out: Vec<(f64, u32)> = Vec::with_capacity(chunk.len());
            for run in chunk.chunks(RUN) {
                let pts: Vec<[f64; 3]> = run.iter().map(|&i| local[i as usize]).collect();
                let found = index.nearest_run(&pts, cutoff, &mut hint, &mut scratch);
                out.extend(
                    found.into_iter().map(|r| r.map_or((f64::NAN, NONE), |(near, _)| (near.distance, near.element))),
                );
            }
            bar.inc(chunk.len() as u64);
            out
        })
        .collect();
    bar.finish_and_clear();
    let mut d = Deviations { distance: vec![f64::NAN; n], element: vec![NONE; n] };
    for (&i, (dist, e)) in order.iter().zip(sorted) {
        d.distance[i as usize] = dist;
        d.element[i as usize] = e;
    }
    d
}

/// Point indices in Morton (Z-curve) order of their positions: neighbours in the order are neighbours in
/// space whatever order the scan file had, which keeps the tree walk in cache and the hints good.
fn morton_order(local: &[[f64; 3]]) -> Vec<u32> {
    let (lo, hi) = local
        .par_iter()
        .fold(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), p| ([0, 1, 2].map(|k| lo[k].min(p[k])), [0, 1, 2].map(|k| hi[k].max(p[k]))),
        )
        .reduce(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |a, b| ([0, 1, 2].map(|k| a.0[k].min(b.0[k])), [0, 1, 2].map(|k| a.1[k].max(b.1[k]))),
        );
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max).max(1e-9);
    let scale = ((1u64 << 21) - 1) as f64 / span;
    let mut keys: Vec<(u64, u32)> = local
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let c = [0, 1, 2].map(|k| ((p[k] - lo[k]) * scale) as u64);
            (spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2, i as u32)
        })
        .collect();
    keys.par_sort_unstable();
    keys.into_iter().map(|k| k.1).collect()
}

/// The 21 low bits of `v` spread to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

/// Structural / clutter split of the points by label: structural are asbuilt's element codes (terrain 2,
/// girder 17 = ASPRS bridge deck, foundation 70, piers 71…), clutter every other code. Used only when
/// labels are on and the scan was segmented for a bridge — some point carries the girder, foundation or
/// a pier code — so an ordinary ASPRS-classified scan (ground 2, everything else unclassified 1) does
/// not have its whole bridge counted as clutter. `None` otherwise.
pub fn structural_mask(cloud: &PointCloud, use_labels: bool) -> Option<Vec<bool>> {
    let labels = cloud.label().filter(|_| use_labels)?;
    let is_structural = |c: u8| crate::base::label::element_name(c).is_some();
    let segmented = labels.par_iter().any(|&c| is_structural(c) && c != crate::base::label::TERRAIN);
    segmented.then(|| labels.par_iter().map(|&c| is_structural(c)).collect())
}

/// Everything `asbuilt inspect` computes.
pub struct Inspection {
    /// Signed distance and nearest element of every scan point.
    pub deviations: Deviations,
    /// Per point: structural (true) or clutter, when labels are used.
    pub structural: Option<Vec<bool>>,
    /// The figures of report.json.
    pub report: InspectReport,
}

/// Compares `cloud` with `reference` and computes the report. `model` and `scans` name the inputs.
pub fn inspect(
    reference: &Reference,
    cloud: &PointCloud,
    opts: &InspectOptions,
    model: &str,
    scans: &[String],
) -> Inspection {
    let index = reference.index();
    let deviations = deviations(reference, &index, cloud, opts.cutoff);
    let structural = structural_mask(cloud, opts.use_labels);
    let report = analyse(reference, cloud, &deviations, structural.as_deref(), opts, model, scans);
    Inspection { deviations, structural, report }
}

/// The points of each element (compared points only), in point order.
fn points_by_element(d: &Deviations, elements: usize) -> Vec<Vec<u32>> {
    let mut by = vec![Vec::new(); elements];
    for (i, &e) in d.element.iter().enumerate() {
        if let Some(v) = by.get_mut(e as usize) {
            v.push(i as u32);
        }
    }
    by
}

/// The statistics of the points `idx` (each judged at its element's tolerance), split by labels.
fn group(idx: &[u32], d: &Deviations, tol: &[f64], structural: Option<&[bool]>) -> report::Group {
    let pairs = |keep: &dyn Fn(usize) -> bool| -> Vec<(f64, f64)> {
        idx.iter()
            .map(|&i| i as usize)
            .filter(|&i| keep(i))
            .map(|i| (d.distance[i], tol[d.element[i] as usize]))
            .collect()
    };
    let all = stats::compute(&pairs(&|_| true));
    let (s, c) = match structural {
        Some(m) => (stats::compute(&pairs(&|i| m[i])), stats::compute(&pairs(&|i| !m[i]))),
        None => (None, None),
    };
    report::Group { all, structural: s, clutter: c }
}

/// The classes in report order.
pub const CLASSES: [ElementClass; 5] =
    [ElementClass::Girder, ElementClass::Pier, ElementClass::Foundation, ElementClass::Terrain, ElementClass::Other];

/// The name of a class in the reports (as report.json spells it).
pub fn class_name(c: ElementClass) -> &'static str {
    match c {
        ElementClass::Girder => "girder",
        ElementClass::Pier => "pier",
        ElementClass::Foundation => "foundation",
        ElementClass::Terrain => "terrain",
        ElementClass::Other => "other",
    }
}

/// The "primary" points of figures that show one population (histograms, clusters, 2D compares, views):
/// structural points when labels are used, else every compared point.
pub fn primary(d: &Deviations, structural: Option<&[bool]>, i: usize) -> bool {
    d.compared(i) && structural.is_none_or(|m| m[i])
}

/// The report of a comparison already made.
pub fn analyse(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    opts: &InspectOptions,
    model: &str,
    scans: &[String],
) -> InspectReport {
    let tol: Vec<f64> = reference.elements.iter().map(|e| tolerance(&opts.tolerances, e.class)).collect();
    let by = points_by_element(d, reference.elements.len());
    let mut found = findings::find(reference, cloud, d, structural, &tol, &opts.findings);
    let railing = railings::find(reference, cloud, opts.findings.railing_min_gap_m);
    let mut pier_tops = pier_tops::measure(reference, cloud, d, 1e-3 * opts.findings.pier.min_depth_mm);
    pier_tops::fold_findings(&mut pier_tops, &mut found.findings);
    let out_of_tolerance = |keep: &dyn Fn(&report::Finding) -> bool| {
        found.findings.iter().filter(|f| f.out_of_tolerance && keep(f)).count()
    };
    let elements: Vec<report::ElementReport> = reference
        .elements
        .iter()
        .zip(&by)
        .zip(&tol)
        .map(|((e, idx), &t)| {
            let stats = group(idx, d, &tol, structural);
            report::ElementReport {
                id: e.id.clone(),
                name: e.name.clone(),
                class: e.class,
                tolerance_mm: t * 1e3,
                verdict: report::Verdict::of(&stats, out_of_tolerance(&|f| f.element == e.id)),
                stats,
            }
        })
        .collect();
    let classes = CLASSES
        .iter()
        .filter(|&&c| reference.elements.iter().any(|e| e.class == c))
        .map(|&c| {
            let idx: Vec<u32> = reference
                .elements
                .iter()
                .zip(&by)
                .filter(|(e, _)| e.class == c)
                .flat_map(|(_, v)| v.iter().copied())
                .collect();
            let t = tolerance(&opts.tolerances, c);
            let mut primary_d: Vec<f64> =
                idx.iter().map(|&i| i as usize).filter(|&i| primary(d, structural, i)).map(|i| d.distance[i]).collect();
            let stats = group(&idx, d, &tol, structural);
            report::ClassReport {
                class: c,
                tolerance_mm: t * 1e3,
                elements: reference.elements.iter().filter(|e| e.class == c).count(),
                histogram: stats::histogram(&mut primary_d, t, opts.histogram_bins),
                verdict: report::Verdict::of(&stats, out_of_tolerance(&|f| f.class == c)),
                stats,
            }
        })
        .collect();
    let compared: Vec<u32> = (0..cloud.len() as u32).filter(|&i| d.compared(i as usize)).collect();
    let not =
        |want: bool| structural.map(|m| (0..cloud.len()).filter(|&i| !d.compared(i) && m[i] == want).count() as u64);
    let counts = report::Counts {
        total: cloud.len() as u64,
        compared: compared.len() as u64,
        not_compared: (cloud.len() - compared.len()) as u64,
        not_compared_structural: not(true),
        not_compared_clutter: not(false),
    };
    let (clusters, scattered) = clusters::find(reference, cloud, d, structural, &tol, opts);
    let sections = opts.slabs.iter().map(|s| section::compare(s, reference, cloud, d, structural, &tol)).collect();
    InspectReport {
        schema_version: report::SCHEMA_VERSION,
        tool_version: crate::VERSION.into(),
        bridge: reference.bridge.clone(),
        model: model.into(),
        scans: scans.to_vec(),
        parameters: report::Parameters {
            cutoff_m: opts.cutoff,
            tolerances: opts.tolerances.clone(),
            labels_used: structural.is_some(),
            histogram_bins: opts.histogram_bins,
            cluster_cell_m: opts.cluster_cell,
            cluster_min_points: opts.cluster_min_points,
            findings: opts.findings.clone(),
            pass_in_tol_pct: report::PASS_IN_TOL_PCT,
            sign: "positive: scan outside / in front of the model surface; negative: inside / behind".into(),
        },
        counts,
        bridge_stats: group(&compared, d, &tol, structural),
        classes,
        elements,
        sections,
        clusters,
        scattered_out_of_tolerance: scattered,
        findings: found.findings,
        residue: found.residue,
        railing_gaps: railing.gaps,
        railing_unseen: railing.unseen,
        pier_tops,
        notes: vec![
            "`asbuilt run` writes each element's results into bridge.ifc as the property set 'Asbuilt_Deviation'.".into(),
            "The signed deviation per point, m (NaN = not compared): `scalar_deviation` in deviation.ply, the LAS 1.4 extra bytes field `deviation` (f32) in deviation.las.".into(),
        ],
    }
}
