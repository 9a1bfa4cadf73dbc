//! STEP
