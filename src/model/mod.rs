//! Reverse modelling: closed, outward-oriented solids lofted from element definitions.
//!
//! [`build`] turns an [`ElementSet`] (world coordinates) into a [`Model`]: one [`Solid`] per element, in a
//! local frame near the origin ([`LocalFrame`]: a whole-metre projected offset plus an optional rotation)
//! so that f64 geometry keeps sub-micrometre precision and the IFC file can put the large offset into
//! IfcMapConversion. Every body has passed [`mesh::Mesh::check`] before it leaves this module, and its
//! quantities (length, volume, areas, section areas) are computed from the body itself.
//!
//! - Girder segments are lofted section to section; consecutive segments share their boundary section
//!   (the first section of the next segment ends the previous one: no gaps, no overlaps). Crown (IP5)
//!   smoothing and corner fillets are options, off by default, so measured deformations survive.
//! - Piers run from their bottom to their top extent: sections beyond the extents are dropped, the end
//!   sections interpolated or extrapolated by a regression over the nearest fitted sections.
//! - Footings are lofted circles, or one exact cylinder when radius and centre are constant within a tolerance.
//! - Terrain stays an open TIN.

pub mod reference;
pub mod sample;
pub(crate) mod semantics;
pub mod tin;

use crate::base::loft::{self, Cap};
use crate::base::mesh::{self, Kind, MIN_ANGLE_DEG, Mesh, dot, norm, polygon_area, sub};
use crate::element::{
    Axis, Column, ElementClass, ElementDef, ElementSet, FitQuality, Footing, Geometry, GirderSegment, PadFooting, Pier,
    Provenance, Terrain,
};

/// Sections used for the regression that extends a solid beyond its fitted sections (the reference
/// workflow used the 5 lowest / 3 highest corner points).
pub const REGRESSION_SECTIONS: usize = 5;

/// A section nearer to a solid end than this angle allows (gap / longest section edge) is dropped, so the
/// side triangles of the last piece stay well above the sliver limit.
const MIN_GAP_ANGLE_DEG: f64 = 1.0;

/// Modelling options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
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

impl Default for Options {
    fn default() -> Self {
        Options {
            smooth_crown: false,
            fillets: false,
            fillet_segments: 4,
            cylinder_tolerance: 0.01,
            circle_sagitta: CIRCLE_SAGITTA,
            align_to_girder: false,
        }
    }
}

impl Options {
    /// The modelling options a configuration asks for. Every command that builds solids (`run`, `export`,
    /// `inspect`) starts from these, so one `elements.json` gives the same solids whichever command reads it;
    /// only `export`'s own flags (`--smooth-crown`, `--align-to-girder`, `--fillets`) may add to them.
    pub fn from_config(cfg: &crate::config::Config) -> Options {
        Options {
            fillets: cfg.fit.girder.fillets || cfg.fit.pier.fillets,
            cylinder_tolerance: cfg.fit.foundation.cylinder_tolerance,
            ..Options::default()
        }
    }
}

/// World = origin + R(rotation) · local, R turning about the vertical axis (counter-clockwise from East).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Projected E, N, H of the local origin, whole metres.
    pub origin: [f64; 3],
    /// Angle of the local x axis from grid East, radians.
    pub rotation: f64,
}

impl LocalFrame {
    pub fn to_local(&self, w: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        let d = sub(w, self.origin);
        [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]
    }
    pub fn to_world(&self, l: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        [self.origin[0] + c * l[0] - s * l[1], self.origin[1] + s * l[0] + c * l[1], self.origin[2] + l[2]]
    }
    /// A direction (no translation) into the local frame.
    pub fn dir_to_local(&self, d: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.rotation.sin_cos();
        [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]
    }
}

/// Default largest gap between a circle and the polygon that stands for it (sagitta), m: 0.1 mm, so the
/// tessellation of a footing biases the deviation analysis by less than a tenth of a millimetre.
pub const CIRCLE_SAGITTA: f64 = 1e-4;

/// An exact vertical cylinder (a footing of constant radius), local coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    /// Centre of the bottom face.
    pub base: [f64; 3],
    pub radius: f64,
    pub height: f64,
}

impl Cylinder {
    /// The closed tessellation: [`circle_prism`] moved to the base.
    pub fn mesh(&self, sagitta: f64) -> Result<Mesh, String> {
        let mut m = circle_prism(self.radius, [0.0, 0.0, self.height], sagitta)?;
        for v in &mut m.vertices {
            *v = mesh::add(*v, self.base);
        }
        Ok(m)
    }
}

/// `n` points of the horizontal circle of radius `r` about `c`, counter-clockwise from +x.
pub fn circle_ring(c: [f64; 3], r: f64, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|j| {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin(), c[2]]
        })
        .collect()
}

/// Longest side band of a circle prism in edge lengths of its polygon.
const PRISM_ASPECT: f64 = 50.0;

/// The closed, outward prism of the circle of `radius` about the origin in the xy plane swept by `sweep`
/// (an extrusion): [`circle_vertices`] per ring for the `sagitta`, fan caps from the ring centres. Shared by
/// the model's cylinders and the IFC reader's extruded circle profiles, so both give the same triangles.
pub fn circle_prism(radius: f64, sweep: [f64; 3], sagitta: f64) -> Result<Mesh, String> {
    if !(radius > 0.0) || sweep[2] == 0.0 {
        return Err(format!(
            "a circle prism needs a positive radius and a sweep out of its plane (radius {radius}, sweep {sweep:?})"
        ));
    }
    let n = circle_vertices(radius, sagitta);
    let base = circle_ring([0.0; 3], radius, n);
    // A tall prism in one band would have needle side triangles (a 15 m column with 25 mm edges: 0.1°):
    // intermediate rings keep every side triangle's smallest angle above about 1°.
    let edge = std::f64::consts::TAU * radius / n as f64;
    let bands = (norm(sweep) / (PRISM_ASPECT * edge)).ceil().max(1.0) as usize;
    let rings: Vec<Vec<[f64; 3]>> = (0..=bands)
        .map(|k| {
            let t = mesh::scale(sweep, k as f64 / bands as f64);
            base.iter().map(|p| mesh::add(*p, t)).collect()
        })
        .collect();
    let mut m = loft::loft(&rings, Cap::Fan)?;
    if sweep[2] < 0.0 {
        m.flip();
    }
    Ok(m)
}

/// The shape of a solid.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// A closed lofted mesh.
    Loft(Mesh),
    /// An exact cylinder; `mesh` is its tessellation (checked like any solid, used by inspection).
    Cylinder { cylinder: Cylinder, mesh: Mesh },
    /// An open surface (terrain); `filled` flags triangles that fill scan holes.
    Surface { mesh: Mesh, filled: Vec<bool> },
}

impl Body {
    pub fn mesh(&self) -> &Mesh {
        match self {
            Body::Loft(m) | Body::Cylinder { mesh: m, .. } | Body::Surface { mesh: m, .. } => m,
        }
    }
}

/// Quantities computed from the body (m, m², m³).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Quantities {
    /// Along the axis (girder, pier); the diameter for a footing.
    pub length: f64,
    /// Footing: diameter across; terrain: none.
    pub width: Option<f64>,
    /// Footing height.
    pub height: Option<f64>,
    /// Mean cross-section area (volume / length for beams and columns, the base area for footings).
    pub cross_section_area: Option<f64>,
    /// Area of every section the solid was lofted through, in order.
    pub section_areas: Vec<f64>,
    /// Surface without the end faces.
    pub outer_surface_area: f64,
    /// Whole surface.
    pub gross_surface_area: f64,
    pub volume: Option<f64>,
}

/// One modelled element.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// The element's stable id (key of derived GUIDs).
    pub id: String,
    pub name: String,
    pub class: ElementClass,
    /// 1-based number within its class.
    pub index: u32,
    pub body: Body,
    pub quantities: Quantities,
    pub quality: FitQuality,
    pub provenance: Provenance,
    /// Median distance between fitted sections / slices, m (none for terrain).
    pub slice_spacing: Option<f64>,
    /// The sections a lofted body runs through, in order, local coordinates (each ring has the same vertex
    /// count, vertex `j` joined to vertex `j` of the next); empty for cylinders and terrain. IFC4X3 writes
    /// them as the cross-sections of the parametric girder (IfcSectionedSolidHorizontal).
    pub rings: Vec<Vec<[f64; 3]>>,
}

/// The modelled bridge in a local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub bridge: String,
    /// EPSG code of the projected coordinates; 0 when unknown.
    pub epsg: u32,
    pub frame: LocalFrame,
    pub solids: Vec<Solid>,
    /// The girder alignment of the element definitions (world coordinates), when they hold one.
    pub alignment: Option<crate::element::AlignmentDef>,
}

/// Why an element could not be modelled.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError {
    /// Position in the element set.
    pub element: usize,
    pub id: String,
    pub reason: String,
}

impl BuildError {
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

/// A section: a station along the element axis and its ring of vertices (local coordinates).
#[derive(Debug, Clone, PartialEq)]
struct Section {
    s: f64,
    ring: Vec<[f64; 3]>,
}

/// Models every element of `set`.
pub fn build(set: &ElementSet, opts: &Options) -> Result<Model, BuildError> {
    let frame = choose_frame(set, opts);
    let mut solids: Vec<Option<Solid>> = vec![None; set.elements.len()];
    let girder: Vec<usize> = {
        let mut g: Vec<usize> =
            (0..set.elements.len()).filter(|&i| set.elements[i].class() == ElementClass::Girder).collect();
        g.sort_by_key(|&i| match &set.elements[i].geometry {
            Geometry::GirderSegment(s) => s.index,
            _ => 0,
        });
        g
    };
    for (i, solid) in girder_solids(set, &girder, &frame, opts)? {
        solids[i] = Some(solid);
    }
    for (i, e) in set.elements.iter().enumerate() {
        let err = |reason: String| BuildError { element: i, id: e.id.clone(), reason };
        let made = match &e.geometry {
            Geometry::GirderSegment(_) => continue,
            Geometry::Pier(p) => pier_solid(e, p, &frame, opts),
            Geometry::Column(c) => column_solid(e, c, &frame, opts),
            Geometry::Footing(f) => footing_solid(e, f, &frame, opts),
            Geometry::PadFooting(f) => pad_footing_solid(e, f, &frame),
            Geometry::Terrain(t) => terrain_solid(e, t, &frame),
        };
        solids[i] = Some(made.map_err(err)?);
    }
    Ok(Model {
        bridge: set.bridge.clone(),
        epsg: set.epsg,
        frame,
        solids: solids.into_iter().flatten().collect(),
        alignment: set.alignment.clone(),
    })
}

/// A whole-metre origin at the centre of the elements in plan and at their lowest point in height, and the
/// rotation of the first girder segment when asked for.
fn choose_frame(set: &ElementSet, opts: &Options) -> LocalFrame {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for e in &set.elements {
        for p in world_points(&e.geometry) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let origin = if lo[0].is_finite() {
        [((lo[0] + hi[0]) / 2.0).round(), ((lo[1] + hi[1]) / 2.0).round(), lo[2].floor()]
    } else {
        [0.0; 3]
    };
    let rotation = set
        .elements
        .iter()
        .find_map(|e| match &e.geometry {
            Geometry::GirderSegment(s) if opts.align_to_girder => Some(s.axis.direction[1].atan2(s.axis.direction[0])),
            _ => None,
        })
        .unwrap_or(0.0);
    LocalFrame { origin, rotation }
}

fn world_points(g: &Geometry) -> Vec<[f64; 3]> {
    match g {
        Geometry::GirderSegment(s) => s.sections.iter().flat_map(|x| x.points.iter().map(|v| v.p)).collect(),
        Geometry::Pier(p) => p.sections.iter().flat_map(|x| x.corners.iter().map(|v| v.p)).collect(),
        Geometry::Column(c) => c.sections.iter().map(|x| x.centre.p).collect(),
        Geometry::PadFooting(f) => {
            f.corners.iter().flat_map(|c| [[c[0], c[1], f.z_min], [c[0], c[1], f.z_max]]).collect()
        }
        Geometry::Footing(f) => f
            .circles
            .iter()
            .flat_map(|c| [[c.centre[0], c.centre[1], f.z_min], [c.centre[0], c.centre[1], f.z_max]])
            .collect(),
        Geometry::Terrain(t) => t.vertices.clone(),
    }
}

/// The girder's segments in index order, junctions shared, lofted.
fn girder_solids(
    set: &ElementSet,
    order: &[usize],
    frame: &LocalFrame,
    opts: &Options,
) -> Result<Vec<(usize, Solid)>, BuildError> {
    let seg = |i: usize| match &set.elements[i].geometry {
        Geometry::GirderSegment(s) => s,
        _ => unreachable!("girder order holds girder segments only"),
    };
    let err = |i: usize, reason: String| BuildError { element: i, id: set.elements[i].id.clone(), reason };
    let mut sections: Vec<Vec<Section>> = order.iter().map(|&i| girder_sections(seg(i), frame)).collect();
    if opts.smooth_crown {
        smooth_crown(&mut sections, order.first().map(|&i| local_axis(&seg(i).axis, frame)));
    }
    if opts.fillets {
        let radii: Vec<Option<&[f64]>> = order
            .iter()
            .flat_map(|&i| seg(i).sections.iter().map(|s| s.fillet_radii.as_ref().map(|r| &r[..])))
            .collect();
        apply_fillets(&radii, &mut sections, opts.fillet_segments);
    }
    for k in 1..sections.len() {
        let axis = local_axis(&seg(order[k]).axis, frame);
        let boundary = sections[k][0].clone();
        let prev = &mut sections[k - 1];
        let gap = min_gap(&boundary.ring);
        let t_b = dot(centroid(&boundary.ring), axis.direction);
        prev.retain(|s| dot(centroid(&s.ring), axis.direction) < t_b - gap);
        if prev.is_empty() {
            return Err(err(order[k - 1], format!("segment {} overlaps it entirely", seg(order[k]).index)));
        }
        prev.push(boundary);
    }
    order
        .iter()
        .zip(sections)
        .map(|(&i, secs)| {
            let e = &set.elements[i];
            let axis = local_axis(&seg(i).axis, frame);
            lofted_solid(e, seg(i).index, &secs, Cap::EarClip, |m, secs| {
                let length = dot(sub(centroid(&secs[secs.len() - 1].ring), centroid(&secs[0].ring)), axis.direction);
                beam_quantities(m, secs, length)
            })
            .map(|s| (i, s))
            .map_err(|r| err(i, r))
        })
        .collect()
}

/// The fitted sections of a segment in local coordinates, nine points each (IP1..IP9).
fn girder_sections(g: &GirderSegment, frame: &LocalFrame) -> Vec<Section> {
    g.sections
        .iter()
        .map(|s| Section { s: s.station, ring: s.points.iter().map(|v| frame.to_local(v.p)).collect() })
        .collect()
}

/// Rounds the corners that have a fitted radius in every section (`radii` in the order of the flattened
/// `sections`): the same corners in all rings — of all segments of a girder — so the loft still pairs
/// vertices across shared junctions. Each arc gets at most `segments` pieces, and fewer where a piece
/// would be so short against the section spacing that the side triangles became slivers (a single
/// piece is a chamfer).
fn apply_fillets(radii: &[Option<&[f64]>], sections: &mut [Vec<Section>], segments: usize) {
    let Some(n) = sections.first().and_then(|s| s.first()).map(|s| s.ring.len()) else { return };
    let pairs = || radii.iter().zip(sections.iter().flatten());
    let spacing = sections.iter().flat_map(|secs| secs.windows(2).map(|w| w[1].s - w[0].s)).fold(0.0, f64::max);
    let limit = spacing * (2.0 * MIN_GAP_ANGLE_DEG).to_radians().tan();
    let pieces: Vec<usize> = (0..n)
        .map(|j| {
            let ok = pairs().all(|(r, s)| r.is_some_and(|r| r.len() == n && loft::can_fillet(&s.ring, j, r[j])));
            if !ok {
                return 0;
            }
            let arc = pairs()
                .map(|(r, s)| r.map_or(0.0, |r| r[j]) * loft::corner_turn(&s.ring, j))
                .fold(f64::INFINITY, f64::min);
            ((arc / limit.max(1e-9)).floor() as usize).clamp(1, segments.max(1))
        })
        .collect();
    if pieces.iter().all(|&k| k == 0) {
        return;
    }
    for (r, s) in radii.iter().zip(sections.iter_mut().flatten()) {
        if let Some(r) = r {
            s.ring = loft::fillet_ring(&s.ring, r, &pieces);
        }
    }
    densify(sections, FILLET_EDGE_LENGTH);
}

/// Longest ring edge once fillets are modelled, m. The arc of a concave fillet (IP2, IP8) sees no vertex
/// but the far ends of the long deck and flange edges, so its short pieces would hang on them as cap
/// slivers; splitting long edges gives the cap triangulation nearby vertices.
const FILLET_EDGE_LENGTH: f64 = 2.0;

/// Splits every ring edge longer than `max_len` (in any ring) evenly, the same way in all rings.
fn densify(sections: &mut [Vec<Section>], max_len: f64) {
    let Some(n) = sections.first().and_then(|s| s.first()).map(|s| s.ring.len()) else { return };
    let all = || sections.iter().flatten();
    let pieces: Vec<usize> = (0..n)
        .map(|j| all().map(|s| norm(sub(s.ring[(j + 1) % n], s.ring[j]))).fold(0.0, f64::max))
        .map(|len| ((len / max_len).ceil() as usize).max(1))
        .collect();
    let pieces = &pieces;
    for s in sections.iter_mut().flatten() {
        let ring = &s.ring;
        s.ring = (0..n)
            .flat_map(|j| {
                let (a, b) = (ring[j], ring[(j + 1) % n]);
                (0..pieces[j]).map(move |k| {
                    let t = k as f64 / pieces[j] as f64;
                    [0, 1, 2].map(|c| a[c] + t * (b[c] - a[c]))
                })
            })
            .collect();
    }
}

/// Crown points (IP5, ring index 4; before fillets add vertices) smoothed along the girder: the crown's
/// offset from the middle of the deck edges (IP4, IP6) onto a least-squares line along the girder axis.
/// The offset, not the crown itself, is smoothed, so the crown follows a girder that curves in plan or
/// sags, while its ill-conditioned sideways scatter (two nearly parallel deck faces) is averaged out.
fn smooth_crown(sections: &mut [Vec<Section>], axis: Option<Axis>) {
    let Some(axis) = axis else { return };
    let (ip4, ip5, ip6) = (3usize, 4usize, 5usize);
    let edges_mid = |s: &Section| mesh::scale(mesh::add(s.ring[ip4], s.ring[ip6]), 0.5);
    let along = |s: &Section| dot(sub(s.ring[ip5], axis.origin), axis.direction);
    let samples: Vec<(f64, [f64; 3])> =
        sections.iter().flatten().map(|s| (along(s), sub(s.ring[ip5], edges_mid(s)))).collect();
    let lines: Vec<(f64, f64)> = (0..3).map(|k| line_fit(samples.iter().map(|(t, p)| (*t, p[k])))).collect();
    for s in sections.iter_mut().flatten() {
        let t = along(s);
        s.ring[ip5] = mesh::add(edges_mid(s), [0, 1, 2].map(|k| lines[k].0 + lines[k].1 * t));
    }
}

/// Least-squares line y = a + b·x; a constant when all x coincide.
fn line_fit(pts: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = pts.collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

fn local_axis(a: &Axis, frame: &LocalFrame) -> Axis {
    let d = frame.dir_to_local(a.direction);
    let len = norm(d);
    Axis {
        origin: frame.to_local(a.origin),
        direction: if len > 0.0 { mesh::scale(d, 1.0 / len) } else { [0.0, 0.0, 1.0] },
    }
}

fn centroid(ring: &[[f64; 3]]) -> [f64; 3] {
    mesh::scale(ring.iter().fold([0.0; 3], |s, p| mesh::add(s, *p)), 1.0 / ring.len() as f64)
}

/// Smallest distance between two lofted sections that keeps side triangles above [`MIN_GAP_ANGLE_DEG`].
fn min_gap(ring: &[[f64; 3]]) -> f64 {
    let longest = (0..ring.len()).map(|j| norm(sub(ring[(j + 1) % ring.len()], ring[j]))).fold(0.0, f64::max);
    longest * MIN_GAP_ANGLE_DEG.to_radians().tan()
}

/// The ring at station `s`: interpolated between the neighbouring sections, or extrapolated by a
/// least-squares line per vertex coordinate over the nearest [`REGRESSION_SECTIONS`] sections.
fn ring_at(sections: &[Section], s: f64) -> Vec<[f64; 3]> {
    let (first, last) = (&sections[0], &sections[sections.len() - 1]);
    let near: &[Section] = if s < first.s {
        &sections[..sections.len().min(REGRESSION_SECTIONS)]
    } else if s > last.s {
        &sections[sections.len().saturating_sub(REGRESSION_SECTIONS)..]
    } else {
        let k = sections.windows(2).position(|w| s <= w[1].s).unwrap_or(0);
        let (a, b) = (&sections[k], &sections[k + 1]);
        let t = if b.s > a.s { (s - a.s) / (b.s - a.s) } else { 0.0 };
        return a.ring.iter().zip(&b.ring).map(|(p, q)| [0, 1, 2].map(|c| p[c] + t * (q[c] - p[c]))).collect();
    };
    (0..first.ring.len())
        .map(|j| {
            [0, 1, 2].map(|c| {
                let (a, b) = line_fit(near.iter().map(|x| (x.s, x.ring[j][c])));
                a + b * s
            })
        })
        .collect()
}

/// Sections from `lo` to `hi`: the two end rings plus the fitted ones strictly between, leaving out any
/// nearer than [`min_gap`] to an end or to the previous section kept (slices fitted twice at one height).
fn sections_between(sections: &[Section], lo: f64, hi: f64) -> Vec<Section> {
    let start = Section { s: lo, ring: ring_at(sections, lo) };
    let end = Section { s: hi, ring: ring_at(sections, hi) };
    let mut out = vec![start];
    for s in sections {
        let g = min_gap(&s.ring);
        let last = out[out.len() - 1].s;
        if s.s > last + g && s.s < hi - g {
            out.push(s.clone());
        }
    }
    out.push(end);
    out
}

fn pier_solid(e: &ElementDef, p: &Pier, frame: &LocalFrame, opts: &Options) -> Result<Solid, String> {
    let fitted: Vec<Section> = p
        .sections
        .iter()
        .map(|s| Section { s: s.station, ring: s.corners.iter().map(|v| frame.to_local(v.p)).collect() })
        .collect();
    let mut nested = vec![fitted];
    if opts.fillets {
        apply_fillets(
            &vec![p.fillet_radii.as_ref().map(|r| &r[..]); p.sections.len()],
            &mut nested,
            opts.fillet_segments,
        );
    }
    let secs = sections_between(&nested[0], p.bottom.station, p.top.station);
    let length = p.top.station - p.bottom.station;
    let mut solid = lofted_solid(e, p.index, &secs, Cap::EarClip, |m, secs| beam_quantities(m, secs, length))?;
    solid.slice_spacing = median_spacing(p.sections.iter().map(|s| s.station));
    Ok(solid)
}

/// A circular column: an exact cylinder when it is plumb and its circles agree within the cylinder
/// tolerance over the whole height (IFC writes it as an extruded circle profile), else the loft of its
/// circles, each with the vertex count that keeps the widest within the sagitta.
fn column_solid(e: &ElementDef, c: &Column, frame: &LocalFrame, opts: &Options) -> Result<Solid, String> {
    let length = c.top.station - c.bottom.station;
    let at = |s: f64| frame.to_local(std::array::from_fn(|i| c.axis.origin[i] + s * c.axis.direction[i]));
    let mut solid = match straight_column(c, opts.cylinder_tolerance) {
        Some(r) => {
            let base = at(c.bottom.station);
            let height = at(c.top.station)[2] - base[2];
            let (body, mut quantities) = exact_cylinder(Cylinder { base, radius: r, height }, opts.circle_sagitta)?;
            // A column's length runs along its axis, and a column has no separate height.
            (quantities.length, quantities.height) = (length, None);
            solid_of(e, c.index, body, quantities)
        }
        None => {
            let r_max = c.sections.iter().map(|x| x.radius).fold(0.0, f64::max);
            let n = circle_vertices(r_max, opts.circle_sagitta);
            let fitted: Vec<Section> = c
                .sections
                .iter()
                .map(|x| Section { s: x.station, ring: circle_ring(frame.to_local(x.centre.p), x.radius, n) })
                .collect();
            let secs = sections_between(&fitted, c.bottom.station, c.top.station);
            lofted_solid(e, c.index, &secs, Cap::Fan, |m, secs| {
                let mut q = beam_quantities(m, secs, length);
                q.width = Some(2.0 * r_max);
                q
            })?
        }
    };
    solid.slice_spacing = median_spacing(c.sections.iter().map(|s| s.station));
    Ok(solid)
}

/// The body of an exact cylinder (its tessellation checked) and its quantities as a footing's: length and
/// width the diameter, the height, areas and volume from the radius.
fn exact_cylinder(cylinder: Cylinder, sagitta: f64) -> Result<(Body, Quantities), String> {
    let mesh = cylinder.mesh(sagitta)?;
    mesh.check(Kind::Solid)?;
    let (r, height) = (cylinder.radius, cylinder.height);
    let area = std::f64::consts::PI * r * r;
    let lateral = std::f64::consts::TAU * r * height;
    let quantities = Quantities {
        length: 2.0 * r,
        width: Some(2.0 * r),
        height: Some(height),
        cross_section_area: Some(area),
        section_areas: vec![area, area],
        outer_surface_area: lateral,
        gross_surface_area: lateral + 2.0 * area,
        volume: Some(area * height),
    };
    Ok((Body::Cylinder { cylinder, mesh }, quantities))
}

/// The mean radius of a column whose axis is plumb and whose circles all lie within `tol` of one vertical
/// cylinder (centre and radius).
fn straight_column(c: &Column, tol: f64) -> Option<f64> {
    let plumb = c.axis.direction[2] / c.axis.direction.iter().map(|v| v * v).sum::<f64>().sqrt();
    let n = c.sections.len() as f64;
    let r = c.sections.iter().map(|x| x.radius).sum::<f64>() / n;
    let cx = c.sections.iter().map(|x| x.centre.p[0]).sum::<f64>() / n;
    let cy = c.sections.iter().map(|x| x.centre.p[1]).sum::<f64>() / n;
    let height = c.top.station - c.bottom.station;
    let ok = (1.0 - plumb) * height < tol
        && c.sections
            .iter()
            .all(|x| (x.radius - r).abs() <= tol && (x.centre.p[0] - cx).hypot(x.centre.p[1] - cy) <= tol);
    ok.then_some(r)
}

/// A rectangular spread footing: the prism of its plan rectangle from `z_min` to `z_max`.
fn pad_footing_solid(e: &ElementDef, f: &PadFooting, frame: &LocalFrame) -> Result<Solid, String> {
    let ring = |z: f64| -> Vec<[f64; 3]> { f.corners.iter().map(|c| frame.to_local([c[0], c[1], z])).collect() };
    let height = f.z_max - f.z_min;
    let side =
        |k: usize| (f.corners[(k + 1) % 4][0] - f.corners[k][0]).hypot(f.corners[(k + 1) % 4][1] - f.corners[k][1]);
    let (a, b) = ((side(0) + side(2)) / 2.0, (side(1) + side(3)) / 2.0);
    let secs = [Section { s: f.z_min, ring: ring(f.z_min) }, Section { s: f.z_max, ring: ring(f.z_max) }];
    let mut solid = lofted_solid(e, f.index, &secs, Cap::EarClip, |m, secs| {
        let mut q = beam_quantities(m, secs, height);
        q.length = a.max(b);
        q.width = Some(a.min(b));
        q.height = Some(height);
        q.cross_section_area = secs.first().map(|s| polygon_area(&s.ring));
        q
    })?;
    solid.slice_spacing = None;
    Ok(solid)
}

fn footing_solid(e: &ElementDef, f: &Footing, frame: &LocalFrame, opts: &Options) -> Result<Solid, String> {
    let r_max = f.circles.iter().map(|c| c.radius).fold(0.0, f64::max);
    let n = circle_vertices(r_max, opts.circle_sagitta);
    let centre = |c: &crate::element::Circle| frame.to_local([c.centre[0], c.centre[1], c.z]);
    let ring = |c: [f64; 3], r: f64| circle_ring(c, r, n);
    let height = f.z_max - f.z_min;
    let mut solid = match constant_circle(f, frame, opts.cylinder_tolerance) {
        Some((c, r)) => {
            let base = [c[0], c[1], f.z_min - frame.origin[2]];
            let (body, quantities) = exact_cylinder(Cylinder { base, radius: r, height }, opts.circle_sagitta)?;
            solid_of(e, f.index, body, quantities)
        }
        None => {
            // Slices in height order (the elements file does not require it).
            let mut fitted: Vec<Section> =
                f.circles.iter().map(|c| Section { s: c.z, ring: ring(centre(c), c.radius) }).collect();
            fitted.sort_by(|a, b| a.s.total_cmp(&b.s));
            let secs = sections_between(&fitted, f.z_min, f.z_max);
            lofted_solid(e, f.index, &secs, Cap::Fan, |m, secs| {
                let mut q = beam_quantities(m, secs, height);
                q.length = 2.0 * r_max;
                q.width = Some(2.0 * r_max);
                q.height = Some(height);
                q.cross_section_area = secs.first().map(|s| polygon_area(&s.ring));
                q
            })?
        }
    };
    solid.slice_spacing = median_spacing(f.circles.iter().map(|c| c.z));
    Ok(solid)
}

/// Vertices per circle so the polygon stays within `sagitta` of the circle (a multiple of 4, at least 16).
pub fn circle_vertices(radius: f64, sagitta: f64) -> usize {
    let half = (1.0 - (sagitta / radius).min(1.0)).acos();
    let n = (std::f64::consts::PI / half.max(1e-3)).ceil() as usize;
    n.div_ceil(4).max(4) * 4
}

/// Mean centre (local) and radius when every circle lies within `tol` of them.
fn constant_circle(f: &Footing, frame: &LocalFrame, tol: f64) -> Option<([f64; 3], f64)> {
    let n = f.circles.len() as f64;
    let r = f.circles.iter().map(|c| c.radius).sum::<f64>() / n;
    let cx = f.circles.iter().map(|c| c.centre[0]).sum::<f64>() / n;
    let cy = f.circles.iter().map(|c| c.centre[1]).sum::<f64>() / n;
    let ok = f.circles.iter().all(|c| (c.radius - r).abs() <= tol && (c.centre[0] - cx).hypot(c.centre[1] - cy) <= tol);
    ok.then(|| (frame.to_local([cx, cy, frame.origin[2]]), r))
}

fn terrain_solid(e: &ElementDef, t: &Terrain, frame: &LocalFrame) -> Result<Solid, String> {
    let mut mesh =
        Mesh { vertices: t.vertices.iter().map(|p| frame.to_local(*p)).collect(), triangles: t.triangles.clone() };
    let mut filled = t.filled.clone();
    let peeled = mesh.drop_slivers(&mut filled);
    mesh.check(Kind::Surface)?;
    let area = mesh.area();
    let quantities = Quantities { outer_surface_area: area, gross_surface_area: area, ..Default::default() };
    let mut solid = solid_of(e, 1, Body::Surface { mesh, filled }, quantities);
    if peeled > 0 {
        solid
            .quality
            .warnings
            .push(format!("{peeled} sliver triangles (smallest angle < {MIN_ANGLE_DEG}°) left out of the surface"));
    }
    Ok(solid)
}

/// Lofts `secs`, checks the mesh, and computes the quantities with `quantities`.
fn lofted_solid(
    e: &ElementDef,
    index: u32,
    secs: &[Section],
    cap: Cap,
    quantities: impl Fn(&Mesh, &[Section]) -> Quantities,
) -> Result<Solid, String> {
    if let Some(s) = secs.iter().find(|s| !loft::is_simple(&s.ring)) {
        return Err(format!("the section at station {:.3} m intersects itself (corners out of order?)", s.s));
    }
    let rings: Vec<Vec<[f64; 3]>> = secs.iter().map(|s| s.ring.clone()).collect();
    let mesh = loft::loft(&rings, cap)?;
    mesh.check(Kind::Solid)?;
    let q = quantities(&mesh, secs);
    let mut solid = solid_of(e, index, Body::Loft(mesh), q);
    solid.slice_spacing = median_spacing(secs.iter().map(|s| s.s));
    solid.rings = rings;
    Ok(solid)
}

fn solid_of(e: &ElementDef, index: u32, body: Body, quantities: Quantities) -> Solid {
    Solid {
        id: e.id.clone(),
        name: e.name.clone(),
        class: e.class(),
        index,
        body,
        quantities,
        quality: e.quality.clone(),
        provenance: e.provenance.clone(),
        slice_spacing: None,
        rings: Vec::new(),
    }
}

/// Quantities of a lofted beam or column of axis length `length`.
fn beam_quantities(m: &Mesh, secs: &[Section], length: f64) -> Quantities {
    let section_areas: Vec<f64> = secs.iter().map(|s| polygon_area(&s.ring)).collect();
    let ends = section_areas.first().copied().unwrap_or(0.0) + section_areas.last().copied().unwrap_or(0.0);
    let volume = m.volume();
    let area = m.area();
    Quantities {
        length,
        width: None,
        height: None,
        cross_section_area: (length > 0.0).then(|| volume / length),
        section_areas,
        outer_surface_area: area - ends,
        gross_surface_area: area,
        volume: Some(volume),
    }
}

fn median_spacing(stations: impl Iterator<Item = f64>) -> Option<f64> {
    let s: Vec<f64> = stations.collect();
    let mut d: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied()
}

/// A file format for models: model in, file out. Implemented by the IFC writers ([`crate::ifc`]) and the
/// viewer formats ([`crate::formats`]); defined here, upstream of both, so that neither depends on the other
/// or on the factory that picks one ([`crate::export::ModelFormat`]).
pub trait Exporter {
    /// Writes `model` to `path`, all or nothing (through [`crate::base::atomic`]).
    fn export(&self, model: &Model, path: &std::path::Path) -> crate::Result<()>;
}
