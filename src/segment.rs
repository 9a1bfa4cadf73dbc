//! Segmentation of a merged bridge scan into element clouds: terrain, girder, piers, foundation and
//! clutter (railings, lamp posts, vegetation, vehicles).
//!
//! Built under issue #7; until then element clouds come segmented (as the reference workflow did by hand,
//! or from `asbuilt synth`'s `segmented/` folder).
