//! Rectangular pier: orientation from the footprint, horizontal slices every `slice_spacing`, four robust
//! face lines per slice (tracked from the middle of the pier outward, so ground clutter at the foot
//! starts from clean lines), corners from their intersections, and the axis through the section centres.
//!
//! A face with too few or badly spread points (vegetation, the ground, a shadow) takes the interpolation of
//! its own lines in the nearest slices that measured it, and its corners are flagged inferred; a slice
//! with fewer than two measured faces is dropped as damaged. Each slice is fitted on its own, so faces
//! that flare (mid-span piers) are followed.

use super::section::{Refind, SliceFit, neighbour_line, polygon, track};
use super::{Fitter, Points, hidden_face};
use crate::base::robust::{self, Line2, P2};
use crate::config::PierFit;
use crate::element::*;

/// The [`Fitter`] of piers: rectangular walls with their corners, and round or tapered columns.
pub struct PierFitter<'a> {
    /// The `[fit.pier]` options.
    pub cfg: &'a PierFit,
    /// The corner fillet radius to take where the pier's own corners do not tell theirs (the bridge's
    /// other piers', [`super::terrain::Surroundings::pier_fillet`]), m.
    pub prior_fillet: Option<f64>,
}

/// Points this close to a pier corner stay out of the face fits, m.
const CORNER: f64 = 0.15;

/// Horizontal frame of the pier: `u` along its long side, `v` across.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame2 {
    pub(super) o: P2,
    pub(super) d: P2,
}

impl Frame2 {
    pub(super) fn to_uv(self, p: [f64; 3]) -> P2 {
        let (dx, dy) = (p[0] - self.o[0], p[1] - self.o[1]);
        [dx * self.d[0] + dy * self.d[1], -dx * self.d[1] + dy * self.d[0]]
    }
    pub(super) fn to_xy(self, q: P2) -> P2 {
        [self.o[0] + q[0] * self.d[0] - q[1] * self.d[1], self.o[1] + q[0] * self.d[1] + q[1] * self.d[0]]
    }
}

/// A pier's sections, the quality of their fit, the corner fillet radii where its corners were seen, and
/// how each face was found ([`Pier::faces`]).
struct Sections {
    sections: Vec<PierSection>,
    quality: FitQuality,
    radii: Option<[f64; 4]>,
    /// The median of the radii the pier's own corners told, where they told any.
    told: Option<f64>,
    faces: [FaceSight; 4],
}

/// Points of one horizontal slice in the pier's plan frame, at its height.
pub(super) type Slice = (f64, Vec<P2>);

/// The height range holding the pier: first and last 0.1 m bin with a tenth of the median bin's points.
pub(super) fn z_range(pts: &Points) -> Option<(f64, f64)> {
    robust::dense_extent(pts.xyz.iter().map(|p| p[2]).collect(), 100_000)
}

/// The last resort for a scan too sparse for any face fit: the pier as the prism of the robust plan
/// envelope (2nd–98th percentiles in its frame) of all its points, from `z0` to `z1`, every corner inferred.
fn envelope(pts: &Points, frame: &Frame2, z0: f64, z1: f64) -> std::result::Result<Sections, String> {
    let uv: Vec<P2> = pts.xyz.iter().map(|&p| frame.to_uv(p)).collect();
    let lines =
        initial_rectangle(&uv).ok_or_else(|| format!("too few or too clustered points for a pier ({})", uv.len()))?;
    let poly = polygon(&lines).ok_or("the pier's plan envelope has no corners")?;
    let section = |z: f64| PierSection {
        station: z,
        corners: std::array::from_fn(|j| {
            let xy = frame.to_xy(poly[j]);
            Vertex { p: pts.world([xy[0], xy[1], z]), status: VertexStatus::Inferred }
        }),
    };
    let q = FitQuality {
        points_used: uv.len() as u64,
        slices_total: 2,
        slices_used: 2,
        inferred_share: 1.0,
        warnings: vec![
            "too sparse for face fits: the pier is the plan envelope of all its points, every corner inferred".into(),
        ],
        ..FitQuality::default()
    };
    Ok(Sections {
        sections: vec![section(z0), section(z1)],
        quality: q,
        radii: None,
        told: None,
        faces: Default::default(),
    })
}

/// Fewest points a slice should hold on average; thinner scans get thicker slices.
const SLICE_POINTS: usize = 120;

/// The horizontal slices of the pier in its frame: `n` slices from `z0`, each the points within the
/// configured half thickness of its height — thickened (up to half the spacing) when the scan is so
/// sparse that the median slice holds fewer than [`SLICE_POINTS`]. Slices at the ends whose points do not
/// reach both halves of the slab (the pier ends inside it, so their points sit off the slice's height)
/// are left empty and returned apart. Also returns the half thickness used.
pub(super) fn slices(pts: &Points, frame: &Frame2, z0: f64, n: usize, cfg: &PierFit) -> (Vec<Slice>, Vec<f64>, f64) {
    let spacing = cfg.slice_spacing;
    let collect = |half: f64| {
        let mut raw: Vec<(f64, Vec<P2>, [f64; 2])> =
            (0..n).map(|k| (z0 + k as f64 * spacing, Vec::new(), [0.0; 2])).collect();
        for &p in &pts.xyz {
            let k = ((p[2] - z0) / spacing).round();
            if k >= 0.0 && (k as usize) < n && (p[2] - raw[k as usize].0).abs() <= half {
                let s = &mut raw[k as usize];
                let dz = p[2] - s.0;
                s.2 = [s.2[0].min(dz), s.2[1].max(dz)];
                s.1.push(frame.to_uv(p));
            }
        }
        raw
    };
    let mut half = cfg.slice_half_width;
    let mut raw = collect(half);
    let mut counts: Vec<f64> = raw.iter().map(|s| s.1.len() as f64).collect();
    let median = robust::median(&mut counts);
    if median < SLICE_POINTS as f64 && spacing / 2.0 > half {
        half = (half * SLICE_POINTS as f64 / median.max(1.0)).min(spacing / 2.0);
        raw = collect(half);
    }
    let mut partial = Vec::new();
    for s in raw.iter_mut() {
        if !s.1.is_empty() && (s.2[0] > -0.5 * half || s.2[1] < 0.5 * half) {
            s.1.clear();
            partial.push(s.0);
        }
    }
    (raw.into_iter().map(|(z, p, _)| (z, p)).collect(), partial, half)
}

/// First guess of the four face lines from the 2nd and 98th percentiles of the slice in the pier frame.
pub(super) fn initial_rectangle(pts: &[P2]) -> Option<[Line2; 4]> {
    if pts.len() < 16 {
        return None;
    }
    let mut u: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let mut v: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let (u0, u1) = (robust::quantile(&mut u, 0.02), robust::quantile(&mut u, 0.98));
    let (v0, v1) = (robust::quantile(&mut v, 0.02), robust::quantile(&mut v, 0.98));
    if !(u1 - u0 > 0.1 && v1 - v0 > 0.1) {
        return None;
    }
    // Counter-clockwise: bottom, right, top, left; corner k joins faces k-1 and k.
    Some([
        Line2 { p: [u0, v0], d: [1.0, 0.0] },
        Line2 { p: [u1, v0], d: [0.0, 1.0] },
        Line2 { p: [u1, v1], d: [-1.0, 0.0] },
        Line2 { p: [u0, v1], d: [0.0, -1.0] },
    ])
}

impl Fitter for PierFitter<'_> {
    fn fit(&self, pts: &Points, index: u32) -> std::result::Result<Vec<ElementDef>, String> {
        let cfg = self.cfg;
        if pts.xyz.len() < 50 {
            return Err(format!("a pier needs at least 50 points, the cloud has {}", pts.xyz.len()));
        }
        if super::column::is_round(&super::column::plan_slices(pts, cfg), u64::from(index)) {
            return super::column::fit(pts, index, cfg);
        }
        let (o, d) = robust::footprint_direction(pts.xyz.iter().map(|q| [q[0], q[1]]), 0.05)
            .ok_or("no pier orientation in the footprint")?;
        let frame = Frame2 { o, d };
        let (z0, z1) = z_range(pts).ok_or("the points have no height extent")?;
        // A scan too sparse for the configured slices is fitted with fewer, thicker ones rather than not
        // at all: the spacing doubles until at least two slices hold a section.
        let mut spaced = cfg.clone();
        let (partial, half, Sections { sections, quality: mut q, radii, told, faces }) = loop {
            let n = ((z1 - z0) / spaced.slice_spacing).floor() as usize + 1;
            let (raw, partial, half) = slices(pts, &frame, z0, n, &spaced);
            let fits = track(&raw, CORNER, 4, Refind::OnLoss, initial_rectangle);
            match complete(&fits, &raw, pts, &frame, self.prior_fillet) {
                Ok(done) => break (partial, half, done),
                Err(_) if n <= 3 => break (Vec::new(), spaced.slice_half_width, envelope(pts, &frame, z0, z1)?),
                Err(_) => {
                    spaced.slice_spacing *= 2.0;
                    spaced.slice_half_width = spaced.slice_half_width.max(spaced.slice_spacing / 4.0);
                }
            }
        };
        if spaced.slice_spacing > cfg.slice_spacing {
            q.warnings.push(format!(
                "sparse scan: slices every {:.2} m instead of {:.2} m",
                spaced.slice_spacing, cfg.slice_spacing
            ));
        }
        for z in partial {
            q.dropped.push(DroppedSlice {
                station: pts.world([0.0, 0.0, z])[2],
                reason: "the pier ends inside the slice".into(),
            });
        }
        q.dropped.sort_by(|a, b| a.station.total_cmp(&b.station));
        if half > cfg.slice_half_width {
            q.warnings.push(format!("sparse scan: slices thickened to ±{:.0} mm to hold enough points", half * 1e3));
        }
        let centres: Vec<[f64; 3]> = sections.iter().map(centre).collect();
        let axis = axis_through(&centres, pts.world([0.0, 0.0, z0])[2]).ok_or("the section centres give no axis")?;
        let station = |p: [f64; 3]| (0..3).map(|i| (p[i] - axis.origin[i]) * axis.direction[i]).sum::<f64>();
        let secs: Vec<PierSection> = sections
            .into_iter()
            .map(|mut s| {
                s.station = station(centre(&s));
                s
            })
            .collect();
        let [bottom, top] = cloud_extents(pts, &axis, z1);
        let geometry = Geometry::Pier(Pier {
            index,
            axis,
            sections: secs,
            bottom,
            top,
            fillet_radii: radii.filter(|_| cfg.fillets),
            told_fillet: told,
            faces,
        });
        Ok(vec![pier_def(index, geometry, q, "rectangular pier: 4 robust face lines per slice", cfg)])
    }
}

fn centre(s: &PierSection) -> [f64; 3] {
    std::array::from_fn(|i| s.corners.iter().map(|v| v.p[i]).sum::<f64>() / 4.0)
}

/// Axis: the least-squares line through the section centres, pointing up, starting at height `z0`
/// `zb` (the pier's lowest points, world height).
pub(super) fn axis_through(c: &[[f64; 3]], zb: f64) -> Option<Axis> {
    let n = c.len() as f64;
    let m: [f64; 3] = std::array::from_fn(|i| c.iter().map(|p| p[i]).sum::<f64>() / n);
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in c {
        let v = nalgebra::Vector3::new(p[0] - m[0], p[1] - m[1], p[2] - m[2]);
        cov += v * v.transpose();
    }
    let e = cov.symmetric_eigen();
    let k = (0..3).max_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]))?;
    let mut d = [e.eigenvectors[(0, k)], e.eigenvectors[(1, k)], e.eigenvectors[(2, k)]];
    if d[2] < 0.0 {
        d = d.map(|x| -x);
    }
    // A pier must stand: a tilt beyond 30° means the centres are noise, keep it plumb.
    if !(d[2] > 0.866) {
        d = [0.0, 0.0, 1.0];
    }
    let t = (zb - m[2]) / d[2];
    Some(Axis { origin: [m[0] + t * d[0], m[1] + t * d[1], zb], direction: d })
}

/// For every face that no kept slice measured, its offset from the opposite face as a function of the
/// slice height (see [`hidden_face`]), from the kept slices with their other faces completed; and how it
/// was placed: from the corners, or at least where its neighbours end when most slices showed no corner.
fn hidden_faces(
    kept: &[&SliceFit<4>],
    slices: &[hidden_face::SliceLines],
    radius: f64,
) -> [Option<(hidden_face::OffsetModel, FaceSight)>; 4] {
    std::array::from_fn(|k| {
        if kept.iter().any(|f| f.measured(k)) {
            return None;
        }
        let placed: Vec<_> =
            slices.iter().map(|(_, pts, lines)| hidden_face::slice_offset(pts, lines, k, radius)).collect();
        let samples: Vec<(f64, f64)> =
            slices.iter().zip(&placed).filter_map(|(s, p)| p.map(|(a, _)| (s.0, a))).collect();
        let lower_bounds: Vec<hidden_face::SliceLines> = slices
            .iter()
            .zip(&placed)
            .filter(|(_, p)| p.is_some_and(|(_, how)| how == hidden_face::Placed::BeyondStraightEnd))
            .map(|(s, _)| *s)
            .collect();
        let sight = if 2 * lower_bounds.len() > samples.len() {
            FaceSight::UnseenAtLeast
        } else {
            FaceSight::UnseenFromCorners
        };
        let model = match sight {
            FaceSight::UnseenAtLeast => hidden_face::OffsetModel::fit_lower_bounds(&samples),
            FaceSight::UnseenFromCorners | FaceSight::Seen => hidden_face::OffsetModel::fit(&samples),
        };
        let (model, bounded) = model?.reaching(&lower_bounds, k, radius);
        // Lower bounds whose pooled points show the corners that bound the face are bounds no longer.
        let sight = if bounded { FaceSight::UnseenFromCorners } else { sight };
        Some((model, sight))
    })
}

/// Completes the kept slices (inferring faces from neighbouring slices), converts corners to world
/// coordinates and collects the fit quality. Sections get provisional stations (their height).
/// Also returns the pier's corner fillet radii where its corners tell them, else `prior_fillet`.
fn complete(
    fits: &[Option<SliceFit<4>>],
    raw: &[Slice],
    pts: &Points,
    frame: &Frame2,
    prior_fillet: Option<f64>,
) -> std::result::Result<Sections, String> {
    let mut dropped = Vec::new();
    for (i, f) in fits.iter().enumerate() {
        match f {
            None => dropped.push(DroppedSlice {
                station: raw[i].0,
                reason: format!("no rectangle fitted ({} points)", raw[i].1.len()),
            }),
            Some(f) if f.measured_count() < 2 => dropped.push(DroppedSlice {
                station: f.station,
                reason: format!("damaged: {} of 4 faces covered", f.measured_count()),
            }),
            _ => {}
        }
    }
    let kept: Vec<&SliceFit<4>> = fits.iter().flatten().filter(|f| f.measured_count() >= 2).collect();
    let (mut used, mut ss, mut inferred) = (0u64, 0.0, 0usize);
    let mut sections = Vec::new();
    let slice_points = |z: f64| raw.iter().find(|r| r.0 == z).map(|r| &r.1[..]);
    let own = hidden_face::corner_radii(&kept, slice_points);
    let radii = own.or(prior_fillet.map(|r| [r; 4]));
    // Each slice's faces that it did not measure but a neighbouring slice did, carried over; a face no
    // kept slice measured is hidden, placed from its completed neighbours.
    let carried: Vec<[Line2; 4]> = (0..kept.len())
        .map(|i| {
            std::array::from_fn(|k| {
                let f = kept[i];
                if f.measured(k) { f.lines[k] } else { neighbour_line(&kept, i, k, false).unwrap_or(f.lines[k]) }
            })
        })
        .collect();
    let slices: Vec<hidden_face::SliceLines> = kept
        .iter()
        .zip(&carried)
        .filter_map(|(f, lines)| Some((f.station, slice_points(f.station)?, *lines)))
        .collect();
    let hidden = hidden_faces(&kept, &slices, hidden_face::hidden_corner_radius(radii));
    for (i, f) in kept.iter().enumerate() {
        let mut lines = carried[i];
        for (k, m) in hidden.iter().enumerate() {
            if let Some((m, _)) = m {
                lines[k] = hidden_face::line_at(&carried[i], k, m.at(f.station));
            }
        }
        let Some(poly) = polygon(&lines) else {
            dropped.push(DroppedSlice { station: f.station, reason: "face lines do not intersect".into() });
            continue;
        };
        for lf in f.fits.iter().flatten() {
            used += lf.inliers as u64;
            ss += lf.rms * lf.rms * lf.inliers as f64;
        }
        let corners = std::array::from_fn(|j| {
            let ok = f.measured((j + 3) % 4) && f.measured(j);
            inferred += usize::from(!ok);
            let xy = frame.to_xy(poly[j]);
            Vertex {
                p: pts.world([xy[0], xy[1], f.station]),
                status: if ok { VertexStatus::Measured } else { VertexStatus::Inferred },
            }
        });
        sections.push(PierSection { station: f.station, corners });
    }
    if sections.len() < 2 {
        return Err(format!("only {} of {} pier slices could be fitted", sections.len(), raw.len()));
    }
    dropped.sort_by(|a, b| a.station.total_cmp(&b.station));
    let mut warnings = Vec::new();
    if inferred > 0 {
        warnings.push(format!("{inferred} corners inferred from neighbouring slices (faces partly covered)"));
    }
    if !dropped.is_empty() {
        warnings.push(format!("{} damaged or empty slices dropped", dropped.len()));
    }
    if let (None, Some(r)) = (own, prior_fillet) {
        warnings.push(format!(
            "corner fillets of {:.0} mm taken from the other piers: its own corners do not tell theirs",
            r * 1e3
        ));
    }
    let q = FitQuality {
        points_used: used,
        residual_rms: if used > 0 { (ss / used as f64).sqrt() } else { 0.0 },
        slices_total: raw.len() as u32,
        slices_used: sections.len() as u32,
        inferred_share: inferred as f64 / (4 * sections.len()) as f64,
        dropped: dropped
            .into_iter()
            .map(|mut d| {
                d.station = pts.world([0.0, 0.0, d.station])[2];
                d
            })
            .collect(),
        warnings,
    };
    let faces = hidden.map(|m| m.map_or(FaceSight::Seen, |(_, sight)| sight));
    let told = own.map(|mut r| robust::median(&mut r));
    Ok(Sections { sections, quality: q, radii, told, faces })
}

/// How far from a pier's own extreme points a neighbour surface may be to end the pier, m.
const NEIGHBOUR_REACH: f64 = 1.5;

/// Ties pier extents to their neighbours once every element of a bridge is fitted: the top to the girder
/// soffit above the pier centre, the bottom to the footing it stands on, else to the terrain under it.
/// A neighbour counts when it lies within [`NEIGHBOUR_REACH`] of the pier's own extreme points (which
/// stop short where the scanner could not see, or reach past the joint through mixed pixels).
pub fn attach_extents(elements: &mut [ElementDef]) {
    let Neighbours { soffits, footings, terrains } = Neighbours::of(elements);
    for e in elements.iter_mut() {
        let Some(p) = Standing::of(&mut e.geometry) else { continue };
        let Some(cb) = p.bottom_ring.last().copied() else { continue };
        let dz = p.axis.direction[2];
        // The soffit may rise towards the pier's ends (a haunch peak over the pier): the pier reaches the
        // highest soffit over its top section, so no gap shows under it.
        let highest = p.top_ring.iter().filter_map(|c| soffit_above(&soffits, *c)).reduce(f64::max);
        if let Some(z) = highest {
            let s = (z - p.axis.origin[2]) / dz;
            if (s - p.top.station).abs() <= NEIGHBOUR_REACH {
                *p.top = Extent { station: s, source: ExtentSource::GirderSoffit };
            }
        }
        let below =
            footings.iter().find(|f| f.holds([cb[0], cb[1]])).map(|f| (f.top(), ExtentSource::Foundation)).or_else(
                || lowest_ground(&terrains, p.bottom_ring.iter().copied()).map(|z| (z, ExtentSource::Terrain)),
            );
        if let Some((z, source)) = below {
            let s = (z - p.axis.origin[2]) / dz;
            if (s - p.bottom.station).abs() <= NEIGHBOUR_REACH && s < p.top.station {
                *p.bottom = Extent { station: s, source };
            }
        }
    }
}

/// What piers stand between, in element order: the girder's soffit edges (IP9 and IP1 of every section),
/// the footings and the terrains.
#[derive(Default)]
struct Neighbours {
    soffits: Vec<[World; 2]>,
    footings: Vec<Footprint>,
    terrains: Vec<Terrain>,
}

impl Neighbours {
    /// One exhaustive match over the kinds, so a new kind has to say what it is to a pier.
    fn of(elements: &[ElementDef]) -> Neighbours {
        let mut n = Neighbours::default();
        for e in elements {
            match &e.geometry {
                Geometry::GirderSegment(g) => {
                    n.soffits.extend(g.sections.iter().map(|s| [s.points[8].p, s.points[0].p]))
                }
                Geometry::DrumFooting(f) => n.footings.extend(f.circles.last().map(|c| Footprint::Circle {
                    centre: c.centre,
                    radius: c.radius,
                    top: f.z_max,
                })),
                Geometry::PadFooting(f) => n.footings.push(Footprint::Polygon { corners: f.corners, top: f.z_max }),
                Geometry::Terrain(t) => n.terrains.push(t.clone()),
                // The standing elements themselves.
                Geometry::Pier(_) | Geometry::Column(_) => {}
            }
        }
        n
    }
}

/// The plan outline and top height of a footing, which a pier foot inside it stands on.
enum Footprint {
    Circle { centre: P2, radius: f64, top: f64 },
    Polygon { corners: [P2; 4], top: f64 },
}

impl Footprint {
    fn top(&self) -> f64 {
        match self {
            Footprint::Circle { top, .. } | Footprint::Polygon { top, .. } => *top,
        }
    }
    fn holds(&self, p: P2) -> bool {
        match self {
            Footprint::Circle { centre, radius, .. } => (p[0] - centre[0]).hypot(p[1] - centre[1]) < *radius,
            Footprint::Polygon { corners, .. } => robust::inside_convex(corners, p),
        }
    }
}

/// A pier or column as [`attach_extents`] sees it: its axis, its extents to set, and the positions to look
/// up neighbours at over its bottom and top section (the corners or points around the circle, the centre
/// last).
struct Standing<'a> {
    axis: Axis,
    bottom: &'a mut Extent,
    top: &'a mut Extent,
    bottom_ring: Vec<[f64; 3]>,
    top_ring: Vec<[f64; 3]>,
}

impl<'a> Standing<'a> {
    fn of(g: &'a mut Geometry) -> Option<Standing<'a>> {
        match g {
            Geometry::Pier(p) => {
                let ring = |s: &PierSection| corners_and_centre(s, centre(s)).collect::<Vec<_>>();
                let (b, t) = (ring(p.sections.first()?), ring(p.sections.last()?));
                Some(Standing { axis: p.axis, bottom: &mut p.bottom, top: &mut p.top, bottom_ring: b, top_ring: t })
            }
            Geometry::Column(c) => {
                let ring = |s: &ColumnSection| {
                    let c = s.centre.p;
                    (0..8)
                        .map(|k| {
                            let a = std::f64::consts::TAU * k as f64 / 8.0;
                            [c[0] + s.radius * a.cos(), c[1] + s.radius * a.sin(), c[2]]
                        })
                        .chain(std::iter::once(c))
                        .collect::<Vec<_>>()
                };
                let (b, t) = (ring(c.sections.first()?), ring(c.sections.last()?));
                Some(Standing { axis: c.axis, bottom: &mut c.bottom, top: &mut c.top, bottom_ring: b, top_ring: t })
            }
            Geometry::GirderSegment(_) | Geometry::DrumFooting(_) | Geometry::PadFooting(_) | Geometry::Terrain(_) => {
                None
            }
        }
    }
}

/// The lowest terrain under any of `at` (a pier's faces reach down to the ground on its downhill side).
fn lowest_ground(terrains: &[Terrain], at: impl Iterator<Item = [f64; 3]>) -> Option<f64> {
    at.filter_map(|c| terrains.iter().find_map(|t| super::terrain::height_at(t, [c[0], c[1]]))).reduce(f64::min)
}

/// The corners of a section and a centre point, as positions to look up neighbours at.
fn corners_and_centre(s: &PierSection, c: [f64; 3]) -> impl Iterator<Item = [f64; 3]> + '_ {
    s.corners.iter().map(|v| v.p).chain(std::iter::once(c))
}

/// Height of the girder soffit (bottom flange line IP9–IP1) over a point: interpolated between the
/// nearest sections on either side of it along the girder (or the nearest one, within a metre).
fn soffit_above(soffits: &[[World; 2]], c: [f64; 3]) -> Option<f64> {
    // The nearest section on each side: (offset, soffit height).
    let mut before: Option<(f64, f64)> = None;
    let mut after: Option<(f64, f64)> = None;
    for [a, b] in soffits {
        let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = ux * ux + uy * uy;
        if l2 < 1e-6 {
            continue;
        }
        let t = ((c[0] - a[0]) * ux + (c[1] - a[1]) * uy) / l2;
        let off = ((c[0] - a[0]) * uy - (c[1] - a[1]) * ux) / l2.sqrt();
        if !(0.0..=1.0).contains(&t) || off.abs() > 20.0 {
            continue;
        }
        let z = a[2] + t * (b[2] - a[2]);
        let slot = if off < 0.0 { &mut before } else { &mut after };
        if slot.is_none_or(|(o, _)| off.abs() < o) {
            *slot = Some((off.abs(), z));
        }
    }
    match (before, after) {
        (Some((da, za)), Some((db, zb))) if da + db > 1e-9 => Some(za + (zb - za) * da / (da + db)),
        (Some((d, z)), _) | (_, Some((d, z))) if d <= 1.0 => Some(z),
        _ => None,
    }
}

/// A standing element's extents along `axis` as its cloud gives them: from the axis origin (the
/// cloud's foot) to the cloud's top at local height `z1`. [`attach_extents`] later replaces each with the
/// soffit, footing or terrain the element meets.
pub(super) fn cloud_extents(pts: &Points, axis: &Axis, z1: f64) -> [Extent; 2] {
    let top = (pts.world([0.0, 0.0, z1])[2] - axis.origin[2]) / axis.direction[2];
    [
        Extent { station: 0.0, source: ExtentSource::CloudExtreme },
        Extent { station: top, source: ExtentSource::CloudExtreme },
    ]
}

/// The definition of pier number `index` (rectangular or a column: the same numbering and names).
pub(super) fn pier_def(index: u32, geometry: Geometry, quality: FitQuality, method: &str, cfg: &PierFit) -> ElementDef {
    ElementDef {
        id: format!("pier_{index}"),
        name: format!("Pier {index}"),
        geometry,
        quality,
        provenance: Provenance { sources: Vec::new(), method: method.into(), parameters: super::params(cfg) },
    }
}
