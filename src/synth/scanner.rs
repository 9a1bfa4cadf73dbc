//! A terrestrial laser scanner simulator: a regular azimuth/elevation grid per station, first return
//! only, range noise along the ray, mixed pixels at depth edges and optional scattered outliers.
//!
//! Every ray draws its random numbers from its own stream ([`Rng::stream`]), so the result is the same
//! whatever order rayon runs the rays in: same seed, same points.

use super::bridge::BridgeParams;
use super::label;
use super::mesh::V3;
use super::plan::PlanCurve;
use super::rng::Rng;
use super::scene::Scene;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The instrument and the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSettings {
    pub step_deg: f64,
    pub max_range: f64,
    /// Range noise σ = `noise_base` + `noise_ppm`·10⁻⁶·range (Leica P50 mode 3: 1.2 mm + 10 ppm).
    pub noise_base: f64,
    pub noise_ppm: f64,
    /// Chance that a return next to a depth jump is a mixed pixel.
    pub mixed_pixels: f64,
    /// Share of returns replaced by a scattered outlier in front of the surface.
    pub outliers: f64,
    /// Girder returns inside this box `[x0, x1, y0, y1]` of the straight design frame (station, offset) are
    /// missing from every station.
    pub missing: Option<[f64; 4]>,
    /// The plan curve that bent the scene, to find a return's station and offset.
    pub plan: PlanCurve,
    pub seed: u64,
}

/// Depth jump (m) between neighbouring returns above which the beam footprint straddles an edge.
const EDGE_JUMP: f64 = 0.3;
/// Neighbouring returns whose surface normals differ by more than ~45° straddle a crease.
const CREASE_COS: f64 = 0.7;

/// A scanner set-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Station {
    /// 1-based, as in the output file names.
    pub index: usize,
    /// `ground`, `deck` or `under` (on the ground under the deck).
    pub kind: String,
    /// Scanner centre in the local bridge frame (in the world: the translation of its pose).
    pub position: [f64; 3],
    /// Direction of the scanner's own x axis, degrees counter-clockwise from the local +x.
    pub heading_deg: f64,
    /// Scanned window, degrees: azimuth (counter-clockwise from local +x) and elevation.
    pub azimuth_deg: [f64; 2],
    pub elevation_deg: [f64; 2],
}

/// The returns of one station, in the local bridge frame.
#[derive(Debug, Clone, Default)]
pub struct RawScan {
    pub points: Vec<V3>,
    pub labels: Vec<u8>,
    pub intensity: Vec<f32>,
    /// Rays fired (hits and misses).
    pub rays: u64,
}

impl RawScan {
    /// Adds another scan's returns (and rays) after this one's.
    pub fn append(&mut self, other: RawScan) {
        self.rays += other.rays;
        self.points.extend(other.points);
        self.labels.extend(other.labels);
        self.intensity.extend(other.intensity);
    }
}

/// Stations as in the reference campaign: ground stations on both sides of the bridge, evenly along
/// it, and deck stations on the crown; each pointed at the structure with a reduced field of view.
pub fn layout(p: &BridgeParams, scene: &Scene, seed: u64) -> Vec<Station> {
    let l = &p.stations;
    if let Some(d) = &l.dome {
        return dome_layout(p, d, seed);
    }
    let mut rng = Rng::stream(seed, 0x57A7, 0);
    let mut out = Vec::new();
    let per_side = [l.ground.div_ceil(2), l.ground / 2];
    for (side, n) in [1.0, -1.0].into_iter().zip(per_side) {
        for k in 0..n {
            let x = p.length * (k as f64 + 0.5) / n as f64;
            let y = side * (p.section.half_width + l.ground_offset);
            let z = p.terrain.height(x, y) + l.instrument_height;
            out.push(aim("ground", p.plan().bend(V3::new(x, y, z)).into(), l.ground_elevation_deg, scene, &mut rng));
        }
    }
    for k in 0..l.deck {
        let x = p.length * (k as f64 + 0.5) / l.deck as f64;
        let z = p.section.crown_height + l.instrument_height;
        out.push(aim("deck", p.plan().bend(V3::new(x, 0.0, z)).into(), l.deck_elevation_deg, scene, &mut rng));
    }
    for (k, x) in under_deck(p).into_iter().enumerate() {
        // Off the axis, alternating sides: clear of tripod targets on it, and each sees other faces.
        let y = if k % 2 == 0 { 0.4 } else { -0.4 } * p.section.web_top_half;
        let z = p.terrain.height(x, y) + l.instrument_height;
        out.push(aim("under", p.plan().bend(V3::new(x, y, z)).into(), l.ground_elevation_deg, scene, &mut rng));
    }
    for (i, s) in out.iter_mut().enumerate() {
        s.index = i + 1;
    }
    out
}

/// Stations of the set-ups under the deck: the middle of every span between consecutive supports (of a
/// layout), else evenly along the bridge.
fn under_deck(p: &BridgeParams) -> Vec<f64> {
    let n = p.stations.under;
    let mids: Vec<f64> = p.supports.windows(2).map(|w| (w[0].station + w[1].station) / 2.0).collect();
    if mids.len() == n {
        return mids;
    }
    (0..n).map(|k| p.length * (k as f64 + 0.5) / n as f64).collect()
}

/// Full-dome set-ups: ground stations on both sides, each in its own stretch of the bridge (jittered
/// within it) at a drawn distance from the deck edge and instrument height, deck stations on the crown;
/// every one scans all round over the dome's elevation window.
fn dome_layout(p: &BridgeParams, d: &super::bridge::Dome, seed: u64) -> Vec<Station> {
    let l = &p.stations;
    let mut rng = Rng::stream(seed, super::field::DOME, 0);
    let station = |kind: &str, x: f64, y: f64, z: f64, rng: &mut Rng| Station {
        index: 0,
        kind: kind.into(),
        position: p.plan().bend(V3::new(x, y, z)).into(),
        heading_deg: rng.range(0.0, 360.0),
        azimuth_deg: [0.0, 360.0],
        elevation_deg: d.elevation_deg,
    };
    let per_side = [l.ground.div_ceil(2), l.ground / 2];
    let mut made = Vec::new();
    for (side, n) in [1.0, -1.0].into_iter().zip(per_side) {
        for k in 0..n {
            let x = p.length * (k as f64 + 0.5 + rng.range(-0.3, 0.3)) / n as f64;
            let y = side * (p.section.half_width + rng.range(d.ground_offset[0], d.ground_offset[1]));
            let z = p.terrain.height(x, y) + rng.range(d.instrument_height[0], d.instrument_height[1]);
            made.push(station("ground", x, y, z, &mut rng));
        }
    }
    for k in 0..l.deck {
        let x = p.length * (k as f64 + 0.5 + rng.range(-0.15, 0.15)) / l.deck as f64;
        let z = p.section.crown_height + rng.range(d.instrument_height[0], d.instrument_height[1]);
        made.push(station("deck", x, 0.0, z, &mut rng));
    }
    for (i, s) in made.iter_mut().enumerate() {
        s.index = i + 1;
    }
    made
}

/// A station at `pos` whose window covers the structure's box (all around when it stands inside it).
fn aim(kind: &str, pos: [f64; 3], elevation: [f64; 2], scene: &Scene, rng: &mut Rng) -> Station {
    let ([x0, x1, y0, y1], [z0, z1]) = scene.structure_box;
    let inside = pos[0] > x0 - 1.0 && pos[0] < x1 + 1.0 && pos[1] > y0 - 1.0 && pos[1] < y1 + 1.0;
    let corners: Vec<[f64; 3]> = [x0, x1]
        .iter()
        .flat_map(|&x| [y0, y1].map(|y| [x, y]))
        .flat_map(|[x, y]| [z0, z1].map(|z| [x - pos[0], y - pos[1], z - pos[2]]))
        .collect();
    const MARGIN: f64 = 3.0;
    let azimuth_deg = if inside {
        [0.0, 360.0]
    } else {
        let centre = ((y0 + y1) / 2.0 - pos[1]).atan2((x0 + x1) / 2.0 - pos[0]);
        let rel = |c: &[f64; 3]| {
            let d = c[1].atan2(c[0]) - centre;
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        };
        let lo = corners.iter().map(rel).fold(f64::INFINITY, f64::min);
        let hi = corners.iter().map(rel).fold(f64::NEG_INFINITY, f64::max);
        [(centre + lo).to_degrees() - MARGIN, (centre + hi).to_degrees() + MARGIN]
    };
    let top = if inside {
        elevation[1]
    } else {
        let e = corners.iter().map(|c| c[2].atan2(c[0].hypot(c[1])).to_degrees()).fold(f64::NEG_INFINITY, f64::max);
        (e + MARGIN).min(elevation[1])
    };
    Station {
        index: 0,
        kind: kind.into(),
        position: pos,
        heading_deg: rng.range(0.0, 360.0),
        azimuth_deg,
        elevation_deg: [elevation[0], top.max(elevation[0] + 1.0)],
    }
}

/// A regular azimuth/elevation grid of rays: a station's whole scan, or a fine scan of one target.
#[derive(Debug, Clone, Copy)]
struct Window {
    azimuth0_deg: f64,
    elevation0_deg: f64,
    step_deg: f64,
    cols: usize,
    rows: usize,
}

impl Window {
    fn station(st: &Station, step_deg: f64) -> Window {
        let cols = ((st.azimuth_deg[1] - st.azimuth_deg[0]) / step_deg).ceil().max(1.0) as usize;
        let rows = ((st.elevation_deg[1] - st.elevation_deg[0]) / step_deg).floor() as usize + 1;
        Window { azimuth0_deg: st.azimuth_deg[0], elevation0_deg: st.elevation_deg[0], step_deg, cols, rows }
    }

    /// A square window of half-size `half_deg` around direction `d`, at `step_deg`.
    fn around(d: V3, half_deg: f64, step_deg: f64) -> Window {
        let az = d.y.atan2(d.x).to_degrees();
        let el = d.z.atan2(d.x.hypot(d.y)).to_degrees();
        let n = (2.0 * half_deg / step_deg).ceil() as usize + 1;
        Window { azimuth0_deg: az - half_deg, elevation0_deg: el - half_deg, step_deg, cols: n, rows: n }
    }

    fn direction(&self, col: usize, row: usize) -> V3 {
        let az = (self.azimuth0_deg + col as f64 * self.step_deg).to_radians();
        let el = (self.elevation0_deg + row as f64 * self.step_deg).to_radians();
        V3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
    }
}

/// A first return: range and triangle.
#[derive(Clone, Copy)]
struct Return {
    range: f64,
    tri: u32,
}

/// Scans the scene from one station.
pub fn scan(scene: &Scene, st: &Station, s: &ScanSettings) -> RawScan {
    scan_window(scene, st, s, &Window::station(st, s.step_deg), |c, r, rows| {
        Rng::stream(s.seed, 0x5CA4, ((st.index as u64) << 40) | (c * rows + r) as u64)
    })
}

/// Point spacing of a target scan on the target, m: a few hundred returns on a 145 mm sphere.
const TARGET_SPACING: f64 = 0.004;

/// Fine scans of the registration targets (sphere centres, local frame) the station sees, as a
/// surveyor's scanner makes them after the overview scan: a small window around each target at a step
/// giving [`TARGET_SPACING`] on it. A target out of range or hidden behind something (its centre ray
/// does not hit it first) is not scanned.
pub fn scan_targets(scene: &Scene, st: &Station, s: &ScanSettings, targets: &[V3], radius: f64) -> RawScan {
    let origin = V3::from(st.position);
    let mut all = RawScan::default();
    for (k, c) in targets.iter().enumerate() {
        let to = c - origin;
        let range = to.norm();
        if range > s.max_range || range <= radius {
            continue;
        }
        let d = to / range;
        let first = scene.bvh.first_hit(origin, d, s.max_range);
        if first.is_none_or(|h| scene.tri_label[h.id as usize] != label::TARGET || h.t > range) {
            continue;
        }
        let half = (radius / range).asin().to_degrees() * 1.5;
        let w = Window::around(d, half, (TARGET_SPACING / range).to_degrees());
        let part = scan_window(scene, st, s, &w, |c, r, rows| {
            Rng::stream(s.seed, 0x7A26, ((st.index as u64) << 40) | ((k as u64) << 24) | (c * rows + r) as u64)
        });
        all.append(part);
    }
    all
}

/// Scans one window; `rng(col, row, rows)` gives every ray its own random stream.
fn scan_window(
    scene: &Scene,
    st: &Station,
    s: &ScanSettings,
    w: &Window,
    rng: impl Fn(usize, usize, usize) -> Rng + Sync,
) -> RawScan {
    let (cols, rows) = (w.cols, w.rows);
    let origin = V3::from(st.position);
    // Pass 1: first returns on the whole grid (a column is one turn of the scanner's mirror).
    let returns: Vec<Vec<Option<Return>>> = (0..cols)
        .into_par_iter()
        .map(|c| {
            (0..rows)
                .map(|r| {
                    let hit = scene.bvh.first_hit(origin, w.direction(c, r), s.max_range)?;
                    Some(Return { range: hit.t, tri: hit.id })
                })
                .collect()
        })
        .collect();
    // Pass 2: turn returns into measured points, which needs the neighbours for mixed pixels.
    let columns: Vec<RawScan> = (0..cols)
        .into_par_iter()
        .map(|c| {
            let mut out = RawScan::default();
            for r in 0..rows {
                let Some(ret) = returns[c][r] else { continue };
                let neighbours = [returns[c].get(r + 1).copied().flatten(), returns.get(c + 1).and_then(|col| col[r])];
                let mut rng = rng(c, r, rows);
                if let Some((p, lab, int)) = measure(scene, st, s, w.direction(c, r), ret, &neighbours, &mut rng) {
                    out.points.push(p);
                    out.labels.push(lab);
                    out.intensity.push(int);
                }
            }
            out
        })
        .collect();
    let mut all = RawScan::default();
    for col in columns {
        all.append(col);
    }
    all.rays = (cols * rows) as u64;
    all
}

/// The measured point of one return: noisy range, or a mixed pixel, or an outlier; `None` if the
/// return falls in the missing region.
fn measure(
    scene: &Scene,
    st: &Station,
    s: &ScanSettings,
    d: V3,
    ret: Return,
    neighbours: &[Option<Return>; 2],
    rng: &mut Rng,
) -> Option<(V3, u8, f32)> {
    let origin = V3::from(st.position);
    let true_label = scene.tri_label[ret.tri as usize];
    if let (Some([x0, x1, y0, y1]), label::GIRDER) = (s.missing, true_label) {
        let p = s.plan.unbend(origin + d * ret.range);
        if p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1 {
            return None;
        }
    }
    let (u_outlier, u_mixed) = (rng.uniform(), rng.uniform());
    let (range, lab) = if u_outlier < s.outliers {
        (rng.range(1.0, ret.range), label::OUTLIER)
    } else {
        // A depth jump onto another element or across a crease is an edge; a jump along one smooth
        // surface seen at grazing incidence (terrain far away) is not.
        let normal = scene.tri_normal[ret.tri as usize];
        let edge = neighbours.iter().flatten().find(|n| {
            let other = n.tri as usize;
            (n.range - ret.range).abs() > EDGE_JUMP
                && (scene.tri_label[other] != true_label || scene.tri_normal[other].dot(&normal).abs() < CREASE_COS)
        });
        match edge {
            Some(n) if u_mixed < s.mixed_pixels => (ret.range + rng.uniform() * (n.range - ret.range), label::MIXED),
            _ => {
                let sigma = s.noise_base + s.noise_ppm * 1e-6 * ret.range;
                (ret.range + sigma * rng.normal(), true_label)
            }
        }
    };
    let cos = scene.tri_normal[ret.tri as usize].dot(&d).abs();
    let reflect = label::reflectivity(true_label);
    let intensity = (reflect * (0.3 + 0.7 * cos) * (-ret.range / 400.0).exp() + 0.02 * rng.normal()).clamp(0.0, 1.0);
    Some((origin + d * range, lab, intensity as f32))
}

/// Hits per station at a coarse step, to choose the step that gives about a wanted point count.
pub fn step_for_points(scene: &Scene, stations: &[Station], s: &ScanSettings, points: u64) -> f64 {
    const PROBE_STEP: f64 = 0.5;
    let probe = ScanSettings { step_deg: PROBE_STEP, ..s.clone() };
    let hits: usize = stations.iter().map(|st| scan(scene, st, &probe).points.len()).sum();
    // Points scale with 1/step² on a fixed window.
    PROBE_STEP * (hits.max(1) as f64 / points.max(1) as f64).sqrt()
}
