//! The ground truth of a synthetic scene, in world coordinates: what fitting should recover.

use super::bridge::{self, BridgeParams, Placement};
use super::label;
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GirderTruth {
    pub label: u8,
    /// World (E, N, H) of the axis start and end at crown height.
    pub axis: [[f64; 3]; 2],
    /// Plan radius of the axis between them (none: straight), m; positive turns left.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_radius: Option<f64>,
    pub fillet_radius: f64,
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PierTruth {
    pub name: String,
    pub label: u8,
    /// World (E, N) of the pier axis.
    pub centre: [f64; 2],
    /// World heights: bottom of the solid, where it meets the ground or foundation, and the soffit.
    pub bottom_z: f64,
    pub ground_z: f64,
    pub top_z: f64,
    /// `foundation` or `terrain`.
    pub bottom_meets: String,
    pub top_meets: String,
    /// Sharp corners of the solid from its bottom to the highest soffit over it (faces show above
    /// `top_z` towards the pier ends where the soffit rises).
    pub sections: Vec<PierSection>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundationTruth {
    pub label: u8,
    pub centre: [f64; 2],
    pub radius: f64,
    pub bottom_z: f64,
    pub top_z: f64,
    /// Terrain height at the centre: the visible part of the cylinder starts about here.
    pub ground_z: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainTruth {
    pub label: u8,
    /// World (E, N) of the extent's boundary, counter-clockwise: the 4 corners, and points every 5 m along
    /// the long sides of a curved bridge's terrain.
    pub outline: Vec<[f64; 2]>,
    pub min_z: f64,
    pub max_z: f64,
}

/// A truth label code and what it stands for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelInfo {
    pub code: u8,
    pub name: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    pub tool_version: String,
    pub placement: Placement,
    pub labels: Vec<LabelInfo>,
    pub girder: GirderTruth,
    pub piers: Vec<PierTruth>,
    pub foundation: Option<FoundationTruth>,
    pub terrain: TerrainTruth,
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
    pub radius: f64,
}

/// Computes the truth of a bridge placed in the world, with registration targets at `targets` (local).
pub fn compute(p: &BridgeParams, pl: &Placement, targets: &[V3]) -> Truth {
    // Points that follow the axis are bent with it; a pier's corners are carried with the axis frame at its
    // station (see `synth::plan`).
    let plan = p.plan();
    let w = |x: f64, y: f64, z: f64| pl.to_world(&plan.bend(V3::new(x, y, z)));
    let carried = |s0: f64, x: f64, y: f64, z: f64| pl.to_world(&plan.carry(s0, V3::new(x, y, z)));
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
    let piers = p
        .piers
        .iter()
        .enumerate()
        .map(|(k, pier)| {
            let e = bridge::pier_extent(p, pier);
            // The solid's sharp corners over all of its visible height: from its bottom (below the
            // ground at its centre where the terrain slopes) to the highest soffit over it.
            let sections = bridge::stations(e.bottom, bridge::highest_soffit(p, pier), p.pier_step)
                .into_iter()
                .map(|z| {
                    let t = (z - e.bottom) / (e.top - e.bottom);
                    PierSection {
                        z: z + pl.origin[2],
                        corners: pier.corners_at(t).iter().map(|&[x, y]| carried(pier.station, x, y, z)).collect(),
                    }
                })
                .collect();
            let c = w(pier.station, pier.offset, 0.0);
            PierTruth {
                name: format!("pier_{}", k + 1),
                label: label::pier(k + 1),
                centre: [c[0], c[1]],
                bottom_z: e.bottom + pl.origin[2],
                ground_z: e.ground + pl.origin[2],
                top_z: e.top + pl.origin[2],
                bottom_meets: if pier.on_foundation { "foundation" } else { "terrain" }.into(),
                top_meets: "girder soffit".into(),
                sections,
            }
        })
        .collect();
    let foundation = p.foundation.as_ref().map(|f| {
        let c = w(f.station, f.offset, 0.0);
        let bottom = p.foundation_bottom(f);
        FoundationTruth {
            label: label::FOUNDATION,
            centre: [c[0], c[1]],
            radius: f.radius,
            bottom_z: bottom + pl.origin[2],
            top_z: bottom + f.height + pl.origin[2],
            ground_z: p.terrain.height(f.station, f.offset) + pl.origin[2],
        }
    });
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
        labels: label::table(p.piers.len()),
        girder,
        piers,
        foundation,
        terrain,
        targets: targets
            .iter()
            .map(|c| TargetTruth { centre: pl.to_world(c), radius: super::targets::RADIUS })
            .collect(),
        defects: Vec::new(),
    }
}
