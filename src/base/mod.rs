//! The base layer: stage-neutral building blocks that every pipeline stage may use and that use no stage.
//!
//! - [`robust`]: robust numerics (quantiles, MAD scale, Tukey weights, 2-D lines and circles, RANSAC, hulls);
//! - [`rng`]: the seeded SplitMix64 generator, so every randomised step gives the same answer on every run;
//! - [`sets`]: disjoint sets (union–find);
//! - [`mesh`]: triangle meshes, their checks (closed, outward, no slivers) and the 3-vector helpers;
//!   [`loft`]: closed solids lofted through rings of sections, with caps and fillets;
//! - [`label`]: the point label codes (LAS classification) shared by the synthetic scanner, segmentation and
//!   inspection;
//! - [`pose`]: rigid station poses (file coordinates → world);
//! - [`atomic`]: all-or-nothing file writing, the one way asbuilt writes a file.
//!
//! These are here, and not in the stage that first needed them, so that dependencies follow the pipeline:
//! `prep`, `segment`, `fit`, `ifc` and `inspect` share them without importing one another or the synthetic
//! generator ([`crate::synth`], a leaf nothing in production imports).

pub mod atomic;
pub mod base64;
pub mod label;
pub(crate) mod loft;
pub mod mesh;
pub mod pose;
pub mod rng;
pub mod robust;
pub(crate) mod sets;
