//! Continuous box-girder bridges of any common layout: 1 to 8 spans, constant depth or one haunch per
//! interior support, and per support a pier kind (end pier pairs at the abutment ends; a single wall,
//! twin walls or 1–3 circular columns inside) and a footing kind (none, a cylinder, a rectangular pad).
//!
//! A [`LayoutSpec`] says what the bridge is made of; [`build`] turns it into [`BridgeParams`], drawing
//! every dimension from a seeded range scaled to the spans and the deck (so the piers fit under the
//! bottom flange, a footing holds its support's piers, and the footing shows above the ground it is
//! embedded in). The named presets ([`named`]) are fixed specs with dimensions drawn from a fixed
//! stream, so they do not change with `--seed`; `--layout random` draws the spec itself from the seed
//! ([`random`]).

use super::bridge::{
    BridgeParams, ClutterParams, ColumnParams, Footing, FoundationParams, PadParams, Pier, PierParams, SectionParams,
    StationLayout, Support, TerrainParams,
};
use super::rng::Rng;
use serde::{Deserialize, Serialize};

/// What stands on a support.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PierKind {
    /// Two short rectangular piers side by side under an abutment end, as the reference's end piers.
    EndPair,
    /// One rectangular wall across the axis, flared towards the girder or not.
    Wall,
    /// Two walls across the axis, one behind the other along it, flaring upward.
    TwinWalls,
    /// One to three circular columns across the axis.
    Columns,
}

/// What a support's piers stand on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FootingKind {
    /// Nothing: the piers are embedded in the terrain.
    None,
    /// A vertical cylinder shared by the support's piers.
    Cylinder,
    /// A rectangular spread footing (a box) shared by the support's piers.
    Rectangle,
}

/// The pier of an interior support.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PierSpec {
    /// One rectangular wall across the axis.
    Wall {
        /// Widening across the axis towards the girder (else a constant section).
        flared: bool,
    },
    /// Two walls across the axis, one behind the other along it, flaring upward.
    TwinWalls,
    /// Circular columns across the axis.
    Columns {
        /// How many: 1 to 3.
        count: usize,
        /// Radius decreasing linearly with height (else straight).
        tapered: bool,
    },
}

impl PierSpec {
    /// The [`PierKind`] this spec builds.
    pub fn kind(&self) -> PierKind {
        match self {
            PierSpec::Wall { .. } => PierKind::Wall,
            PierSpec::TwinWalls => PierKind::TwinWalls,
            PierSpec::Columns { .. } => PierKind::Columns,
        }
    }
}

/// An interior support: its pier and its footing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SupportSpec {
    /// What stands on the support.
    pub pier: PierSpec,
    /// What the pier stands on.
    pub footing: FootingKind,
}

/// A layout: spans between consecutive supports (the end pier pairs are the first and last support),
/// the depth law, and one spec per interior support (one fewer than the spans).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayoutSpec {
    /// Span lengths along the axis, m, first span first.
    pub spans: Vec<f64>,
    /// One haunch (parabolic depth increase) over every interior support; else constant depth.
    pub haunched: bool,
    /// The interior supports along the axis (one fewer than the spans).
    pub supports: Vec<SupportSpec>,
}

/// The named multi-span bridges of `asbuilt synth --preset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Named {
    /// Three spans on single walls with rectangular footings, constant depth.
    ThreeSpan,
    /// Five spans on pairs of tapered circular columns with rectangular footings, constant depth.
    Viaduct,
    /// Four haunched spans: twin walls on a cylinder, three columns on a pad, a wall on a pad (the
    /// foreign multi-span case's layout).
    Mixed4,
}

/// Most spans a layout may have.
pub const MAX_SPANS: usize = 8;

/// The spec of a named layout.
pub fn named(n: Named) -> LayoutSpec {
    let on = |pier, footing| SupportSpec { pier, footing };
    match n {
        Named::ThreeSpan => LayoutSpec {
            spans: vec![32.0, 42.0, 32.0],
            haunched: false,
            supports: vec![on(PierSpec::Wall { flared: false }, FootingKind::Rectangle); 2],
        },
        Named::Viaduct => LayoutSpec {
            spans: vec![34.0, 40.0, 40.0, 40.0, 34.0],
            haunched: false,
            supports: vec![on(PierSpec::Columns { count: 2, tapered: true }, FootingKind::Rectangle); 4],
        },
        Named::Mixed4 => LayoutSpec {
            spans: vec![40.0, 50.0, 50.0, 40.0],
            haunched: true,
            supports: vec![
                on(PierSpec::TwinWalls, FootingKind::Cylinder),
                on(PierSpec::Columns { count: 3, tapered: false }, FootingKind::Rectangle),
                on(PierSpec::Wall { flared: false }, FootingKind::Rectangle),
            ],
        },
    }
}

// Seeded streams: the random spec, the dimensions of a random layout, the dimensions of a named one.
const SPEC: u64 = 0x1A70_0001;
const DIMENSIONS: u64 = 0x1A70_0002;
const NAMED: u64 = 0x1A70_0003;

/// The bridge of a named layout: the same whatever the survey's seed.
pub fn named_bridge(n: Named) -> BridgeParams {
    build(&named(n), &mut Rng::stream(0, NAMED, n as u64))
}

/// A layout drawn from `seed`: 1–8 spans of 28–50 m (each within 10 % of the bridge's typical span),
/// haunched or not, and for each interior support any pier kind on any footing kind.
pub fn random(seed: u64) -> LayoutSpec {
    let mut rng = Rng::stream(seed, SPEC, 0);
    let n = 1 + rng.below(MAX_SPANS);
    let typical = rng.range(28.0, 45.0);
    let spans = (0..n).map(|_| typical * rng.range(0.9, 1.1)).collect();
    let haunched = n > 1 && rng.uniform() < 0.5;
    let supports = (1..n)
        .map(|_| {
            let pier = match rng.below(3) {
                0 => PierSpec::Wall { flared: rng.uniform() < 0.5 },
                1 => PierSpec::TwinWalls,
                _ => PierSpec::Columns { count: 1 + rng.below(3), tapered: rng.uniform() < 0.5 },
            };
            let footing = [FootingKind::None, FootingKind::Cylinder, FootingKind::Rectangle][rng.below(3)];
            SupportSpec { pier, footing }
        })
        .collect();
    LayoutSpec { spans, haunched, supports }
}

/// The bridge of a random layout drawn from `seed`.
pub fn random_bridge(seed: u64) -> BridgeParams {
    build(&random(seed), &mut Rng::stream(seed, DIMENSIONS, 0))
}

/// Clearance kept between a pier and the edge of the bottom flange above it, m.
const FLANGE_CLEAR: f64 = 0.4;

/// The bridge of a layout, every dimension drawn from `rng`.
pub fn build(spec: &LayoutSpec, rng: &mut Rng) -> BridgeParams {
    let overhang = rng.range(2.5, 4.0);
    let mut at = overhang;
    let mut support_stations = vec![at];
    for s in &spec.spans {
        at += s;
        support_stations.push(at);
    }
    let length = at + overhang;
    let section = section(spec, &support_stations, rng);
    let terrain = terrain(length, section.half_width, rng);
    let mut p = BridgeParams {
        length,
        section,
        piers: Vec::new(),
        footings: Vec::new(),
        terrain,
        clutter: clutter(spec, overhang, rng),
        stations: stations(spec.spans.len(), rng),
        fillet_radius: 0.1,
        section_step: 0.5,
        pier_step: 0.25,
        plan_radius: None,
        supports: Vec::new(),
    };
    let last = support_stations.len() - 1;
    for (k, &station) in support_stations.iter().enumerate() {
        let interior = (k > 0 && k < last).then(|| spec.supports[k - 1]);
        let (pier_kind, piers) = match interior {
            Some(s) => (s.pier.kind(), interior_piers(&p, station, s, rng)),
            None => (PierKind::EndPair, end_pair(&p, station, rng)),
        };
        let footing_kind = interior.map_or(FootingKind::None, |s| s.footing);
        let first = p.piers.len() + 1;
        let footing = footing(&p, station, footing_kind, &piers, rng).map(|f| {
            p.footings.push(f);
            p.footings.len() - 1
        });
        let numbers = (first..first + piers.len()).collect();
        p.piers.extend(piers);
        p.supports.push(Support { station, pier_kind, footing_kind, piers: numbers, footing });
    }
    p
}

/// The box section, its depth a share of the longest span; one haunch over every interior support.
fn section(spec: &LayoutSpec, supports: &[f64], rng: &mut Rng) -> SectionParams {
    let half_width = rng.range(5.5, 8.0);
    let longest = spec.spans.iter().copied().fold(0.0, f64::max);
    let depth_min = (longest * rng.range(1.0 / 22.0, 1.0 / 18.0)).max(1.6);
    let depth_max = if spec.haunched { depth_min * rng.range(1.5, 1.9) } else { depth_min };
    let interior = &supports[1..supports.len() - 1];
    // A haunch reaches a share of its shorter neighbouring span, so haunches never cover a whole span.
    let shortest = spec.spans.iter().copied().fold(f64::INFINITY, f64::min);
    let clearance = rng.range(6.0, 10.0);
    SectionParams {
        half_width,
        crown_height: clearance + depth_max,
        cross_slope: rng.range(0.015, 0.025),
        edge_depth: rng.range(0.25, 0.35),
        cantilever_drop: rng.range(0.25, 0.4),
        web_top_half: half_width - rng.range(1.5, 2.5),
        web_batter: rng.range(0.15, 0.25),
        depth_min,
        depth_max,
        depth_peaks: if spec.haunched { interior.to_vec() } else { Vec::new() },
        haunch_length: shortest * rng.range(0.3, 0.45),
    }
}

/// A gentle plane with a low undulation, reaching well past the deck.
fn terrain(length: f64, half_width: f64, rng: &mut Rng) -> TerrainParams {
    TerrainParams {
        margin_along: 15.0,
        half_width: half_width + 20.0,
        base: 0.0,
        slope_along: rng.range(-0.01, 0.01),
        slope_across: rng.range(-0.005, 0.005),
        amplitude: rng.range(0.1, 0.3),
        wavelength: (length / 4.0).clamp(25.0, 45.0) * rng.range(0.9, 1.1),
        cell: 1.0,
        valley: None,
    }
}

/// Railings, lamps, bushes at the pier feet and a van parked in the first span, clear of its supports
/// and of the station under its middle (a van at a fixed share of the length could stand in a support
/// of a long viaduct).
fn clutter(spec: &LayoutSpec, overhang: f64, rng: &mut Rng) -> ClutterParams {
    ClutterParams {
        railings: true,
        post_spacing: 2.0,
        rail_height: 1.1,
        lamp_spacing: rng.range(20.0, 30.0),
        lamp_height: 6.0,
        bushes_per_pier: 2,
        vehicle: false,
        shrubs: None,
        van: Some([overhang + spec.spans[0] * 0.3, rng.range(-1.5, 1.5), rng.range(0.0, 360.0)]),
    }
}

/// Ground stations on both sides, one more per side than spans; one deck station per two spans; one
/// station under the deck at every mid-span, for the faces piers turn to each other.
fn stations(spans: usize, rng: &mut Rng) -> StationLayout {
    StationLayout {
        ground: 2 * (spans + 1),
        deck: spans.div_ceil(2),
        ground_offset: rng.range(8.0, 12.0),
        instrument_height: 1.5,
        ground_elevation_deg: [-25.0, 80.0],
        deck_elevation_deg: [-40.0, 35.0],
        under: spans,
        angular_step_deg: 0.2,
        dome: None,
    }
}

/// Half-width of the bottom flange (IP1's offset) at `station`: piers stand under it.
fn flange(p: &BridgeParams, station: f64) -> f64 {
    p.section.sharp_points(station)[0][0]
}

/// A rectangular pier of constant or flaring section.
fn rect(station: f64, offset: f64, along: [f64; 2], across: [f64; 2], on: bool, flare: Option<f64>) -> Pier {
    Pier::Rect(PierParams { station, offset, along, across, on_foundation: on, flare_exponent: flare })
}

/// The end pier pair: two short piers symmetric about the axis, on the terrain.
fn end_pair(p: &BridgeParams, station: f64, rng: &mut Rng) -> Vec<Pier> {
    let along = rng.range(1.2, 1.8);
    let across = rng.range(1.6, 2.6).min(flange(p, station) - FLANGE_CLEAR);
    let offset = (flange(p, station) - FLANGE_CLEAR - across / 2.0) * rng.range(0.6, 0.9);
    [offset, -offset].map(|y| rect(station, y, [along; 2], [across; 2], false, None)).into()
}

/// The piers of an interior support, on its footing when it has one.
fn interior_piers(p: &BridgeParams, station: f64, s: SupportSpec, rng: &mut Rng) -> Vec<Pier> {
    let on = s.footing != FootingKind::None;
    let room = 2.0 * (flange(p, station) - FLANGE_CLEAR);
    // A wall's width across the axis, bottom and top, and its flare law.
    let wall = |flared: bool, rng: &mut Rng| {
        let bottom = room * rng.range(0.55, 0.8);
        if flared {
            ([bottom, (bottom * rng.range(1.15, 1.35)).min(room)], Some(rng.range(1.5, 2.5)))
        } else {
            ([bottom; 2], None)
        }
    };
    match s.pier {
        PierSpec::Wall { flared } => {
            let thick = rng.range(1.2, 2.2);
            let (across, flare) = wall(flared, rng);
            vec![rect(station, 0.0, [thick; 2], across, on, flare)]
        }
        PierSpec::TwinWalls => {
            let thick = rng.range(0.8, 1.4);
            let centre = (rng.range(1.5, 3.0) + thick) / 2.0;
            let (across, flare) = wall(true, rng);
            [station - centre, station + centre].map(|x| rect(x, 0.0, [thick; 2], across, on, flare)).into()
        }
        PierSpec::Columns { count, tapered } => columns(p, station, count, tapered, on, rng),
    }
}

/// `count` circular columns spread evenly across the axis, a gap of at least 0.9 m between them.
fn columns(p: &BridgeParams, station: f64, count: usize, tapered: bool, on: bool, rng: &mut Rng) -> Vec<Pier> {
    const GAP: f64 = 0.9;
    let reach = flange(p, station) - FLANGE_CLEAR;
    let n = count as f64;
    // The widest radius the columns can have side by side under the flange.
    let fits = (2.0 * reach - (n - 1.0) * GAP) / (2.0 * n);
    let bottom = rng.range(0.45, 0.85).min(fits);
    let top = if tapered { bottom * rng.range(0.85, 0.95) } else { bottom };
    // Centre spacing between the tightest and the widest that keeps the outer columns under the flange.
    let spacing = if count > 1 {
        let (tight, wide) = (2.0 * bottom + GAP, 2.0 * (reach - bottom) / (n - 1.0));
        tight + (wide - tight) * rng.range(0.5, 1.0)
    } else {
        0.0
    };
    (0..count)
        .map(|k| {
            let offset = spacing * (k as f64 - (n - 1.0) / 2.0);
            Pier::Column(ColumnParams { station, offset, radius: [bottom, top], on_foundation: on })
        })
        .collect()
}

/// The footing of a support round its piers' feet, a drawn margin clear of them, tall enough to show
/// above the highest ground over it.
fn footing(p: &BridgeParams, station: f64, kind: FootingKind, piers: &[Pier], rng: &mut Rng) -> Option<Footing> {
    let feet: Vec<[f64; 2]> = piers.iter().flat_map(Pier::foot).map(|[x, y]| [x - station, y]).collect();
    let embed = rng.range(0.3, 0.8);
    let exposed = rng.range(0.4, 1.2);
    let mut f = match kind {
        FootingKind::None => return None,
        FootingKind::Cylinder => {
            let reach = feet.iter().map(|[x, y]| x.hypot(*y)).fold(0.0, f64::max);
            let radius = reach + rng.range(0.8, 1.5);
            Footing::Cylinder(FoundationParams { station, offset: 0.0, radius, height: 0.0, embed })
        }
        FootingKind::Rectangle => {
            let half = |k: usize| feet.iter().map(|v| v[k].abs()).fold(0.0, f64::max);
            let length = 2.0 * (half(0) + rng.range(0.8, 1.8));
            let width = 2.0 * (half(1) + rng.range(0.8, 1.8));
            Footing::Pad(PadParams { station, offset: 0.0, length, width, height: 0.0, embed })
        }
    };
    // The ground over the footing's rim, above its centre's, sets how much taller it must be.
    let centre = p.terrain.height(station, 0.0);
    let r = f.plan_radius();
    let rim = (0..16)
        .map(|k| std::f64::consts::TAU * k as f64 / 16.0)
        .map(|a| [station + r * a.cos(), r * a.sin()])
        .chain(f.corners().into_iter().flatten())
        .filter(|[x, y]| f.holds(*x, *y, -1e-9))
        .chain([[station, 0.0]])
        .map(|[x, y]| p.terrain.height(x, y))
        .fold(f64::NEG_INFINITY, f64::max);
    let height = embed + (rim - centre) + exposed;
    match &mut f {
        Footing::Cylinder(c) => c.height = height,
        Footing::Pad(q) => q.height = height,
    }
    Some(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_layouts_cover_every_kind_and_fit_under_the_flange() {
        let mut kinds = std::collections::BTreeSet::new();
        for seed in 0..40 {
            let spec = random(seed);
            assert!((1..=MAX_SPANS).contains(&spec.spans.len()));
            assert_eq!(spec.supports.len(), spec.spans.len() - 1);
            let p = random_bridge(seed);
            assert_eq!(p.supports.len(), spec.spans.len() + 1);
            for s in &p.supports {
                kinds.insert(format!("{:?}/{:?}", s.pier_kind, s.footing_kind));
                for &k in &s.piers {
                    let q = &p.piers[k - 1];
                    let half_across = match q {
                        Pier::Rect(r) => r.across[0].max(r.across[1]) / 2.0,
                        Pier::Column(c) => c.radius[0].max(c.radius[1]),
                    };
                    let reach = q.offset().abs() + half_across;
                    assert!(reach < flange(&p, q.station()), "seed {seed}: pier {k} sticks out of the flange");
                    if let Some(f) = s.footing.map(|i| &p.footings[i]) {
                        assert!(
                            q.foot().iter().all(|[x, y]| f.holds(*x, *y, 0.5)),
                            "seed {seed}: pier {k} off its footing"
                        );
                    }
                }
            }
        }
        assert!(kinds.len() >= 9, "{kinds:?}");
    }

    #[test]
    fn named_layouts_do_not_depend_on_anything_but_their_name() {
        assert_eq!(named_bridge(Named::Mixed4), named_bridge(Named::Mixed4));
        assert_ne!(random_bridge(1), random_bridge(2));
    }
}
