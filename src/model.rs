//! Reverse modelling: closed, outward-oriented solids lofted from element definitions.
//!
//! Built under issue #5.
