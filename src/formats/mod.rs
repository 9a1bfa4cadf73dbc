//! Viewer formats: glTF 2.0 ([`gltf`], GLB or embedded, with the optional deviation point layer) and USDA
//! ([`usd`]), over the [`scene`] they share (elements grouped under the bridge, with identities and
//! property sets). Point-cloud formats are written by [`crate::cloud::io`], characteristic-value tables by
//! [`crate::fit::table`].
//!
//! May use `model`, `element` and `base`, never [`crate::ifc`] nor inspection: the GlobalIds, classes and
//! property sets come from the model's semantics (`model::semantics`), which the IFC writers write too, and
//! `inspect` builds the [`gltf::PointLayer`] it adds.

pub mod gltf;
pub mod scene;
pub mod usd;
