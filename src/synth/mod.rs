//! Synthetic laser scans of box-girder bridges with known truth (`asbuilt synth`).
//!
//! No public scan of the reference bridge exists, so asbuilt makes its own: a parametric bridge
//! ([`bridge`]: girder with the 9-point cross-section and parabolic depth, rectangular and flaring piers,
//! a cylindrical foundation, terrain, clutter) scanned by a simulated terrestrial laser scanner
//! ([`scanner`]: station grids, first returns through a BVH, range noise, mixed pixels, outliers) —
//! the embedded default of `asbuilt demo` and the fixture of every accuracy test. Besides the two-span
//! reference-style presets, [`layout`] builds any continuous box-girder layout (1–8 spans, constant or
//! haunched depth, walls, twin walls or circular columns on no footing, a cylinder or a pad per support):
//! the named multi-span presets and `--layout random`.
//! [`field`] adds, on request, what field scans of real sites have and this survey lacks: full-dome
//! uncropped stations over a wide valley, porous shrubs at pier feet, twin walls close together, a van
//! by a pier; `density` thins any survey (0.25: a quarter of the points).
//!
//! [`generate`] builds everything in memory; [`write_outputs`] writes the folder:
//! ```text
//! scan.las, scan.xyz            merged scan, truth label per point (LAS classification / label column)
//! stations/station_K.ply        per-station scans (own scanner frame with --misregister, else world)
//! stations.json                 station poses, applied registration errors, point counts
//! segmented/girder.ply …        merged scan split by element (pier_K, foundation or foundation_K …);
//!                               clutter goes to the nearest element
//! truth.json                    all parameters and the sharp truth geometry per element
//! truth/girder.ply …            truth surfaces (filleted, as scanned) per element, binary PLY meshes
//! preview_top.png, preview_side.png   plan and elevation of the merged scan, coloured by label
//! ```
//! Same options (seed included) → byte-identical files.

pub mod accuracy;
pub mod bridge;
pub(crate) mod bvh;
pub mod defects;
pub(crate) mod field;
pub mod layout;
pub(crate) mod mesh;
mod one_or_many;
mod output;
pub(crate) mod plan;
pub(crate) mod scanner;
pub mod scene;
pub(crate) mod targets;
pub mod truth;

pub use bridge::{BridgeParams, Placement};
pub use field::Phenomena;
pub use output::write_outputs;
pub use truth::Truth;

use crate::base::pose::Pose;
use crate::base::rng;
use crate::cloud::io::Format;
use crate::cloud::{Frame, PointCloud};
use crate::error::{Error, Result};
use mesh::{Mesh, V3};
use nalgebra::{Rotation3, Unit};
use rayon::prelude::*;
use rng::Rng;
use scanner::{RawScan, ScanSettings, Station};
use serde::{Deserialize, Serialize};

/// Truth label codes ([`crate::base::label`]), with what only the synthetic scanner needs: reflectivity and
/// the code table of truth.json.
pub mod label {
    use super::truth::LabelInfo;
    pub use crate::base::label::*;

    /// Rough diffuse reflectivity per material, for the intensity channel.
    pub fn reflectivity(code: u8) -> f64 {
        match code {
            TERRAIN => 0.25,
            VEGETATION => 0.45,
            RAILING | LAMP => 0.6,
            TARGET => 0.9,
            VEHICLE => 0.7,
            _ => 0.35, // concrete
        }
    }

    /// Every code a scene with `piers` piers and `footings` footings uses, with its meaning.
    pub fn table(piers: usize, footings: usize) -> Vec<LabelInfo> {
        let mut t: Vec<(u8, String)> = vec![
            (TERRAIN, "terrain".into()),
            (VEGETATION, "vegetation".into()),
            (MIXED, "mixed pixel".into()),
            (GIRDER, "girder".into()),
            (OUTLIER, "outlier".into()),
            (RAILING, "railing".into()),
            (LAMP, "lamp post".into()),
            (VEHICLE, "vehicle".into()),
            (TARGET, "registration target".into()),
            (FOUNDATION, "foundation".into()),
        ];
        t.extend((1..=piers).map(|k| (pier(k), format!("pier_{k}"))));
        if footings > 1 {
            t.extend((1..=footings).map(|k| (footing(k), format!("foundation_{k}"))));
        }
        t.into_iter().map(|(code, name)| LabelInfo { code, name }).collect()
    }
}

/// A built-in bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The reference bridge's scale: 130 m, 6 piers, a foundation, 8 stations.
    #[default]
    Dade,
    /// A 30 m, 2-pier bridge on a foundation, 5 stations: seconds, for tests.
    Small,
    /// Three spans (32, 42, 32 m) on single walls with rectangular footings, constant depth.
    #[serde(rename = "three-span")]
    #[value(name = "three-span")]
    ThreeSpan,
    /// Five spans (188 m) on pairs of tapered circular columns with rectangular footings, constant depth.
    Viaduct,
    /// Four haunched spans: twin walls on a cylinder, three columns on a pad, a wall on a pad.
    #[value(name = "mixed4")]
    Mixed4,
}

impl Preset {
    /// The preset's bridge.
    pub fn bridge(self) -> BridgeParams {
        match self {
            Preset::Dade => BridgeParams::dade(),
            Preset::Small => BridgeParams::small(),
            Preset::ThreeSpan => layout::named_bridge(layout::Named::ThreeSpan),
            Preset::Viaduct => layout::named_bridge(layout::Named::Viaduct),
            Preset::Mixed4 => layout::named_bridge(layout::Named::Mixed4),
        }
    }
}

/// Where the bridge comes from when it is not a preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LayoutChoice {
    /// A layout drawn from the seed ([`layout::random`]): 1–8 spans, constant or haunched depth, a pier
    /// kind and a footing kind per support.
    Random,
}

/// Everything `asbuilt synth` can be told.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SynthOptions {
    /// The built-in bridge used when neither `layout` nor `bridge` is given.
    pub preset: Preset,
    /// A layout drawn from the seed instead of the preset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutChoice>,
    /// A full bridge definition instead of the preset's (a serde config).
    pub bridge: Option<BridgeParams>,
    /// Seed of every random draw (noise, clutter, layouts): the same seed gives byte-identical files.
    pub seed: u64,
    /// About this many points in the merged scan: sets the angular step.
    pub points: Option<u64>,
    /// Angular step of every station, degrees (default: the preset's); ignored when `points` is set.
    pub angular_step_deg: Option<f64>,
    /// Removes one girder side (the cantilever edge region) over half the span from every station.
    pub missing_side: bool,
    /// Hides a whole girder side, web and cantilever, over half the span from every station: what a
    /// river, a road or a steep bank beside the bridge does to a survey (the foreign p2 case). The
    /// girder's axis and its unseen faces must then come from the side that was seen.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub unseen_side: bool,
    /// Gives each station a small rigid error (0.01–0.05°, 1–5 cm) and writes stations in their own frames.
    pub misregister: bool,
    /// Places registration targets (spheres, [`targets`]) and fine-scans them from every station that
    /// sees them.
    pub targets: bool,
    /// Share of returns replaced by scattered outliers (0–0.5).
    pub outliers: f64,
    /// Chance that a return at a depth edge is a mixed pixel (0–1).
    pub mixed_pixels: f64,
    /// Corner radius of girder and piers, m (default: the preset's).
    pub fillet_radius: Option<f64>,
    /// Bearing of the bridge axis at its start, degrees clockwise from grid north.
    pub azimuth_deg: f64,
    /// Plan radius of the axis, m (positive turns left, negative right; default: the preset's, straight).
    pub plan_radius: Option<f64>,
    /// World easting of the axis start, m.
    pub origin_e: f64,
    /// World northing of the axis start, m.
    pub origin_n: f64,
    /// World height of the local datum (z = 0), m.
    pub origin_h: f64,
    /// Longest range the scanner returns, m (1–2000).
    pub max_range: f64,
    /// Writes every cloud in this format instead of LAS + XYZ (merged) and PLY (stations, segments).
    pub cloud_format: Option<Format>,
    /// Planted defects ([`defects`]), their truth in truth.json.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub defects: Vec<defects::Defect>,
    /// Field phenomena ([`field`]): full-dome stations, a valley, shrubs, twin walls, a van by a pier.
    #[serde(skip_serializing_if = "Phenomena::is_off")]
    pub field: Phenomena,
    /// Point density relative to the preset's (or the chosen step's, or `points`): 0.25 is a quarter of
    /// the points, the angular step twice as coarse.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            preset: Preset::Dade,
            layout: None,
            bridge: None,
            seed: 1,
            points: None,
            angular_step_deg: None,
            missing_side: false,
            unseen_side: false,
            misregister: false,
            targets: false,
            outliers: 0.0,
            mixed_pixels: 0.3,
            fillet_radius: None,
            azimuth_deg: 48.0,
            plan_radius: None,
            origin_e: 500_000.0,
            origin_n: 6_600_000.0,
            origin_h: 150.0,
            max_range: 270.0,
            cloud_format: None,
            defects: Vec::new(),
            field: Phenomena::default(),
            density: None,
        }
    }
}

impl SynthOptions {
    /// The bridge these options describe: the custom one, a random layout or the preset, with overrides
    /// applied.
    pub fn bridge_params(&self) -> BridgeParams {
        let mut p = self.bridge.clone().unwrap_or_else(|| match self.layout {
            Some(LayoutChoice::Random) => layout::random_bridge(self.seed),
            None => self.preset.bridge(),
        });
        if let Some(r) = self.fillet_radius {
            p.fillet_radius = r;
        }
        if self.plan_radius.is_some() {
            p.plan_radius = self.plan_radius;
        }
        if !self.field.is_off() {
            field::apply(&mut p, &self.field, self.seed);
        }
        p
    }

    /// The angular step with `density` applied (points scale with 1/step²).
    fn step_deg(&self, p: &BridgeParams) -> f64 {
        self.angular_step_deg.unwrap_or(p.stations.angular_step_deg) / self.density.unwrap_or(1.0).sqrt()
    }

    /// The wanted point count with `density` applied.
    fn points_wanted(&self) -> Option<u64> {
        self.points.map(|n| match self.density {
            Some(d) => (n as f64 * d).round() as u64,
            None => n,
        })
    }

    /// Formats of the merged scan: LAS (for viewers and classification) and XYZ, or the forced one.
    pub fn merged_formats(&self) -> Vec<Format> {
        self.cloud_format.map_or(vec![Format::Las, Format::Xyz], |f| vec![f])
    }

    /// Format of station and segment files: PLY (labels as a property), or the forced one.
    pub fn part_format(&self) -> Format {
        self.cloud_format.unwrap_or(Format::Ply)
    }

    /// Where the bridge's local frame stands in the world: `origin_*` and `azimuth_deg`.
    pub fn placement(&self) -> Placement {
        Placement { origin: [self.origin_e, self.origin_n, self.origin_h], azimuth_deg: self.azimuth_deg }
    }

    /// Refuses options that cannot give a sensible scan, naming the option.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Usage(format!("synth: {what}")));
        if let Some(d) = self.density.filter(|d| !(0.01..=16.0).contains(d)) {
            return bad(&format!("density {d} is outside 0.01–16"));
        }
        let p = self.bridge_params();
        let step = self.step_deg(&p);
        if self.points.is_none() && !(0.005..=5.0).contains(&step) {
            return bad(&format!("angular step {step}° is outside 0.005–5°"));
        }
        if let Some(n) = self.points.filter(|n| !(1_000..=500_000_000).contains(n)) {
            return bad(&format!("--points {n} is outside 1000–500000000"));
        }
        if let Some(n) = self.points_wanted().filter(|n| !(1_000..=500_000_000).contains(n)) {
            return bad(&format!("--points × --density = {n} is outside 1000–500000000"));
        }
        if !(0.0..=0.5).contains(&self.outliers) {
            return bad(&format!("outlier share {} is outside 0–0.5", self.outliers));
        }
        if !(0.0..=1.0).contains(&self.mixed_pixels) {
            return bad(&format!("mixed-pixel chance {} is outside 0–1", self.mixed_pixels));
        }
        if !(0.0..=1.0).contains(&p.fillet_radius) {
            return bad(&format!("fillet radius {} m is outside 0–1 m", p.fillet_radius));
        }
        if !(1.0..=2000.0).contains(&self.max_range) {
            return bad(&format!("maximum range {} m is outside 1–2000 m", self.max_range));
        }
        if ![self.origin_e, self.origin_n, self.origin_h, self.azimuth_deg]
            .iter()
            .all(|v| v.is_finite() && v.abs() < 1e8)
        {
            return bad("origin and azimuth must be finite numbers below 10⁸");
        }
        check_bridge(&p).or_else(|why| bad(&format!("bridge: {why}")))
    }
}

/// Refuses a bridge definition (a user's config) whose geometry cannot be built or would not fit in
/// memory, before anything is allocated.
fn check_bridge(p: &BridgeParams) -> std::result::Result<(), String> {
    let s = &p.section;
    let t = &p.terrain;
    let positive = [
        ("length", p.length),
        ("section_step", p.section_step),
        ("pier_step", p.pier_step),
        ("section.web_top_half", s.web_top_half),
        ("section.haunch_length", s.haunch_length),
        ("section.edge_depth", s.edge_depth),
        ("terrain.cell", t.cell),
        ("terrain.wavelength", t.wavelength),
    ];
    if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(format!("{name} = {v} must be a positive number"));
    }
    if p.length / p.section_step > 1e5 || p.length / p.pier_step > 1e5 {
        return Err("more than 10⁵ sections: the section or pier step is too fine".into());
    }
    let cells = (p.length + 2.0 * t.margin_along) * 2.0 * t.half_width / (t.cell * t.cell);
    if !(cells.is_finite() && t.margin_along >= 0.0 && cells <= 4e6) {
        return Err(format!("the terrain grid would have {cells:.0} cells (at most 4·10⁶)"));
    }
    if !(s.half_width > s.web_top_half && t.half_width > s.half_width) {
        return Err("need terrain.half_width > section.half_width > section.web_top_half".into());
    }
    if !(s.depth_min > s.edge_depth + s.cantilever_drop + s.cross_slope * s.half_width && s.depth_max >= s.depth_min) {
        return Err(
            "the girder depth must reach below the cantilevers (depth_max ≥ depth_min > edge and cantilever)".into()
        );
    }
    for (k, q) in p.piers.iter().enumerate() {
        let sizes: Vec<f64> = match q {
            bridge::Pier::Rect(r) => r.along.iter().chain(&r.across).copied().collect(),
            bridge::Pier::Column(c) => c.radius.to_vec(),
        };
        if !sizes.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(format!("pier {} needs positive sizes", k + 1));
        }
        if let Some(f) = p.footing_of(q)
            && !q.foot().iter().all(|[x, y]| f.holds(*x, *y, 0.0))
        {
            return Err(format!("pier {} stands on a footing but its foot reaches beyond it", k + 1));
        }
        let e = bridge::pier_extent(p, q);
        let height = e.top - e.bottom;
        if height.is_nan() || height <= p.pier_step {
            return Err(format!("pier {} would be {height:.2} m tall: its bottom is not below the soffit", k + 1));
        }
    }
    if p.piers.len() > label::MAX_PIERS {
        return Err(format!("{} piers: at most {} have label codes", p.piers.len(), label::MAX_PIERS));
    }
    if p.piers.iter().any(|q| q.on_foundation()) && p.footings.is_empty() {
        return Err("a pier stands on the foundation but there is none".into());
    }
    if p.footings.len() > label::MAX_FOOTINGS {
        return Err(format!("{} footings: at most {} have label codes", p.footings.len(), label::MAX_FOOTINGS));
    }
    let footing_sizes = |f: &bridge::Footing| match f {
        bridge::Footing::Cylinder(c) => vec![c.radius, c.height],
        bridge::Footing::Pad(q) => vec![q.length, q.width, q.height],
    };
    if let Some(k) = p.footings.iter().position(|f| !footing_sizes(f).iter().all(|v| v.is_finite() && *v > 0.0)) {
        return Err(format!("footing {} needs positive sizes", k + 1));
    }
    let numbered = |k: &usize| (1..=p.piers.len()).contains(k);
    let known = |f: &Option<usize>| f.is_none_or(|i| i < p.footings.len());
    if !p.supports.iter().all(|s| s.piers.iter().all(numbered) && known(&s.footing)) {
        return Err("a support names a pier or footing the bridge does not have".into());
    }
    if let Some(r) = p.plan_radius {
        // The terrain is bent with the axis: its far edge must stay on this side of the arc's centre, and
        // a turn beyond a right angle would fold the station layout and the terrain grid over itself.
        let (min, turn) = (2.0 * t.half_width, (p.length + 2.0 * t.margin_along) / r.abs());
        if !(r.is_finite() && r.abs() >= min && turn <= std::f64::consts::FRAC_PI_2) {
            return Err(format!(
                "plan radius {r} m: |radius| must be at least {min} m (twice the terrain half width) and turn the axis and terrain by at most 90°"
            ));
        }
    }
    let n = p.stations.ground + p.stations.deck + p.stations.under;
    if !(1..=100).contains(&n) {
        return Err(format!("{n} stations (1–100)"));
    }
    Ok(())
}

/// The rigid error given to a station by `misregister`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseError {
    /// Rotation angle, degrees (0.01–0.05).
    pub rotation_deg: f64,
    /// Unit rotation axis (world), the rotation being about the scanner centre.
    pub axis: [f64; 3],
    /// World translation, m.
    pub translation: [f64; 3],
}

/// What stations.json says of one station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationRecord {
    /// Where the scanner stood and how it scanned.
    pub station: Station,
    /// The station's cloud, relative to the output folder.
    pub file: String,
    /// `world` (already registered) or `station` (the scanner's own frame, with `misregister`).
    pub frame: String,
    /// Scanner frame → world, exactly.
    pub true_pose: Pose,
    /// The pose a user has from rough registration: scanner frame → world with the error applied; the
    /// merged scan is built with it.
    pub pose: Pose,
    /// The error applied to [`pose`](Self::pose); `None` without `misregister`.
    pub error: Option<PoseError>,
    /// Rays the station sent out (its azimuth × elevation grid, target fine scans included).
    pub rays: u64,
    /// Returns the station recorded.
    pub points: usize,
}

/// A whole synthetic survey, in memory.
pub struct Synthetic {
    /// The options it was made with.
    pub options: SynthOptions,
    /// The bridge that was scanned (preset or layout, overrides applied).
    pub params: BridgeParams,
    /// The truth geometry and labels (truth.json).
    pub truth: Truth,
    /// The angular step every station scanned at, degrees (after `points` and `density`).
    pub angular_step_deg: f64,
    /// One record per station (stations.json), in station order.
    pub stations: Vec<StationRecord>,
    /// Per-station scans, truth label and intensity per point, in the frame `stations[k].frame` says.
    pub station_clouds: Vec<PointCloud>,
    /// All stations in world coordinates (through `stations[k].pose`).
    pub merged: PointCloud,
    /// The merged scan split by element: `girder`, `pier_1` …, `foundation`, `terrain`.
    pub segmented: Vec<(String, PointCloud)>,
    /// Truth surfaces per element (local frame; `truth.placement` puts them in the world).
    pub meshes: Vec<(String, Mesh)>,
}

/// Builds the scene, scans it from every station and splits the result: everything but the files.
pub fn generate(opts: &SynthOptions) -> Result<Synthetic> {
    opts.validate()?;
    let params = opts.bridge_params();
    let placement = opts.placement();
    let target_centres = if opts.targets { targets::place(&params) } else { Vec::new() };
    let (scene, mut planted) =
        defects::edit_scene(&opts.defects, &params, scene::build(&params, opts.seed, &target_centres), |v| {
            placement.to_world(&v)
        })?;
    let stations = scanner::layout(&params, &scene, opts.seed);
    let section = &params.section;
    let mut settings = ScanSettings {
        step_deg: opts.step_deg(&params),
        max_range: opts.max_range,
        noise_base: 0.0012,
        noise_ppm: 10.0,
        mixed_pixels: opts.mixed_pixels,
        outliers: opts.outliers,
        // The outer half of the right cantilever (IP6–IP7 region) over the first half of the span.
        // With `unseen_side`, everything beyond the right web's foot where the web is deepest (so the
        // whole web, at every depth) over the same half.
        missing: if opts.unseen_side {
            let foot = (0..=64)
                .map(|k| section.sharp_points(params.length * k as f64 / 64.0)[0][0])
                .fold(f64::INFINITY, f64::min);
            Some([f64::NEG_INFINITY, params.length / 2.0, f64::NEG_INFINITY, -foot])
        } else {
            opts.missing_side.then(|| {
                let inner = (section.web_top_half + section.half_width) / 2.0;
                [f64::NEG_INFINITY, params.length / 2.0, f64::NEG_INFINITY, -inner]
            })
        },
        plan: params.plan(),
        seed: opts.seed,
    };
    if let Some(n) = opts.points_wanted() {
        settings.step_deg = scanner::step_for_points(&scene, &stations, &settings, n);
    }
    let bar = crate::progress::bar(stations.len() as u64, "scanning stations", false);
    let mut raws: Vec<RawScan> = stations
        .iter()
        .map(|st| {
            let mut r = scanner::scan(&scene, st, &settings);
            r.append(scanner::scan_targets(&scene, st, &settings, &target_centres, targets::RADIUS));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    planted.extend(defects::apply(&opts.defects, &scene, &stations, &mut raws, |v| placement.to_world(&v))?);

    let world_frame =
        Frame::around(placement.origin).ok_or_else(|| Error::Usage("synth: origin out of range".into()))?;
    let mut merged = PointCloud::empty(world_frame);
    let mut records = Vec::new();
    let mut station_clouds = Vec::new();
    // Full-dome stations are not cropped; the merged scan is, to the region of interest, as a surveyor
    // crops the registered survey to the bridge.
    let roi = field::roi(&params);
    let plan = params.plan();
    for (st, raw) in stations.iter().zip(&raws) {
        let (record, own, world) = place_station(opts, &placement, world_frame, st, raw)?;
        let world = match roi {
            Some([x0, x1, y0, y1]) => {
                let keep: Vec<usize> = (0..raw.points.len())
                    .filter(|&i| {
                        let q = plan.unbend(raw.points[i]);
                        (x0..=x1).contains(&q.x) && (y0..=y1).contains(&q.y)
                    })
                    .collect();
                world.select(&keep)
            }
            None => world,
        };
        merged.append(&world).map_err(|i| reach_error(st, i))?;
        records.push(record);
        station_clouds.push(own);
    }
    let segmented = split_by_element(&merged, params.piers.len(), params.footings.len())?;
    let meshes = scene.elements.into_iter().map(|e| (e.name, e.mesh)).collect();
    Ok(Synthetic {
        options: opts.clone(),
        truth: Truth { defects: planted, ..truth::compute(&params, &placement, &target_centres) },
        params,
        angular_step_deg: settings.step_deg,
        stations: records,
        station_clouds,
        merged,
        segmented,
        meshes,
    })
}

fn reach_error(st: &Station, i: usize) -> Error {
    Error::Usage(format!("synth: point {i} of station {} is beyond the ±21 km reach of the cloud frame", st.index))
}

/// The station's pose (and error), its cloud in its own frame, and its cloud in the world as merged.
fn place_station(
    opts: &SynthOptions,
    pl: &Placement,
    world_frame: Frame,
    st: &Station,
    raw: &RawScan,
) -> Result<(StationRecord, PointCloud, PointCloud)> {
    // The scanner's x axis in world terms: local +x points along the bearing, i.e. at 90° − azimuth
    // counter-clockwise from east.
    let theta = (90.0 - pl.azimuth_deg + st.heading_deg).to_radians();
    let rot = *Rotation3::from_axis_angle(&V3::z_axis(), theta).matrix();
    let true_pose = Pose::new(&rot, V3::from(pl.to_world(&V3::from(st.position))));
    let (pose, error) = if opts.misregister {
        let mut rng = Rng::stream(opts.seed, 0xE220, st.index as u64);
        let angle = rng.range(0.01, 0.05);
        let axis = rng.unit_vector();
        let shift = V3::from(rng.unit_vector()) * rng.range(0.01, 0.05);
        let r_err = *Rotation3::from_axis_angle(&Unit::new_normalize(V3::from(axis)), angle.to_radians()).matrix();
        let pose = Pose::new(&(r_err * rot), V3::from(true_pose.translation) + shift);
        (pose, Some(PoseError { rotation_deg: angle, axis, translation: [shift.x, shift.y, shift.z] }))
    } else {
        (true_pose.clone(), None)
    };
    // Scanner-frame coordinates of every return, then the world as registered (with any error).
    let own: Vec<[f64; 3]> = raw.points.par_iter().map(|p| true_pose.apply_inverse(pl.to_world(p))).collect();
    let world: Vec<[f64; 3]> = own.par_iter().map(|p| pose.apply(*p)).collect();
    let to_cloud = |frame: Frame, pts: &[[f64; 3]]| -> Result<PointCloud> {
        let xyz = pts.par_iter().map(|p| frame.local_of_world(*p)).collect::<Option<Vec<_>>>();
        let xyz = xyz.ok_or_else(|| {
            let i = pts.iter().position(|p| frame.local_of_world(*p).is_none()).unwrap_or(0);
            reach_error(st, i)
        })?;
        let mut c = PointCloud::new(frame, xyz);
        c.set_label(raw.labels.clone());
        c.set_intensity(raw.intensity.clone());
        Ok(c)
    };
    let world_cloud = to_cloud(world_frame, &world)?;
    let own_cloud = if opts.misregister {
        to_cloud(Frame::around([0.0; 3]).unwrap_or(world_frame), &own)?
    } else {
        world_cloud.clone()
    };
    let record = StationRecord {
        station: st.clone(),
        file: format!("stations/station_{}.{}", st.index, opts.part_format().name()),
        frame: if opts.misregister { "station" } else { "world" }.into(),
        true_pose,
        pose,
        error,
        rays: raw.rays,
        points: raw.points.len(),
    };
    Ok((record, own_cloud, world_cloud))
}

/// Splits a labelled cloud by element, as hand segmentation would: structural points by their label,
/// clutter and noise points to the element of the nearest structural point. Girder first, then the
/// `piers` piers, the footings (`foundation`, or `foundation_k` of `footings` several) and the terrain.
pub fn split_by_element(cloud: &PointCloud, piers: usize, footings: usize) -> Result<Vec<(String, PointCloud)>> {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    let Some(labels) = cloud.label() else { return Ok(Vec::new()) };
    let structural: Vec<usize> = (0..cloud.len()).filter(|&i| label::element_name(labels[i]).is_some()).collect();
    let mut element_of: Vec<u8> = labels.to_vec();
    if !structural.is_empty() {
        let pts: Vec<[f32; 3]> = structural.iter().map(|&i| cloud.local(i).map(|v| v as f32)).collect();
        let tree = ImmutableKdTree::<f32, 3>::new_from_slice(&pts)
            .map_err(|e| Error::Usage(format!("synth: indexing the scan for segmentation: {e}")))?;
        let clutter: Vec<usize> = (0..cloud.len()).filter(|&i| label::element_name(labels[i]).is_none()).collect();
        let nearest: Vec<(usize, u8)> = clutter
            .par_iter()
            .map(|&i| {
                let q = cloud.local(i).map(|v| v as f32);
                let n = tree.query(&q).nearest_one::<SquaredEuclidean<f32>>().execute();
                (i, labels[structural[n.item as usize]])
            })
            .collect();
        for (i, l) in nearest {
            element_of[i] = l;
        }
    }
    let mut order = vec![label::GIRDER];
    order.extend((1..=piers).map(label::pier));
    order.extend((1..=footings.max(1)).map(|k| label::footing_of(k, footings.max(1))));
    order.push(label::TERRAIN);
    Ok(order
        .into_iter()
        .filter_map(|code| {
            let idx: Vec<usize> = (0..cloud.len()).filter(|&i| element_of[i] == code).collect();
            let name = label::element_name(code)?;
            (!idx.is_empty()).then(|| (name, cloud.select(&idx)))
        })
        .collect())
}
