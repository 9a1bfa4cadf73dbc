//! The girder's solids: its segments lofted section to section in index order, consecutive segments
//! sharing their boundary section (no gaps, no overlaps); crown smoothing and corner fillets as options.

use super::fillet::apply_fillets;
use super::frame::local_axis;
use super::section::{Section, centroid, line_fit, longest_edge};
use super::solid::{beam_quantities, lofted_solid};
use super::{BuildError, LocalFrame, ModelOptions, Solid};
use crate::base::loft::Cap;
use crate::base::mesh::{self, dot, sub};
use crate::element::{Axis, ElementDef, GirderSegment};

/// The girder's segments (element position, segment) lofted in index order, junctions shared.
pub(super) fn solids(
    elements: &[ElementDef],
    mut segments: Vec<(usize, &GirderSegment)>,
    frame: &LocalFrame,
    opts: &ModelOptions,
) -> Result<Vec<(usize, Solid)>, BuildError> {
    segments.sort_by_key(|(_, s)| s.index);
    let err = |i: usize, reason: String| BuildError::of(elements, i, reason);
    let mut sections: Vec<Vec<Section>> = segments.iter().map(|(_, s)| girder_sections(s, frame)).collect();
    if opts.smooth_crown {
        smooth_crown(&mut sections, segments.first().map(|(_, s)| local_axis(&s.axis, frame)));
    }
    if opts.fillets {
        let radii: Vec<Option<&[f64]>> = segments
            .iter()
            .flat_map(|(_, s)| s.sections.iter().map(|x| x.fillet_radii.as_ref().map(|r| &r[..])))
            .collect();
        apply_fillets(&radii, &mut sections, opts.fillet_segments);
    }
    for k in 1..sections.len() {
        let next = segments[k].1;
        let axis = local_axis(&next.axis, frame);
        let boundary = sections[k][0].clone();
        let prev = &mut sections[k - 1];
        // Leave out the previous segment's own copy of the boundary, and any section too near it for the
        // loft (sections are at least this far apart where the fitter placed them).
        let gap = longest_edge(&boundary.ring) * mesh::MIN_SECTION_ANGLE_DEG.to_radians().tan();
        let t_b = dot(centroid(&boundary.ring), axis.direction);
        prev.retain(|s| dot(centroid(&s.ring), axis.direction) < t_b - gap);
        if prev.is_empty() {
            return Err(err(segments[k - 1].0, format!("segment {} overlaps it entirely", next.index)));
        }
        prev.push(boundary);
    }
    segments
        .iter()
        .zip(sections)
        .map(|(&(i, seg), secs)| {
            let axis = local_axis(&seg.axis, frame);
            lofted_solid(&elements[i], seg.index, &secs, Cap::EarClip, |m, secs| {
                let length = dot(sub(centroid(&secs[secs.len() - 1].ring), centroid(&secs[0].ring)), axis.direction);
                beam_quantities(m, secs, length)
            })
            .map(|s| (i, s))
            .map_err(|r| err(i, r))
        })
        .collect()
}

/// The fitted sections of a segment in local coordinates, nine points each (IP1..IP9).
fn girder_sections(g: &GirderSegment, frame: &LocalFrame) -> Vec<Section> {
    g.sections
        .iter()
        .map(|s| Section { s: s.station, ring: s.points.iter().map(|v| frame.to_local(v.p)).collect() })
        .collect()
}

/// Crown points (IP5, ring index 4; before fillets add vertices) smoothed along the girder: the crown's
/// offset from the middle of the deck edges (IP4, IP6) onto a least-squares line along the girder axis.
/// The offset, not the crown itself, is smoothed, so the crown follows a girder that curves in plan or
/// sags, while its ill-conditioned sideways scatter (two nearly parallel deck faces) is averaged out.
fn smooth_crown(sections: &mut [Vec<Section>], axis: Option<Axis>) {
    let Some(axis) = axis else { return };
    let (ip4, ip5, ip6) = (3usize, 4usize, 5usize);
    let edges_mid = |s: &Section| mesh::scale(mesh::add(s.ring[ip4], s.ring[ip6]), 0.5);
    let along = |s: &Section| dot(sub(s.ring[ip5], axis.origin), axis.direction);
    let samples: Vec<(f64, [f64; 3])> =
        sections.iter().flatten().map(|s| (along(s), sub(s.ring[ip5], edges_mid(s)))).collect();
    let lines: Vec<(f64, f64)> = (0..3).map(|k| line_fit(samples.iter().map(|(t, p)| (*t, p[k])))).collect();
    for s in sections.iter_mut().flatten() {
        let t = along(s);
        s.ring[ip5] = mesh::add(edges_mid(s), [0, 1, 2].map(|k| lines[k].0 + lines[k].1 * t));
    }
}
