//! What the model means to every output format alike, computed once so that no format renders another:
//! - each solid's GlobalId, name, IFC class and property / quantity sets, and the project's ([`describe`],
//!   over [`guid`], `class` and `property`), with what the [`ExportOptions`] add besides the model (concrete
//!   class, provenance, the inspection's deviations);
//! - the checked mesh every format draws a solid with ([`checked_mesh`]);
//! - its group in the spatial structure and how it looks (material name, colour, sidedness).
//!
//! The IFC4 and IFC 4.3 writers write these as entities; the glTF / USD scene carries the same GlobalIds,
//! classes and values and the same groups and colours, without consulting the IFC writer.

pub mod guid;

mod class;
mod describe;
mod options;
mod property;

pub use class::Schema;
pub use describe::{DescribedSolid, Semantics, checked_mesh, describe};
pub use options::{Deviation, ExportOptions, iso8601, time_stamp};
pub use property::{
    ELEMENT_STATUS, Measure, NO_CRS, Property, PropertySet, PropertyValues, Quantity, QuantitySet, crs_name,
};

use crate::element::ElementClass;

/// Group names in scene order.
pub const GROUPS: [&str; 3] = ["Superstructure", "Substructure", "Terrain"];

/// The group an element class belongs to (girders carry the deck; piers and footings hold it up).
pub fn group_of(class: ElementClass) -> &'static str {
    match class {
        ElementClass::Girder => GROUPS[0],
        ElementClass::Pier | ElementClass::Foundation | ElementClass::Other => GROUPS[1],
        ElementClass::Terrain => GROUPS[2],
    }
}

/// How a class looks in a viewer: material name, linear RGB base colour, and whether both sides are drawn
/// (terrain is an open surface also seen from below; solids are closed and need only their outside).
pub fn appearance(class: ElementClass) -> (&'static str, [f32; 3], bool) {
    match class {
        ElementClass::Terrain => ("Terrain", [0.30, 0.36, 0.22], true),
        ElementClass::Girder | ElementClass::Pier | ElementClass::Foundation | ElementClass::Other => {
            ("Concrete", [0.55, 0.55, 0.52], false)
        }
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
