//! The ground truth of a synthetic scene, in world coordinates: what fitting should recover.

use super::bridge::{self, BridgeParams, Footing, Pier, Placement};
use super::label;
use super::layout::{FootingKind, PierKind};
use super::mesh::V3;
use serde::{Deserialize, Serialize};

/// One girder cross-section: the 9 sharp intersection points (IP1…IP9) at a station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GirderSection {
    /// Distance along the axis from the girder start (m).
    pub station: f64,
    /// Crown-to-soffit depth (m).
    pub depth: f64,
    /// World (E, N, H) of IP1…IP9.
    pub points: Vec<[f64; 3]>,
}

/// The girder: its axis and its sharp cross-sections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GirderTruth {
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N, H) of the axis start and end at crown height.
    pub axis: [[f64; 3]; 2],
    /// Plan radius of the axis between them (none: straight), m; positive turns left.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_radius: Option<f64>,
    /// Radius of the rounded corners the scanner saw, m (the sections' points stay sharp).
    pub fillet_radius: f64,
    /// Sharp sections every `section_step` along the axis, first to last.
    pub sections: Vec<GirderSection>,
}

/// One pier section: the 4 sharp corners at a height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierSection {
    /// World height H of the section.
    pub z: f64,
    /// World (E, N, H) of the corners, counter-clockwise seen from above.
    pub corners: Vec<[f64; 3]>,
}

/// One pier: a rectangular wall or a circular column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierTruth {
    /// `pier_k`, 1-based along the axis.
    pub name: String,
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N) of the pier axis.
    pub centre: [f64; 2],
    /// World height of the solid's bottom, m (embedded below the ground for a pier on the terrain).
    pub bottom_z: f64,
    /// World height where it meets the ground or its footing, m.
    pub ground_z: f64,
    /// World height of the soffit at the pier's centre, m.
    pub top_z: f64,
    /// `foundation` or `terrain`.
    pub bottom_meets: String,
    /// `girder soffit`.
    pub top_meets: String,
    /// Sharp corners of the solid from its bottom to the highest soffit over it (faces show above
    /// `top_z` towards the pier ends where the soffit rises); none for a circular column.
    pub sections: Vec<PierSection>,
    /// `rectangle` (corners per slice in `sections`) or `circle` (a circular column: `circles`).
    #[serde(default, skip_serializing_if = "PierShape::is_rectangle")]
    pub shape: PierShape,
    /// A circular column's circles over the same heights as a rectangle's sections.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub circles: Vec<ColumnCircle>,
    /// 0-based index of its support in [`Truth::supports`] (a bridge built from a layout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<usize>,
}

/// The plan shape of a pier.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PierShape {
    /// A rectangular wall or column: corners in [`PierTruth::sections`].
    #[default]
    Rectangle,
    /// A circular column: circles in [`PierTruth::circles`].
    Circle,
}

impl PierShape {
    fn is_rectangle(&self) -> bool {
        *self == PierShape::Rectangle
    }
}

/// One slice of a circular column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnCircle {
    /// World height H of the slice.
    pub z: f64,
    /// World (E, N, H) of the circle's centre.
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// A footing of a multi-span layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FootingTruth {
    /// `foundation` (a bridge's one footing) or `foundation_k`.
    pub name: String,
    /// Truth label code of its returns.
    pub label: u8,
    /// 0-based index of its support in [`Truth::supports`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<usize>,
    /// Its plan shape (written inline, with `kind`).
    #[serde(flatten)]
    pub shape: FootingShape,
    /// World height of its bottom, m.
    pub bottom_z: f64,
    /// World height of its top, where the piers stand, m.
    pub top_z: f64,
    /// Terrain height at the centre.
    pub ground_z: f64,
}

/// A footing's plan shape, world (E, N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FootingShape {
    /// A vertical cylinder.
    Cylinder {
        /// World (E, N) of its axis.
        centre: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// A rectangular pad.
    Rectangle {
        /// The four plan corners, counter-clockwise seen from above.
        corners: [[f64; 2]; 4],
    },
}

/// One support of a multi-span layout: what stands there and the names of its elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SupportTruth {
    /// Distance along the axis from the girder start (m).
    pub station: f64,
    /// What stands on it.
    pub pier_kind: PierKind,
    /// What its piers stand on.
    pub footing_kind: FootingKind,
    /// Names of its piers (`pier_k`).
    pub piers: Vec<String>,
    /// Name of its footing, if it has one (`foundation` or `foundation_k`).
    pub footings: Vec<String>,
}

/// The one cylindrical footing of a reference-style bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundationTruth {
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N) of the cylinder's axis.
    pub centre: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// World height of its bottom, m.
    pub bottom_z: f64,
    /// World height of its top, m.
    pub top_z: f64,
    /// Terrain height at the centre: the visible part of the cylinder starts about here.
    pub ground_z: f64,
}

/// The terrain's extent and height range (its surface is `truth/terrain.ply`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainTruth {
    /// Truth label code of its returns.
    pub label: u8,
    /// World (E, N) of the extent's boundary, counter-clockwise: the 4 corners, and points every 5 m along
    /// the long sides of a curved bridge's terrain.
    pub outline: Vec<[f64; 2]>,
    /// Lowest world height of the terrain mesh, m.
    pub min_z: f64,
    /// Highest world height of the terrain mesh, m.
    pub max_z: f64,
}

/// A truth label code and what it stands for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelInfo {
    /// The code, as in the scan's classification.
    pub code: u8,
    /// What it stands for (`girder`, `pier_2`, `mixed pixel`, …).
    pub name: String,
}

/// truth.json: the sharp geometry of every element in world coordinates, and the label table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The asbuilt version that made the scene.
    pub tool_version: String,
    /// Where the bridge's local frame stands in the world.
    pub placement: Placement,
    /// Every label code the scan uses.
    pub labels: Vec<LabelInfo>,
    /// The girder.
    pub girder: GirderTruth,
    /// Every pier, in number order.
    pub piers: Vec<PierTruth>,
    /// The footing when a bridge has exactly one and it is a cylinder (the reference's layout, as older
    /// tooling reads it); `footings` lists every footing of any kind.
    pub foundation: Option<FoundationTruth>,
    /// The terrain.
    pub terrain: TerrainTruth,
    /// The supports along the axis, for a bridge built from a layout.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<SupportTruth>,
    /// Every footing of a bridge built from a layout, support by support; none for the reference-style
    /// bridges, whose one footing is `foundation` ([`Truth::all_footings`] reads either).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub footings: Vec<FootingTruth>,
    /// Registration target spheres (world), when the survey placed them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<TargetTruth>,
    /// Planted defects (`synth --defect`), when any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub defects: Vec<super::defects::Planted>,
}

/// A registration target sphere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetTruth {
    /// Centre, world (E, N, H).
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// Computes the truth of a bridge placed in the world, with registration targets at `targets` (local).
pub fn compute(p: &BridgeParams, pl: &Placement, targets: &[V3]) -> Truth {
    // Points that follow the axis are bent with it; a pier's corners and a footing are carried with the
    // axis frame at their station (see `synth::plan`).
    let plan = p.plan();
    let w = |x: f64, y: f64, z: f64| pl.to_world(&plan.bend(V3::new(x, y, z)));
    let sections = bridge::stations(0.0, p.length, p.section_step)
        .into_iter()
        .map(|s| GirderSection {
            station: s,
            depth: p.section.depth(s),
            points: p.section.sharp_points(s).iter().map(|&[y, z]| w(s, y, z)).collect(),
        })
        .collect();
    let zc = p.section.crown_height;
    let girder = GirderTruth {
        label: label::GIRDER,
        axis: [w(0.0, 0.0, zc), w(p.length, 0.0, zc)],
        plan_radius: p.plan_radius,
        fillet_radius: p.fillet_radius,
        sections,
    };
    let support_of = |number: usize| p.supports.iter().position(|s| s.piers.contains(&number));
    let piers = p
        .piers
        .iter()
        .enumerate()
        .map(|(k, pier)| PierTruth { support: support_of(k + 1), ..pier_truth(p, pl, k, pier) })
        .collect();
    let footings: Vec<FootingTruth> = p.footings.iter().enumerate().map(|(k, f)| footing_truth(p, pl, k, f)).collect();
    let foundation = match (p.footings.as_slice(), footings.as_slice()) {
        ([Footing::Cylinder(c)], [t]) => Some(FoundationTruth {
            label: label::FOUNDATION,
            centre: [w(c.station, c.offset, 0.0)[0], w(c.station, c.offset, 0.0)[1]],
            radius: c.radius,
            bottom_z: t.bottom_z,
            top_z: t.top_z,
            ground_z: t.ground_z,
        }),
        _ => None,
    };
    let footing_name = |i: usize| footings[i].name.clone();
    let supports = p
        .supports
        .iter()
        .map(|s| SupportTruth {
            station: s.station,
            pier_kind: s.pier_kind,
            footing_kind: s.footing_kind,
            piers: s.piers.iter().map(|k| format!("pier_{k}")).collect(),
            footings: s.footing.into_iter().map(footing_name).collect(),
        })
        .collect();
    let [x0, x1, y0, y1] = bridge::terrain_extent(p);
    let mesh = bridge::terrain_mesh(p);
    let (min_z, max_z) =
        mesh.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v.z), hi.max(v.z)));
    let terrain = TerrainTruth {
        label: label::TERRAIN,
        outline: {
            // A bent terrain's long sides are arcs: sampled every 5 m.
            let along = if plan.is_straight() { vec![x0, x1] } else { bridge::stations(x0, x1, 5.0) };
            let side = |y: f64| along.clone().into_iter().map(move |x| (x, y));
            side(y0)
                .chain(side(y1).rev())
                .map(|(x, y)| {
                    let c = w(x, y, 0.0);
                    [c[0], c[1]]
                })
                .collect()
        },
        min_z: min_z + pl.origin[2],
        max_z: max_z + pl.origin[2],
    };
    Truth {
        tool_version: crate::VERSION.into(),
        placement: *pl,
        labels: label::table(p.piers.len(), p.footings.len()),
        girder,
        piers,
        foundation,
        terrain,
        supports,
        footings: footings
            .into_iter()
            .enumerate()
            .filter(|_| !p.supports.is_empty())
            .map(|(i, f)| FootingTruth { support: p.supports.iter().position(|s| s.footing == Some(i)), ..f })
            .collect(),
        targets: targets
            .iter()
            .map(|c| TargetTruth { centre: pl.to_world(c), radius: super::targets::RADIUS })
            .collect(),
        defects: Vec::new(),
    }
}

/// The truth of pier `k` (0-based): its extents and its sharp section (corners or circle) every
/// `pier_step` over all of its visible height, from its bottom (below the ground at its centre where the
/// terrain slopes) to the highest soffit over it.
fn pier_truth(p: &BridgeParams, pl: &Placement, k: usize, pier: &Pier) -> PierTruth {
    let plan = p.plan();
    let carried = |x: f64, y: f64, z: f64| pl.to_world(&plan.carry(pier.station(), V3::new(x, y, z)));
    let e = bridge::pier_extent(p, pier);
    let heights = bridge::stations(e.bottom, bridge::highest_soffit(p, pier), p.pier_step);
    let fraction = |z: f64| (z - e.bottom) / (e.top - e.bottom);
    let (shape, sections, circles) = match pier {
        Pier::Rect(q) => {
            let section = |z: f64| PierSection {
                z: z + pl.origin[2],
                corners: q.corners_at(fraction(z)).iter().map(|&[x, y]| carried(x, y, z)).collect(),
            };
            (PierShape::Rectangle, heights.into_iter().map(section).collect(), Vec::new())
        }
        Pier::Column(c) => {
            let circle = |z: f64| ColumnCircle {
                z: z + pl.origin[2],
                centre: carried(c.station, c.offset, z),
                radius: c.radius_at(fraction(z)),
            };
            (PierShape::Circle, Vec::new(), heights.into_iter().map(circle).collect())
        }
    };
    let c = pl.to_world(&plan.bend(V3::new(pier.station(), pier.offset(), 0.0)));
    PierTruth {
        name: format!("pier_{}", k + 1),
        label: label::pier(k + 1),
        centre: [c[0], c[1]],
        bottom_z: e.bottom + pl.origin[2],
        ground_z: e.ground + pl.origin[2],
        top_z: e.top + pl.origin[2],
        bottom_meets: if pier.on_foundation() { "foundation" } else { "terrain" }.into(),
        top_meets: "girder soffit".into(),
        sections,
        shape,
        circles,
        support: None,
    }
}

/// The truth of footing `k` (0-based) of the bridge's footings.
fn footing_truth(p: &BridgeParams, pl: &Placement, k: usize, f: &Footing) -> FootingTruth {
    let plan = p.plan();
    let carried = |x: f64, y: f64| {
        let c = pl.to_world(&plan.carry(f.station(), V3::new(x, y, 0.0)));
        [c[0], c[1]]
    };
    let shape = match f {
        Footing::Cylinder(c) => FootingShape::Cylinder { centre: carried(c.station, c.offset), radius: c.radius },
        Footing::Pad(q) => FootingShape::Rectangle { corners: q.corners().map(|[x, y]| carried(x, y)) },
    };
    let count = p.footings.len();
    let code = label::footing_of(k + 1, count);
    let bottom = p.footing_bottom(f);
    FootingTruth {
        name: label::element_name(code).unwrap_or_default(),
        label: code,
        support: None,
        shape,
        bottom_z: bottom + pl.origin[2],
        top_z: bottom + f.height() + pl.origin[2],
        ground_z: p.terrain.height(f.station(), f.offset()) + pl.origin[2],
    }
}

impl Truth {
    /// Every footing: `footings`, or a reference-style bridge's `foundation` cylinder.
    pub fn all_footings(&self) -> Vec<FootingTruth> {
        if !self.footings.is_empty() {
            return self.footings.clone();
        }
        self.foundation
            .iter()
            .map(|f| FootingTruth {
                name: "foundation".into(),
                label: f.label,
                support: None,
                shape: FootingShape::Cylinder { centre: f.centre, radius: f.radius },
                bottom_z: f.bottom_z,
                top_z: f.top_z,
                ground_z: f.ground_z,
            })
            .collect()
    }
}
