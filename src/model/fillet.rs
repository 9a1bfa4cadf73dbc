//! Corner fillets of lofted sections (girder and pier corners), modelled as arcs of extra ring vertices.

use super::section::{MIN_GAP_ANGLE_DEG, Section};
use crate::base::loft;
use crate::base::mesh::{norm, sub};

/// Rounds the corners that have a fitted radius in every section (`radii` in the order of the flattened
/// `sections`): the same corners in all rings — of all segments of a girder — so the loft still pairs
/// vertices across shared junctions. Each arc gets at most `segments` pieces, and fewer where a piece
/// would be so short against the section spacing that the side triangles became slivers (a single
/// piece is a chamfer).
pub(super) fn apply_fillets(radii: &[Option<&[f64]>], sections: &mut [Vec<Section>], segments: usize) {
    let Some(n) = sections.first().and_then(|s| s.first()).map(|s| s.ring.len()) else { return };
    let pairs = || radii.iter().zip(sections.iter().flatten());
    let spacing = sections.iter().flat_map(|secs| secs.windows(2).map(|w| w[1].s - w[0].s)).fold(0.0, f64::max);
    let limit = spacing * (2.0 * MIN_GAP_ANGLE_DEG).to_radians().tan();
    let pieces: Vec<usize> = (0..n)
        .map(|j| {
            let ok = pairs().all(|(r, s)| r.is_some_and(|r| r.len() == n && loft::can_fillet(&s.ring, j, r[j])));
            if !ok {
                return 0;
            }
            let arc = pairs()
                .map(|(r, s)| r.map_or(0.0, |r| r[j]) * loft::corner_turn(&s.ring, j))
                .fold(f64::INFINITY, f64::min);
            ((arc / limit.max(1e-9)).floor() as usize).clamp(1, segments.max(1))
        })
        .collect();
    if pieces.iter().all(|&k| k == 0) {
        return;
    }
    for (r, s) in radii.iter().zip(sections.iter_mut().flatten()) {
        if let Some(r) = r {
            s.ring = loft::fillet_ring(&s.ring, r, &pieces);
        }
    }
    densify(sections, FILLET_EDGE_LENGTH);
}

/// Longest ring edge once fillets are modelled, m. The arc of a concave fillet (IP2, IP8) sees no vertex
/// but the far ends of the long deck and flange edges, so its short pieces would hang on them as cap
/// slivers; splitting long edges gives the cap triangulation nearby vertices.
const FILLET_EDGE_LENGTH: f64 = 2.0;

/// Splits every ring edge longer than `max_len` (in any ring) evenly, the same way in all rings.
fn densify(sections: &mut [Vec<Section>], max_len: f64) {
    let Some(n) = sections.first().and_then(|s| s.first()).map(|s| s.ring.len()) else { return };
    let all = || sections.iter().flatten();
    let pieces: Vec<usize> = (0..n)
        .map(|j| all().map(|s| norm(sub(s.ring[(j + 1) % n], s.ring[j]))).fold(0.0, f64::max))
        .map(|len| ((len / max_len).ceil() as usize).max(1))
        .collect();
    let pieces = &pieces;
    for s in sections.iter_mut().flatten() {
        let ring = &s.ring;
        s.ring = (0..n)
            .flat_map(|j| {
                let (a, b) = (ring[j], ring[(j + 1) % n]);
                (0..pieces[j]).map(move |k| {
                    let t = k as f64 / pieces[j] as f64;
                    [0, 1, 2].map(|c| a[c] + t * (b[c] - a[c]))
                })
            })
            .collect();
    }
}
