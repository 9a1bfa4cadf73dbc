//! The phenomena of field scans that the reference-style survey lacks (`asbuilt synth --field`, or one
//! flag each): full-dome stations over a wide valley whose slopes rise towards the deck ends, porous
//! shrubs round pier feet and the foundation, twin walls close together on the foundation, a van parked
//! near a pier, and (with `--density`) sparse scans.
//!
//! Each phenomenon turns into parameters of the [`BridgeParams`] (so truth.json records what was drawn
//! and a custom bridge can set them by hand); every drawn quantity comes from its own seeded stream
//! ([`Rng::stream`]), so switching one phenomenon on leaves the others' draws, and a survey with none
//! of them on, exactly as before. Ranges are relative to the bridge where the quantity scales with it
//! (valley extent and rise, wall sizes on the foundation) and physical where it does not (leaf sizes and
//! density, a van's size, instrument heights), wide enough to cover what independent simulators draw.

use super::bridge::{self, BridgeParams, Dome, Shrubs, Valley};
use super::mesh::{Mesh, V3};
use super::rng::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Which field phenomena a survey has (all off: the reference-style survey).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Phenomena {
    /// Full-dome stations to full range (uncropped station clouds; the merged scan is cropped to the
    /// region of interest, [`ROI_MARGIN`] round the deck).
    pub dome: bool,
    /// A wide valley rising towards and beyond the deck ends ([`Valley`]).
    pub valley: bool,
    /// Porous shrubs round pier feet and the foundation and scattered nearby ([`Shrubs`]).
    pub shrubs: bool,
    /// The piers on the foundation become two walls across the axis, close together, flaring upward.
    pub twin_walls: bool,
    /// A van parked under the deck near a pier (instead of the preset's van).
    pub van: bool,
}

impl Phenomena {
    /// Every phenomenon on: `asbuilt synth --field`.
    pub const ALL: Phenomena = Phenomena { dome: true, valley: true, shrubs: true, twin_walls: true, van: true };

    /// Whether every phenomenon is off (the survey as the preset defines it).
    pub fn is_off(&self) -> bool {
        *self == Phenomena::default()
    }
}

/// The region of interest round the deck footprint, m: what a surveyor crops the merged scan to, and
/// what a model of the site must cover (issue 22: deck footprint + 15 m).
pub const ROI_MARGIN: f64 = 15.0;

/// The region of interest `[x0, x1, y0, y1]` (straight design frame) the merged scan is cropped to:
/// with full-dome stations only (aimed windows see little beyond it anyway).
pub fn roi(p: &BridgeParams) -> Option<[f64; 4]> {
    p.stations.dome.as_ref().map(|_| {
        let m = ROI_MARGIN;
        [-m, p.length + m, -(p.section.half_width + m), p.section.half_width + m]
    })
}

// Seeded streams, one per phenomenon.
const VALLEY: u64 = 0xF1E1_0001;
const TWIN: u64 = 0xF1E1_0002;
const VAN: u64 = 0xF1E1_0003;
const SHRUBS: u64 = 0xF1E1_0004;
/// Station layout of full-dome surveys (used by the scanner's layout).
pub const DOME: u64 = 0xF1E1_0005;

/// Half the diagonal of the van's 4.8 × 1.9 m plan: the circle it needs whatever its heading.
const VAN_HALF_DIAGONAL: f64 = 2.6;

/// Turns the phenomena into bridge parameters, drawn under `seed`.
pub fn apply(p: &mut BridgeParams, f: &Phenomena, seed: u64) {
    if f.twin_walls {
        twin_walls(p, seed);
    }
    if f.valley {
        valley(p, seed);
    }
    if f.dome {
        let g = p.stations.ground_offset;
        // Instrument heights of a tripod set-up; the elevation window of a full-dome scanner (the
        // tripod and base hide the steepest 30° below).
        p.stations.dome = Some(Dome {
            ground_offset: [1.2 * g, 3.0 * g],
            instrument_height: [1.5, 1.8],
            elevation_deg: [-60.0, 90.0],
        });
    }
    if f.van {
        van(p, seed);
    }
    if f.shrubs {
        // Scattered shrubs keep clear of the nearest possible ground station (3 m: a set-up needs room).
        let spread = match &p.stations.dome {
            Some(d) => ROI_MARGIN.min(d.ground_offset[0] - 3.0),
            None => ROI_MARGIN.min(p.stations.ground_offset - 3.0),
        }
        .max(0.0);
        p.clutter.shrubs = Some(Shrubs {
            per_pier: [2, 4],
            foundation: [3, 5],
            scattered: [8, 16],
            spread,
            radius: [0.4, 1.6],
            leaf_area_density: [1.5, 3.0],
            leaf_size: [0.05, 0.1],
        });
        p.clutter.bushes_per_pier = 0;
    }
}

/// The valley: its rise at the deck ends a share of the clearance under them, its extent a few bridge
/// lengths (a scanner at full range sees it all), mounds up to 7 % of the clearance high and 5–25 % of the
/// length wide.
fn valley(p: &mut BridgeParams, seed: u64) {
    let mut rng = Rng::stream(seed, VALLEY, 0);
    let l = p.length;
    let t = &mut p.terrain;
    let clearance = p.section.soffit(0.0).min(p.section.soffit(l)) - t.base;
    let rise = clearance * rng.range(0.2, 0.45);
    let flattening = rng.range(0.1, 0.2);
    t.margin_along = l * rng.range(1.1, 1.4);
    t.half_width = l * rng.range(1.4, 1.8);
    let n = 6 + rng.below(7);
    let bumps = (0..n)
        .map(|_| {
            [
                rng.range(-t.margin_along, l + t.margin_along),
                rng.range(-t.half_width, t.half_width),
                clearance * rng.range(-0.07, 0.07),
                l * rng.range(0.05, 0.25),
            ]
        })
        .collect();
    let ripple = [rng.range(0.02, 0.1), rng.range(10.0, 25.0), rng.range(0.0, PI), rng.range(0.0, TAU)];
    let pads = p
        .footings
        .iter()
        .map(|f| [f.station(), f.offset(), f.plan_radius() + rng.range(0.5, 1.5), rng.range(3.0, 8.0)])
        .collect();
    t.valley = Some(Valley { length: l, rise, flattening, cross_slope: rng.range(-0.03, 0.03), bumps, ripple, pads });
}

/// The piers on the foundation become two walls across the axis, one each side of its centre, with a
/// gap of about half the foundation radius between them, flaring across the axis towards the girder
/// (reference-style bridges only: a multi-span layout draws its own twin walls).
fn twin_walls(p: &mut BridgeParams, seed: u64) {
    // A layout's supports have their own twin-wall kind; replacing their piers would break its numbering.
    if !p.supports.is_empty() {
        return;
    }
    let Some(bridge::Footing::Cylinder(f)) = p.footings.first().cloned() else { return };
    let on: Vec<usize> = (0..p.piers.len()).filter(|&k| p.piers[k].on_foundation()).collect();
    if on.len() < 2 {
        return;
    }
    let mut rng = Rng::stream(seed, TWIN, 0);
    let r = f.radius;
    let thick = r * rng.range(0.29, 0.36);
    let gap = r * rng.range(0.45, 0.58);
    let centre = (gap + thick) / 2.0;
    let outer = gap / 2.0 + thick;
    // The bottom corners stay on the foundation top (5 % inside its edge)…
    let fits = 2.0 * 0.95 * (r * r - outer * outer).max(0.0).sqrt();
    let bottom = (r * rng.range(1.1, 1.4)).min(fits);
    // …and the top under the bottom flange, clear of its fillets.
    let flange = [f.station - outer, f.station + outer]
        .map(|s| p.section.sharp_points(s)[0][0])
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let top = (bottom * rng.range(1.2, 1.9)).min(1.8 * flange).max(bottom);
    let exponent = rng.range(1.5, 2.5);
    let wall = |station: f64| {
        bridge::Pier::Rect(bridge::PierParams {
            station,
            offset: f.offset,
            along: [thick; 2],
            across: [bottom, top],
            on_foundation: true,
            flare_exponent: Some(exponent),
        })
    };
    let (first, second) = (on[0], on[1]);
    p.piers[first] = wall(f.station - centre);
    p.piers[second] = wall(f.station + centre);
    let drop: Vec<usize> = on[2..].to_vec();
    let mut k = 0;
    p.piers.retain(|_| {
        k += 1;
        !drop.contains(&(k - 1))
    });
}

/// Plan circles `(x, y, radius)` of every pier foot and the foundation: what a van or shrub keeps clear
/// of (a pier's circle is its widest plan section's).
fn obstacles(p: &BridgeParams) -> Vec<(f64, f64, f64)> {
    let piers = p.piers.iter().map(|q| (q.station(), q.offset(), q.plan_radius()));
    piers.chain(p.footings.iter().map(|f| (f.station(), f.offset(), f.plan_radius()))).collect()
}

/// A van 1–6 m from a pier or the foundation, under the deck, at any heading, clear of every support.
fn van(p: &mut BridgeParams, seed: u64) {
    let mut rng = Rng::stream(seed, VAN, 0);
    let hosts = obstacles(p);
    for _ in 0..256 {
        let (hx, hy, hr) = hosts[rng.below(hosts.len())];
        let a = rng.range(0.0, TAU);
        let d = hr + VAN_HALF_DIAGONAL + rng.range(1.0, 6.0);
        let (x, y) = (hx + d * a.cos(), hy + d * a.sin());
        let heading = rng.range(0.0, 360.0);
        let under = y.abs() + VAN_HALF_DIAGONAL <= p.section.half_width
            && x >= VAN_HALF_DIAGONAL
            && x <= p.length - VAN_HALF_DIAGONAL;
        let clear = hosts.iter().all(|&(ox, oy, or)| (x - ox).hypot(y - oy) >= or + VAN_HALF_DIAGONAL + 0.5);
        if under && clear {
            p.clutter.van = Some([x, y, heading]);
            p.clutter.vehicle = false;
            return;
        }
    }
}

/// The van of [`ClutterParams::van`](bridge::ClutterParams::van): body, cabin and four wheels, turned to
/// its heading, standing on the lowest ground under its wheels.
pub fn van_mesh(p: &BridgeParams) -> Mesh {
    let Some([x, y, heading]) = p.clutter.van else { return Mesh::default() };
    let (s, c) = heading.to_radians().sin_cos();
    let wheels = [(-1.6, -0.7), (1.6, -0.7), (-1.6, 0.7), (1.6, 0.7)];
    let at = |dx: f64, dy: f64| (x + c * dx - s * dy, y + s * dx + c * dy);
    let g = wheels
        .iter()
        .map(|&(dx, dy)| at(dx, dy))
        .map(|(wx, wy)| p.terrain.height(wx, wy))
        .fold(f64::INFINITY, f64::min);
    let mut m = Mesh::cuboid(V3::new(-2.4, -0.95, g + 0.35), V3::new(2.4, 0.95, g + 1.4));
    m.append(&Mesh::cuboid(V3::new(-2.4, -0.9, g + 1.4), V3::new(0.6, 0.9, g + 2.1)));
    for (dx, dy) in wheels {
        m.append(&Mesh::cuboid(V3::new(dx - 0.33, dy - 0.12, g - 0.05), V3::new(dx + 0.33, dy + 0.12, g + 0.6)));
    }
    let m = m.map(|v| {
        let (wx, wy) = at(v.x, v.y);
        V3::new(wx, wy, v.z)
    });
    p.plan().bend_mesh(m)
}

/// Every shrub of [`ClutterParams::shrubs`](bridge::ClutterParams::shrubs), drawn under `seed`: against
/// the faces of the piers standing on the ground, round the foundation, and scattered nearby.
pub fn shrubs_mesh(p: &BridgeParams, seed: u64) -> Mesh {
    let Some(sh) = &p.clutter.shrubs else { return Mesh::default() };
    let mut rng = Rng::stream(seed, SHRUBS, 0);
    let mut m = Mesh::default();
    let count = |r: [usize; 2], rng: &mut Rng| r[0] + rng.below(r[1] - r[0] + 1);
    // A crown of radius r whose edge lies `out` from a face at (x, y) with outward normal (nx, ny):
    // from a little inside the face (hidden in the concrete) to half a radius clear of it.
    for q in p.piers.iter().filter(|q| !q.on_foundation()) {
        let (station, offset) = (q.station(), q.offset());
        // A column's foot stands in for its square of the same width.
        let (a, b) = match q {
            bridge::Pier::Rect(r) => (r.along[0] / 2.0, r.across[0] / 2.0),
            bridge::Pier::Column(c) => (c.radius[0], c.radius[0]),
        };
        for _ in 0..count(sh.per_pier, &mut rng) {
            let r = rng.range(sh.radius[0], sh.radius[1]);
            // A point on the foot's perimeter, uniform by length.
            let u = rng.range(0.0, 4.0 * (a + b));
            let (fx, fy, nx, ny) = if u < 2.0 * a {
                (u - a, -b, 0.0, -1.0)
            } else if u < 2.0 * (a + b) {
                (a, u - 2.0 * a - b, 1.0, 0.0)
            } else if u < 4.0 * a + 2.0 * b {
                (a - (u - 2.0 * a - 2.0 * b), b, 0.0, 1.0)
            } else {
                (-a, b - (u - 4.0 * a - 2.0 * b), -1.0, 0.0)
            };
            let out = r * rng.range(0.9, 1.5);
            m.append(&shrub(p, sh, station + fx + nx * out, offset + fy + ny * out, r, &mut rng));
        }
    }
    for f in &p.footings {
        for _ in 0..count(sh.foundation, &mut rng) {
            let r = rng.range(sh.radius[0], sh.radius[1]);
            let a = rng.range(0.0, TAU);
            let d = f.plan_radius() + r * rng.range(0.9, 1.5);
            m.append(&shrub(p, sh, f.station() + d * a.cos(), f.offset() + d * a.sin(), r, &mut rng));
        }
    }
    let supports = obstacles(p);
    let van = p.clutter.van.map(|[x, y, _]| (x, y, VAN_HALF_DIAGONAL));
    let n = count(sh.scattered, &mut rng);
    let mut placed = 0;
    for _ in 0..20 * n {
        if placed == n {
            break;
        }
        let r = rng.range(sh.radius[0], sh.radius[1]);
        let x = rng.range(-sh.spread, p.length + sh.spread);
        let y = rng.range(-1.0, 1.0) * (p.section.half_width + sh.spread - r);
        // Scattered shrubs stand in the open: clear of supports and the van.
        if supports.iter().chain(&van).any(|&(ox, oy, or)| (x - ox).hypot(y - oy) < or + r + 0.5) {
            continue;
        }
        m.append(&shrub(p, sh, x, y, r, &mut rng));
        placed += 1;
    }
    p.plan().bend_mesh(m)
}

/// One shrub with its crown centred over (x, y): leaf facets filling an ellipsoid of plan radius `r`
/// (about as tall as wide, its lower part in the ground), and a few stems.
fn shrub(p: &BridgeParams, sh: &Shrubs, x: f64, y: f64, r: f64, rng: &mut Rng) -> Mesh {
    let ground = p.terrain.height(x, y);
    let c = r * rng.range(0.6, 1.0);
    let centre = V3::new(x, y, ground + c * rng.range(0.2, 0.6));
    let lad = rng.range(sh.leaf_area_density[0], sh.leaf_area_density[1]);
    let leaf = rng.range(sh.leaf_size[0], sh.leaf_size[1]);
    let leaf_area = 3f64.sqrt() / 4.0 * leaf * leaf;
    let volume = 4.0 / 3.0 * PI * r * r * c;
    let leaves = (lad * volume / leaf_area).round() as usize;
    let mut m = Mesh::default();
    let mut made = 0;
    // Rejection sampling of the ellipsoid; leaves under the ground are not grown.
    while made < leaves {
        let d = V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        if d.norm_squared() > 1.0 {
            continue;
        }
        let at = centre + V3::new(d.x * r, d.y * r, d.z * c);
        made += 1;
        if at.z < p.terrain.height(at.x, at.y) + 0.02 {
            continue;
        }
        let n = V3::from(rng.unit_vector());
        let u = n.cross(&if n.x.abs() < 0.9 { V3::x() } else { V3::y() }).normalize();
        let v = n.cross(&u);
        let turn = rng.range(0.0, TAU);
        let base = m.vertices.len() as u32;
        for k in 0..3 {
            let a = turn + k as f64 * TAU / 3.0;
            m.vertices.push(at + (u * a.cos() + v * a.sin()) * (leaf / 3f64.sqrt()));
        }
        m.triangles.push([base, base + 1, base + 2]);
    }
    // Stems: thin posts from the ground into the crown.
    for _ in 0..2 + rng.below(3) {
        let (sx, sy) = (x + rng.range(-0.3, 0.3) * r, y + rng.range(-0.3, 0.3) * r);
        let w = rng.range(0.01, 0.02);
        let g = p.terrain.height(sx, sy);
        m.append(&Mesh::cuboid(V3::new(sx - w, sy - w, g - 0.05), V3::new(sx + w, sy + w, centre.z + 0.3 * c)));
    }
    m
}
