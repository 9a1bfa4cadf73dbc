//! The parametric bridge: parameters and presets, the sharp (truth) geometry of every element, and the
//! filleted solids the scanner sees.
//!
//! Local frame: `x` along the bridge axis from its start (the *station*), `y` to the left, `z` up, all in
//! metres; [`Placement`] puts it at projected coordinates. The girder cross-section has the 9
//! intersection points of the reference workflow (figures.md, Figure 4.3), numbered around the section:
//! 1 bottom-flange/web, 2 web/cantilever underside, 3 cantilever underside/edge, 4 edge/deck top, 5 crown,
//! 6–9 the mirror of 4–1 (IP 1–4 on the left, +y, side).

use super::mesh::{Mesh, V3};
use super::plan::PlanCurve;
use super::rng::Rng;
use serde::{Deserialize, Serialize};

/// Where the local frame sits in the world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// World coordinates (E, N, H) of local (0, 0, 0): the start of the axis at datum height.
    pub origin: [f64; 3],
    /// Bearing of the bridge axis (+x), degrees clockwise from grid north.
    pub azimuth_deg: f64,
}

impl Placement {
    fn axes(&self) -> ([f64; 2], [f64; 2]) {
        let (s, c) = self.azimuth_deg.to_radians().sin_cos();
        ([s, c], [-c, s]) // along the axis, and to its left
    }
    /// World (E, N, H) of a local point.
    pub fn to_world(&self, p: &V3) -> [f64; 3] {
        let (d, n) = self.axes();
        let o = self.origin;
        [o[0] + p.x * d[0] + p.y * n[0], o[1] + p.x * d[1] + p.y * n[1], o[2] + p.z]
    }
    /// Local coordinates of a world point (the inverse of [`Placement::to_world`]).
    pub fn to_local(&self, w: [f64; 3]) -> V3 {
        let (d, n) = self.axes();
        let (e, no) = (w[0] - self.origin[0], w[1] - self.origin[1]);
        V3::new(e * d[0] + no * d[1], e * n[0] + no * n[1], w[2] - self.origin[2])
    }
}

/// The box-girder cross-section and how its depth varies along the span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SectionParams {
    /// Half the deck width (IP4 / IP6 at ±half_width).
    pub half_width: f64,
    /// Height of the crown (IP5).
    pub crown_height: f64,
    /// Cross fall of the deck top from the crown to the edges (m/m).
    pub cross_slope: f64,
    /// Height of the cantilever edge face (IP3–IP4).
    pub edge_depth: f64,
    /// How much lower the cantilever underside is at the web (IP2) than at the edge (IP3).
    pub cantilever_drop: f64,
    /// Offset of the web top (IP2) from the axis.
    pub web_top_half: f64,
    /// Web inclination: horizontal inward run per metre of drop.
    pub web_batter: f64,
    /// Depth from crown to soffit away from the haunch.
    pub depth_min: f64,
    /// Depth from crown to soffit at a haunch peak (over an interior support).
    pub depth_max: f64,
    /// Stations of the deepest sections, one per haunch (over each interior support); none for a girder of
    /// constant depth `depth_min`. One peak is written as a bare number, as files before multi-span
    /// layouts hold it.
    #[serde(rename = "depth_peak", with = "super::one_or_many")]
    pub depth_peaks: Vec<f64>,
    /// Distance from a peak over which the depth falls parabolically to `depth_min`.
    pub haunch_length: f64,
}

impl SectionParams {
    /// Girder depth at station `s`: the deepest of the haunches there, each a parabola with its vertex
    /// `haunch_length` from its peak (so every interior support is a local maximum of the depth, and
    /// neighbouring haunches that overlap meet at a kink rather than adding up).
    pub fn depth(&self, s: f64) -> f64 {
        let haunch = |peak: &f64| {
            let u = ((s - peak).abs() / self.haunch_length).min(1.0);
            self.depth_min + (self.depth_max - self.depth_min) * (1.0 - u) * (1.0 - u)
        };
        self.depth_peaks.iter().map(haunch).fold(self.depth_min, f64::max)
    }

    /// The 9 sharp intersection points `(y, z)` at station `s`, IP1 first.
    pub fn sharp_points(&self, s: f64) -> [[f64; 2]; 9] {
        let hw = self.half_width;
        let z5 = self.crown_height;
        let z4 = z5 - self.cross_slope * hw;
        let z3 = z4 - self.edge_depth;
        let z2 = z3 - self.cantilever_drop;
        let z1 = z5 - self.depth(s);
        let y1 = self.web_top_half - self.web_batter * (z2 - z1);
        let left = [[y1, z1], [self.web_top_half, z2], [hw, z3], [hw, z4]];
        let m = |[y, z]: [f64; 2]| [-y, z];
        [left[0], left[1], left[2], left[3], [0.0, z5], m(left[3]), m(left[2]), m(left[1]), m(left[0])]
    }

    /// Height of the soffit (bottom flange underside) at station `s`.
    pub fn soffit(&self, s: f64) -> f64 {
        self.crown_height - self.depth(s)
    }

    /// Height of the deck top at offset `y`.
    pub fn deck_top(&self, y: f64) -> f64 {
        self.crown_height - self.cross_slope * y.abs().min(self.half_width)
    }
}

/// A rectangular pier column; its sides are parallel to the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierParams {
    /// Station of the centre along the axis, m.
    pub station: f64,
    /// Offset of the centre to the left of the axis, m.
    pub offset: f64,
    /// Size along the axis at the bottom and at the top (equal for a constant section).
    pub along: [f64; 2],
    /// Size across the axis at the bottom and at the top.
    pub across: [f64; 2],
    /// Stands on the foundation (else on the terrain, embedded below it).
    pub on_foundation: bool,
    /// Exponent `e` of the flare law `size = bottom + (top − bottom)·tᵉ` (none: 2, the quadratic flare of
    /// the reference's mid piers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flare_exponent: Option<f64>,
}

/// A circular pier column, vertical, straight or tapered (the radius changes linearly with height).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnParams {
    /// Station of the centre along the axis, m.
    pub station: f64,
    /// Offset of the centre to the left of the axis, m.
    pub offset: f64,
    /// Radius at the bottom and at the top (the soffit); equal for a straight column.
    pub radius: [f64; 2],
    /// Stands on its support's footing (else on the terrain, embedded below it).
    pub on_foundation: bool,
}

/// A pier: a rectangular wall or column (as in the reference) or a circular column. Written as the
/// variant's own fields, so files of rectangular piers read and write as before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Pier {
    /// A rectangular wall or column.
    Rect(PierParams),
    /// A circular column.
    Column(ColumnParams),
}

/// The cylindrical foundation (the turntable of a swivel-built bridge in the reference).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundationParams {
    /// Station of the centre along the axis, m.
    pub station: f64,
    /// Offset of the centre to the left of the axis, m.
    pub offset: f64,
    /// Radius, m.
    pub radius: f64,
    /// Full height of the cylinder, m, of which `embed` is below the terrain.
    pub height: f64,
    /// How deep the cylinder reaches below the terrain at its centre, m.
    pub embed: f64,
}

/// A rectangular spread footing: a box whose plan sides are parallel and square to the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PadParams {
    /// Station of the centre along the axis, m.
    pub station: f64,
    /// Offset of the centre to the left of the axis, m.
    pub offset: f64,
    /// Plan size along the axis, m.
    pub length: f64,
    /// Plan size across the axis, m.
    pub width: f64,
    /// Full height of the box, m, of which `embed` is below the terrain at its centre.
    pub height: f64,
    /// How deep the box reaches below the terrain at its centre, m.
    pub embed: f64,
}

/// A footing under a support's piers: a cylinder or a rectangular pad. Written as the variant's own
/// fields, so files with the one cylindrical foundation read and write as before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Footing {
    /// A vertical cylinder.
    Cylinder(FoundationParams),
    /// A rectangular pad.
    Pad(PadParams),
}

/// One support of a multi-span layout ([`super::layout`]): where it stands, what kind of pier and footing
/// it has, and which of the bridge's piers and footings are its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Support {
    /// Station of the support's centre line.
    pub station: f64,
    /// What stands on the support.
    pub pier_kind: super::layout::PierKind,
    /// What its piers stand on.
    pub footing_kind: super::layout::FootingKind,
    /// 1-based numbers of its piers (`pier_k`).
    pub piers: Vec<usize>,
    /// Its footing: an index into [`BridgeParams::footings`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footing: Option<usize>,
}

/// A smooth terrain height field: plane plus a gentle undulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainParams {
    /// Terrain extends this far beyond the bridge ends…
    pub margin_along: f64,
    /// …and this far to each side of the axis.
    pub half_width: f64,
    /// Height of the terrain plane at the local origin, m.
    pub base: f64,
    /// Rise of the plane per metre along the axis (m/m).
    pub slope_along: f64,
    /// Rise of the plane per metre to the left of the axis (m/m).
    pub slope_across: f64,
    /// Amplitude of the undulation, m.
    pub amplitude: f64,
    /// Wavelength of the undulation along the axis, m (across it 1/0.7 times as long).
    pub wavelength: f64,
    /// Grid cell of the terrain mesh.
    pub cell: f64,
    /// A valley the bridge crosses instead of the plane and undulation ([`Valley`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valley: Option<Valley>,
}

/// A valley across the bridge (`asbuilt synth --valley`): the ground is lowest at mid-length and rises
/// towards both deck ends and on beyond them, as the slopes of a valley a viaduct spans do, with a cross
/// fall, gaussian mounds and hollows, a short ripple, and a flat pad round each footing.
///
/// Height above `base`: `rise·ξ²(1+k)/(1+kξ²) + cross_slope·y + Σ bumps + ripple`, with
/// `ξ = (x − L/2)/(L/2)` (so exactly `rise` at the deck ends, growing without bound but ever more slowly,
/// towards `rise·(1+k)/k`, beyond them); inside a pad the ground is the pad centre's height, blended
/// back to the valley with a smoothstep over `pad[3]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Valley {
    /// Bridge length the profile is scaled to (ξ = ±1 at the deck ends).
    pub length: f64,
    /// How much higher the ground is at the deck ends than at mid-length.
    pub rise: f64,
    /// Flattening of the slopes beyond the ends (k above).
    pub flattening: f64,
    /// Rise of the ground per metre to the left of the axis (m/m).
    pub cross_slope: f64,
    /// Gaussian mounds (+) and hollows (−): `[x, y, amplitude, σ]`.
    pub bumps: Vec<[f64; 4]>,
    /// A plane wave `[amplitude, wavelength, direction (rad from +x), phase]`.
    pub ripple: [f64; 4],
    /// Levelled pads `[x, y, radius, blend]`, one round each footing (none without footings); one pad is
    /// written as a bare `[x, y, radius, blend]`, as files of the one-foundation layout hold it.
    #[serde(rename = "pad", with = "super::one_or_many", default)]
    pub pads: Vec<[f64; 4]>,
}

impl Valley {
    fn shape(&self, x: f64, y: f64) -> f64 {
        let xi = (x - self.length / 2.0) / (self.length / 2.0);
        let k = self.flattening;
        let bumps: f64 = self
            .bumps
            .iter()
            .map(|[bx, by, a, s]| a * (-((x - bx).powi(2) + (y - by).powi(2)) / (2.0 * s * s)).exp())
            .sum();
        let [a, wl, dir, ph] = self.ripple;
        let wave = a * (std::f64::consts::TAU * (x * dir.cos() + y * dir.sin()) / wl + ph).sin();
        self.rise * xi * xi * (1.0 + k) / (1.0 + k * xi * xi) + self.cross_slope * y + bumps + wave
    }

    /// Height above the terrain base at local (x, y): the valley, levelled round each pad in turn.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.pads.iter().fold(self.shape(x, y), |h, &[px, py, r, blend]| {
            let centre = self.shape(px, py);
            let t = (((x - px).hypot(y - py) - r) / blend).clamp(0.0, 1.0);
            centre + t * t * (3.0 - 2.0 * t) * (h - centre)
        })
    }
}

impl TerrainParams {
    /// Terrain height at local (x, y), m: the valley when there is one, else plane plus undulation.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        if let Some(v) = &self.valley {
            return self.base + v.height(x, y);
        }
        let k = std::f64::consts::TAU / self.wavelength;
        self.base + self.slope_along * x + self.slope_across * y + self.amplitude * (k * x).sin() * (0.7 * k * y).cos()
    }
}

/// Things that are not the bridge but stand in the scanner's way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClutterParams {
    /// Railings (posts and rails) along both deck edges.
    pub railings: bool,
    /// Distance between railing posts, m.
    pub post_spacing: f64,
    /// Height of the top rail above the deck, m.
    pub rail_height: f64,
    /// Lamp posts on both deck edges every this many metres (0: none).
    pub lamp_spacing: f64,
    /// Height of the lamp posts above the deck, m.
    pub lamp_height: f64,
    /// Bushes around every pier bottom (or the foundation).
    pub bushes_per_pier: usize,
    /// A van parked under the first span.
    pub vehicle: bool,
    /// Porous shrubs round pier feet and the foundation and scattered over the ground ([`Shrubs`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shrubs: Option<Shrubs>,
    /// Another van, parked at `[x, y, heading°]` (local frame, heading counter-clockwise from +x) near a
    /// pier (`asbuilt synth --van`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub van: Option<[f64; 3]>,
}

/// Shrubs as a laser sees them: leaves (small facets at random orientations) filling an ellipsoidal
/// crown, and a few stems, so a beam may pass a gap and return from deeper in the shrub or from what is
/// behind it. How far a beam gets follows from the leaf area density (LAD, m² of leaf per m³ of crown):
/// with random leaf orientation, half the leaf area faces the beam, so the mean free path is
/// 1 / (0.5·LAD), about a metre for the 1.5–3 m²/m³ of dense shrubs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shrubs {
    /// Shrubs against each pier that stands on the terrain (count range, drawn per pier).
    pub per_pier: [usize; 2],
    /// Shrubs round the foundation (count range).
    pub foundation: [usize; 2],
    /// Shrubs scattered over the ground near the bridge (count range, within `spread` m of the deck
    /// footprint).
    pub scattered: [usize; 2],
    /// How far from the deck footprint scattered shrubs stand, m.
    pub spread: f64,
    /// Crown radius range, m.
    pub radius: [f64; 2],
    /// Leaf area density range, m²/m³.
    pub leaf_area_density: [f64; 2],
    /// Leaf size (facet side) range, m.
    pub leaf_size: [f64; 2],
}

/// Where the scanner stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationLayout {
    /// Ground stations, split over both sides of the bridge.
    pub ground: usize,
    /// Stations on the deck crown.
    pub deck: usize,
    /// Distance of the ground stations from the deck edge.
    pub ground_offset: f64,
    /// Height of the scanner centre above the ground or deck it stands on, m.
    pub instrument_height: f64,
    /// Elevation window of ground stations, degrees (the upper end is cut to what the structure needs).
    pub ground_elevation_deg: [f64; 2],
    /// Elevation window of deck stations, degrees.
    pub deck_elevation_deg: [f64; 2],
    /// Stations on the ground under the deck, on the axis at mid-span (they see the faces the piers
    /// turn to each other).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub under: usize,
    /// Default angular step of the preset, degrees.
    pub angular_step_deg: f64,
    /// Full-dome set-ups instead of windows aimed at the structure ([`Dome`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dome: Option<Dome>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Full-dome stations (`asbuilt synth --dome`): every set-up scans all round (360° × the elevation
/// window) to the scanner's full range, as a surveyor does who scans a whole site rather than aiming at
/// the structure; ground stations stand at drawn distances from the deck edge and along the bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dome {
    /// Distance of a ground station from the deck edge, m (drawn in this range).
    pub ground_offset: [f64; 2],
    /// Instrument height range, m.
    pub instrument_height: [f64; 2],
    /// Elevation window of every station, degrees.
    pub elevation_deg: [f64; 2],
}

/// Everything that defines a synthetic bridge scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BridgeParams {
    /// Length of the girder along the axis, m.
    pub length: f64,
    /// The girder cross-section and its depth law.
    pub section: SectionParams,
    /// Every pier, numbered in this order (`pier_1` …): support by support along the axis.
    pub piers: Vec<Pier>,
    /// Every footing, support by support (one: the `foundation` of the reference's layout).
    #[serde(rename = "foundation", with = "super::one_or_many", default)]
    pub footings: Vec<Footing>,
    /// The ground.
    pub terrain: TerrainParams,
    /// What stands in the scanner's way.
    pub clutter: ClutterParams,
    /// Where the scanner stands.
    pub stations: StationLayout,
    /// Radius of the rounded corners of girder and piers (the truth's sharp points stay sharp).
    pub fillet_radius: f64,
    /// Spacing of the girder truth sections (and of the girder mesh rings).
    pub section_step: f64,
    /// Spacing of the pier truth sections.
    pub pier_step: f64,
    /// Plan radius of the axis, m: a circular arc turning left (positive) or right (negative); none for a
    /// straight bridge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_radius: Option<f64>,
    /// The supports of a bridge built from a layout ([`super::layout`]), along the axis; none for the
    /// reference-style presets.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<Support>,
}

impl BridgeParams {
    /// The axis in plan, which puts every element of the straight design frame in place.
    pub fn plan(&self) -> PlanCurve {
        PlanCurve::new(self.plan_radius)
    }

    /// The reference bridge's scale (figures.md): 130 m, 33.5 m deck, 3.2–6.7 m deep girder, 6 piers with
    /// the mid-span pair flaring on a 5.5 m cylindrical foundation.
    pub fn dade() -> BridgeParams {
        let end_pier = |station, offset| PierParams {
            station,
            offset,
            along: [2.2; 2],
            across: [5.9; 2],
            on_foundation: false,
            flare_exponent: None,
        };
        let mid_pier = |offset| PierParams {
            station: 65.0,
            offset,
            along: [5.0, 8.0],
            across: [2.2; 2],
            on_foundation: true,
            flare_exponent: None,
        };
        BridgeParams {
            length: 130.0,
            section: SectionParams {
                half_width: 16.75,
                crown_height: 19.0,
                cross_slope: 0.02,
                edge_depth: 0.35,
                cantilever_drop: 0.45,
                web_top_half: 13.0,
                web_batter: 0.25,
                depth_min: 3.2,
                depth_max: 6.7,
                depth_peaks: vec![65.0],
                haunch_length: 55.0,
            },
            piers: [
                end_pier(5.0, 7.0),
                end_pier(5.0, -7.0),
                mid_pier(3.0),
                mid_pier(-3.0),
                end_pier(125.0, 7.0),
                end_pier(125.0, -7.0),
            ]
            .map(Pier::Rect)
            .into(),
            footings: vec![Footing::Cylinder(FoundationParams {
                station: 65.0,
                offset: 0.0,
                radius: 5.5,
                height: 4.0,
                embed: 0.5,
            })],
            terrain: TerrainParams {
                margin_along: 40.0,
                half_width: 62.0,
                base: -1.4,
                slope_along: 0.025,
                slope_across: 0.004,
                amplitude: 0.4,
                wavelength: 40.0,
                cell: 1.0,
                valley: None,
            },
            clutter: ClutterParams {
                railings: true,
                post_spacing: 2.0,
                rail_height: 1.1,
                lamp_spacing: 30.0,
                lamp_height: 8.0,
                bushes_per_pier: 4,
                vehicle: true,
                shrubs: None,
                van: None,
            },
            stations: StationLayout {
                ground: 6,
                deck: 2,
                ground_offset: 20.0,
                instrument_height: 1.5,
                ground_elevation_deg: [-25.0, 80.0],
                deck_elevation_deg: [-40.0, 35.0],
                under: 0,
                angular_step_deg: 0.1,
                dome: None,
            },
            fillet_radius: 0.1,
            section_step: 0.5,
            pier_step: 0.25,
            plan_radius: None,
            supports: Vec::new(),
        }
    }

    /// A 30 m, 2-pier bridge with every element kind, for fast tests.
    pub fn small() -> BridgeParams {
        let pier = |offset| PierParams {
            station: 15.0,
            offset,
            along: [2.4, 3.6],
            across: [1.0; 2],
            on_foundation: true,
            flare_exponent: None,
        };
        BridgeParams {
            length: 30.0,
            section: SectionParams {
                half_width: 6.0,
                crown_height: 10.0,
                cross_slope: 0.02,
                edge_depth: 0.25,
                cantilever_drop: 0.3,
                web_top_half: 4.5,
                web_batter: 0.2,
                depth_min: 1.8,
                depth_max: 3.0,
                depth_peaks: vec![15.0],
                haunch_length: 14.0,
            },
            piers: vec![Pier::Rect(pier(1.2)), Pier::Rect(pier(-1.2))],
            footings: vec![Footing::Cylinder(FoundationParams {
                station: 15.0,
                offset: 0.0,
                radius: 2.5,
                height: 2.0,
                embed: 0.3,
            })],
            terrain: TerrainParams {
                margin_along: 15.0,
                half_width: 24.0,
                base: 0.0,
                slope_along: 0.01,
                slope_across: 0.0,
                amplitude: 0.2,
                wavelength: 20.0,
                cell: 1.0,
                valley: None,
            },
            clutter: ClutterParams {
                railings: true,
                post_spacing: 2.0,
                rail_height: 1.1,
                lamp_spacing: 15.0,
                lamp_height: 6.0,
                bushes_per_pier: 2,
                vehicle: true,
                shrubs: None,
                van: None,
            },
            stations: StationLayout {
                ground: 4,
                deck: 1,
                ground_offset: 8.0,
                instrument_height: 1.5,
                ground_elevation_deg: [-25.0, 80.0],
                deck_elevation_deg: [-40.0, 35.0],
                under: 0,
                angular_step_deg: 0.25,
                dome: None,
            },
            fillet_radius: 0.1,
            section_step: 0.5,
            pier_step: 0.25,
            plan_radius: None,
            supports: Vec::new(),
        }
    }

    /// The footing pier `pier` stands on: its support's, the one nearest in plan; none when it stands on
    /// the terrain.
    pub fn footing_of(&self, pier: &Pier) -> Option<&Footing> {
        let (x, y) = (pier.station(), pier.offset());
        let distance = |f: &&Footing| (f.station() - x).hypot(f.offset() - y);
        let nearest = self.footings.iter().min_by(|a, b| distance(a).total_cmp(&distance(b)));
        nearest.filter(|_| pier.on_foundation())
    }

    /// Bottom of a pier's solid: its footing's top, or below the lowest terrain under its footprint.
    pub fn pier_bottom(&self, p: &Pier) -> f64 {
        match self.footing_of(p) {
            Some(f) => self.footing_bottom(f) + f.height(),
            None => {
                p.foot().iter().map(|[x, y]| self.terrain.height(*x, *y)).fold(f64::INFINITY, f64::min) - PIER_EMBED
            }
        }
    }

    /// Bottom of a footing: `embed` below the terrain at its centre.
    pub fn footing_bottom(&self, f: &Footing) -> f64 {
        self.terrain.height(f.station(), f.offset()) - f.embed()
    }
}

/// How deep a terrain-standing pier reaches below the lowest ground under it.
const PIER_EMBED: f64 = 0.5;
/// How far a pier solid reaches up into the girder above the soffit, so no gap shows between them.
const PIER_INTO_GIRDER: f64 = 0.3;
/// Arc segments per filleted corner.
const FILLET_SEGMENTS: usize = 6;

impl PierParams {
    /// Plan size (along, across) at height fraction `t` of the pier: a quadratic flare, so the change
    /// quickens towards the top as on the reference's mid-span piers.
    pub fn size_at(&self, t: f64) -> [f64; 2] {
        let w = match self.flare_exponent {
            Some(e) => t.max(0.0).powf(e),
            None => t * t,
        };
        let f = |v: [f64; 2]| v[0] + (v[1] - v[0]) * w;
        [f(self.along), f(self.across)]
    }
    /// The 4 sharp corners `(x, y)` at height fraction `t`, counter-clockwise from (−along, −across).
    pub fn corners_at(&self, t: f64) -> [[f64; 2]; 4] {
        let [a, b] = self.size_at(t).map(|v| v / 2.0);
        let (x, y) = (self.station, self.offset);
        [[x - a, y - b], [x + a, y - b], [x + a, y + b], [x - a, y + b]]
    }
}

impl ColumnParams {
    /// Radius at height fraction `t` (0 at the bottom, 1 at the soffit): linear.
    pub fn radius_at(&self, t: f64) -> f64 {
        self.radius[0] + (self.radius[1] - self.radius[0]) * t
    }
}

/// Points round a column's foot the terrain is sampled at (every 30°).
const COLUMN_FOOT_SAMPLES: usize = 12;

impl Pier {
    /// Station of the pier's centre along the axis, m.
    pub fn station(&self) -> f64 {
        match self {
            Pier::Rect(q) => q.station,
            Pier::Column(c) => c.station,
        }
    }
    /// Offset of the pier's centre to the left of the axis, m.
    pub fn offset(&self) -> f64 {
        match self {
            Pier::Rect(q) => q.offset,
            Pier::Column(c) => c.offset,
        }
    }
    /// Whether it stands on its support's footing (else on the terrain).
    pub fn on_foundation(&self) -> bool {
        match self {
            Pier::Rect(q) => q.on_foundation,
            Pier::Column(c) => c.on_foundation,
        }
    }
    /// Plan points of the pier's foot (local x, y): the 4 corners of a rectangle, points round a circle.
    pub fn foot(&self) -> Vec<[f64; 2]> {
        match self {
            Pier::Rect(q) => {
                let (a, b) = (q.along[0] / 2.0, q.across[0] / 2.0);
                [(-a, -b), (a, -b), (a, b), (-a, b)].map(|(dx, dy)| [q.station + dx, q.offset + dy]).into()
            }
            Pier::Column(c) => (0..COLUMN_FOOT_SAMPLES)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / COLUMN_FOOT_SAMPLES as f64;
                    [c.station + c.radius[0] * a.cos(), c.offset + c.radius[0] * a.sin()]
                })
                .collect(),
        }
    }
    /// Half the pier's size along the axis where it meets the girder.
    pub fn half_along_top(&self) -> f64 {
        match self {
            Pier::Rect(q) => q.size_at(1.0)[0] / 2.0,
            Pier::Column(c) => c.radius[1],
        }
    }
    /// Radius of the smallest plan circle about the axis holding the pier at every height.
    pub fn plan_radius(&self) -> f64 {
        match self {
            Pier::Rect(q) => q.along[0].max(q.along[1]).hypot(q.across[0].max(q.across[1])) / 2.0,
            Pier::Column(c) => c.radius[0].max(c.radius[1]),
        }
    }
    /// Whether it is a circular column.
    pub fn is_column(&self) -> bool {
        matches!(self, Pier::Column(_))
    }
    /// The rectangular pier's parameters; none for a column.
    pub fn as_rect(&self) -> Option<&PierParams> {
        match self {
            Pier::Rect(q) => Some(q),
            Pier::Column(_) => None,
        }
    }
}

impl Footing {
    /// Station of the footing's centre along the axis, m.
    pub fn station(&self) -> f64 {
        match self {
            Footing::Cylinder(c) => c.station,
            Footing::Pad(q) => q.station,
        }
    }
    /// Offset of the footing's centre to the left of the axis, m.
    pub fn offset(&self) -> f64 {
        match self {
            Footing::Cylinder(c) => c.offset,
            Footing::Pad(q) => q.offset,
        }
    }
    /// Full height, m.
    pub fn height(&self) -> f64 {
        match self {
            Footing::Cylinder(c) => c.height,
            Footing::Pad(q) => q.height,
        }
    }
    /// How deep it reaches below the terrain at its centre, m.
    pub fn embed(&self) -> f64 {
        match self {
            Footing::Cylinder(c) => c.embed,
            Footing::Pad(q) => q.embed,
        }
    }
    /// Radius of the smallest plan circle about the centre holding the footing: what shrubs, targets
    /// and a van keep clear of.
    pub fn plan_radius(&self) -> f64 {
        match self {
            Footing::Cylinder(c) => c.radius,
            Footing::Pad(q) => q.length.hypot(q.width) / 2.0,
        }
    }
    /// Whether the plan point (x, y) lies inside the footing, `margin` inside its edge.
    pub fn holds(&self, x: f64, y: f64, margin: f64) -> bool {
        let (dx, dy) = (x - self.station(), y - self.offset());
        match self {
            Footing::Cylinder(c) => dx.hypot(dy) <= c.radius - margin,
            Footing::Pad(q) => dx.abs() <= q.length / 2.0 - margin && dy.abs() <= q.width / 2.0 - margin,
        }
    }
    /// The cylinder's parameters; none for a pad.
    pub fn as_cylinder(&self) -> Option<&FoundationParams> {
        match self {
            Footing::Cylinder(c) => Some(c),
            Footing::Pad(_) => None,
        }
    }
    /// Plan corners of a pad; none for a cylinder.
    pub fn corners(&self) -> Option<[[f64; 2]; 4]> {
        match self {
            Footing::Pad(q) => Some(q.corners()),
            Footing::Cylinder(_) => None,
        }
    }
}

impl PadParams {
    /// Plan corners, counter-clockwise from (−length, −width).
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (a, b) = (self.length / 2.0, self.width / 2.0);
        let (x, y) = (self.station, self.offset);
        [[x - a, y - b], [x + a, y - b], [x + a, y + b], [x - a, y + b]]
    }
}

/// Replaces every corner of a closed polygon by a circular arc of `radius` tangent to both sides
/// (`segments` chords, `segments + 1` points per corner; a straight corner gives coincident points so
/// that rings of a loft keep one vertex count). The radius shrinks where a side is too short for it.
pub fn fillet(poly: &[[f64; 2]], radius: f64, segments: usize) -> Vec<[f64; 2]> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n * (segments + 1));
    for i in 0..n {
        let (prev, p, next) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
        let (la, lb) = (dist(prev, p), dist(p, next));
        let a = [(p[0] - prev[0]) / la, (p[1] - prev[1]) / la];
        let b = [(next[0] - p[0]) / lb, (next[1] - p[1]) / lb];
        let turn = (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
        let half_tan = (turn.abs() / 2.0).tan();
        let tangent = (radius * half_tan).min(0.45 * la.min(lb));
        let r = if half_tan > 1e-12 { tangent / half_tan } else { 0.0 };
        let t1 = [p[0] - a[0] * tangent, p[1] - a[1] * tangent];
        // The centre lies on the inner side of the turn, a radius off the incoming side.
        let side = turn.signum();
        let c = [t1[0] - a[1] * r * side, t1[1] + a[0] * r * side];
        let start = (t1[1] - c[1]).atan2(t1[0] - c[0]);
        for k in 0..=segments {
            let ang = start + turn * k as f64 / segments as f64;
            out.push(if r > 0.0 { [c[0] + r * ang.cos(), c[1] + r * ang.sin()] } else { p });
        }
    }
    out
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Stations from `from` to `to` every `step` (the last one exactly at `to`).
pub fn stations(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step - 1e-9).ceil().max(1.0) as usize;
    (0..=n).map(|k| if k == n { to } else { from + k as f64 * step }).collect()
}

/// The girder solid: filleted sections lofted every `section_step`.
pub fn girder_mesh(p: &BridgeParams) -> Mesh {
    let rings: Vec<Vec<V3>> = stations(0.0, p.length, p.section_step)
        .into_iter()
        .map(|s| {
            let sharp = p.section.sharp_points(s);
            fillet(&sharp, p.fillet_radius, FILLET_SEGMENTS).into_iter().map(|[y, z]| V3::new(s, y, z)).collect()
        })
        .collect();
    p.plan().bend_mesh(Mesh::loft(&rings))
}

/// Truth extents of a pier: solid bottom, where it meets the ground (or foundation) and the soffit.
#[derive(Debug, Clone, Copy)]
pub struct PierExtent {
    /// Local height of the solid's bottom, m.
    pub bottom: f64,
    /// Local height where it meets the ground, or its footing's top (then equal to `bottom`), m.
    pub ground: f64,
    /// Local height of the soffit at the pier's station, m.
    pub top: f64,
}

/// The truth extents of `pier` on bridge `p` (local heights).
pub fn pier_extent(p: &BridgeParams, pier: &Pier) -> PierExtent {
    let bottom = p.pier_bottom(pier);
    let ground = if pier.on_foundation() { bottom } else { p.terrain.height(pier.station(), pier.offset()) };
    PierExtent { bottom, ground, top: p.section.soffit(pier.station()) }
}

/// The highest soffit over a pier's length: the soffit is lowest over the haunch peak, so a pier's faces
/// show above the soffit height at its centre towards its ends.
pub fn highest_soffit(p: &BridgeParams, pier: &Pier) -> f64 {
    let half_along = pier.half_along_top();
    [-half_along, 0.0, half_along]
        .iter()
        .map(|dx| p.section.soffit(pier.station() + dx))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Sides of a circular column: 128 keep the chord error under 0.35 mm up to 1.1 m radius.
pub const COLUMN_SEGMENTS: usize = 128;

/// A pier solid from its bottom up into the girder: filleted plan rectangles every `pier_step`, or the
/// two end circles of a column (its taper is linear).
pub fn pier_mesh(p: &BridgeParams, pier: &Pier) -> Mesh {
    pier_solid(p, pier, None)
}

/// A pier that has sunk `offset` m (`synth --defect settle:…`): the solid as built, moved down, so that its
/// top (which was cast against the soffit) now follows the soffit `offset` below it, and a slot that high
/// opens between them.
pub fn settled_pier_mesh(p: &BridgeParams, pier: &Pier, offset: f64) -> Mesh {
    pier_solid(p, pier, Some(offset))
}

/// Longest edge of a settled pier's top ring, m: the ring follows a haunched soffit along the pier.
const SETTLED_RING_EDGE: f64 = 0.1;

fn pier_solid(p: &BridgeParams, pier: &Pier, settled: Option<f64>) -> Mesh {
    let e = pier_extent(p, pier);
    let fraction = |z: f64| (z - e.bottom) / (e.top - e.bottom);
    let plan_at = |z: f64| -> Vec<[f64; 2]> {
        match pier {
            Pier::Rect(q) => fillet(&q.corners_at(fraction(z)), p.fillet_radius, FILLET_SEGMENTS),
            Pier::Column(c) => {
                super::mesh::circle([c.station, c.offset], c.radius_at(fraction(z)), 0.0, COLUMN_SEGMENTS)
                    .into_iter()
                    .map(|v| [v.x, v.y])
                    .collect()
            }
        }
    };
    let heights = |top: f64| match pier {
        Pier::Rect(_) => stations(e.bottom, top, p.pier_step),
        Pier::Column(_) => vec![e.bottom, top],
    };
    let rings: Vec<Vec<V3>> = match settled {
        None => heights(highest_soffit(p, pier) + PIER_INTO_GIRDER)
            .into_iter()
            .map(|z| plan_at(z).into_iter().map(|[x, y]| V3::new(x, y, z)).collect())
            .collect(),
        Some(offset) => {
            // Every ring split alike (the loft pairs their vertices), finely enough that the top ring
            // follows the soffit along the pier; the rings end under the lowest soffit less the offset,
            // and the top ring meets the soffit less the offset over each of its vertices.
            let parts: Vec<usize> = {
                let r = plan_at(e.top);
                (0..r.len())
                    .map(|i| {
                        let (a, b) = (r[i], r[(i + 1) % r.len()]);
                        ((a[0] - b[0]).hypot(a[1] - b[1]) / SETTLED_RING_EDGE).ceil().max(1.0) as usize
                    })
                    .collect()
            };
            let split = |r: Vec<[f64; 2]>| -> Vec<[f64; 2]> {
                (0..r.len())
                    .flat_map(|i| {
                        let (a, b) = (r[i], r[(i + 1) % r.len()]);
                        let n = parts[i];
                        (0..n).map(move |k| {
                            let t = k as f64 / n as f64;
                            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
                        })
                    })
                    .collect()
            };
            let lowest = split(plan_at(e.top)).iter().map(|v| p.section.soffit(v[0])).fold(f64::INFINITY, f64::min);
            let flat_top = lowest - offset - 0.05;
            let mut rings: Vec<Vec<V3>> = heights(flat_top)
                .into_iter()
                .map(|z| split(plan_at(z)).into_iter().map(|[x, y]| V3::new(x, y, z)).collect())
                .collect();
            let top: Vec<V3> = split(plan_at(flat_top))
                .into_iter()
                .map(|[x, y]| V3::new(x, y, p.section.soffit(x) - offset))
                .collect();
            rings.push(top);
            rings
        }
    };
    p.plan().carry_mesh(pier.station(), Mesh::loft(&rings))
}

/// Sides of the foundation cylinder: 180 keeps the chord error under 1 mm at 5.5 m radius.
pub const FOUNDATION_SEGMENTS: usize = 180;

/// A footing solid: the cylinder, or the box of a pad.
pub fn footing_mesh(p: &BridgeParams, f: &Footing) -> Mesh {
    let z0 = p.footing_bottom(f);
    let mesh = match f {
        Footing::Cylinder(c) => Mesh::cylinder([c.station, c.offset], c.radius, z0, z0 + c.height, FOUNDATION_SEGMENTS),
        Footing::Pad(q) => {
            let [a, b] = [q.length / 2.0, q.width / 2.0];
            Mesh::cuboid(V3::new(q.station - a, q.offset - b, z0), V3::new(q.station + a, q.offset + b, z0 + q.height))
        }
    };
    p.plan().carry_mesh(f.station(), mesh)
}

/// The terrain extent in local (x, y): `[x0, x1, y0, y1]`.
pub fn terrain_extent(p: &BridgeParams) -> [f64; 4] {
    let t = &p.terrain;
    [-t.margin_along, p.length + t.margin_along, -t.half_width, t.half_width]
}

/// The terrain as a regular grid of the height field, two triangles a cell, facing up.
pub fn terrain_mesh(p: &BridgeParams) -> Mesh {
    let [x0, x1, y0, y1] = terrain_extent(p);
    let xs = stations(x0, x1, p.terrain.cell);
    let ys = stations(y0, y1, p.terrain.cell);
    let mut m = Mesh::default();
    for &x in &xs {
        for &y in &ys {
            m.vertices.push(V3::new(x, y, p.terrain.height(x, y)));
        }
    }
    let ny = ys.len() as u32;
    for i in 0..xs.len() as u32 - 1 {
        for j in 0..ny - 1 {
            let (a, b, c, d) = (i * ny + j, (i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1);
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
    }
    p.plan().bend_mesh(m)
}

/// Railings and lamp posts on both deck edges.
pub fn deck_furniture(p: &BridgeParams) -> (Mesh, Mesh) {
    let c = &p.clutter;
    let s = &p.section;
    let mut rails = Mesh::default();
    let mut lamps = Mesh::default();
    for side in [1.0, -1.0] {
        let y = side * (s.half_width - 0.25);
        let z = s.deck_top(y) - 0.05;
        if c.railings {
            let posts = stations(0.25, p.length - 0.25, c.post_spacing);
            for (k, &x) in posts.iter().enumerate() {
                rails.append(&Mesh::cuboid(
                    V3::new(x - 0.04, y - 0.04, z),
                    V3::new(x + 0.04, y + 0.04, z + c.rail_height),
                ));
                if let Some(&next) = posts.get(k + 1) {
                    for h in [c.rail_height / 2.0, c.rail_height - 0.03] {
                        rails.append(&Mesh::cuboid(
                            V3::new(x, y - 0.03, z + h - 0.03),
                            V3::new(next, y + 0.03, z + h + 0.03),
                        ));
                    }
                }
            }
        }
        if c.lamp_spacing > 0.0 {
            let y = side * (s.half_width - 0.6);
            let mut x = c.lamp_spacing / 2.0;
            while x < p.length {
                let top = z + c.lamp_height;
                lamps.append(&Mesh::cuboid(V3::new(x - 0.1, y - 0.1, z), V3::new(x + 0.1, y + 0.1, top)));
                let inward = -side * 1.5;
                let (ya, yb) = if inward < 0.0 { (y + inward, y) } else { (y, y + inward) };
                lamps.append(&Mesh::cuboid(V3::new(x - 0.05, ya, top - 0.1), V3::new(x + 0.05, yb, top)));
                let yh = y + inward;
                lamps.append(&Mesh::cuboid(
                    V3::new(x - 0.25, yh - 0.15, top - 0.3),
                    V3::new(x + 0.25, yh + 0.15, top - 0.1),
                ));
                x += c.lamp_spacing;
            }
        }
    }
    (p.plan().bend_mesh(rails), p.plan().bend_mesh(lamps))
}

/// A bush: a lumpy ellipsoid, half sunk into the ground.
fn bush(centre: V3, radius: f64, rng: &mut Rng) -> Mesh {
    const LON: usize = 10;
    let rings: Vec<Vec<V3>> = (1..6)
        .map(|k| {
            let lat = std::f64::consts::PI * (k as f64 / 6.0 - 0.5);
            (0..LON)
                .map(|j| {
                    let lon = std::f64::consts::TAU * j as f64 / LON as f64;
                    let r = radius * rng.range(0.75, 1.2);
                    centre + V3::new(r * lat.cos() * lon.cos(), r * lat.cos() * lon.sin(), 0.8 * r * lat.sin())
                })
                .collect()
        })
        .collect();
    Mesh::loft(&rings)
}

/// Bushes around the bottom of every pier (around the footing for piers standing on one).
pub fn vegetation(p: &BridgeParams, rng: &mut Rng) -> Mesh {
    let mut m = Mesh::default();
    let mut around = |cx: f64, cy: f64, clear: f64, m: &mut Mesh| {
        for _ in 0..p.clutter.bushes_per_pier {
            let a = rng.range(0.0, std::f64::consts::TAU);
            let d = clear + rng.range(1.0, 4.0);
            let (x, y) = (cx + d * a.cos(), cy + d * a.sin());
            let r = rng.range(0.6, 1.6);
            m.append(&bush(V3::new(x, y, p.terrain.height(x, y) + 0.2 * r), r, rng));
        }
    };
    for pier in p.piers.iter().filter(|q| !q.on_foundation()) {
        let clear = match pier {
            Pier::Rect(q) => q.along[0].max(q.across[0]) / 2.0,
            Pier::Column(c) => c.radius[0],
        };
        around(pier.station(), pier.offset(), clear, &mut m);
    }
    for f in &p.footings {
        around(f.station(), f.offset(), f.plan_radius(), &mut m);
    }
    p.plan().bend_mesh(m)
}

/// A van parked under the first span (clear of piers and foundation): body, cabin and four wheels.
pub fn vehicle(p: &BridgeParams) -> Mesh {
    let x = 0.2 * p.length;
    let y = 0.45 * p.section.web_top_half;
    let g = p.terrain.height(x, y);
    let mut m = Mesh::cuboid(V3::new(x - 2.4, y - 0.95, g + 0.35), V3::new(x + 2.4, y + 0.95, g + 1.4));
    m.append(&Mesh::cuboid(V3::new(x - 2.4, y - 0.9, g + 1.4), V3::new(x + 0.6, y + 0.9, g + 2.1)));
    for (dx, dy) in [(-1.6, -0.7), (1.6, -0.7), (-1.6, 0.7), (1.6, 0.7)] {
        m.append(&Mesh::cuboid(
            V3::new(x + dx - 0.33, y + dy - 0.12, g - 0.05),
            V3::new(x + dx + 0.33, y + dy + 0.12, g + 0.6),
        ));
    }
    p.plan().carry_mesh(x, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_round_trips_and_axis_points_at_azimuth() {
        let pl = Placement { origin: [500000.0, 6600000.0, 150.0], azimuth_deg: 90.0 };
        let w = pl.to_world(&V3::new(10.0, 2.0, 3.0));
        // Axis due east: +x is east, left (+y) is north.
        assert!((w[0] - 500010.0).abs() < 1e-9 && (w[1] - 6600002.0).abs() < 1e-9 && w[2] == 153.0, "{w:?}");
        let pl = Placement { azimuth_deg: 37.0, ..pl };
        let p = V3::new(61.5, -12.25, 7.0);
        assert!((pl.to_local(pl.to_world(&p)) - p).norm() < 1e-9);
    }

    #[test]
    fn fillet_arcs_are_tangent_and_at_radius() {
        let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        let f = fillet(&square, 0.5, 4);
        assert_eq!(f.len(), 20);
        // Corner (2, 0) is points 5–9: tangent points (1.5, 0) and (2, 0.5), centre (1.5, 0.5).
        assert!(dist(f[5], [1.5, 0.0]) < 1e-12 && dist(f[9], [2.0, 0.5]) < 1e-12, "{:?}", &f[5..10]);
        for q in &f[5..10] {
            assert!((dist(*q, [1.5, 0.5]) - 0.5).abs() < 1e-12);
        }
        // A concave corner (the web / cantilever joint) adds material on the outside.
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let f = fillet(&l, 0.2, 4);
        let mid = f[3 * 5 + 2]; // middle of the arc at (1, 1)
        assert!(mid[0] > 1.0 && mid[1] > 1.0, "{mid:?}");
    }

    #[test]
    fn girder_depth_is_parabolic_and_section_symmetric() {
        let p = BridgeParams::dade();
        let s = &p.section;
        assert_eq!(s.depth(65.0), 6.7);
        assert_eq!(s.depth(0.0), 3.2);
        // Half-way up the haunch: a quarter of the extra depth.
        assert!((s.depth(65.0 - 27.5) - (3.2 + 3.5 * 0.25)).abs() < 1e-12);
        let ip = s.sharp_points(40.0);
        for k in 0..4 {
            assert_eq!(ip[k][0], -ip[8 - k][0]);
            assert_eq!(ip[k][1], ip[8 - k][1]);
        }
        assert!((ip[2][0] - ip[6][0] - 33.5).abs() < 1e-12, "deck width");
    }

    #[test]
    fn several_haunches_peak_over_their_supports_and_a_constant_girder_is_flat() {
        let mut s = BridgeParams::small().section;
        (s.depth_peaks, s.haunch_length) = (vec![10.0, 20.0], 8.0);
        assert_eq!([s.depth(10.0), s.depth(20.0)], [s.depth_max; 2]);
        // Half-way between two overlapping haunches the deeper of the two, not their sum.
        let between = s.depth_min + (s.depth_max - s.depth_min) * (3.0f64 / 8.0).powi(2);
        assert!((s.depth(15.0) - between).abs() < 1e-12, "{}", s.depth(15.0));
        assert!(s.depth(9.0) < s.depth_max && s.depth(11.0) < s.depth_max);
        s.depth_peaks.clear();
        assert!([0.0, 10.0, 15.0, 30.0].iter().all(|&x| s.depth(x) == s.depth_min));
    }

    #[test]
    fn curved_solids_keep_their_volume_and_piers_stay_rectangular() {
        let straight = BridgeParams::small();
        let curved = BridgeParams { plan_radius: Some(-90.0), ..BridgeParams::small() };
        // Bending about the axis keeps a symmetric section's volume (Pappus: the centroid is on the axis).
        let (vs, vc) = (girder_mesh(&straight).signed_volume(), girder_mesh(&curved).signed_volume());
        assert!((vc - vs).abs() / vs < 1e-3, "{vc} vs {vs}");
        for pier in &curved.piers {
            let (a, b) = (pier_mesh(&straight, pier), pier_mesh(&curved, pier));
            assert!((a.signed_volume() - b.signed_volume()).abs() < 1e-9);
            // Carried rigidly: every edge keeps its length.
            for t in &b.triangles {
                for k in 0..3 {
                    let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                    let d = |m: &Mesh| (m.vertices[i] - m.vertices[j]).norm();
                    assert!((d(&a) - d(&b)).abs() < 1e-9);
                }
            }
        }
        // The crown line of the curved girder lies on the 90 m circle about (0, −90).
        let t = crate::synth::truth::compute(&curved, &Placement { origin: [0.0; 3], azimuth_deg: 90.0 }, &[]);
        for sec in &t.girder.sections {
            let c = sec.points[4];
            assert!((c[0].hypot(c[1] + 90.0) - 90.0).abs() < 1e-9, "{c:?}");
        }
    }

    #[test]
    fn solids_are_closed_with_positive_volume() {
        let p = BridgeParams::small();
        let g = girder_mesh(&p);
        // Volume of the filleted loft is close to the sharp sections' area integrated along the span.
        let area = |s: f64| {
            let ip = p.section.sharp_points(s);
            (0..9).map(|i| ip[i][0] * ip[(i + 1) % 9][1] - ip[(i + 1) % 9][0] * ip[i][1]).sum::<f64>().abs() / 2.0
        };
        let sharp: f64 =
            stations(0.0, 30.0, 0.5).windows(2).map(|w| (area(w[0]) + area(w[1])) / 2.0 * (w[1] - w[0])).sum();
        let v = g.signed_volume();
        assert!(v > 0.0 && (v - sharp).abs() / sharp < 0.01, "{v} vs {sharp}");
        for pier in &p.piers {
            assert!(pier_mesh(&p, pier).signed_volume() > 0.0);
        }
    }

    #[test]
    fn a_settled_pier_stops_its_offset_under_the_soffit_all_round() {
        // A haunch peaking over the first pier: the soffit rises along it either way.
        let mut p = BridgeParams::small();
        (p.section.depth_peaks, p.section.haunch_length) = (vec![p.piers[0].station()], 8.0);
        for pier in &p.piers {
            let (built, settled) = (pier_mesh(&p, pier), settled_pier_mesh(&p, pier, 0.03));
            assert!(settled.signed_volume() > 0.0);
            // Built, it reaches into the girder; settled, its highest points lie 30 mm under the soffit
            // over them, wherever they are along the pier.
            let under = |m: &Mesh| m.vertices.iter().map(|v| p.section.soffit(v.x) - v.z).fold(f64::INFINITY, f64::min);
            assert!(under(&built) < -0.2, "{}", under(&built));
            assert!((under(&settled) - 0.03).abs() < 1e-9, "{}", under(&settled));
            let top = settled.vertices.iter().map(|v| v.z).fold(f64::NEG_INFINITY, f64::max);
            let s0 = p.section.soffit(pier.station());
            let rising = p.section.soffit(pier.station() - 0.5) > s0 && p.section.soffit(pier.station() + 0.5) > s0;
            assert!(
                rising || pier.station() != p.piers[0].station(),
                "the case needs a soffit that rises from the pier"
            );
            // Below the top it is the pier as built.
            let bottom = |m: &Mesh| m.vertices.iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
            assert_eq!(bottom(&built), bottom(&settled));
            assert!(top < highest_soffit(&p, pier));
        }
    }
}
