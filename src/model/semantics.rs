//! What an element class means to every output format alike: its group in the spatial structure and how it
//! looks (material name, colour, sidedness). The IFC styles and the glTF / USD materials all draw from here,
//! so the formats show the same groups and colours without one format's writer consulting another's.

use crate::element::ElementClass;

/// Group names in scene order.
pub const GROUPS: [&str; 3] = ["Superstructure", "Substructure", "Terrain"];

/// The group an element class belongs to (girders carry the deck; piers and footings hold it up).
pub fn group_of(class: ElementClass) -> &'static str {
    match class {
        ElementClass::Girder => GROUPS[0],
        ElementClass::Pier | ElementClass::Foundation => GROUPS[1],
        ElementClass::Terrain => GROUPS[2],
    }
}

/// How a class looks in a viewer: material name, linear RGB base colour, and whether both sides are drawn
/// (terrain is an open surface also seen from below; solids are closed and need only their outside).
pub fn appearance(class: ElementClass) -> (&'static str, [f32; 3], bool) {
    match class {
        ElementClass::Terrain => ("Terrain", [0.30, 0.36, 0.22], true),
        _ => ("Concrete", [0.55, 0.55, 0.52], false),
    }
}

/// The sRGB (display) value of a linear colour component, IEC 61966-2-1: what IFC colours are given in,
/// so the IFC styles show the glTF / USD materials' colour.
/// Rounded to 0.001 (finer than an 8-bit channel step), so the file carries short, stable numbers.
pub fn linear_to_srgb(c: f32) -> f64 {
    let c = f64::from(c).clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 1e3).round() / 1e3
}
