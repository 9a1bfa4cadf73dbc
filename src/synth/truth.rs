//! The ground truth of a synthetic scene, in world coordinates: what fitting should recover. The
//! elements' sharp geometry is [`crate::fit::truth`]'s (what `fit --truth` reads back); this adds what only
//! a synthetic scene knows: its placement, labels, supports, terrain, targets and planted defects.

use super::bridge::{self, BridgeParams, Footing, Pier, Placement};
use super::label;
use super::layout::{FootingKind, PierKind};
use super::mesh::V3;
pub use crate::fit::truth::{
    ColumnCircle, ElementTruth, FootingShape, FootingTruth, FoundationTruth, GirderSection, GirderTruth, PierSection,
    PierShape, PierTruth,
};
use serde::{Deserialize, Serialize};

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
    /// The elements' sharp geometry: what a fit is scored against ([`crate::fit::truth::errors`]).
    pub fn elements(&self) -> ElementTruth {
        ElementTruth {
            girder: self.girder.clone(),
            piers: self.piers.clone(),
            foundation: self.foundation.clone(),
            footings: self.footings.clone(),
        }
    }

    /// Every footing: `footings`, or a reference-style bridge's `foundation` cylinder.
    pub fn all_footings(&self) -> Vec<FootingTruth> {
        crate::fit::truth::all_footings(&self.footings, self.foundation.as_ref())
    }
}

#[cfg(test)]
mod tests {
    //! The generator's truth scored by `fit::truth`: exact against itself, and a known move measured as such.
    use super::*;
    use crate::element::{
        Axis, ElementDef, ElementSet, FitQuality, Geometry, GirderSection as Section, GirderSegment, Provenance,
        Vertex, VertexStatus,
    };
    use crate::fit::truth::{ClassError, errors, truth_elements};

    /// A girder segment whose vertices are the truth's own sharp points, moved by `offset`.
    fn girder_from_truth(truth: &ElementTruth, offset: [f64; 3]) -> ElementSet {
        let sections = truth
            .girder
            .sections
            .iter()
            .map(|s| Section {
                station: s.station,
                points: std::array::from_fn(|k| Vertex {
                    p: [s.points[k][0] + offset[0], s.points[k][1] + offset[1], s.points[k][2] + offset[2]],
                    status: VertexStatus::Measured,
                }),
                fillet_radii: None,
            })
            .collect();
        let e = ElementDef {
            id: "girder_segment_1".into(),
            name: "Girder segment 1".into(),
            geometry: Geometry::GirderSegment(GirderSegment {
                index: 1,
                axis: Axis { origin: truth.girder.axis[0], direction: [1.0, 0.0, 0.0] },
                sections,
            }),
            quality: FitQuality::default(),
            provenance: Provenance::default(),
        };
        ElementSet::new("t", 0, vec![e])
    }

    #[test]
    fn truth_against_itself_is_exact_and_an_offset_is_measured() {
        let opts = crate::synth::SynthOptions { preset: crate::synth::Preset::Small, ..Default::default() };
        let truth = compute(&opts.bridge_params(), &opts.placement(), &[]).elements();
        let exact = errors(&girder_from_truth(&truth, [0.0; 3]), &truth);
        assert_eq!(exact.len(), 1);
        assert!(exact[0].max_mm < 1e-6, "{exact:?}");
        let moved = errors(&girder_from_truth(&truth, [0.0, 0.0, 0.004]), &truth);
        // A vertical 4 mm shift: no sharp-point line of the section is closer than 4 mm along the
        // vertical except through the horizontal faces' neighbours, so the error is 4 mm or a bit less.
        assert!(moved[0].rms_mm > 3.0 && moved[0].rms_mm <= 4.0 + 1e-9, "{moved:?}");
    }

    fn truth_of(preset: crate::synth::Preset) -> ElementTruth {
        let opts = crate::synth::SynthOptions { preset, ..Default::default() };
        compute(&opts.bridge_params(), &opts.placement(), &[]).elements()
    }

    fn error_of<'a>(errors: &'a [ClassError], what: &str) -> &'a ClassError {
        errors.iter().find(|e| e.what == what).unwrap_or_else(|| panic!("no {what} in {errors:?}"))
    }

    #[test]
    fn truth_of_every_kind_as_elements_scores_zero() {
        let truth = truth_of(crate::synth::Preset::Mixed4);
        let errors = errors(&truth_elements(&truth), &truth);
        for what in ["measured", "column centre measured", "column radius", "circles", "pad corners"] {
            let e = error_of(&errors, what);
            assert!(e.count > 0 && e.max_mm < 1e-6, "{e:?}");
        }
        // Girder and rectangular piers both score `measured`: one row each, every row exact.
        assert_eq!(errors.iter().filter(|e| e.what == "measured").count(), 2, "{errors:?}");
        assert!(errors.iter().all(|e| e.max_mm < 1e-6), "{errors:?}");
    }

    #[test]
    fn moved_columns_and_pads_are_measured_by_how_far_they_moved() {
        let truth = truth_of(crate::synth::Preset::Viaduct);
        let mut set = truth_elements(&truth);
        for e in &mut set.elements {
            match &mut e.geometry {
                Geometry::Column(c) => {
                    for s in &mut c.sections {
                        s.centre.p[0] += 0.005;
                        s.radius += 0.002;
                    }
                }
                Geometry::PadFooting(f) => {
                    for c in &mut f.corners {
                        c[1] -= 0.007;
                    }
                }
                _ => {}
            }
        }
        let errors = errors(&set, &truth);
        // Columns are vertical: a plan shift is the distance to the axis.
        for (what, mm) in [("column centre measured", 5.0), ("column radius", 2.0), ("pad corners", 7.0)] {
            let e = error_of(&errors, what);
            assert!((e.rms_mm - mm).abs() < 1e-6 && (e.max_mm - mm).abs() < 1e-6, "{e:?}");
        }
    }
}
