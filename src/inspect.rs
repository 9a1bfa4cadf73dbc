//! Deviation analysis of the scan against the model: signed distances, statistics per element and class,
//! tolerance checks, out-of-tolerance clusters, reports.
//!
//! Built under issue #6.
