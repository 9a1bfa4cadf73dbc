//! Segmentation of a merged bridge scan into element clouds: terrain, girder, piers, foundation and
//! clutter (railings, lamp posts, vegetation, vehicles, noise) — `asbuilt segment`.
//!
//! Nothing is assumed about the bridge's position, bearing or size beyond "a box-girder bridge over
//! terrain"; all geometry is done in local f64 metres relative to the cloud's frame origin, and the
//! input's classification (if any) is never read. The steps, each on one shared plan grid ([`grid`]) so
//! that 5·10⁶ points take about a second:
//! 1. **Ground** ([`ground`]): progressive morphological filter on the grid of lowest points; points up to
//!    `ground_tolerance` above the filled surface are terrain, points far below it low noise.
//! 2. **Isolated points** ([`noise`]): outliers and mixed pixels hanging in the air, by a voxel count.
//! 3. **Girder footprint**: the largest plan-connected region of cells holding high points (above half
//!    the median height above ground of everything not ground — the girder holds most of those points),
//!    closed and hole-filled; its axis is the robust principal direction of the footprint.
//! 4. **Piers** ([`pier`]): clusters half-way between ground and soffit, followed slice by slice.
//! 5. **Soffit**: per footprint cell the lowest high point, cells at piers left out, dips (mixed pixels)
//!    rejected against the neighbourhood median, holes filled from around; everything in the footprint
//!    from just under the soffit up is the girder, pier points below it are the piers.
//! 6. **Deck furniture**: a morphological opening of the girder's top raster removes railings and lamp
//!    posts (narrow, raised) and keeps the deck surface; points above it are furniture.
//! 7. **Footing** ([`footing`]): a cylinder around the foot of a pier that ends above the ground.
//! 8. **Feet**: element points within a few centimetres above the ground (taken as terrain in step 1)
//!    are given back to the pier or footing they belong to, the threshold from the local ground noise.
//!
//! Piers are numbered along the girder axis (direction with a positive east component), piers at one
//! station from left to right.
//!
//! # Label codes (LAS classification of `labelled.las`)
//! | code | meaning |
//! |---|---|
//! | 2 | ground (terrain) |
//! | 3, 4, 5 | other objects above ground (vegetation, vehicles) below 0.5 m, 0.5–2 m, above 2 m |
//! | 7 | low noise (below the ground surface) |
//! | 17 | bridge deck: the girder |
//! | 18 | high noise: isolated points, stray returns under the girder |
//! | 64 | deck furniture up to 1.5 m over the deck: railings |
//! | 65 | tall deck furniture: lamp posts, signs |
//! | 70 | foundation (footings; several are written to `foundation_k`, each taking the points nearest it) |
//! | 70 + k | pier k (k = 1…150) |
//!
//! These are the codes of `asbuilt synth`'s truth labels ([`crate::base::label`]), so a synthetic scan's
//! classification can be compared class by class ([`truth`]).

pub(crate) mod footing;
pub(crate) mod girder;
pub(crate) mod grid;
pub(crate) mod ground;
pub(crate) mod noise;
pub mod pier;
pub mod truth;

use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use grid::Grid;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::config::Segment as SegmentOptions;

/// Label codes written by segmentation (see the module docs): `asbuilt synth`'s truth codes where one
/// fits, the ASPRS vegetation classes for other objects above ground.
pub mod code {
    pub use crate::base::label::{FOUNDATION, GIRDER, LAMP, MAX_PIERS, RAILING, TERRAIN, pier};
    /// An object above ground lower than 0.5 m (ASPRS low vegetation).
    pub const LOW_OBJECT: u8 = 3;
    /// An object above ground 0.5–2 m high (ASPRS medium vegetation).
    pub const MEDIUM_OBJECT: u8 = 4;
    /// An object above ground higher than 2 m (ASPRS high vegetation).
    pub const HIGH_OBJECT: u8 = 5;
    /// ASPRS low noise (synth's mixed pixels carry it too).
    pub const LOW_NOISE: u8 = crate::base::label::MIXED;
    /// ASPRS high noise (synth's outliers carry it too).
    pub const HIGH_NOISE: u8 = crate::base::label::OUTLIER;
    /// Pier number of a code, if it is one.
    pub fn pier_of(c: u8) -> Option<usize> {
        crate::base::label::pier_number(c)
    }
    /// Human name of a code.
    pub fn name(c: u8) -> String {
        match c {
            0 => "unclassified".into(),
            TERRAIN => "terrain".into(),
            LOW_OBJECT => "low object".into(),
            MEDIUM_OBJECT => "medium object".into(),
            HIGH_OBJECT => "high object".into(),
            LOW_NOISE => "low noise".into(),
            GIRDER => "girder".into(),
            HIGH_NOISE => "high noise".into(),
            RAILING => "railing".into(),
            LAMP => "lamp post".into(),
            c => crate::base::label::element_name(c).unwrap_or_else(|| format!("code {c}")),
        }
    }
}

/// A pier as found.
#[derive(Debug, Clone, Serialize)]
pub struct PierReport {
    /// Pier number, 1-based, in the order of the module docs (its cloud is `pier_{index}`).
    pub index: usize,
    /// Points labelled as this pier.
    pub points: usize,
    /// World plan position of the seed outline's centre.
    pub centre: [f64; 2],
    /// Station along the girder axis from the axis origin ([`AxisReport::origin`]), m; without an axis
    /// the local x of the frame.
    pub station: f64,
    /// Offset to the left of the girder axis, m; without an axis the local y of the frame.
    pub offset: f64,
    /// World height of the pier's foot, m.
    pub foot_z: f64,
    /// Number ([`FootingReport::index`]) of the footing it stands on; `None` on the ground.
    pub footing: Option<usize>,
}

/// A footing as found.
#[derive(Debug, Clone, Serialize)]
pub struct FootingReport {
    /// Footing number, 1-based, in the order of the piers it was found under.
    pub index: usize,
    /// Points labelled as this footing.
    pub points: usize,
    /// World plan position of the outline's centre.
    pub centre: [f64; 2],
    /// `circle` or `rectangle`.
    pub shape: &'static str,
    /// Circle radius, or a rectangle's largest distance from its centre (half its diagonal), m.
    pub radius: f64,
    /// A rectangle's corners (world plan positions, counter-clockwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corners: Option<[[f64; 2]; 4]>,
    /// World height of the footing's top (where its pier stands), m.
    pub top_z: f64,
}

/// The girder axis in world plan coordinates.
#[derive(Debug, Clone, Serialize)]
pub struct AxisReport {
    /// A point on the axis (the centroid of the girder footprint's cells), world E/N, m.
    pub origin: [f64; 2],
    /// Unit direction in plan, with a positive east component (north for an axis due north).
    pub direction: [f64; 2],
}

/// What `segment.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentReport {
    /// Points of the segmented cloud.
    pub points: usize,
    /// Points per class name.
    pub classes: BTreeMap<String, usize>,
    /// The girder axis; `None` when no girder footprint was found.
    pub axis: Option<AxisReport>,
    /// The piers, in number order.
    pub piers: Vec<PierReport>,
    /// The footings, in number order.
    pub footings: Vec<FootingReport>,
    /// What could not be found or looks wrong ("no piers found", a pier ending above ground without a
    /// footing), each a sentence.
    pub warnings: Vec<String>,
    /// The options segmentation ran with.
    pub options: SegmentOptions,
    /// Precision and recall against truth labels, when the caller compared (`--truth-labels`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth: Option<Vec<truth::ClassScore>>,
}

/// The result: a label per point (codes of [`code`]) and the report.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// One label per point of the input cloud, in point order.
    pub labels: Vec<u8>,
    /// What was found.
    pub report: SegmentReport,
}

impl Segmentation {
    /// The element clouds `asbuilt fit` reads, in order: girder, pier_1…pier_K, foundation (or
    /// foundation_k for several), terrain; empty ones are left out. Points carry the segmentation's label.
    pub fn element_clouds(&self, cloud: &PointCloud) -> Vec<(String, PointCloud)> {
        type Selects = Box<dyn Fn(u8) -> bool>;
        let mut names: Vec<(String, Selects)> = vec![("girder".into(), Box::new(|c| c == code::GIRDER))];
        for k in 1..=self.report.piers.len() {
            names.push((format!("pier_{k}"), Box::new(move |c| c == code::pier(k))));
        }
        let foundation = names.len();
        names.push(("foundation".into(), Box::new(|c| c == code::FOUNDATION)));
        names.push(("terrain".into(), Box::new(|c| c == code::TERRAIN)));
        let mut labelled = cloud.clone();
        labelled.set_label(self.labels.clone());
        let mut clouds: Vec<(String, PointCloud)> = names
            .into_iter()
            .enumerate()
            .flat_map(|(k, (name, is))| {
                let idx: Vec<usize> = (0..self.labels.len()).filter(|&i| is(self.labels[i])).collect();
                if k == foundation && self.report.footings.len() > 1 {
                    return self.footing_clouds(&labelled, &idx);
                }
                if idx.is_empty() { Vec::new() } else { vec![(name, labelled.select(&idx))] }
            })
            .collect();
        clouds.retain(|(_, c)| !c.is_empty());
        clouds
    }

    /// Several footings share one label code: each takes the foundation points nearest its centre, as
    /// `foundation_k` (supports stand metres apart, footings do not touch).
    fn footing_clouds(&self, cloud: &PointCloud, idx: &[usize]) -> Vec<(String, PointCloud)> {
        let o = cloud.frame().origin();
        let mut per: Vec<Vec<usize>> = vec![Vec::new(); self.report.footings.len()];
        for &i in idx {
            let p = cloud.local(i);
            let w = [o[0] + p[0], o[1] + p[1]];
            let near = |f: &FootingReport| (f.centre[0] - w[0]).hypot(f.centre[1] - w[1]) - f.radius;
            let k = (0..per.len())
                .min_by(|&a, &b| near(&self.report.footings[a]).total_cmp(&near(&self.report.footings[b])));
            if let Some(k) = k {
                per[k].push(i);
            }
        }
        per.into_iter()
            .enumerate()
            .map(|(k, idx)| (format!("foundation_{}", self.report.footings[k].index), cloud.select(&idx)))
            .collect()
    }
}

/// Checks the options, naming the bad one.
fn validate(o: &SegmentOptions) -> Result<()> {
    let positive = [
        ("cell", o.cell),
        ("ground_max_window", o.ground_max_window),
        ("ground_tolerance", o.ground_tolerance),
        ("noise_voxel", o.noise_voxel),
        ("slice", o.slice),
        ("pier_margin", o.pier_margin),
        ("surface_tolerance", o.surface_tolerance),
        ("deck_clutter_height", o.deck_clutter_height),
    ];
    if let Some((k, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::Usage(format!("segment.{k} = {v} must be a positive number")));
    }
    if !(o.ground_max_slope.is_finite() && o.ground_max_slope >= 0.0) {
        return Err(Error::Usage(format!("segment.ground_max_slope = {} must be ≥ 0", o.ground_max_slope)));
    }
    if o.cell > 5.0 || o.slice > 5.0 {
        return Err(Error::Usage("segment.cell and segment.slice must be at most 5 m".into()));
    }
    Ok(())
}

/// Height above the terrain below which a pier foot counts as standing on the ground, m.
const ON_GROUND: f64 = 0.5;
/// Seed band of piers as fractions of the typical girder clearance.
const SEED_BAND: [f64; 2] = [0.4, 0.7];
/// Plan cell of the pier seed clusters, m: two piers this far apart stay two.
const SEED_CELL: f64 = 0.2;
/// A footing's points reach this far above the lowest foot standing on it, m: above, the free points in its
/// outline are the feet's own (missed by the pier tracking) or clutter, and would lift the footing's top.
const FOOT_CLEARANCE: f64 = 0.02;
/// Thinnest deck slab over the underside seen below it (a cantilever's edge, a box's top slab), m.
const MIN_SLAB: f64 = 0.2;
/// Tall deck furniture: reaches this far above the deck, m.
const LAMP_HEIGHT: f64 = 1.5;

/// Segments a merged scan. Never reads the cloud's labels.
pub fn segment(cloud: &PointCloud, opts: &SegmentOptions) -> Result<Segmentation> {
    validate(opts)?;
    let n = cloud.len();
    let xyz: Vec<[f64; 3]> = (0..n).into_par_iter().map(|i| cloud.local(i)).collect();
    let mut warnings = Vec::new();
    let mut labels = vec![0u8; n];
    if n == 0 {
        warnings.push("the cloud is empty".into());
        return Ok(finish(cloud, labels, None, Vec::new(), Vec::new(), warnings, opts));
    }
    let g = Grid::new(&xyz, opts.cell);
    let ground = ground::filter(&g, &xyz, opts.ground_max_slope, opts.ground_max_window, opts.ground_tolerance);
    let h: Vec<f64> = xyz.par_iter().map(|p| p[2] - g.bilinear(&ground.surface, p[0], p[1])).collect();
    let tol = opts.ground_tolerance;
    let below = -(2.0 * tol).max(0.3);
    for i in 0..n {
        labels[i] = if h[i] < below {
            code::LOW_NOISE
        } else if h[i] <= tol {
            code::TERRAIN
        } else {
            0
        };
    }
    let above: Vec<u32> = (0..n as u32).filter(|&i| labels[i as usize] == 0).collect();
    let voxel = noise::voxel_for(&xyz, &above, opts.noise_voxel, opts.noise_min_neighbours);
    if voxel > opts.noise_voxel {
        warnings.push(format!(
            "sparse scan: isolated points tested on {voxel:.3} m voxels (segment.noise_voxel = {})",
            opts.noise_voxel
        ));
    }
    let iso = noise::isolated(&xyz, &above, voxel, opts.noise_min_neighbours);
    let (iso, sparse) = noise::on_sparse_surface(&xyz, &above, &iso, voxel, opts.noise_min_neighbours);
    if sparse > 0 {
        warnings.push(format!(
            "{sparse} points kept as sparse surface though their voxels hold fewer than {} points (far or grazing views)",
            opts.noise_min_neighbours
        ));
    }
    for (&i, &b) in above.iter().zip(&iso) {
        if b {
            labels[i as usize] = code::HIGH_NOISE;
        }
    }
    let cand: Vec<bool> = labels.iter().map(|&l| l == 0).collect();
    let mut hs: Vec<f64> = (0..n).filter(|&i| cand[i]).map(|i| h[i]).collect();
    if hs.len() < 100 {
        warnings.push("almost nothing stands above the ground: no bridge found".into());
        label_objects(&mut labels, &h, &cand, f64::INFINITY);
        return Ok(finish(cloud, labels, None, Vec::new(), Vec::new(), warnings, opts));
    }
    let high = 0.5 * crate::base::robust::median(&mut hs);
    let footprint = girder::footprint(&g, &h, &cand, high);
    let Some(seen) = footprint else {
        warnings.push("no girder footprint found".into());
        label_objects(&mut labels, &h, &cand, f64::INFINITY);
        return Ok(finish(cloud, labels, None, Vec::new(), Vec::new(), warnings, opts));
    };
    let axis = girder::axis(&g, &seen);
    // Typical clearance under the girder: a low quantile of the lowest high point per footprint cell.
    let mut lowest: Vec<f64> = (0..g.cell_count())
        .filter(|&c| seen[c])
        .map(|c| {
            g.points(c)
                .iter()
                .filter(|&&i| cand[i as usize] && h[i as usize] >= high)
                .map(|&i| h[i as usize])
                .fold(f64::NAN, f64::min)
        })
        .filter(|v| !v.is_nan())
        .collect();
    let clearance = crate::base::robust::quantile(&mut lowest, 0.25);
    let girder_low = high.min(0.5 * clearance);
    // The clearance is measured where the girder was seen; from here on the girder spans its stations.
    let in_f = axis.as_ref().map_or_else(|| seen.clone(), |a| girder::span_across(&g, &seen, a));

    // Piers.
    let under_girder: Vec<bool> = (0..n).map(|i| in_f[g.cell_of[i] as usize]).collect();
    let seeds =
        pier::seeds(&g, &xyz, &h, &cand, &under_girder, SEED_BAND.map(|f| f * clearance), opts.slice, SEED_CELL);
    let mut taken = vec![false; n];
    let mut tracked = Vec::new();
    for s in &seeds {
        let hull = pier::Hull::of(s.iter().map(|&i| [xyz[i as usize][0], xyz[i as usize][1]]));
        let (lo, hi) = hull.bbox();
        let e = (0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1])).max(2.0);
        let pool: Vec<u32> = g
            .cells_in([lo[0] - e, lo[1] - e], [hi[0] + e, hi[1] + e])
            .flat_map(|c| g.points(c).iter().copied())
            .filter(|&i| cand[i as usize])
            .collect();
        let t = pier::track(&xyz, s, &pool, &taken, opts.slice, opts.pier_margin);
        if t.points.len() < opts.min_pier_points {
            warnings.push(format!(
                "a vertical cluster of {} points near ({:.1}, {:.1}) is too small for a pier",
                t.points.len(),
                hull.centroid()[0],
                hull.centroid()[1]
            ));
            continue;
        }
        for &i in &t.points {
            taken[i as usize] = true;
        }
        tracked.push(t);
    }
    if tracked.len() > code::MAX_PIERS {
        warnings.push(format!("{} piers found, only the first {} get codes", tracked.len(), code::MAX_PIERS));
        tracked.truncate(code::MAX_PIERS);
    }
    number_piers(&mut tracked, axis.as_ref());

    // Soffit and girder.
    let soffit = girder::soffit_raster(&g, &xyz, &h, &cand, &in_f, &taken, girder_low, axis.as_ref());
    let tol_s = opts.surface_tolerance;
    let girder_cand: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| {
            cand[i] && in_f[g.cell_of[i] as usize] && xyz[i][2] >= g.bilinear(&soffit, xyz[i][0], xyz[i][1]) - tol_s
        })
        .collect();
    // The deck top per cell; a cell whose highest girder point lies less than a slab above the soffit saw
    // only the underside (the deck top out of every station's sight there), and holds no deck top: left
    // in, its low value would spread through the opening and lower the deck of its neighbours, whose deck
    // points would then count as furniture (foreign p3: a 34 m deck seen from the ground, 60 k deck
    // points taken for lamp posts). Only cells where the girder was seen hold a deck top, for the same
    // reason: a cell the footprint only spans (between the cantilevers' edges over an end pier) saw the
    // web or the end face at most, whose top edge is no deck.
    let top: Vec<f64> = g
        .per_cell(|pts| {
            pts.iter().filter(|&&i| girder_cand[i as usize]).map(|&i| xyz[i as usize][2]).fold(f64::NAN, f64::max)
        })
        .into_iter()
        .zip(&soffit)
        .zip(&seen)
        .map(|((t, s), &seen)| if seen && t - s > MIN_SLAB { t } else { f64::NAN })
        .collect();
    let deck = grid::opening(&top, g.nx, g.ny, 2);
    let lamp_cells = girder::tall_furniture(&g, &xyz, &girder_cand, &deck, opts.deck_clutter_height, LAMP_HEIGHT);
    for i in 0..n {
        if !girder_cand[i] {
            continue;
        }
        let c = g.cell_of[i] as usize;
        labels[i] = if xyz[i][2] > deck[c] + opts.deck_clutter_height {
            if lamp_cells[c] { code::LAMP } else { code::RAILING }
        } else {
            code::GIRDER
        };
    }
    for (k, t) in tracked.iter().enumerate() {
        for &i in &t.points {
            let i = i as usize;
            if !girder_cand[i] {
                labels[i] = code::pier(k + 1);
            }
        }
    }

    // Footings and feet.
    let mut cylinders: Vec<footing::Cylinder> = Vec::new();
    let mut on_footing = vec![None; tracked.len()];
    for (k, t) in tracked.iter().enumerate() {
        let c = t.bottom_hull.centroid();
        let ground_z = g.bilinear(&ground.surface, c[0], c[1]);
        if let Some(j) = cylinders.iter().position(|f| f.holds(c)) {
            cylinders[j].top = cylinders[j].top.min(t.bottom_z);
            on_footing[k] = Some(j);
            continue;
        }
        if t.bottom_z - ground_z <= ON_GROUND {
            // The ground filter keeps the top of a pad wider than its windows allow for its height, and
            // ground stations do not see that top: the pier then seems to stand on the ground. A mantle
            // round its foot that stands clear of the ground outside it tells the footing apart.
            if let Some(f) = footing_on_seeming_ground(&g, &xyz, &labels, t, k, opts.slice) {
                on_footing[k] = Some(cylinders.len());
                cylinders.push(f);
                continue;
            }
        }
        if t.bottom_z - ground_z <= ON_GROUND {
            give_back_feet(&g, &xyz, &h, &mut labels, &t.bottom_hull, t.bottom_z + opts.slice, code::pier(k + 1), tol);
            continue;
        }
        let free = |i: usize| labels[i] == 0;
        match footing_under(&g, &xyz, t, k, free, opts.slice) {
            Some(mut f) => {
                f.top = t.bottom_z;
                on_footing[k] = Some(cylinders.len());
                cylinders.push(f);
            }
            None => warnings.push(format!(
                "pier {} ends {:.2} m above the ground and no footing was found under it",
                k + 1,
                t.bottom_z - ground_z
            )),
        }
    }
    drop_feet_off_footings(&g, &xyz, &mut labels, &mut tracked, &on_footing, &mut cylinders, opts.slice);
    let mut footing_points = vec![0usize; cylinders.len()];
    for (j, f) in cylinders.iter().enumerate() {
        let r = f.reach() + f.band;
        let t_low = local_ground_threshold(&g, &xyz, &h, &labels, f, tol);
        let z_low = ground_outside(&g, &xyz, f).map_or(f64::INFINITY, |(z, s)| z + (4.0 * s + 0.005).clamp(0.01, tol));
        for c in g.cells_in([f.centre[0] - r, f.centre[1] - r], [f.centre[0] + r, f.centre[1] + r]).collect::<Vec<_>>()
        {
            for &i in g.points(c) {
                let i = i as usize;
                let p = [xyz[i][0], xyz[i][1]];
                if xyz[i][2] > f.top + FOOT_CLEARANCE || !f.holds(p) {
                    continue;
                }
                let free = labels[i] == 0;
                let foot = labels[i] == code::TERRAIN && h[i] > t_low && f.on_mantle(p);
                // Clear of the ground outside: the mantle and top of a pad the ground surface runs over.
                let clear = matches!(labels[i], code::TERRAIN | code::LOW_NOISE) && xyz[i][2] > z_low;
                if free || foot || clear {
                    labels[i] = code::FOUNDATION;
                    footing_points[j] += 1;
                }
            }
        }
    }
    label_objects(&mut labels, &h, &cand, girder_low);
    let piers = pier_reports(cloud, &tracked, axis.as_ref(), &on_footing, &labels);
    let footings = cylinders
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let o = cloud.frame().origin();
            FootingReport {
                index: j + 1,
                points: footing_points[j],
                centre: [o[0] + f.centre[0], o[1] + f.centre[1]],
                shape: match f.outline {
                    footing::Outline::Circle { .. } => "circle",
                    footing::Outline::Rectangle { .. } => "rectangle",
                },
                radius: f.reach(),
                corners: f.corners().map(|c| c.map(|q| [o[0] + q[0], o[1] + q[1]])),
                top_z: o[2] + f.top,
            }
        })
        .collect();
    if tracked.is_empty() {
        warnings.push("no piers found".into());
    }
    let axis_report = axis.map(|(o, d)| {
        let w = cloud.frame().origin();
        AxisReport { origin: [w[0] + o[0], w[1] + o[1]], direction: d }
    });
    Ok(finish(cloud, labels, axis_report, piers, footings, warnings, opts))
}

fn finish(
    cloud: &PointCloud,
    labels: Vec<u8>,
    axis: Option<AxisReport>,
    piers: Vec<PierReport>,
    footings: Vec<FootingReport>,
    warnings: Vec<String>,
    opts: &SegmentOptions,
) -> Segmentation {
    let mut classes = BTreeMap::new();
    for &l in &labels {
        *classes.entry(code::name(l)).or_insert(0) += 1;
    }
    Segmentation {
        report: SegmentReport {
            points: cloud.len(),
            classes,
            axis,
            piers,
            footings,
            warnings,
            options: opts.clone(),
            truth: None,
        },
        labels,
    }
}

/// Station and left offset of a local plan point along the axis.
fn station_offset(axis: Option<&([f64; 2], [f64; 2])>, p: [f64; 2]) -> (f64, f64) {
    match axis {
        Some((o, d)) => {
            let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
            (dx * d[0] + dy * d[1], -dx * d[1] + dy * d[0])
        }
        None => (p[0], p[1]),
    }
}

/// Orders piers by station along the axis; piers within a metre of one station from left to right.
fn number_piers(piers: &mut [pier::TrackedPier], axis: Option<&([f64; 2], [f64; 2])>) {
    let key = |t: &pier::TrackedPier| station_offset(axis, t.seed_hull.centroid());
    piers.sort_by(|a, b| key(a).0.total_cmp(&key(b).0));
    let mut k = 0;
    while k < piers.len() {
        let s0 = key(&piers[k]).0;
        let end = (k..piers.len()).take_while(|&j| key(&piers[j]).0 - s0 < 1.0).last().unwrap_or(k) + 1;
        piers[k..end].sort_by(|a, b| key(b).1.total_cmp(&key(a).1));
        k = end;
    }
}

/// Slices above a pier's foot whose points outline the foot: one slice of a sparse scan holds a few
/// points of a face, too few for an outline, and a wall flares by millimetres over a metre.
const FOOT_OUTLINE_SLICES: f64 = 4.0;

/// Frees the points a pier took off its footing's mantle (or beside it) below the pier's lowest point
/// inside the footing's outline, takes the unclaimed points under that foot's outline (down to the
/// footing; free, or taken for terrain where the ground surface ran over the footing's top) into the
/// pier, and sets each footing's top at the lowest foot standing on it again.
///
/// Why: a wall flaring up from its footing is followed down in its outline at the seed band, wider than
/// its foot, and that outline overhangs the footing's edge. On foreign p4 (a quarter of the reference
/// density) both twin walls took returns off the drum's mantle there, down to 0.7 m below its top; the
/// footing's top, set at the lowest foot, then lay 0.21 m low, and the footing's own top returns, above
/// it, stayed terrain: the footing lost its top and the TIN climbed onto it. Below its footing's top a
/// pier has no points outside the footing's outline, so its lowest point inside is where it starts, and
/// the footing's mantle points are the footing's to claim. Under that point the sparse slices that ended
/// the tracking still hold the wall's last returns, down to its base; inside the foot's outline nothing
/// but the pier stands there (the footing is solid below its top), so they are the pier's.
fn drop_feet_off_footings(
    g: &Grid,
    xyz: &[[f64; 3]],
    labels: &mut [u8],
    tracked: &mut [pier::TrackedPier],
    on_footing: &[Option<usize>],
    cylinders: &mut [footing::Cylinder],
    slice: f64,
) {
    let xy = |i: u32| [xyz[i as usize][0], xyz[i as usize][1]];
    for (k, t) in tracked.iter_mut().enumerate() {
        let Some(f) = on_footing[k].map(|j| &cylinders[j]) else { continue };
        let inside = |i: u32| f.signed(xy(i)) < -f.band;
        let foot = t.points.iter().filter(|&&i| inside(i)).map(|&i| xyz[i as usize][2]).fold(f64::INFINITY, f64::min);
        if !foot.is_finite() || foot <= t.bottom_z {
            continue;
        }
        t.points.retain(|&i| {
            let keep = inside(i) || xyz[i as usize][2] >= foot;
            if !keep && labels[i as usize] == code::pier(k + 1) {
                labels[i as usize] = 0;
            }
            keep
        });
        let hull = pier::Hull::of(
            t.points
                .iter()
                .filter(|&&i| inside(i) && xyz[i as usize][2] < foot + FOOT_OUTLINE_SLICES * slice)
                .map(|&i| xy(i)),
        );
        let (lo, hi) = hull.bbox();
        let under: Vec<u32> = g
            .cells_in([lo[0] - 0.1, lo[1] - 0.1], [hi[0] + 0.1, hi[1] + 0.1])
            .flat_map(|c| g.points(c).iter().copied())
            .filter(|&i| {
                matches!(labels[i as usize], 0 | code::TERRAIN)
                    && xyz[i as usize][2] < foot
                    && inside(i)
                    && hull.outside(xy(i)) <= 0.03
            })
            .collect();
        for &i in &under {
            labels[i as usize] = code::pier(k + 1);
        }
        t.points.extend(&under);
        t.points.sort_unstable();
        t.bottom_z = under.iter().map(|&i| xyz[i as usize][2]).fold(foot, f64::min);
        t.bottom_hull = hull;
    }
    for (j, f) in cylinders.iter_mut().enumerate() {
        let feet = tracked.iter().zip(on_footing).filter(|(_, on)| **on == Some(j)).map(|(t, _)| t.bottom_z);
        if let Some(top) = feet.reduce(f64::min) {
            f.top = top;
        }
    }
}

/// Height (local z) and robust σ of the ground in a 1 m ring outside a footing's mantle: the low half of the
/// points there below the footing's top (bushes and the pier stand above it), `None` with fewer than 20.
fn ground_outside(g: &Grid, xyz: &[[f64; 3]], f: &footing::Cylinder) -> Option<(f64, f64)> {
    let r = f.reach() + f.band + 1.0;
    let mut z: Vec<f64> = g
        .cells_in([f.centre[0] - r, f.centre[1] - r], [f.centre[0] + r, f.centre[1] + r])
        .flat_map(|c| g.points(c).iter().copied())
        .map(|i| xyz[i as usize])
        .filter(|p| {
            let d = f.signed([p[0], p[1]]);
            d > f.band && d <= f.band + 1.0 && p[2] < f.top
        })
        .map(|p| p[2])
        .collect();
    if z.len() < 20 {
        return None;
    }
    z.sort_by(f64::total_cmp);
    let low = &z[..z.len().div_ceil(2)];
    let mut v = low.to_vec();
    let med = crate::base::robust::median(&mut v);
    Some((med, crate::base::robust::mad_sigma(&low.iter().map(|x| x - med).collect::<Vec<_>>())))
}

/// A footing under a pier whose foot the ground surface reaches (the surface ran over the pad's top): a
/// mantle fitted to the points around the foot that are not yet an element, accepted when the ground
/// outside it lies more than [`ON_GROUND`] below the foot.
fn footing_on_seeming_ground(
    g: &Grid,
    xyz: &[[f64; 3]],
    labels: &[u8],
    t: &pier::TrackedPier,
    k: usize,
    slice: f64,
) -> Option<footing::Cylinder> {
    let near_ground = |i: usize| matches!(labels[i], 0 | code::TERRAIN | code::LOW_NOISE);
    let mut f = footing_under(g, xyz, t, k, near_ground, slice)?;
    f.top = t.bottom_z;
    let (z, _) = ground_outside(g, xyz, &f)?;
    (t.bottom_z - z > ON_GROUND).then_some(f)
}

/// Times the search region round a pier's foot is doubled in the search for its footing.
const FOOTING_REGION_DOUBLINGS: usize = 3;

/// The footing under pier `t` (number `k`), fitted to the points that pass `keep` below its foot within
/// the foot's own size around it, then in regions doubled [`FOOTING_REGION_DOUBLINGS`] times (a pad shared
/// by three columns spans the whole support, metres beyond each foot): of the footings that lie inside
/// their region, the one with most points on its mantle (a part of a pad's outline, found in a small
/// region, holds fewer than the whole).
fn footing_under(
    g: &Grid,
    xyz: &[[f64; 3]],
    t: &pier::TrackedPier,
    k: usize,
    keep: impl Fn(usize) -> bool,
    slice: f64,
) -> Option<footing::Cylinder> {
    let (lo, hi) = t.bottom_hull.bbox();
    let mut e = (hi[0] - lo[0]).hypot(hi[1] - lo[1]).max(2.0);
    let mut best: Option<(usize, footing::Cylinder)> = None;
    for _ in 0..=FOOTING_REGION_DOUBLINGS {
        let (a, b) = ([lo[0] - e, lo[1] - e], [hi[0] + e, hi[1] + e]);
        let pts: Vec<[f64; 2]> = g
            .cells_in(a, b)
            .flat_map(|c| g.points(c).iter().copied())
            .map(|i| i as usize)
            .filter(|&i| keep(i) && xyz[i][2] < t.bottom_z + slice)
            .map(|i| [xyz[i][0], xyz[i][1]])
            .collect();
        if let Some(f) = footing::fit(&pts, &t.bottom_hull, k as u64 + 1) {
            let r = f.reach() + f.band + 0.5;
            let inside =
                f.centre[0] - r > a[0] && f.centre[1] - r > a[1] && f.centre[0] + r < b[0] && f.centre[1] + r < b[1];
            let on = pts.iter().filter(|p| f.on_mantle(**p)).count();
            if inside && best.as_ref().is_none_or(|(n, _)| on > *n) {
                best = Some((on, f));
            }
        }
        e *= 2.0;
    }
    best.map(|(_, f)| f)
}

/// Threshold above the ground for the foot of a footing: four robust σ of the ground heights in a 1 m
/// ring around it (plus 5 mm), between 1 cm and the ground tolerance.
fn local_ground_threshold(
    g: &Grid,
    xyz: &[[f64; 3]],
    h: &[f64],
    labels: &[u8],
    f: &footing::Cylinder,
    tol: f64,
) -> f64 {
    let r = f.reach() + f.band + 1.0;
    let hs: Vec<f64> = g
        .cells_in([f.centre[0] - r, f.centre[1] - r], [f.centre[0] + r, f.centre[1] + r])
        .flat_map(|c| g.points(c).iter().copied())
        .filter(|&i| {
            let p = xyz[i as usize];
            let d = f.signed([p[0], p[1]]);
            labels[i as usize] == code::TERRAIN && d > f.band && d <= f.band + 1.0
        })
        .map(|i| h[i as usize])
        .collect();
    if hs.len() < 20 {
        return tol;
    }
    let mut v = hs.clone();
    let med = crate::base::robust::median(&mut v);
    let sigma = crate::base::robust::mad_sigma(&hs.iter().map(|x| x - med).collect::<Vec<_>>());
    (med + 4.0 * sigma + 0.005).clamp(0.01, tol)
}

/// Gives terrain points just above the ground under a pier's foot outline back to the pier.
#[allow(clippy::too_many_arguments)]
fn give_back_feet(
    g: &Grid,
    xyz: &[[f64; 3]],
    h: &[f64],
    labels: &mut [u8],
    foot: &pier::Hull,
    z_max: f64,
    code: u8,
    tol: f64,
) {
    let (lo, hi) = foot.bbox();
    let cells: Vec<usize> = g.cells_in([lo[0] - 0.1, lo[1] - 0.1], [hi[0] + 0.1, hi[1] + 0.1]).collect();
    let near = |i: usize| foot.outside([xyz[i][0], xyz[i][1]]) <= 0.03;
    let ring: Vec<f64> = cells
        .iter()
        .flat_map(|&c| g.points(c).iter().copied())
        .map(|i| i as usize)
        .filter(|&i| labels[i] == code::TERRAIN && !near(i))
        .map(|i| h[i])
        .collect();
    let t_low = if ring.len() >= 20 {
        let mut v = ring.clone();
        let med = crate::base::robust::median(&mut v);
        (med + 4.0 * crate::base::robust::mad_sigma(&ring.iter().map(|x| x - med).collect::<Vec<_>>()) + 0.005)
            .clamp(0.01, tol)
    } else {
        tol
    };
    for c in cells {
        for &i in g.points(c) {
            let i = i as usize;
            if labels[i] == code::TERRAIN && h[i] > t_low && xyz[i][2] <= z_max && near(i) {
                labels[i] = code;
            }
        }
    }
}

/// Labels what is left above the ground: stray returns in the air over the footprint are high noise,
/// everything else an object by its height above ground.
fn label_objects(labels: &mut [u8], h: &[f64], cand: &[bool], girder_low: f64) {
    for i in 0..labels.len() {
        if labels[i] != 0 || !cand[i] {
            continue;
        }
        labels[i] = if h[i] >= girder_low {
            code::HIGH_NOISE
        } else if h[i] < 0.5 {
            code::LOW_OBJECT
        } else if h[i] < 2.0 {
            code::MEDIUM_OBJECT
        } else {
            code::HIGH_OBJECT
        };
    }
}

fn pier_reports(
    cloud: &PointCloud,
    piers: &[pier::TrackedPier],
    axis: Option<&([f64; 2], [f64; 2])>,
    on_footing: &[Option<usize>],
    labels: &[u8],
) -> Vec<PierReport> {
    let o = cloud.frame().origin();
    let mut counts = vec![0usize; piers.len()];
    for &l in labels {
        if let Some(k) = code::pier_of(l).filter(|&k| k <= piers.len()) {
            counts[k - 1] += 1;
        }
    }
    piers
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let c = t.seed_hull.centroid();
            let (station, offset) = station_offset(axis, c);
            PierReport {
                index: k + 1,
                points: counts[k],
                centre: [o[0] + c[0], o[1] + c[1]],
                station,
                offset,
                foot_z: o[2] + t.bottom_z,
                footing: on_footing[k].map(|j| j + 1),
            }
        })
        .collect()
}

/// Writes the element clouds (`girder.ply`, `pier_K.ply`, `foundation.ply`, `terrain.ply`), `labelled.las`
/// and `segment.json` into `dir`; returns the files written.
pub fn write_folder(cloud: &PointCloud, seg: &Segmentation, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create folder", e))?;
    let mut written = Vec::new();
    let wo = crate::cloud::io::WriteOptions::default();
    for (name, part) in seg.element_clouds(cloud) {
        let p = dir.join(format!("{name}.ply"));
        crate::cloud::io::write(&p, &part, &wo)?;
        written.push(p);
    }
    let mut labelled = cloud.clone();
    labelled.set_label(seg.labels.clone());
    let p = dir.join("labelled.las");
    crate::cloud::io::write(&p, &labelled, &wo)?;
    written.push(p);
    let p = dir.join("segment.json");
    let text = serde_json::to_string_pretty(&seg.report)
        .map_err(|e| Error::internal(format!("segment.json: JSON serialisation: {e}")))?;
    crate::base::atomic::write_bytes(&p, format!("{text}\n").as_bytes())?;
    written.push(p);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drum of radius 5 m with its top at 3.0 m, and a wall on it that tracking followed down past that
    /// top: it took four returns off the drum's mantle (2.3–2.8 m) and missed its own last returns above
    /// the top (3.0–3.15 m), which the ground surface made terrain. The mantle returns go free, the wall's
    /// foot returns are its own again, the wall stands at 3.0 m and so does the drum's top; the drum's top
    /// returns beside the wall stay as they were.
    #[test]
    fn a_pier_followed_past_its_footing_gives_back_the_mantle_and_takes_its_foot() {
        let mut xyz = Vec::new();
        let mut labels = Vec::new();
        let mut wall = Vec::new();
        let push = |xyz: &mut Vec<[f64; 3]>, labels: &mut Vec<u8>, p: [f64; 3], l: u8| {
            xyz.push(p);
            labels.push(l);
            (xyz.len() - 1) as u32
        };
        let corners = [[1.5, -3.0], [3.3, -3.0], [3.3, 3.0], [1.5, 3.0]];
        for k in 0..40 {
            let [x, y] = corners[k % 4];
            wall.push(push(&mut xyz, &mut labels, [x, y, 3.2 + 0.2 * k as f64], code::pier(1)));
        }
        let mantle: Vec<u32> = (0..4)
            .map(|k| {
                let a = 0.8 + 0.05 * k as f64;
                push(&mut xyz, &mut labels, [5.0 * a.cos(), 5.0 * a.sin(), 2.3 + 0.15 * k as f64], code::pier(1))
            })
            .collect();
        wall.extend(&mantle);
        let foot: Vec<u32> = (0..4)
            .map(|k| push(&mut xyz, &mut labels, [2.0 + 0.3 * k as f64, 0.5, 3.0 + 0.05 * k as f64], code::TERRAIN))
            .collect();
        let top: Vec<u32> =
            (0..4).map(|k| push(&mut xyz, &mut labels, [-2.0, -1.0 + 0.5 * k as f64, 3.0], code::TERRAIN)).collect();
        let hull = pier::Hull::of(wall.iter().map(|&i| [xyz[i as usize][0], xyz[i as usize][1]]));
        let mut tracked =
            vec![pier::TrackedPier { points: wall.clone(), bottom_hull: hull.clone(), bottom_z: 2.3, seed_hull: hull }];
        let mut drum = vec![footing::Cylinder {
            centre: [0.0, 0.0],
            outline: footing::Outline::Circle { radius: 5.0 },
            top: 2.3,
            band: 0.02,
        }];
        let g = Grid::new(&xyz, 0.5);
        drop_feet_off_footings(&g, &xyz, &mut labels, &mut tracked, &[Some(0)], &mut drum, 0.25);
        assert!(mantle.iter().all(|&i| labels[i as usize] == 0 && !tracked[0].points.contains(&i)));
        assert!(foot.iter().all(|&i| labels[i as usize] == code::pier(1) && tracked[0].points.contains(&i)));
        assert!(top.iter().all(|&i| labels[i as usize] == code::TERRAIN));
        assert!((tracked[0].bottom_z - 3.0).abs() < 1e-9, "foot at {}", tracked[0].bottom_z);
        assert!((drum[0].top - 3.0).abs() < 1e-9, "top at {}", drum[0].top);
    }
}
