//! Reverse modelling: closed, outward-oriented solids lofted from element definitions.
//!
//! [`build`] turns an [`ElementSet`] (world coordinates) into a [`Model`]: one [`Solid`] per element, in a
//! local frame near the origin ([`LocalFrame`]: a whole-metre projected offset plus an optional rotation)
//! so that f64 geometry keeps sub-micrometre precision and the IFC file can put the large offset into
//! IfcMapConversion. Every body has passed [`Mesh::check`](crate::base::mesh::Mesh::check) before it leaves this module, and its
//! quantities (length, volume, areas, section areas) are computed from the body itself.
//!
//! One file per element kind builds that kind's solid, and [`build`] dispatches to them by an exhaustive
//! match, so a new kind is a compile error here until it has one:
//! - `girder`: segments are lofted section to section; consecutive segments share their boundary section
//!   (the first section of the next segment ends the previous one: no gaps, no overlaps). Crown (IP5)
//!   smoothing and corner fillets are options, off by default, so measured deformations survive.
//! - `pier`, `column`: from their bottom to their top extent: sections beyond the extents are dropped, the
//!   end sections interpolated or extrapolated by a regression over the nearest fitted sections; a plumb
//!   column of constant circles is one exact cylinder.
//! - `footing`: lofted circles, or one exact cylinder when radius and centre are constant within a tolerance;
//!   `pad_footing`: the prism of its plan rectangle.
//! - `terrain`: stays an open TIN ([`tin`] cleans it for the model files).
//!
//! What the kinds share: `frame` (the local frame and its choice), `section` (sections along an axis and
//! the rings between extents), `solid` (bodies, quantities, lofting a solid), `circle` (circle polygons and
//! exact cylinders), `fillet` (corner fillets).

mod circle;
mod column;
mod fillet;
mod footing;
mod frame;
mod girder;
mod pad_footing;
mod pier;
pub mod reference;
pub mod sample;
mod section;
pub(crate) mod semantics;
mod solid;
mod terrain;
pub mod tin;

pub use circle::{CIRCLE_SAGITTA, Cylinder, circle_prism, circle_ring, circle_vertices};
pub use frame::LocalFrame;
pub use section::REGRESSION_SECTIONS;
pub use solid::{Body, Quantities, Solid};

use crate::element::{ElementDef, ElementSet, Geometry};

/// Modelling options.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOptions {
    /// Replace the crown points (IP5) by a straight regression line along the girder (off: keep deformations).
    pub smooth_crown: bool,
    /// Model fitted corner fillets as arcs of extra polygon vertices.
    pub fillets: bool,
    /// Pieces per fillet arc.
    pub fillet_segments: usize,
    /// Radius and centre spread below which a footing is one exact cylinder, m.
    pub cylinder_tolerance: f64,
    /// Largest gap between a lofted circle and its polygon (sagitta), m.
    pub circle_sagitta: f64,
    /// Turn the local x axis along the first girder segment (written as the IfcMapConversion rotation).
    pub align_to_girder: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            smooth_crown: false,
            fillets: false,
            fillet_segments: 4,
            cylinder_tolerance: 0.01,
            circle_sagitta: CIRCLE_SAGITTA,
            align_to_girder: false,
        }
    }
}

impl ModelOptions {
    /// The modelling options a configuration asks for. Every command that builds solids (`run`, `export`,
    /// `inspect`) starts from these, so one `elements.json` gives the same solids whichever command reads it;
    /// only `export`'s own flags (`--smooth-crown`, `--align-to-girder`, `--fillets`) may add to them.
    pub fn from_config(cfg: &crate::config::Config) -> ModelOptions {
        ModelOptions {
            fillets: cfg.fit.girder.fillets || cfg.fit.pier.fillets,
            cylinder_tolerance: cfg.fit.foundation.cylinder_tolerance,
            ..ModelOptions::default()
        }
    }
}

/// The modelled bridge in a local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Bridge name.
    pub bridge: String,
    /// EPSG code of the projected coordinates; 0 when unknown.
    pub epsg: u32,
    /// The frame every solid's coordinates are local to.
    pub frame: LocalFrame,
    /// One per element, in the order of the element set.
    pub solids: Vec<Solid>,
    /// The girder alignment of the element definitions (world coordinates), when they hold one.
    pub alignment: Option<crate::element::AlignmentDef>,
}

/// Why an element could not be modelled.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError {
    /// Position in the element set.
    pub element: usize,
    /// The element's id.
    pub id: String,
    /// Why its solid could not be built.
    pub reason: String,
}

impl BuildError {
    /// The error of element `element` of `elements`.
    fn of(elements: &[ElementDef], element: usize, reason: String) -> BuildError {
        BuildError { element, id: elements[element].id.clone(), reason }
    }

    /// The crate error for the elements file `path`, naming the element.
    pub fn at(self, path: &std::path::Path) -> crate::Error {
        crate::Error::input(
            path,
            crate::error::Location::Key(format!("elements[{}]", self.element)),
            format!("{}: {}", self.id, self.reason),
        )
    }
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "elements[{}] ({}): {}", self.element, self.id, self.reason)
    }
}

/// Models every element of `set`.
pub fn build(set: &ElementSet, opts: &ModelOptions) -> Result<Model, BuildError> {
    let frame = frame::choose(set, opts);
    let mut segments = Vec::new();
    let mut made: Vec<Option<Result<Solid, String>>> = Vec::with_capacity(set.elements.len());
    for (i, e) in set.elements.iter().enumerate() {
        made.push(match &e.geometry {
            // Lofted together below: consecutive segments share their junction.
            Geometry::GirderSegment(s) => {
                segments.push((i, s));
                None
            }
            Geometry::Pier(p) => Some(pier::solid(e, p, &frame, opts)),
            Geometry::Column(c) => Some(column::solid(e, c, &frame, opts)),
            Geometry::DrumFooting(f) => Some(footing::solid(e, f, &frame, opts)),
            Geometry::PadFooting(f) => Some(pad_footing::solid(e, f, &frame)),
            Geometry::Terrain(t) => Some(terrain::solid(e, t, &frame)),
        });
    }
    // The girder's errors come first, then the other elements' in their order.
    let girder = girder::solids(&set.elements, segments, &frame, opts)?;
    let mut solids = Vec::with_capacity(made.len());
    for (i, m) in made.into_iter().enumerate() {
        solids.push(m.transpose().map_err(|reason| BuildError::of(&set.elements, i, reason))?);
    }
    for (i, solid) in girder {
        solids[i] = Some(solid);
    }
    Ok(Model {
        bridge: set.bridge.clone(),
        epsg: set.epsg,
        frame,
        solids: solids.into_iter().flatten().collect(),
        alignment: set.alignment.clone(),
    })
}

/// A file format for models: model in, file out. Implemented by the IFC writers ([`crate::ifc`]) and the
/// viewer formats ([`crate::formats`]); defined here, upstream of both, so that neither depends on the other
/// or on the factory that picks one ([`crate::export::ModelFormat`]).
pub trait Exporter {
    /// Writes `model` to `path`, all or nothing (through [`crate::base::atomic`]).
    fn export(&self, model: &Model, path: &std::path::Path) -> crate::Result<()>;
}
