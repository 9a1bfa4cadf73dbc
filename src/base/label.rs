//! Point label codes, written as LAS classification: ASPRS codes where one fits, user codes (≥ 64) else.
//!
//! The synthetic scanner labels its truth with them, segmentation writes them into the classification
//! channel of its output, and inspection tells structural points from clutter by them; so they live in
//! the base layer rather than in any one of these.

pub const TERRAIN: u8 = 2;
pub const VEGETATION: u8 = 4;
/// Mixed pixel: a return between two surfaces at a depth edge (ASPRS "low noise").
pub const MIXED: u8 = 7;
/// ASPRS "bridge deck".
pub const GIRDER: u8 = 17;
/// Scattered outlier (ASPRS "high noise").
pub const OUTLIER: u8 = 18;
pub const RAILING: u8 = 64;
pub const LAMP: u8 = 65;
pub const VEHICLE: u8 = 66;
/// A registration target (sphere), see `crate::synth::targets`.
pub const TARGET: u8 = 67;
pub const FOUNDATION: u8 = 70;
/// Most piers a scene may have (their codes run up to 255).
pub const MAX_PIERS: usize = 185;

/// Code of pier `k` (1-based).
pub const fn pier(k: usize) -> u8 {
    FOUNDATION + k as u8
}

/// Element file name of a structural label (`girder`, `pier_3` …); `None` for clutter and noise.
pub fn element_name(code: u8) -> Option<String> {
    match code {
        GIRDER => Some("girder".into()),
        FOUNDATION => Some("foundation".into()),
        TERRAIN => Some("terrain".into()),
        c if c > FOUNDATION => Some(format!("pier_{}", c - FOUNDATION)),
        _ => None,
    }
}
