//! Fitting of characteristic parameters per element kind (box girder cross-sections, rectangular pier
//! corners, footing circles, terrain TIN) into element definitions — the pivot of the pipeline.
//!
//! Built under issue #4.
