//! Point label codes, written as LAS classification: ASPRS codes where one fits, user codes (≥ 64) else.
//!
//! The synthetic scanner labels its truth with them, segmentation writes them into the classification
//! channel of its output, and inspection tells structural points from clutter by them; so they live in
//! the base layer rather than in any one of these.

/// Ground (ASPRS "ground").
pub const TERRAIN: u8 = 2;
/// Vegetation (ASPRS "medium vegetation").
pub const VEGETATION: u8 = 4;
/// Mixed pixel: a return between two surfaces at a depth edge (ASPRS "low noise").
pub const MIXED: u8 = 7;
/// ASPRS "bridge deck".
pub const GIRDER: u8 = 17;
/// Scattered outlier (ASPRS "high noise").
pub const OUTLIER: u8 = 18;
/// Deck furniture: railings and parapets (user code).
pub const RAILING: u8 = 64;
/// Deck furniture: lamp posts (user code).
pub const LAMP: u8 = 65;
/// Vehicles on the deck or under the bridge (user code).
pub const VEHICLE: u8 = 66;
/// A registration target (sphere), see `crate::synth::targets`.
pub const TARGET: u8 = 67;
/// The footing of a bridge with one footing (the reference's cylinder).
pub const FOUNDATION: u8 = 70;
/// Most piers a scene may have (their codes run from 71 to 220).
pub const MAX_PIERS: usize = 150;
/// Code below footing 1's, when a bridge has several footings (`foundation_k`, codes 221 to 255).
const FOOTINGS: u8 = FOUNDATION + MAX_PIERS as u8;
/// Most footings a scene with several may have.
pub const MAX_FOOTINGS: usize = (u8::MAX - FOOTINGS) as usize;

/// Code of pier `k` (1-based).
pub const fn pier(k: usize) -> u8 {
    FOUNDATION + k as u8
}

/// Code of footing `k` (1-based) of a bridge with several footings; a bridge with one has
/// [`FOUNDATION`] ([`footing_of`] picks).
pub const fn footing(k: usize) -> u8 {
    FOOTINGS + k as u8
}

/// Code of footing `k` (1-based) of a bridge with `count` footings.
pub const fn footing_of(k: usize, count: usize) -> u8 {
    if count == 1 { FOUNDATION } else { footing(k) }
}

/// The pier number of a pier code.
pub fn pier_number(code: u8) -> Option<usize> {
    (code > FOUNDATION && code <= FOOTINGS).then(|| (code - FOUNDATION) as usize)
}

/// Whether a code is a footing's (the one foundation or one of several).
pub fn is_footing(code: u8) -> bool {
    code == FOUNDATION || code > FOOTINGS
}

/// Element file name of a structural label (`girder`, `pier_3`, `foundation`, `foundation_2` …); `None`
/// for clutter and noise.
pub fn element_name(code: u8) -> Option<String> {
    match code {
        GIRDER => Some("girder".into()),
        FOUNDATION => Some("foundation".into()),
        TERRAIN => Some("terrain".into()),
        c if c > FOOTINGS => Some(format!("foundation_{}", c - FOOTINGS)),
        c if c > FOUNDATION => Some(format!("pier_{}", c - FOUNDATION)),
        _ => None,
    }
}

/// The code of a structural element by its file name (the inverse of [`element_name`]).
pub fn code_of(name: &str) -> Option<u8> {
    let numbered = |prefix: &str, max: usize| {
        name.strip_prefix(prefix).and_then(|k| k.parse::<usize>().ok()).filter(|k| (1..=max).contains(k))
    };
    match name {
        "girder" => Some(GIRDER),
        "foundation" => Some(FOUNDATION),
        "terrain" => Some(TERRAIN),
        _ => numbered("pier_", MAX_PIERS).map(pier).or_else(|| numbered("foundation_", MAX_FOOTINGS).map(footing)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_codes_round_trip_and_ranges_do_not_overlap() {
        for code in [GIRDER, FOUNDATION, TERRAIN, pier(1), pier(MAX_PIERS), footing(1), footing(MAX_FOOTINGS)] {
            let name = element_name(code).unwrap_or_default();
            assert_eq!(code_of(&name), Some(code), "{name}");
        }
        assert_eq!(footing(MAX_FOOTINGS), u8::MAX);
        assert_eq!(pier_number(pier(MAX_PIERS)), Some(MAX_PIERS));
        assert_eq!(pier_number(footing(1)), None);
        assert!(is_footing(footing(3)) && is_footing(FOUNDATION) && !is_footing(pier(3)));
        assert_eq!(footing_of(1, 1), FOUNDATION);
        assert_eq!(element_name(footing_of(2, 3)).as_deref(), Some("foundation_2"));
    }
}
