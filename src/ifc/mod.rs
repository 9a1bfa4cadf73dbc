//! IFC: the typed STEP writer ([`step`], entities in [`entities`]), the IFC4 ADD2 TC1 and IFC4X3 ADD2 writers
//! ([`ifc4`], one writer with the schema a parameter; the 4.3-only alignment entities in [`ifc43`], the
//! alignment fitted in [`alignment`]; the document both add to and its relationships in `doc`), and the
//! reader of an IFC file — asbuilt's own, or one another tool wrote — back into a
//! [`Reference`](crate::model::reference::Reference) for inspection ([`read`], over [`step_read`], with the
//! file's units from [`units`] and the geometry other tools write meshed by [`kernel`]).
//!
//! What the file says about each element — GlobalId ([`guid`]), name, class, property and quantity sets —
//! comes from the model's semantics (`model::semantics`, re-exported here where callers name it: [`ExportOptions`],
//! [`Schema`], [`Deviation`]), which glTF and USD carry too; this module writes it as IFC entities.
//!
//! Depends on `model`, `element` and `base` only: not on the viewer formats ([`crate::formats`]) nor on
//! inspection.

pub(crate) mod alignment;
mod doc;
/// The girder alignment fitted from the element definitions' girder sections, as `fit` and `run` store it
/// in `elements.json` (lines, arcs and gradients, which the IFC 4.3 writer then writes as they are).
pub use alignment::fit_elements as fit_alignment;
pub mod entities;
/// GlobalIds: derived in the model's semantics, so that glTF and USD carry the IFC file's.
pub use crate::model::semantics::guid;
pub(crate) mod ifc4;
mod ifc43;
pub mod kernel;
pub mod read;
pub mod step;
pub(crate) mod step_read;
pub mod units;

pub use crate::model::semantics::{Deviation, ExportOptions, NO_CRS, Schema, iso8601, time_stamp};
pub use ifc4::{AlignmentReport, Crs, Ifc4, Ifc4x3, IfcReport, ObjectReport, document, exporter, no_crs_warning};
