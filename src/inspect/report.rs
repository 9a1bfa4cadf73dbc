//! The content of report.json: every figure of the deviation analysis and the parameters that made it.
//! The JSON schema in `schemas/asbuilt.report.schema.json` is generated from these types ([`schema`]).

use super::stats::{Histogram, Stats};
use crate::config::{Findings, Tolerances};
use crate::element::ElementClass;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Version of the report layout; raised when a field changes meaning (3: histograms over a range that
/// follows the data, no longer ± twice the tolerance).
pub const SCHEMA_VERSION: u32 = 3;

/// Share of a class's or element's points within ± its tolerance that a pass needs, percent: the 95 %
/// confidence the USIBD level of accuracy is stated at (2σ), so a verdict and an LOA band read alike.
pub const PASS_IN_TOL_PCT: f64 = 95.0;

/// Statistics of one scope, for every compared point and, when the scan carries segmentation labels,
/// for structural points and clutter apart (clutter inside the cut-off would otherwise inflate every figure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Group {
    /// Every compared point; absent when none.
    pub all: Option<Stats>,
    /// Points labelled as a structural element (girder, pier, foundation, terrain).
    pub structural: Option<Stats>,
    /// Points labelled otherwise (railings, vegetation, vehicles, mixed pixels, outliers).
    pub clutter: Option<Stats>,
}

/// Point counts of the whole analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Counts {
    /// Points read from the scans.
    pub total: u64,
    /// Points within the cut-off of some element.
    pub compared: u64,
    /// Points farther than the cut-off from every element (railings, clutter, other objects).
    pub not_compared: u64,
    /// Structural points among the not compared ones; `None` without labels.
    pub not_compared_structural: Option<u64>,
    /// Clutter points among the not compared ones; `None` without labels.
    pub not_compared_clutter: Option<u64>,
}

/// The parameters of the analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Parameters {
    /// Points farther than this from every element are not compared, m.
    pub cutoff_m: f64,
    /// Tolerances per class, and the name of the tolerance class.
    pub tolerances: Tolerances,
    /// Whether the scan's labels split structural points from clutter.
    pub labels_used: bool,
    /// Bins of each class histogram (over a range that follows the data, on round bin edges).
    pub histogram_bins: usize,
    /// Edge of the grid cells that connect out-of-tolerance points into clusters, m.
    pub cluster_cell_m: f64,
    /// Fewest points a listed cluster has.
    pub cluster_min_points: usize,
    /// What makes a region a finding (`[findings]` of the configuration).
    pub findings: Findings,
    /// Share of points within tolerance a class or element needs to pass, percent ([`PASS_IN_TOL_PCT`]).
    pub pass_in_tol_pct: f64,
    /// Sign convention of the deviations.
    pub sign: String,
}

/// How a class or an element measures up against its tolerance, judged on its primary points
/// (structural ones when labels are used, else every compared point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Verdict {
    /// At least [`Parameters::pass_in_tol_pct`] % of the points within ± the tolerance, and no finding out
    /// of tolerance: a share alone would pass a girder with one real spall, which holds few of its points.
    pub pass: bool,
    /// Findings out of tolerance on it.
    pub findings_out_of_tolerance: usize,
    /// The USIBD level of accuracy its points reach at 95 % confidence: the finest band (`LOA50` … `LOA10`)
    /// whose upper limit covers 95 % of the |deviations|.
    pub loa: String,
}

impl Verdict {
    /// The verdict on statistics `stats`, with `findings_out` out-of-tolerance findings on the same scope.
    pub fn of(stats: &Group, findings_out: usize) -> Option<Verdict> {
        let s = stats.primary()?;
        Some(Verdict {
            pass: s.in_tol_pct >= PASS_IN_TOL_PCT && findings_out == 0,
            findings_out_of_tolerance: findings_out,
            loa: s.loa.level().into(),
        })
    }
}

/// One element's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ElementReport {
    /// The element's id in elements.json (`girder_segment_1`, `pier_2`, …).
    pub id: String,
    /// The element's human-readable name.
    pub name: String,
    /// Its class, which sets its tolerance.
    pub class: ElementClass,
    /// ± tolerance its points are judged at, mm.
    pub tolerance_mm: f64,
    /// Statistics of the points nearest to it.
    pub stats: Group,
    /// Pass or fail against its tolerance; `None` when no point was compared with it.
    pub verdict: Option<Verdict>,
}

/// One class's results (girder, pier, foundation, terrain).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ClassReport {
    /// The class.
    pub class: ElementClass,
    /// ± tolerance of the class, mm.
    pub tolerance_mm: f64,
    /// Elements of the class in the model.
    pub elements: usize,
    /// Statistics of the points of all its elements.
    pub stats: Group,
    /// Of the structural points when labels are used, else of all compared points of the class.
    pub histogram: Histogram,
    /// Pass or fail against its tolerance; `None` when no point was compared with the class.
    pub verdict: Option<Verdict>,
}

/// A point of a 2D compare with a large deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Gap {
    /// Id of the element the point was compared with.
    pub element: String,
    /// Signed deviation, mm.
    pub deviation_mm: f64,
    /// World E, N, H, m.
    pub at: [f64; 3],
    /// Position in the section plane, m: horizontal offset from the section origin (right of the normal
    /// seen along it).
    pub offset_m: f64,
    /// Position in the section plane, m: height above the section origin, along the plane.
    pub height_m: f64,
}

/// A 2D compare: the deviations of the points within a thin slab around a plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SectionReport {
    /// What the plane cuts ("girder station 42.000 m", "piers at H 12.500 m").
    pub name: String,
    /// World E, N, H of a point on the plane, m.
    pub origin: [f64; 3],
    /// Unit normal of the plane, world axes.
    pub normal: [f64; 3],
    /// Points within this distance of the plane are in the slab, m.
    pub half_width_m: f64,
    /// Classes whose points are used; all when empty.
    pub classes: Vec<ElementClass>,
    /// Only this element's points are used, when given (the default pier sections).
    pub element: Option<String>,
    /// Statistics of every point in the slab; `None` when it holds none.
    pub stats: Option<Stats>,
    /// Per element met by the slab.
    pub elements: Vec<(String, Stats)>,
    /// The largest |deviations| in the slab, largest first.
    pub largest_gaps: Vec<Gap>,
}

/// A connected region of out-of-tolerance points on one element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Cluster {
    /// Id of the element.
    pub element: String,
    /// The element's class.
    pub class: ElementClass,
    /// Out-of-tolerance points in the cluster.
    pub points: u64,
    /// Mean position of the points, world E, N, H, m.
    pub centre: [f64; 3],
    /// Lowest corner of the points' bounding box (taken in the model frame), world E, N, H, m.
    pub min: [f64; 3],
    /// Highest corner of the points' bounding box (taken in the model frame), world E, N, H, m.
    pub max: [f64; 3],
    /// Bounding-box size in the model frame, m.
    pub extent_m: [f64; 3],
    /// The deviation of largest magnitude, with its sign, mm.
    pub max_gap_mm: f64,
    /// Where [`max_gap_mm`](Self::max_gap_mm) is, world E, N, H, m.
    pub max_gap_at: [f64; 3],
    /// Mean signed deviation of the cluster's points, mm.
    pub mean_mm: f64,
}

/// A finding: a surface region of one element displaced consistently, large enough to act on
/// ([`super::findings`]). The BCF topics are these, with these numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Finding {
    /// 1 = most severe.
    pub rank: usize,
    /// Id of the element.
    pub element: String,
    /// The element's class.
    pub class: ElementClass,
    /// The face, from the region's mean outward normal in the model frame (x along the axis, y left, z up):
    /// top, underside, left side, right side, start face, end face.
    pub face: String,
    /// Where on the element, e.g. "left side, chainage 42.0–44.5 m".
    pub region: String,
    /// `bulge` (scan in front of the model surface) or `recess` (behind it: spalling, a hollow).
    pub direction: String,
    /// Surface area of the region, m²: its outline in its own plane grown by half the point spacing.
    pub area_m2: f64,
    /// Scan points in the region.
    pub points: u64,
    /// [`points`](Self::points) per m² of [`area_m2`](Self::area_m2).
    pub density_per_m2: f64,
    /// Depth (negative, recess) or height (positive, bulge): the median deviation magnitude, signed, mm.
    pub depth_mm: f64,
    /// Mean signed deviation of the region's points, mm.
    pub mean_mm: f64,
    /// The deviation of largest magnitude, with its sign, mm.
    pub max_mm: f64,
    /// Where [`max_mm`](Self::max_mm) is, world E, N, H, m.
    pub max_at: [f64; 3],
    /// ± tolerance of the element, mm.
    pub tolerance_mm: f64,
    /// |depth| / tolerance: the ranking key (then area).
    pub severity: f64,
    /// |depth| exceeds the tolerance.
    pub out_of_tolerance: bool,
    /// `high`, or `low` where segmentation is unsure (see `notes`).
    pub confidence: String,
    /// Why the confidence is low: the other elements the region touches.
    pub notes: Vec<String>,
    /// Mean position of the region's points, world E, N, H, m.
    pub centre: [f64; 3],
    /// Lowest corner of the region's bounding box (taken in the model frame), world E, N, H, m.
    pub min: [f64; 3],
    /// Highest corner of the region's bounding box (taken in the model frame), world E, N, H, m.
    pub max: [f64; 3],
    /// Bounding-box size in the model frame, m.
    pub extent_m: [f64; 3],
}

/// A stretch of one side's railing without railing returns, between runs of them ([`crate::inspect`]'s
/// railing check).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RailingGap {
    /// `left` or `right` of the bridge axis, looking along increasing chainage.
    pub side: String,
    /// Where, e.g. "left railing, chainage 50.2–56.1 m".
    pub region: String,
    /// Chainage of the last railing return before the gap, m.
    pub from_chainage: f64,
    /// Chainage of the first railing return after it, m.
    pub to_chainage: f64,
    /// Length of the gap, m.
    pub length_m: f64,
    /// Share of the gap's length along which the deck edge under the railing was seen, %.
    pub deck_edge_seen_pct: f64,
    /// The railing line's foot at the gap's start, world E, N, H, m.
    pub from: [f64; 3],
    /// The railing line's foot at the gap's end, world E, N, H, m.
    pub to: [f64; 3],
    /// The railing line's foot half-way, world E, N, H, m.
    pub centre: [f64; 3],
}

/// One pier's top against the soffit above it ([`crate::inspect`]'s pier-top check): how far below the
/// soffit the pier's face returns stop, side by side. A pier built into the girder runs up into it; one
/// that stops short has settled (or the girder lifted off it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PierTop {
    /// Id of the pier.
    pub element: String,
    /// Its name.
    pub name: String,
    /// Median over the judged sides of the gap between the top of the face returns and the soffit, mm;
    /// `None` when no side could be measured (too few face returns below the soffit, or no soffit seen).
    pub gap_mm: Option<f64>,
    /// The smallest gap the scan can tell from none, mm: the soffit's returns reach this far below it;
    /// `None` when the pier's top was not measured (too few soffit returns around it, or face returns under it).
    pub resolution_mm: Option<f64>,
    /// The gap is at least the pier rule's depth (`findings.pier.min_depth_mm`) and above the resolution:
    /// a finding, and a BCF topic.
    pub clear: bool,
    /// The sides measured, in the bridge's directions.
    pub sides: Vec<PierSide>,
    /// Middle of the pier's top, world E, N, H, m.
    pub centre: [f64; 3],
    /// Lowest corner of the band under the soffit that was looked at, world E, N, H, m.
    pub min: [f64; 3],
    /// Highest corner of that band, world E, N, H, m.
    pub max: [f64; 3],
    /// Surface findings on this pier within the band under the soffit, folded into this one when the pier
    /// is clear: the slot's mixed returns (beams split between the face's new top edge and the soffit
    /// behind it) read as a recess there, a symptom of the gap, not a defect of their own.
    #[serde(default)]
    pub folded_findings: u64,
}

impl PierTop {
    /// Each measured side's gap, e.g. "end face 30 mm, left side 29 mm".
    pub fn sides_text(&self) -> String {
        self.sides.iter().map(|s| format!("{} {:.0} mm", s.face, s.gap_mm)).collect::<Vec<_>>().join(", ")
    }
    /// A sentence on the surface findings folded into this one, or nothing.
    pub fn folded_note(&self) -> String {
        match self.folded_findings {
            0 => String::new(),
            n => format!(
                " {n} surface finding{} just under the soffit (the slot's mixed returns, a recess) {} folded into this one.",
                if n == 1 { "" } else { "s" },
                if n == 1 { "is" } else { "are" }
            ),
        }
    }
}

/// One side of a pier's top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PierSide {
    /// `left side`, `right side`, `start face` or `end face` (of the bridge, looking along its chainage).
    pub face: String,
    /// Gap between the top of this side's face returns and the soffit, mm (no smaller than the resolution).
    pub gap_mm: f64,
    /// Face returns within the band under the soffit.
    pub face_returns: u64,
    /// Soffit returns outside this side.
    pub soffit_returns: u64,
    /// Soffit returns behind this side's face, seen through a slot over the pier (none at a sound joint).
    pub slot_returns: u64,
    /// Whether the side counts towards the pier's gap: it meets the soffit, or its gap shows soffit returns
    /// through the slot. A gap without them is a face hidden near the top, not judged.
    pub judged: bool,
}

/// Out-of-tolerance points of one element in no finding: one summary line, never a topic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Residue {
    /// Id of the element.
    pub element: String,
    /// Its out-of-tolerance points outside every finding.
    pub points: u64,
    /// The largest of their deviations in magnitude, with its sign, mm.
    pub largest_mm: f64,
    /// Candidate points beyond an edge or corner of the element (mixed pixels, grazing returns).
    pub edge_returns: u64,
    /// Recessed strips along the model's sharp corners that a rounded corner of that radius explains
    /// (the structure's corners are rounded where the model's are not): not findings.
    #[serde(default)]
    pub rounded_corners: u64,
    /// The line as the reports print it.
    pub summary: String,
}

impl Group {
    /// The populations present, each with its name: `all`, then `structural` and `clutter` when labels
    /// split them (the tables' rows, in this order).
    pub fn populations(&self) -> impl Iterator<Item = (&'static str, &Stats)> {
        [("all", &self.all), ("structural", &self.structural), ("clutter", &self.clutter)]
            .into_iter()
            .filter_map(|(name, s)| s.as_ref().map(|s| (name, s)))
    }

    /// The statistics a verdict, a card or a histogram speaks of ([`super::primary`]): the structural
    /// points when labels split them (none when all its points are clutter), else every compared point.
    pub fn primary(&self) -> Option<&Stats> {
        let split = self.structural.is_some() || self.clutter.is_some();
        if split { self.structural.as_ref() } else { self.all.as_ref() }
    }
}

/// report.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct InspectReport {
    /// [`SCHEMA_VERSION`] of the layout.
    pub schema_version: u32,
    /// The asbuilt version that wrote the report.
    pub tool_version: String,
    /// The bridge's name (`project.name`).
    pub bridge: String,
    /// The model file (element definitions) compared.
    pub model: String,
    /// The scan files compared.
    pub scans: Vec<String>,
    /// The parameters of the analysis.
    pub parameters: Parameters,
    /// Points read, compared and not compared.
    pub counts: Counts,
    /// Whole bridge: each point judged at its own element's tolerance.
    pub bridge_stats: Group,
    /// Per class present in the model, in the order girder, pier, foundation, terrain.
    pub classes: Vec<ClassReport>,
    /// Per element, in model order.
    pub elements: Vec<ElementReport>,
    /// The 2D compares asked for (`--station`, `--height`), in the order asked, then the ones every report
    /// shows: each girder segment at its mid-station, each pier at its mid-height ([`super::Slab::defaults`]).
    pub sections: Vec<SectionReport>,
    /// Out-of-tolerance clusters, largest |gap| first.
    pub clusters: Vec<Cluster>,
    /// Out-of-tolerance points in clusters too small to list.
    pub scattered_out_of_tolerance: u64,
    /// What an inspector acts on, most severe first; the BCF topics.
    pub findings: Vec<Finding>,
    /// One line per element for its out-of-tolerance points outside every finding.
    pub residue: Vec<Residue>,
    /// Stretches of a deck edge where the railing is missing (the deck edge below seen): findings of their
    /// own, BCF topics before the surface findings. Empty without labels or railing returns.
    #[serde(default)]
    pub railing_gaps: Vec<RailingGap>,
    /// Stretches without railing returns that are not judged: the deck edge below was not seen either
    /// (`deck_edge_seen_pct` under 80), or returns of another label stand where the railing would.
    #[serde(default)]
    pub railing_unseen: Vec<RailingGap>,
    /// Every pier's top against the soffit; those `clear` of it are findings of their own, BCF topics after
    /// the railing gaps. Empty without piers or girder in the model.
    #[serde(default)]
    pub pier_tops: Vec<PierTop>,
    /// What this analysis does not (yet) do, so nobody mistakes an absence for a result.
    pub notes: Vec<String>,
}

/// The JSON schema of report.json.
pub fn schema() -> serde_json::Value {
    schemars::schema_for!(InspectReport).to_value()
}
