//! A rectangular pier's solid: its four-corner sections lofted from the bottom extent to the top one.

use super::fillet::apply_fillets;
use super::section::{Section, median_spacing, sections_between};
use super::solid::{beam_quantities, lofted_solid};
use super::{LocalFrame, ModelOptions, Solid};
use crate::base::loft::Cap;
use crate::element::{ElementDef, Pier};

/// A rectangular pier: its sections (filleted where asked and fitted) lofted from its bottom extent to its top.
pub(super) fn solid(e: &ElementDef, p: &Pier, frame: &LocalFrame, opts: &ModelOptions) -> Result<Solid, String> {
    let fitted: Vec<Section> = p
        .sections
        .iter()
        .map(|s| Section { s: s.station, ring: s.corners.iter().map(|v| frame.to_local(v.p)).collect() })
        .collect();
    let mut nested = vec![fitted];
    if opts.fillets {
        apply_fillets(
            &vec![p.fillet_radii.as_ref().map(|r| &r[..]); p.sections.len()],
            &mut nested,
            opts.fillet_segments,
        );
    }
    let secs = sections_between(&nested[0], p.bottom.station, p.top.station);
    let length = p.top.station - p.bottom.station;
    let mut solid = lofted_solid(e, p.index, &secs, Cap::EarClip, |m, secs| beam_quantities(m, secs, length))?;
    solid.slice_spacing = median_spacing(p.sections.iter().map(|s| s.station));
    Ok(solid)
}
