//! A small synthetic bridge as element definitions, with its geometry known in closed form.
//!
//! Until fitting exists this is the input of modelling and export tests, of the Python tests (through
//! `tests/data/elements_small.json`, which a test keeps equal to [`small_bridge`]) and of demos:
//! `asbuilt export --elements tests/data/elements_small.json --out bridge.ifc`.
//!
//! A 130 m box girder in 3 segments along a bearing of 30° from grid East, 33.5 m deck with a 2.5 % crown,
//! cantilevers with a 0.35 m edge face, webs inclined 1:6 and a flat bottom flange; the depth varies
//! parabolically from 3.2 m at the ends to 6.7 m at mid-span, where two 5.9 m × 2.2 m piers stand on one
//! cylindrical foundation of radius 5.515 m; a small terrain TIN around it. Projected coordinates near
//! E 512345, N 6612345, H 250 (ETRS89 / UTM 32N).

use crate::element::*;

/// Projected position of the mid-span point of the girder axis at the crown (E, N, H).
pub const MID: [f64; 3] = [512345.6789, 6612345.4321, 267.7];
/// Bearing of the girder axis from grid East, degrees.
pub const BEARING_DEG: f64 = 30.0;
/// Length of the girder axis, m.
pub const GIRDER_LENGTH: f64 = 130.0;
/// Segment boundaries along the girder, m.
pub const SEGMENT_ENDS: [f64; 4] = [0.0, 40.0, 90.0, 130.0];
/// Section spacing of the sample (a real fit uses 0.5 m; coarser keeps the file small).
pub const SECTION_SPACING: f64 = 2.5;
/// Half the deck width, crown to deck edge, m.
pub const DECK_HALF_WIDTH: f64 = 16.75;
/// Fall of the deck from the crown to its edges (2.5 %).
pub const CROSSFALL: f64 = 0.025;
/// Height of the cantilevers' edge face, m.
pub const EDGE_FACE: f64 = 0.35;
/// Half width at the web top (IP2), m.
pub const WEB_TOP_HALF: f64 = 7.5;
/// Cantilever thickness at the web top (IP2), m.
pub const CANTILEVER_ROOT: f64 = 0.6;
/// Web inclination, horizontal per vertical.
pub const WEB_BATTER: f64 = 1.0 / 6.0;
/// Girder depth (crown to soffit) at the ends, m.
pub const DEPTH_END: f64 = 3.2;
/// Girder depth (crown to soffit) at mid-span, m.
pub const DEPTH_MID: f64 = 6.7;
/// Pier plan size: along the girder, across it.
pub const PIER_SIZE: [f64; 2] = [2.2, 5.9];
/// Pier centres along the girder, m.
pub const PIER_STATIONS: [f64; 2] = [62.5, 67.5];
/// Radius of the cylindrical footing under both piers, m.
pub const FOOTING_RADIUS: f64 = 5.515;
/// Bottom and top height of the footing, m (world).
pub const FOOTING_Z: [f64; 2] = [248.5, 251.0];

/// Unit vectors along the girder and to its left (in plan).
pub fn girder_frame() -> ([f64; 3], [f64; 3]) {
    let (s, c) = BEARING_DEG.to_radians().sin_cos();
    ([c, s, 0.0], [-s, c, 0.0])
}

/// World point at station `u` along the girder axis (from its start), lateral `v` (left positive), height `w`
/// above the crown.
pub fn girder_point(u: f64, v: f64, w: f64) -> [f64; 3] {
    let (d, l) = girder_frame();
    let u = u - GIRDER_LENGTH / 2.0;
    [0, 1, 2].map(|k| MID[k] + u * d[k] + v * l[k] + if k == 2 { w } else { 0.0 })
}

/// Girder depth (crown to soffit) at station `u`: parabolic between the ends and mid-span.
pub fn depth(u: f64) -> f64 {
    let t = (u - GIRDER_LENGTH / 2.0) / (GIRDER_LENGTH / 2.0);
    DEPTH_END + (DEPTH_MID - DEPTH_END) * (1.0 - t * t)
}

/// The nine intersection points in section coordinates (lateral, height above crown), IP1..IP9.
pub fn section_yz(u: f64) -> [[f64; 2]; 9] {
    let d = depth(u);
    let deck_edge = -CROSSFALL * DECK_HALF_WIDTH;
    let web_top = -CROSSFALL * WEB_TOP_HALF - CANTILEVER_ROOT;
    let bottom_half = WEB_TOP_HALF - (d + web_top) * WEB_BATTER;
    let half = [
        [bottom_half, -d],
        [WEB_TOP_HALF, web_top],
        [DECK_HALF_WIDTH, deck_edge - EDGE_FACE],
        [DECK_HALF_WIDTH, deck_edge],
    ];
    let left = |p: [f64; 2]| [-p[0], p[1]];
    [left(half[0]), left(half[1]), left(half[2]), left(half[3]), [0.0, 0.0], half[3], half[2], half[1], half[0]]
}

/// Exact cross-section area at station `u` (shoelace formula on [`section_yz`]).
pub fn section_area(u: f64) -> f64 {
    crate::base::robust::signed_area(&section_yz(u)).abs()
}

fn vertex(p: [f64; 3], status: VertexStatus) -> Vertex {
    Vertex { p, status }
}

fn girder_segment(index: u32, from: f64, to: f64, spacing: f64) -> ElementDef {
    let (d, _) = girder_frame();
    let n = ((to - from) / spacing).round() as usize;
    let sections = (0..=n)
        .map(|k| {
            let station = k as f64 * spacing;
            let u = from + station;
            let yz = section_yz(u);
            // The far cantilever edge (IP6, IP7) is occluded over the first segment, as on the reference bridge.
            let status = |i: usize| {
                if index == 1 && (i == 5 || i == 6) { VertexStatus::Inferred } else { VertexStatus::Measured }
            };
            let points = std::array::from_fn(|i| vertex(girder_point(u, yz[i][0], yz[i][1]), status(i)));
            GirderSection { station, points, fillet_radii: None }
        })
        .collect::<Vec<_>>();
    let slices = sections.len() as u32;
    let inferred = if index == 1 { 2.0 / 9.0 } else { 0.0 };
    ElementDef {
        id: format!("girder_segment_{index}"),
        name: format!("Girder segment {index}"),
        geometry: Geometry::GirderSegment(GirderSegment {
            index,
            axis: Axis { origin: girder_point(from, 0.0, 0.0), direction: d },
            sections,
        }),
        quality: quality(120_000 * slices as u64 / 10, 0.0031, slices, inferred, index == 1),
        provenance: provenance("girder.laz", "box girder: 9 face lines per slice, intersected"),
    }
}

fn quality(points: u64, rms: f64, slices: u32, inferred: f64, occluded: bool) -> FitQuality {
    FitQuality {
        points_used: points,
        residual_rms: rms,
        slices_total: slices + u32::from(occluded),
        slices_used: slices,
        dropped: if occluded {
            vec![DroppedSlice { station: 1.25, reason: "too few points on the web faces".into() }]
        } else {
            vec![]
        },
        inferred_share: inferred,
        warnings: if occluded {
            vec!["cantilever edge IP6–IP7 inferred from neighbouring slices".into()]
        } else {
            vec![]
        },
    }
}

fn provenance(file: &str, method: &str) -> Provenance {
    Provenance {
        sources: vec![format!("scans/{file}").into()],
        method: method.into(),
        parameters: serde_json::Map::new(),
    }
}

/// Pier `index` (1-based) at [`PIER_STATIONS`]: fitted every 0.5 m from 0.5 m to 9 m above the foundation,
/// extents at the foundation top and at the girder soffit.
fn pier(index: u32) -> ElementDef {
    let u = PIER_STATIONS[index as usize - 1];
    let (d, l) = girder_frame();
    let c = girder_point(u, 0.0, 0.0);
    let base = [c[0], c[1], FOOTING_Z[1]];
    let [a, b] = [PIER_SIZE[0] / 2.0, PIER_SIZE[1] / 2.0];
    let corner = |s: f64, x: f64, y: f64| [base[0] + x * d[0] + y * l[0], base[1] + x * d[1] + y * l[1], base[2] + s];
    let sections: Vec<PierSection> = (1..=18)
        .map(|k| {
            let s = 0.5 * k as f64;
            let corners =
                [(-a, -b), (a, -b), (a, b), (-a, b)].map(|(x, y)| vertex(corner(s, x, y), VertexStatus::Measured));
            PierSection { station: s, corners }
        })
        .collect();
    let top = MID[2] - depth(u) - FOOTING_Z[1];
    ElementDef {
        id: format!("pier_{index}"),
        name: format!("Pier {index}"),
        geometry: Geometry::Pier(Pier {
            index,
            axis: Axis { origin: base, direction: [0.0, 0.0, 1.0] },
            sections,
            bottom: Extent { station: 0.0, source: ExtentSource::Foundation },
            top: Extent { station: top, source: ExtentSource::GirderSoffit },
            fillet_radii: None,
            told_fillet: None,
            faces: Default::default(),
        }),
        quality: quality(48_000, 0.0024, 18, 0.0, false),
        provenance: provenance(&format!("pier_{index}.laz"), "rectangular pier: 4 face lines per slice"),
    }
}

fn footing() -> ElementDef {
    let c = girder_point(GIRDER_LENGTH / 2.0, 0.0, 0.0);
    let circles = (0..5)
        .map(|k| Circle {
            z: FOOTING_Z[0] + 0.25 + 0.5 * k as f64,
            centre: [c[0], c[1]],
            radius: FOOTING_RADIUS,
            residual_rms: 0.0042,
            points: 9000,
        })
        .collect();
    ElementDef {
        id: "foundation_1".into(),
        name: "Foundation".into(),
        geometry: Geometry::DrumFooting(DrumFooting { index: 1, circles, z_min: FOOTING_Z[0], z_max: FOOTING_Z[1] }),
        quality: quality(45_000, 0.0042, 5, 0.0, false),
        provenance: provenance("foundation.laz", "cylinder: Kåsa circle per 0.5 m slice"),
    }
}

/// Terrain height at plan offset (x, y) from the mid-span point: a gentle slope with a swale.
pub fn terrain_height(x: f64, y: f64) -> f64 {
    249.6 + 0.004 * x + 0.006 * y + 0.4 * (x / 40.0).cos() * (y / 30.0).cos()
}

/// A 15 × 8 cell grid TIN (10 m cells) centred on the mid-span point; cells within 12 m of the foundation
/// flagged as filled holes.
fn terrain() -> ElementDef {
    let (nx, ny, cell) = (15usize, 8usize, 10.0);
    let (x0, y0) = (-(nx as f64) * cell / 2.0, -(ny as f64) * cell / 2.0);
    let mut vertices = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (x0 + i as f64 * cell, y0 + j as f64 * cell);
            vertices.push([MID[0] + x, MID[1] + y, terrain_height(x, y)]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut triangles = Vec::new();
    let mut filled = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let near = (x0 + (i as f64 + 0.5) * cell).hypot(y0 + (j as f64 + 0.5) * cell) < 12.0;
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            filled.extend([near, near]);
        }
    }
    ElementDef {
        id: "terrain".into(),
        name: "Terrain".into(),
        geometry: Geometry::Terrain(Terrain { vertices, triangles, filled, contours: vec![] }),
        quality: quality(210_000, 0.011, 0, 0.0, false),
        provenance: provenance("terrain.laz", "grid TIN, holes filled by interpolation"),
    }
}

/// The sample bridge (girder sections every [`SECTION_SPACING`]).
pub fn small_bridge() -> ElementSet {
    bridge(SECTION_SPACING)
}

/// The sample bridge with girder sections every `spacing` metres (a divisor of the segment lengths).
pub fn bridge(spacing: f64) -> ElementSet {
    let mut elements: Vec<ElementDef> =
        (0..3).map(|k| girder_segment(k as u32 + 1, SEGMENT_ENDS[k], SEGMENT_ENDS[k + 1], spacing)).collect();
    elements.extend([pier(1), pier(2), footing(), terrain()]);
    ElementSet::new("Sample bridge (Brücke)", 25832, elements)
}
