//! Preparation of station scans: registration of stations into one frame (ICP on a k-d tree) and
//! cleaning (statistical, radius and small-cluster outlier filters, voxel downsampling).
//!
//! Built under issue #7; today the stages start from an already merged cloud.
