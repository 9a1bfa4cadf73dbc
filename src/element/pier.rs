//! The rectangular pier: four-corner cross-sections along an axis between two extents, and their
//! validation.

use super::{Axis, Check, Extent, Vertex, check_axis, check_ends, check_stations, finite, not_finite};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A pier cross-section: the four corners, going around the section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PierSection {
    /// Height along the pier axis from the axis start, m.
    pub station: f64,
    /// P1–P4 (the names of their table sheets), in order around the section.
    pub corners: [Vertex; 4],
}

/// A rectangular pier column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Pier {
    /// 1-based pier number.
    pub index: u32,
    /// The pier's axis, pointing up through the section centres; stations are measured along it.
    pub axis: Axis,
    /// Fitted cross-sections at increasing stations, at least two.
    pub sections: Vec<PierSection>,
    /// Lower end of the solid (may lie below the fitted sections).
    pub bottom: Extent,
    /// Upper end of the solid, above `bottom` (may lie above the fitted sections).
    pub top: Extent,
    /// Corner fillet radius per corner (in the order of the section corners), m, where fitted: one radius
    /// per corner over the pier's height (a formwork's rounding does not change along a column).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fillet_radii: Option<[f64; 4]>,
    /// The fillet radius the pier's own corners told (the median over its corners), m, whether or not
    /// the model rounds them (`[fit.pier] fillets`): what the fit hands on to the bridge's piers whose
    /// corners do not tell theirs ([`crate::fit::terrain::Surroundings::pier_fillet`]). Not written: a
    /// fit's working figure, not part of the definition.
    #[serde(skip)]
    #[schemars(skip)]
    pub told_fillet: Option<f64>,
    /// How each face was found (face k runs from corner k to corner k + 1): seen, or placed from its
    /// neighbouring faces where no station saw it. Left out when every face was seen.
    #[serde(default, skip_serializing_if = "Pier::all_seen")]
    pub faces: [FaceSight; 4],
}

/// How a pier face was found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FaceSight {
    /// Measured in at least one slice.
    #[default]
    Seen,
    /// No station saw it; placed from the rounded corners its neighbouring faces show: an estimate.
    UnseenFromCorners,
    /// No station saw it, and its neighbouring faces show no corner: placed a fillet radius beyond where
    /// their points end, so at least that far out, farther wherever the view was blocked short of it.
    UnseenAtLeast,
}

impl Pier {
    /// Whether every face was seen (nothing to write).
    fn all_seen(faces: &[FaceSight; 4]) -> bool {
        faces.iter().all(|&f| f == FaceSight::Seen)
    }

    /// A usable axis, at least two sections at increasing stations, the top above the bottom, every corner
    /// finite.
    pub(super) fn validate(&self) -> Check {
        check_axis(&self.axis)?;
        check_stations(self.sections.iter().map(|x| x.station), "sections")?;
        check_ends(&self.bottom, &self.top)?;
        for (k, sec) in self.sections.iter().enumerate() {
            if sec.corners.iter().any(|v| !finite(&v.p)) {
                return not_finite(format!("geometry.sections[{k}].corners"));
            }
        }
        Ok(())
    }
}
