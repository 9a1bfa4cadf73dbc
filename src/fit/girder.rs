//! Box girder: an axis from the footprint, cross-section slices along it, nine robust face fits per slice
//! and their intersections (the reference's nine intersection points), then occlusion inference, ragged-end
//! trimming and automatic segmentation.
//!
//! Faces go around the section with the points: face `k` joins IP`k+1` and IP`k+2` (face 0 the left web
//! IP1–IP2, 1 the left cantilever underside, 2 the left edge, 3 the left deck top, 4 the right deck top,
//! …, 7 the right web, 8 the bottom flange IP9–IP1). "Left" is +y, to the left of the axis direction; the
//! axis points into the half-plane of positive easting (north for an exact north–south girder), which
//! fixes the numbering for any orientation.

use super::centreline::Centreline;
use super::section::{polygon, vertex_faces};
use super::{Fitter, Points};
use crate::base::robust::{self, Line2, P2, Rng};
use crate::config::GirderFit;
use crate::element::*;
use rayon::prelude::*;

/// Faces and vertices of the cross-section.
const N: usize = 9;
/// Mirror face of each face about the section's symmetry axis.
const MIRROR: [usize; N] = [7, 6, 5, 4, 3, 2, 1, 0, 8];
/// Passes of slicing, fitting and refining the axis from the section centres (straight axes settle in
/// two, curved ones in three).
const MAX_AXIS_PASSES: usize = 5;
/// Slices the axis is refined from: several per spline piece of the axis, every slice on short girders.
const AXIS_SLICES: f64 = 60.0;
/// Width of the profile bins of the initial partition, m.
const BIN: f64 = 0.1;
/// Below this angle between the two deck faces their intersection is ill-conditioned (a 1 mm height error
/// moves it by 1 mm / angle sideways), so the crown is put on the section's symmetry axis instead.
const CROWN_MIN_ANGLE_DEG: f64 = 10.0;

/// The [`Fitter`] of box girders: one definition per segment of piecewise-linear depth.
pub struct GirderFitter<'a> {
    /// The `[fit.girder]` options.
    pub cfg: &'a GirderFit,
}

/// The girder's straight reference axis in the points' local frame.
#[derive(Debug, Clone, Copy)]
pub struct AxisFrame {
    /// Horizontal point of the axis at station 0.
    pub o: P2,
    /// Unit horizontal direction.
    pub d: P2,
}

impl AxisFrame {
    /// Station, offset to the left, height.
    pub fn to_section(self, p: [f64; 3]) -> [f64; 3] {
        let (dx, dy) = (p[0] - self.o[0], p[1] - self.o[1]);
        [dx * self.d[0] + dy * self.d[1], -dx * self.d[1] + dy * self.d[0], p[2]]
    }
    /// The local point at station `s`, offset `y` to the left and height `z` (inverse of
    /// [`to_section`](Self::to_section)).
    pub fn to_local(self, s: f64, y: f64, z: f64) -> [f64; 3] {
        [self.o[0] + s * self.d[0] - y * self.d[1], self.o[1] + s * self.d[1] + y * self.d[0], z]
    }
}

impl AxisFrame {
    /// The frame turned and moved onto the centre line `y = offset + slope · s` of the current frame.
    pub fn shifted(&self, offset: f64, slope: f64) -> AxisFrame {
        let n = [-self.d[1], self.d[0]];
        let k = 1.0 / (1.0 + slope * slope).sqrt();
        AxisFrame {
            o: [self.o[0] + offset * n[0], self.o[1] + offset * n[1]],
            d: [k * (self.d[0] + slope * n[0]), k * (self.d[1] + slope * n[1])],
        }
    }
}

/// The sections' centres (station, offset of the symmetry axis) in the current axis frame: the footprint
/// direction is only a start, as a girder piece can be nearly as wide as it is long, and a curved girder's
/// axis is found from them ([`Centreline::refined`]); slices cut square to the refined axis.
fn section_centres(fits: &[Option<SliceFit>]) -> Vec<P2> {
    let kept: Vec<&SliceFit> = fits.iter().flatten().collect();
    kept.iter().zip(slice_centres(&kept)).filter_map(|(f, c)| Some([f.station, c?])).collect()
}

/// The web tops (+side, −side): where each web meets its cantilever's underside.
const WEB_TOPS: (usize, usize) = (1, 7);

/// Each slice's symmetry axis offset: the midpoint of a symmetric vertex pair it measured on both sides
/// ([`symmetry_axis`]), else, for a slice that saw one side only, its web top less the web tops' half
/// distance measured on the two-sided slices. The web tops are the one pair of constant width that
/// clutter leaves alone: the web feet move with the depth law, and the deck edges carry railing posts
/// and lamps (on the foreign p1 case a deck edge taken from a lamp put a slice's centre 0.3 m off).
/// Without this, a girder seen from one side over half its length (the foreign p2 case) had no centres
/// there, and its axis, extrapolated with its end curvature, drifted 1.2 m off the straight truth.
fn slice_centres(kept: &[&SliceFit]) -> Vec<Option<f64>> {
    let polys: Vec<Option<[P2; N]>> = kept.iter().map(|f| polygon(&f.lines)).collect();
    let seen = |f: &SliceFit, v: usize| {
        let (a, b) = vertex_faces::<N>(v);
        f.measured(a) && f.measured(b)
    };
    let half_width = |(a, b): (usize, usize)| -> Option<f64> {
        let mut w: Vec<f64> = kept
            .iter()
            .zip(&polys)
            .filter_map(|(f, p)| (seen(f, a) && seen(f, b)).then(|| p.map(|p| (p[a][0] - p[b][0]) / 2.0)).flatten())
            .collect();
        (!w.is_empty()).then(|| robust::median(&mut w))
    };
    let (a, b) = WEB_TOPS;
    let w = half_width(WEB_TOPS);
    kept.iter()
        .zip(&polys)
        .map(|(f, p)| {
            let p = p.as_ref()?;
            symmetry_axis(f, p).or_else(|| {
                let w = w?;
                if seen(f, a) { Some(p[a][0] - w) } else { seen(f, b).then(|| p[b][0] + w) }
            })
        })
        .collect()
}

/// Axis from the robust footprint direction, oriented to positive easting, starting at the points' first
/// station.
fn axis_frame(pts: &Points) -> Option<AxisFrame> {
    let (p, mut d) = robust::footprint_direction(pts.xyz.iter().map(|q| [q[0], q[1]]), 0.5)?;
    if d[0] < 0.0 || (d[0] == 0.0 && d[1] < 0.0) {
        d = [-d[0], -d[1]];
    }
    Some(AxisFrame { o: p, d })
}

type SliceFit = super::section::SliceFit<N>;

/// Upper and lower envelope of the section points in `BIN`-wide offset bins.
struct Profile {
    upper: Vec<Option<P2>>,
    lower: Vec<Option<P2>>,
}

impl Profile {
    fn new(pts: &[P2]) -> Option<Profile> {
        let mut ys: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let (lo, hi) = (robust::quantile(&mut ys, 0.0), robust::quantile(&mut ys, 1.0));
        let n = ((hi - lo) / BIN).ceil() as usize + 1;
        if !(lo.is_finite() && hi.is_finite()) || n > 5000 {
            return None;
        }
        let (mut upper, mut lower) = (vec![None::<P2>; n], vec![None::<P2>; n]);
        for &p in pts {
            let b = (((p[0] - lo) / BIN) as usize).min(n - 1);
            if upper[b].is_none_or(|u| p[1] > u[1]) {
                upper[b] = Some(p);
            }
            if lower[b].is_none_or(|u| p[1] < u[1]) {
                lower[b] = Some(p);
            }
        }
        Some(Profile { upper, lower })
    }
    /// The envelope's points (one per bin, in offset order) whose offset passes `keep`.
    fn points(&self, env: &[Option<P2>], keep: impl Fn(f64) -> bool) -> Vec<P2> {
        env.iter().flatten().copied().filter(|p| keep(p[0])).collect()
    }
}

fn gentle(max_slope: f64) -> impl Fn(&Line2) -> bool {
    move |l: &Line2| l.d[0].abs() > 1e-6 && (l.d[1] / l.d[0]).abs() < max_slope
}

/// Splits an envelope run ordered by offset into two straight pieces (web, then underside) at the break
/// with the least robust cost (squared residuals capped at 5 cm, so stray points in the hollow of the
/// box cannot choose the break).
fn two_pieces(run: &[P2]) -> Option<(Line2, Line2)> {
    let cost = |l: &Line2, pts: &[P2]| pts.iter().map(|&q| l.dist(q).powi(2).min(0.0025)).sum::<f64>();
    let mut best: Option<(f64, Line2, Line2)> = None;
    for k in 3..run.len().saturating_sub(2) {
        let (a, b) = run.split_at(k);
        let (Some(la), Some(lb)) = (robust::robust_line(a, None), robust::robust_line(b, None)) else {
            continue;
        };
        let e = cost(&la.line, a) + cost(&lb.line, b);
        if best.as_ref().is_none_or(|(m, _, _)| e < *m) {
            best = Some((e, la.line, lb.line));
        }
    }
    best.map(|(_, a, b)| (a, b))
}

/// A first guess of the nine face lines from the section's envelopes, for the slice where tracking starts:
/// deck tops are the upper envelope on each side of its median offset, the bottom flange the longest
/// gentle line of the lower envelope, and between the flange end and the deck edge the lower envelope
/// breaks from the steep web into the cantilever underside.
fn initial_lines(pts: &[P2], rng: &mut Rng) -> Option<[Line2; N]> {
    let prof = Profile::new(pts)?;
    let mut top_y: Vec<f64> = prof.points(&prof.upper, |_| true).iter().map(|p| p[0]).collect();
    let c0 = robust::median(&mut top_y);
    let deck = |left: bool, rng: &mut Rng| {
        let side = prof.points(&prof.upper, |y| if left { y > c0 + 0.3 } else { y < c0 - 0.3 });
        robust::ransac_line(&side, 0.02, gentle(0.15), rng)
    };
    let (dl, dr) = (deck(true, rng)?, deck(false, rng)?);
    // Deck edges: the outermost points of the slab just under the deck top (the edge faces), robustly;
    // railings and lamp posts stand above the deck top and do not count.
    let deck_z = |y: f64| if y >= c0 { dl.line.y_at(y) } else { dr.line.y_at(y) };
    let slab = |q: &P2| deck_z(q[0]).is_some_and(|z| q[1] < z + 0.03 && q[1] > z - 1.0);
    let mut left: Vec<f64> = pts.iter().filter(|q| q[0] > c0 && slab(q)).map(|q| q[0]).collect();
    let mut right: Vec<f64> = pts.iter().filter(|q| q[0] < c0 && slab(q)).map(|q| q[0]).collect();
    let (yl, yr) = (robust::quantile(&mut left, 0.995), robust::quantile(&mut right, 0.005));
    if !(yl.is_finite() && yr.is_finite()) {
        return None;
    }
    // The lower envelope of what lies under the deck slab's top: where a sparse scan leaves a bin without
    // soffit points, the deck top must not stand in for it.
    let below: Vec<P2> = pts.iter().copied().filter(|q| deck_z(q[0]).is_some_and(|z| q[1] < z - 0.05)).collect();
    let low = Profile::new(&below)?;
    let under = low.points(&low.lower, |y| y > yr && y < yl);
    let bottom = robust::ransac_line(&under, 0.03, gentle(0.15), rng)?;
    let flange: Vec<f64> = under.iter().filter(|&&q| bottom.line.dist(q).abs() < 0.03).map(|q| q[0]).collect();
    let (fr, fl) = flange.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    let left_run: Vec<P2> = under.iter().copied().filter(|q| q[0] > fl && q[0] < yl - BIN).collect();
    let mut right_run: Vec<P2> = under.iter().copied().filter(|q| q[0] < fr && q[0] > yr + BIN).collect();
    right_run.reverse();
    let (wl, ul) = two_pieces(&left_run)?;
    let (wr, ur) = two_pieces(&right_run)?;
    let vertical = |y: f64| Line2 { p: [y, 0.0], d: [0.0, 1.0] };
    Some([wl, ul, vertical(yl), dl.line, dr.line, vertical(yr), ur, wr, bottom.line])
}

/// Fewest points a girder slice should hold on average (nine faces of several points each, with railings
/// and clutter among them); thinner scans get thicker slices.
const SLICE_POINTS: f64 = 400.0;

/// Slices of the girder: (station, section points), every `spacing` over the points' extent, each the
/// points within the configured half thickness of its station — thickened (up to half the spacing) when
/// the median slice would hold fewer than [`SLICE_POINTS`]. Also returns the half thickness used.
fn slices(sec: &[[f64; 3]], s_range: (f64, f64), cfg: &GirderFit) -> (Vec<(f64, Vec<P2>)>, f64) {
    let spacing = cfg.slice_spacing;
    let n = ((s_range.1 - s_range.0) / spacing).floor() as usize + 1;
    let collect = |half: f64| {
        let mut out: Vec<(f64, Vec<P2>)> = (0..n).map(|k| (s_range.0 + k as f64 * spacing, Vec::new())).collect();
        for p in sec {
            let k = ((p[0] - s_range.0) / spacing).round();
            if k < 0.0 || k as usize >= n {
                continue;
            }
            let (s, v) = &mut out[k as usize];
            if (p[0] - *s).abs() <= half {
                v.push([p[1], p[2]]);
            }
        }
        out
    };
    let half = cfg.slice_half_width;
    let out = collect(half);
    let mut counts: Vec<f64> = out.iter().map(|s| s.1.len() as f64).collect();
    let median = robust::median(&mut counts);
    if median < SLICE_POINTS && spacing / 2.0 > half {
        let thick = (half * SLICE_POINTS / median.max(1.0)).min(spacing / 2.0);
        return (collect(thick), thick);
    }
    (out, half)
}

/// A face measured in fewer than this share of the fitted slices is looked for in thicker slabs.
const THIN_FACE_SHARE: f64 = 0.5;
/// Lengths of those slabs, in slice spacings: the face is taken from the thinnest that measures it.
const THICK_SLABS: [usize; 2] = [2, 4];

/// Faces too small for the slices' points (the edge faces of a wide deck: a few decimetres high, seen at a
/// grazing angle, a handful of points in a slice that holds a thousand) are fitted in thicker slabs that
/// tile the girder (one or two metres long, each point in one): such a face runs straight along the
/// girder, so a slab of a metre or two measures it where one of ten centimetres sees only noise. Each
/// slice takes the fit of the slab it lies in. Only faces that most slices left unmeasured are taken
/// from the thick slabs; every other face keeps its thin-slice fit (a haunch's soffit changes too fast
/// along the girder for a thick slab). On the foreign p3 deck (34 m wide) this measures the edges that
/// were inferred 0.2-1.7 m off.
fn thin_faces_from_thick_slabs(
    sec: &[[f64; 3]],
    raw: &[(f64, Vec<P2>)],
    fits: &mut [Option<SliceFit>],
    cfg: &GirderFit,
) {
    let Some(&(s0, _)) = raw.first() else { return };
    for m in THICK_SLABS {
        let fitted = fits.iter().flatten().count();
        let thin: Vec<usize> = (0..N)
            .filter(|&k| {
                (fits.iter().flatten().filter(|f| f.measured(k)).count() as f64) < THIN_FACE_SHARE * fitted as f64
            })
            .collect();
        if thin.is_empty() || fitted == 0 {
            return;
        }
        let length = m as f64 * cfg.slice_spacing;
        let thick = fit_slices(&tiling_slabs(sec, s0, length, raw.len().div_ceil(m) + 1), cfg.corner_exclusion);
        for (i, f) in fits.iter_mut().enumerate() {
            let (Some(f), Some(Some(t))) = (f.as_mut(), thick.get((i as f64 / m as f64).round() as usize)) else {
                continue;
            };
            for &k in &thin {
                if f.measured(k) || !t.measured(k) {
                    continue;
                }
                f.lines[k] = t.lines[k];
                f.fits[k] = t.fits[k];
            }
        }
    }
}

/// `n` slabs of `length` centred every `length` from station `s0` (section coordinates), each point in
/// the one nearest it.
fn tiling_slabs(sec: &[[f64; 3]], s0: f64, length: f64, n: usize) -> Vec<(f64, Vec<P2>)> {
    let mut out: Vec<(f64, Vec<P2>)> = (0..n).map(|k| (s0 + k as f64 * length, Vec::new())).collect();
    for p in sec {
        let k = ((p[0] - s0) / length).round();
        if k >= 0.0 && (k as usize) < n {
            out[k as usize].1.push([p[1], p[2]]);
        }
    }
    out
}

/// The dense part of the girder along the axis: the first and last 0.1 m station bin holding at least a
/// tenth of the median bin's points ([`robust::dense_extent`]), so stray points beyond the ends do not
/// stretch it. The slices are laid out over it; [`girder_ends`] then finds where the girder ends.
fn station_range(sec: &[[f64; 3]]) -> Option<(f64, f64)> {
    robust::dense_extent(sec.iter().map(|p| p[0]).collect(), 1_000_000)
}

/// The girder's ends: each end of its dense part `range` carried outward while the next 0.1 m holds at
/// least a tenth of the median bin of the [`END_WINDOW`] inside the end (and [`END_MIN_POINTS`]), to the
/// outermost point of the last such bin. The end sections are placed there.
///
/// Why: the stations see a girder's ends obliquely and few of them see them at all, so its last metres
/// hold a fraction of the points per metre of its middle, where the deck top and soffit are seen square
/// on. Measured against the whole girder, the end is lost: on foreign p2 from the raw stations the last
/// half metre held 1/6 to 1/17 of the median bin, and the fitted girder ended 0.39 m short of its end face.
/// Measured against the metres just inside it, the end is where the points stop. Why not slice over the
/// carried range too: the slices would shift with it, and on the hand-segmented p2 girder a shift of 13 mm
/// of the slice grid moved its largest truth error from 83 to 427 mm (a slice's fit, not the end).
fn girder_ends(sec: &[[f64; 3]], (a, b): (f64, f64)) -> (f64, f64) {
    let mut s: Vec<f64> = sec.iter().map(|p| p[0]).collect();
    s.sort_by(f64::total_cmp);
    (carry_end(&s, a, false), carry_end(&s, b, true))
}

/// Length inside a girder end whose density the points beyond it are held to, m.
const END_WINDOW: f64 = 3.0;
/// Fewest points of a 0.1 m bin that carries a girder end outward.
const END_MIN_POINTS: usize = 3;

/// [`girder_ends`]' outward step for one end: `s` sorted, `end` a station in it, `up` for the high end.
fn carry_end(s: &[f64], mut end: f64, up: bool) -> f64 {
    const BIN: f64 = 0.1;
    let sign = if up { 1.0 } else { -1.0 };
    // Points with station in (x, x + BIN] for the high end, [x - BIN, x) for the low one: indices lo..hi.
    let beyond = |x: f64| {
        if up {
            (s.partition_point(|&v| v <= x), s.partition_point(|&v| v <= x + BIN))
        } else {
            (s.partition_point(|&v| v < x - BIN), s.partition_point(|&v| v < x))
        }
    };
    let bins = (END_WINDOW / BIN).round() as usize;
    let mut inside: Vec<f64> = (1..=bins)
        .map(|k| {
            let (lo, hi) = beyond(end - sign * k as f64 * BIN);
            (hi - lo) as f64
        })
        .collect();
    let need = (0.1 * robust::median(&mut inside)).max(END_MIN_POINTS as f64);
    loop {
        let (lo, hi) = beyond(end);
        if ((hi - lo) as f64) < need {
            return end;
        }
        end = if up { s[hi - 1] } else { s[lo] };
    }
}

/// Fits every slice, tracked outward from the middle; the envelope guess starts the first slice.
fn fit_slices(raw: &[(f64, Vec<P2>)], corner: f64) -> Vec<Option<SliceFit>> {
    let mut rng = Rng::new(4);
    super::section::track(raw, corner, N - 1, super::section::Refind::WhileShort, |pts| initial_lines(pts, &mut rng))
}

/// Drops slices at either end whose section is incomplete compared with the slices inside them
/// (fewer points or fewer measured faces): the ragged ends of a hand-cut cloud.
fn trim_ragged(fits: &mut [Option<SliceFit>], dropped: &mut Vec<DroppedSlice>, stations: &[f64]) {
    let mut counts: Vec<f64> = fits.iter().flatten().map(|f| f.points as f64).collect();
    let med = robust::median(&mut counts);
    let ragged = |fits: &[Option<SliceFit>], i: usize, inward: &[usize]| -> Option<String> {
        let Some(f) = &fits[i] else { return Some("no section could be fitted".into()) };
        // Scan density falls off towards the ends anyway, so only a slice far below the median is ragged
        // by its point count; an incomplete section shows in its measured faces.
        if (f.points as f64) < 0.25 * med {
            return Some(format!("ragged end: {} points, median slice has {med:.0}", f.points));
        }
        let inner: Vec<usize> = inward.iter().filter_map(|&j| fits[j].as_ref().map(|g| g.measured_count())).collect();
        let reference = inner.iter().copied().min().unwrap_or(0);
        (f.measured_count() < reference)
            .then(|| format!("ragged end: {} of {N} faces measured, inner slices {reference}", f.measured_count()))
    };
    let n = fits.len();
    for forward in [true, false] {
        for step in 0..n {
            let i = if forward { step } else { n - 1 - step };
            let inward: Vec<usize> = (1..=4)
                .filter_map(|k| if forward { Some(i + k).filter(|&j| j < n) } else { i.checked_sub(k) })
                .collect();
            match ragged(fits, i, &inward) {
                Some(reason) => {
                    if fits[i].is_some() || !dropped.iter().any(|d| d.station == stations[i]) {
                        dropped.push(DroppedSlice { station: stations[i], reason });
                    }
                    fits[i] = None;
                }
                None => break,
            }
        }
    }
}

/// The section's lateral symmetry axis from the first vertex pair whose four faces were measured.
fn symmetry_axis(f: &SliceFit, poly: &[P2; N]) -> Option<f64> {
    [(0usize, 8usize), (1, 7), (3, 5), (2, 6)].into_iter().find_map(|(a, b)| {
        let ok = |v: usize| {
            let (x, y) = vertex_faces::<N>(v);
            f.measured(x) && f.measured(y)
        };
        (ok(a) && ok(b)).then(|| (poly[a][0] + poly[b][0]) / 2.0)
    })
}

/// A cross-section in the axis frame, with per-vertex status.
#[derive(Debug, Clone)]
struct Section2 {
    station: f64,
    v: [P2; N],
    measured: [bool; N],
    fillets: Option<[f64; N]>,
    /// Faces of this section inferred: from the symmetric face, from neighbouring slices, from the
    /// section envelope (reported per segment, so each segment's warning counts its own).
    inferred: [usize; 3],
}

/// A warning about the girder at one station; it goes to the segment holding that station.
type Located = (f64, String);

/// Completes every kept slice: a face without enough points takes the mirror image of its symmetric
/// face in the same slice (box girders are symmetric by design, and the mirror follows the depth
/// change of this very slice), else the interpolation of its own lines in the nearest slices that
/// measured it, else (a face no slice measured, such as a thin edge in a sparse scan) the envelope
/// guess it was tracked from. Vertices touching such a face are flagged inferred.
fn complete(fits: &[Option<SliceFit>], dropped: &mut Vec<DroppedSlice>) -> Vec<Section2> {
    let kept: Vec<&SliceFit> = fits.iter().flatten().collect();
    // Only a slice's own two-sided symmetry axis is used to mirror faces within it: a one-sided centre
    // ([`slice_centres`]) steers the axis well, but mirroring that slice's clutter-prone deck edge about it
    // put both edges of the foreign p1 girder 0.3 m out over 5 m.
    let own_axes: Vec<Option<f64>> =
        kept.iter().map(|f| polygon(&f.lines).and_then(|p| symmetry_axis(f, &p))).collect();
    // A face no slice measured (p1's deck edges, seen by no station) keeps only each slice's first guess
    // from its own section envelope, which clutter and thin returns move: 0.3 m inward over 5 m beside a
    // lamp on p1. The robust trend of those guesses along the girder stands for all of them.
    let guesses: [Option<(Line2, Line2)>; N] = std::array::from_fn(|k| {
        (!kept.iter().any(|f| f.measured(k))).then(|| super::section::guess_trend(&kept, k)).flatten()
    });
    let mut out = Vec::new();
    for (i, f) in kept.iter().enumerate() {
        if polygon(&f.lines).is_none() {
            dropped.push(DroppedSlice { station: f.station, reason: "face lines do not intersect".into() });
            continue;
        }
        // A slice that sees too little to place its own symmetry axis takes the nearest slice's: the axis
        // frame follows the girder, so the offset of its plane of symmetry changes slowly along it.
        let c = own_axes[i].or_else(|| {
            (0..kept.len())
                .filter(|&j| own_axes[j].is_some())
                .min_by(|&a, &b| {
                    let d = |j: usize| (kept[j].station - f.station).abs();
                    d(a).total_cmp(&d(b))
                })
                .and_then(|j| own_axes[j])
        });
        // The deck top faces (3, 4) follow the road's grade, straight for tens of metres, and are carried
        // on along their trend; webs and flanges follow the depth law (haunches), where a trend ran
        // inferred vertices 58 mm RMS off on the small preset with a missing side. A grade moves a face
        // by centimetres over a gap, so where the trend changes the section's shape instead (crosses it,
        // or shrinks an edge to under half its length with the nearest lines copied: on the foreign p2
        // girder, one side unseen, a deck top ran down through the flange underside), the copy is used;
        // a section that does not close simply even so is dropped, never lofted.
        // Whether each face's mirror was seen nearer than the face itself (the same for both inferences).
        let nearest: [Option<f64>; N] = std::array::from_fn(|k| nearest_measured(&kept, i, k));
        let mirror_nearer: [bool; N] = std::array::from_fn(|k| {
            let m = MIRROR[k];
            m != k && nearest[m].is_some_and(|dm| nearest[k].is_none_or(|d| dm < d))
        });
        let inferred = |trend: bool| {
            let (mut lines, mut counts) = (f.lines, [0usize; 3]);
            for k in (0..N).filter(|&k| !f.measured(k)) {
                let m = MIRROR[k];
                if let (true, Some(c)) = (f.measured(m) && m != k, c) {
                    lines[k] = f.lines[m].mirrored(c);
                    counts[0] += 1;
                } else if let (true, Some(c), Some(l)) =
                    (mirror_nearer[k], c, super::section::neighbour_line(&kept, i, m, trend && (m == 3 || m == 4)))
                {
                    // The mirror face was seen nearer than this one: the symmetric design is better
                    // evidence than this face's own line from far away (one girder side unseen over half
                    // the span, on the foreign p2 case: 42 mm RMS on the unobserved girder, 19 mm so).
                    lines[k] = l.mirrored(c);
                    counts[1] += 1;
                } else if let Some(l) = super::section::neighbour_line(&kept, i, k, trend && (k == 3 || k == 4)) {
                    lines[k] = l;
                    counts[1] += 1;
                } else {
                    // Never measured anywhere: the trend of the tracked first guesses (envelope-based).
                    if let Some(l) = guesses[k].as_ref().and_then(|t| super::section::on_trend(t, f.station)) {
                        lines[k] = l;
                    }
                    counts[2] += 1;
                }
            }
            let v = polygon(&lines).filter(|v| robust::is_simple_polygon(v))?;
            Some((lines, v, counts))
        };
        let copied = inferred(false);
        let trended = inferred(true).filter(|t| copied.as_ref().is_none_or(|c| same_shape(&t.1, &c.1)));
        let Some((lines, mut v, inferred)) = trended.or(copied) else {
            let reason = "the face lines do not close a simple section (inferred faces cross)".into();
            dropped.push(DroppedSlice { station: f.station, reason });
            continue;
        };
        let measured: [bool; N] = std::array::from_fn(|j| {
            let (a, b) = vertex_faces::<N>(j);
            f.measured(a) && f.measured(b)
        });
        let flat_crown = lines[3].sin_angle(&lines[4]) < CROWN_MIN_ANGLE_DEG.to_radians().sin();
        if let (true, Some(c)) = (flat_crown, c)
            && let (Some(za), Some(zb)) = (lines[3].y_at(c), lines[4].y_at(c))
        {
            v[4] = [c, (za + zb) / 2.0];
        }
        out.push(Section2 { station: f.station, v, measured, fillets: None, inferred });
    }
    out
}

/// Station distance from slice `i` to the nearest other slice that measured face `k`.
fn nearest_measured(kept: &[&SliceFit], i: usize, k: usize) -> Option<f64> {
    kept.iter()
        .enumerate()
        .filter(|&(j, f)| j != i && f.measured(k))
        .map(|(_, f)| (f.station - kept[i].station).abs())
        .min_by(f64::total_cmp)
}

/// Whether polygon `a` keeps the shape of `b`, its counterpart with other inferred lines: every edge
/// points the same way and is at least half as long (a face moved by a grade, not past a corner).
fn same_shape(a: &[P2; N], b: &[P2; N]) -> bool {
    (0..N).all(|j| {
        let k = (j + 1) % N;
        let (ea, eb) = ([a[k][0] - a[j][0], a[k][1] - a[j][1]], [b[k][0] - b[j][0], b[k][1] - b[j][1]]);
        let dot = ea[0] * eb[0] + ea[1] * eb[1];
        let lb = eb[0].hypot(eb[1]);
        lb < 1e-9 || (dot > 0.0 && ea[0].hypot(ea[1]) >= 0.5 * lb)
    })
}

/// A section at the girder's real end, extrapolated by straight regression through up to five kept
/// sections next to it (what the reference did by hand for its first and last segment).
fn end_section(near: &[&Section2], station: f64) -> Section2 {
    let mut v = [[0.0; 2]; N];
    for (j, vj) in v.iter_mut().enumerate() {
        for (c, out) in vj.iter_mut().enumerate() {
            let xs: Vec<(f64, f64)> = near.iter().map(|s| (s.station, s.v[j][c])).collect();
            *out = regress_at(&xs, station);
        }
    }
    // The corner radii run on along the girder (they are the same at every section).
    Section2 { station, v, measured: [false; N], fillets: near.first().and_then(|s| s.fillets), inferred: [0; 3] }
}

fn regress_at(xs: &[(f64, f64)], at: f64) -> f64 {
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().map(|p| p.0).sum::<f64>() / n, xs.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = xs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx < 1e-12 { my } else { my + sxy / sxx * (at - mx) }
}

/// Segment boundaries (indices into `secs`): greedy from the start, each segment as long as its inner
/// sections stay within `tol` of the straight interpolation between its end sections and no longer than
/// the maximum; at least the minimum length, and no leftover shorter than it.
fn segment_bounds(secs: &[Section2], cfg: &GirderFit) -> Vec<usize> {
    let last = secs.len() - 1;
    let smooth = smoothed(secs);
    let mut bounds = vec![0usize];
    let mut a = 0;
    while a < last {
        let mut b = a + 1;
        while b < last
            && secs[b + 1].station - secs[a].station <= cfg.max_segment_length
            && linear_within(&smooth, secs, a, b + 1, cfg.segment_tolerance)
        {
            b += 1;
        }
        while b < last && secs[b].station - secs[a].station < cfg.min_segment_length {
            b += 1;
        }
        if b < last && secs[last].station - secs[b].station < cfg.min_segment_length {
            b = if secs[last].station - secs[a].station <= cfg.max_segment_length {
                last
            } else {
                let mid = (secs[a].station + secs[last].station) / 2.0;
                (a + 1..last)
                    .min_by(|&x, &y| (secs[x].station - mid).abs().total_cmp(&(secs[y].station - mid).abs()))
                    .unwrap_or(last)
            };
        }
        bounds.push(b);
        a = b;
    }
    bounds
}

/// Whether the (noise-smoothed) sections strictly between `a` and `b` stay within `tol` of the straight
/// interpolation between the smoothed sections `a` and `b`.
fn linear_within(smooth: &[[P2; N]], secs: &[Section2], a: usize, b: usize, tol: f64) -> bool {
    let (sa, sb) = (&smooth[a], &smooth[b]);
    let span = secs[b].station - secs[a].station;
    (a + 1..b).all(|j| {
        let t = (secs[j].station - secs[a].station) / span;
        (0..N).all(|v| (0..2).all(|c| (sa[v][c] + t * (sb[v][c] - sa[v][c]) - smooth[j][v][c]).abs() <= tol))
    })
}

/// Sections averaged over their neighbours (five at most), so scan noise does not cut segments.
fn smoothed(secs: &[Section2]) -> Vec<[P2; N]> {
    (0..secs.len())
        .map(|i| {
            let w = &secs[i.saturating_sub(2)..(i + 3).min(secs.len())];
            std::array::from_fn(|v| {
                let m = |c: usize| w.iter().map(|s| s.v[v][c]).sum::<f64>() / w.len() as f64;
                [m(0), m(1)]
            })
        })
        .collect()
}

/// Statistics of the face fits of the slices in a station range.
fn quality(
    fits: &[Option<SliceFit>],
    range: (f64, f64),
    secs: &[Section2],
    dropped: &[DroppedSlice],
    located: &[Located],
) -> FitQuality {
    let inside = |s: f64| s >= range.0 - 1e-9 && s <= range.1 + 1e-9;
    let [by_mirror, by_neighbours, by_guess] =
        secs.iter().fold([0; 3], |a, s| std::array::from_fn(|k| a[k] + s.inferred[k]));
    let mut warnings = Vec::new();
    if by_mirror + by_neighbours + by_guess > 0 {
        warnings.push(format!(
            "{} face fits inferred ({by_mirror} from the symmetric face, {by_neighbours} from neighbouring slices, {by_guess} from the \
             section envelope): too few points",
            by_mirror + by_neighbours + by_guess
        ));
    }
    warnings.extend(located.iter().filter(|(s, _)| inside(*s)).map(|(_, w)| w.clone()));
    let (mut used, mut ss) = (0u64, 0.0);
    for f in fits.iter().flatten().filter(|f| inside(f.station)) {
        for lf in f.fits.iter().flatten() {
            used += lf.inliers as u64;
            ss += lf.rms * lf.rms * lf.inliers as f64;
        }
    }
    let dropped: Vec<DroppedSlice> = dropped.iter().filter(|d| inside(d.station)).cloned().collect();
    let n_vert = (secs.len() * N) as f64;
    let inferred = secs.iter().map(|s| s.measured.iter().filter(|m| !**m).count()).sum::<usize>() as f64;
    let used_slices = secs.iter().filter(|s| s.measured.iter().any(|m| *m)).count() as u32;
    FitQuality {
        points_used: used,
        residual_rms: if used > 0 { (ss / used as f64).sqrt() } else { 0.0 },
        slices_total: used_slices + dropped.len() as u32,
        slices_used: used_slices,
        dropped,
        inferred_share: if n_vert > 0.0 { inferred / n_vert } else { 0.0 },
        warnings,
    }
}

/// The girder's fitted sections along its axis, and what they came from.
struct Sectioned {
    axis: Centreline,
    /// The girder's ends along the axis ([`girder_ends`]).
    range: (f64, f64),
    raw: Vec<(f64, Vec<P2>)>,
    fits: Vec<Option<SliceFit>>,
    secs: Vec<Section2>,
    dropped: Vec<DroppedSlice>,
    /// Half thickness of the slices used, m.
    half: f64,
}

/// Slices the girder square to its axis (starting from `frame`), refining the axis from the sections'
/// centres, fits every slice and completes the kept ones.
fn sectioned(pts: &Points, frame: AxisFrame, cfg: &GirderFit) -> std::result::Result<Sectioned, String> {
    let mut axis = Centreline::straight(frame);
    // The axis is found on every few slices (at most AXIS_SLICES of them): as many centres as it needs,
    // for a fraction of the face fits; the sections are then fitted on every slice — by the last pass
    // already when it sliced at the configured spacing (a short girder).
    let mut pass = 0;
    let (sec, range, last) = loop {
        let sec: Vec<[f64; 3]> = pts.xyz.par_iter().map(|&p| axis.to_section(p)).collect();
        let range = station_range(&sec).ok_or("the points do not extend along an axis")?;
        let coarse =
            GirderFit { slice_spacing: cfg.slice_spacing.max((range.1 - range.0) / AXIS_SLICES), ..cfg.clone() };
        let (raw, half) = slices(&sec, range, &coarse);
        let fits = fit_slices(&raw, cfg.corner_exclusion);
        match axis.refined(&section_centres(&fits)) {
            Some(next) if pass + 1 < MAX_AXIS_PASSES => {
                axis = next;
                pass += 1;
            }
            // Settled (or out of passes): `sec` is still in this axis's frame.
            _ => break (sec, range, (coarse.slice_spacing == cfg.slice_spacing).then_some((raw, half, fits))),
        }
    };
    let (raw, half, mut fits) = last.unwrap_or_else(|| {
        let (raw, half) = slices(&sec, range, cfg);
        let fits = fit_slices(&raw, cfg.corner_exclusion);
        (raw, half, fits)
    });
    thin_faces_from_thick_slabs(&sec, &raw, &mut fits, cfg);
    let stations: Vec<f64> = raw.iter().map(|r| r.0).collect();
    let mut dropped = Vec::new();
    trim_ragged(&mut fits, &mut dropped, &stations);
    for (i, f) in fits.iter().enumerate() {
        if f.is_none() && !dropped.iter().any(|d| d.station == stations[i]) {
            dropped.push(DroppedSlice { station: stations[i], reason: "no section could be fitted".into() });
        }
    }
    let secs = complete(&fits, &mut dropped);
    if secs.len() < 2 {
        return Err(format!("no girder cross-section could be fitted in {} slices", raw.len()));
    }
    Ok(Sectioned { axis, range: girder_ends(&sec, range), raw, fits, secs, dropped, half })
}

/// Fewest slices along a girder: a sparse scan is fitted with fewer, longer-spaced slices, but no fewer.
const MIN_SLICES: f64 = 4.0;

impl Fitter for GirderFitter<'_> {
    fn fit(&self, pts: &Points, index: u32) -> std::result::Result<Vec<ElementDef>, String> {
        let cfg = self.cfg;
        if pts.xyz.len() < 100 {
            return Err(format!("a girder needs at least 100 points, the cloud has {}", pts.xyz.len()));
        }
        // A scan too sparse for the configured slices is fitted with fewer, thicker ones rather than not
        // at all: the spacing doubles until at least two slices hold a section.
        let frame = axis_frame(pts).ok_or("no axis direction could be found in the footprint")?;
        // The girder's length along the first axis, for the fewest slices; only a sparse scan needs it.
        let length = || {
            station_range(&pts.xyz.iter().map(|&p| frame.to_section(p)).collect::<Vec<_>>()).map_or(0.0, |(a, b)| b - a)
        };
        let mut used = cfg.clone();
        let Sectioned { axis, range, raw, fits, mut secs, mut dropped, half } = loop {
            match sectioned(pts, frame, &used) {
                Ok(done) => break done,
                Err(e) => {
                    if length() / (used.slice_spacing * 2.0) < MIN_SLICES {
                        return Err(e);
                    }
                    used.slice_spacing *= 2.0;
                    used.slice_half_width = used.slice_half_width.max(used.slice_spacing / 4.0);
                }
            }
        };
        let mut sparse = Vec::new();
        if used.slice_spacing > cfg.slice_spacing {
            sparse.push(format!(
                "sparse scan: slices every {:.2} m instead of {:.2} m",
                used.slice_spacing, cfg.slice_spacing
            ));
        }
        if half > cfg.slice_half_width {
            sparse.push(format!("sparse scan: slices thickened to ±{:.0} mm to hold enough points", half * 1e3));
        }
        let mut warnings = Vec::new();
        if cfg.fillets {
            fit_fillets(&mut secs, &raw, cfg.corner_exclusion * 2.0);
        }
        extend_to_ends(&mut secs, range, &mut warnings);
        add_kink_sections(&mut secs);
        dropped.sort_by(|a, b| a.station.total_cmp(&b.station));
        let bounds = segment_bounds(&secs, cfg);
        let defs = bounds
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let part = &secs[w[0]..=w[1]];
                let r = (part[0].station, part[part.len() - 1].station);
                let mut q = quality(&fits, r, part, &dropped, &warnings);
                q.warnings.extend(sparse.iter().cloned());
                segment_def(pts, &axis, part, index, k as u32 + 1, q, &used)
            })
            .collect();
        Ok(defs)
    }
}

/// Corner fillet radii of the girder: per corner, the median of the radii fitted at the sections where
/// the corner was measured (one formwork rounds a corner the same all along, and single slices see
/// an edge corner from a few points only); a corner measured nowhere takes its mirror corner's radius,
/// else none (0). Every section gets the same radii, so the modelled arcs run straight along the girder.
fn fit_fillets(secs: &mut [Section2], raw: &[(f64, Vec<P2>)], r_max: f64) {
    let mut per: [Vec<f64>; N] = Default::default();
    for s in secs.iter() {
        let Some((_, pts)) = raw.iter().find(|r| (r.0 - s.station).abs() < 1e-9) else { continue };
        for j in (0..N).filter(|&j| s.measured[j]) {
            per[j].extend(super::fillet::corner_radius(pts, s.v[(j + N - 1) % N], s.v[j], s.v[(j + 1) % N], r_max));
        }
    }
    let own: [Option<f64>; N] =
        std::array::from_fn(|j| (!per[j].is_empty()).then(|| robust::median(&mut per[j].clone())));
    let radii: [f64; N] = std::array::from_fn(|j| own[j].or(own[N - 1 - j]).unwrap_or(0.0));
    for s in secs.iter_mut() {
        s.fillets = Some(radii);
    }
}

/// Adds extrapolated sections where the kept slices stop short of the girder's real ends.
fn extend_to_ends(secs: &mut Vec<Section2>, range: (f64, f64), warnings: &mut Vec<Located>) {
    let n = secs.len();
    let (first, last) = (secs[0].station, secs[n - 1].station);
    if last - first < 1e-6 {
        return;
    }
    if first - range.0 > 0.01 {
        let near: Vec<&Section2> = secs.iter().take(5).collect();
        let s = end_section(&near, range.0);
        warnings.push((
            range.0,
            format!("start section extrapolated {:.2} m beyond the first fitted slice", first - range.0),
        ));
        secs.insert(0, s);
    }
    if range.1 - last > 0.01 {
        let near: Vec<&Section2> = secs.iter().rev().take(5).collect();
        let s = end_section(&near, range.1);
        warnings
            .push((range.1, format!("end section extrapolated {:.2} m beyond the last fitted slice", range.1 - last)));
        secs.push(s);
    }
}

/// Sections on each side of a gap that locate a kink in it.
const KINK_WINDOW: usize = 4;
/// Smallest loft error at a kink worth a section of its own, m: below the noise of a fitted vertex.
const KINK_MIN_ERROR: f64 = 0.002;

/// A section where a vertex's path along the girder turns sharply between two fitted sections: the loft
/// runs straight from section to section, so it cuts the corner of such a kink. A haunch meets the constant
/// depth of a pier block or of the mid-span with a sudden change of slope, and the slice spacing can put the
/// kink anywhere between two slices: on the foreign p3 the loft passed 23 mm inside the soffit there. For each
/// gap and each vertex coordinate, a line through the `KINK_WINDOW` sections on either side; where the two
/// lines meet inside the gap, and the loft between the gap's sections passes that meeting point by more than
/// four times the coordinate's noise (from its second differences along the girder) and by more than
/// `KINK_MIN_ERROR`, a section goes there, its every vertex where the two lines of its coordinates meet it.
/// Only vertices measured in every section of both windows are looked at.
fn add_kink_sections(secs: &mut Vec<Section2>) {
    let n = secs.len();
    if n < 2 * KINK_WINDOW {
        return;
    }
    let value = |i: usize, j: usize, c: usize| secs[i].v[j][c];
    // Noise of each coordinate: second differences of white noise have six times its variance.
    let noise: Vec<[f64; 2]> = (0..N)
        .map(|j| {
            std::array::from_fn(|c| {
                let mut d: Vec<f64> = (1..n - 1)
                    .map(|i| {
                        let (a, b) = (secs[i].station - secs[i - 1].station, secs[i + 1].station - secs[i].station);
                        let mid = value(i - 1, j, c) + (value(i + 1, j, c) - value(i - 1, j, c)) * a / (a + b);
                        (value(i, j, c) - mid).abs()
                    })
                    .collect();
                1.4826 * robust::median(&mut d) / 1.5f64.sqrt()
            })
        })
        .collect();
    let line = |range: std::ops::Range<usize>, j: usize, c: usize| -> (f64, f64) {
        let xs: Vec<(f64, f64)> = range.map(|i| (secs[i].station, value(i, j, c))).collect();
        let (a, b) = (regress_at(&xs, 0.0), regress_at(&xs, 1.0));
        (a, b - a)
    };
    let mut added = Vec::new();
    for i in KINK_WINDOW - 1..n - KINK_WINDOW {
        let (s0, s1) = (secs[i].station, secs[i + 1].station);
        let mut best: Option<(f64, f64)> = None;
        for (j, noise_j) in noise.iter().enumerate() {
            // A kink is seen, not inferred: a vertex interpolated or mirrored from elsewhere has no kink
            // of its own to follow.
            if !(i + 1 - KINK_WINDOW..i + 1 + KINK_WINDOW).all(|k| secs[k].measured[j]) {
                continue;
            }
            for (c, &noise_c) in noise_j.iter().enumerate() {
                let (la, lb) = line(i + 1 - KINK_WINDOW..i + 1, j, c);
                let (ra, rb) = line(i + 1..i + 1 + KINK_WINDOW, j, c);
                if (lb - rb).abs() < 1e-9 {
                    continue;
                }
                let at = (ra - la) / (lb - rb);
                let margin = 0.05 * (s1 - s0);
                if !(s0 + margin < at && at < s1 - margin) {
                    continue;
                }
                let loft = value(i, j, c) + (value(i + 1, j, c) - value(i, j, c)) * (at - s0) / (s1 - s0);
                let error = (la + lb * at - loft).abs();
                if error > KINK_MIN_ERROR.max(4.0 * noise_c) && best.is_none_or(|b| error > b.1) {
                    best = Some((at, error));
                }
            }
        }
        let Some((at, _)) = best else { continue };
        let v = std::array::from_fn(|j| {
            std::array::from_fn(|c| {
                let (la, lb) = line(i + 1 - KINK_WINDOW..i + 1, j, c);
                let (ra, rb) = line(i + 1..i + 1 + KINK_WINDOW, j, c);
                (la + lb * at + ra + rb * at) / 2.0
            })
        });
        let measured = std::array::from_fn(|j| secs[i].measured[j] && secs[i + 1].measured[j]);
        let sec = Section2 { station: at, v, measured, fillets: secs[i].fillets, inferred: [0; 3] };
        // A section too near another would make sliver triangles of the loft between them (its faces
        // span the widest face of the section): the nearer section moves to the kink instead.
        let widest = (0..N)
            .map(|j| {
                let (a, b) = (secs[i].v[j], secs[i].v[(j + 1) % N]);
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .fold(0.0, f64::max);
        let near = widest * crate::base::mesh::MIN_SECTION_ANGLE_DEG.to_radians().tan();
        let place = if at - s0 >= near && s1 - at >= near {
            Kink::Between(i + 1)
        } else if at - s0 < s1 - at {
            Kink::Replace(i)
        } else {
            Kink::Replace(i + 1)
        };
        added.push((place, sec));
    }
    // Last first, so the indices of those before stay valid.
    for (place, sec) in added.into_iter().rev() {
        match place {
            Kink::Between(k) => secs.insert(k, sec),
            Kink::Replace(k) => secs[k] = sec,
        }
    }
}

/// Where a kink's section goes: between two sections (before index k), or in place of section k.
enum Kink {
    Between(usize),
    Replace(usize),
}

fn segment_def(
    pts: &Points,
    frame: &Centreline,
    part: &[Section2],
    girder: u32,
    k: u32,
    quality: FitQuality,
    cfg: &GirderFit,
) -> ElementDef {
    let s0 = part[0].station;
    let crown_z = part[0].v[4][1];
    // A segment's own axis is straight: along its chord (the girder's direction when that is straight).
    let d = frame.chord(s0, part[part.len() - 1].station);
    let axis = Axis { origin: pts.world(frame.to_local(s0, 0.0, crown_z)), direction: [d[0], d[1], 0.0] };
    let sections = part
        .iter()
        .map(|s| GirderSection {
            station: s.station - s0,
            points: std::array::from_fn(|j| Vertex {
                p: pts.world(frame.to_local(s.station, s.v[j][0], s.v[j][1])),
                status: if s.measured[j] { VertexStatus::Measured } else { VertexStatus::Inferred },
            }),
            fillet_radii: s.fillets,
        })
        .collect();
    let id = if girder > 1 { format!("girder_{girder}_segment_{k}") } else { format!("girder_segment_{k}") };
    ElementDef {
        id,
        name: format!("Girder segment {k}"),
        geometry: Geometry::GirderSegment(GirderSegment { index: k, axis, sections }),
        quality,
        provenance: Provenance {
            sources: Vec::new(),
            method: "box girder: 9 robust face lines per slice".into(),
            parameters: super::params(cfg),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::super::section::lerp_line;
    use super::*;

    /// A girder 50 m long whose points per 0.1 m fall from 200 in its middle to 60 over 45–48 m and to 15
    /// over its last 2 m (the ends seen obliquely), with strays beyond its end: the range reaches the end,
    /// though the last 2 m hold less than a tenth of the median bin, and the strays do not stretch it.
    #[test]
    fn the_girder_range_reaches_an_end_seen_at_a_fraction_of_the_density() {
        let mut sec = Vec::new();
        for bin in 0..500 {
            let per = match bin {
                0..450 => 200,
                450..480 => 60,
                _ => 15,
            };
            for k in 0..per {
                sec.push([(bin as f64 + (k as f64 + 0.5) / per as f64) * 0.1, 0.0, 0.0]);
            }
        }
        sec.extend((1..=5).map(|k| [50.0 + 0.3 * k as f64, 0.0, 0.0]));
        let (a, b) = girder_ends(&sec, station_range(&sec).expect("a range"));
        assert!(a.abs() < 0.01, "start {a}");
        assert!((b - 50.0).abs() < 0.01, "end {b}");
    }

    /// Sections every 0.5 m over 10 m whose bottom vertices (first and last) follow `bottom(s)` in height and
    /// whose other vertices stay put, 12 m wide, with ±0.3 mm of alternating noise.
    fn profile(bottom: impl Fn(f64) -> f64, measured: bool) -> Vec<Section2> {
        (0..=20)
            .map(|k| {
                let s = 0.5 * k as f64;
                let e = if k % 2 == 0 { 3e-4 } else { -3e-4 };
                let v = std::array::from_fn(|j| {
                    let y = 6.0 - 12.0 * j as f64 / (N - 1) as f64;
                    let z = if j == 0 || j == N - 1 { bottom(s) } else { 0.5 * (1.0 - (y / 6.0).abs()) };
                    [y, z + e]
                });
                Section2 { station: s, v, measured: [measured; N], fillets: None, inferred: [0; 3] }
            })
            .collect()
    }

    /// A soffit that turns down at 5.2 m with a slope of 0.25, between the sections at 5.0 and 5.5 m, which
    /// the loft would cut by 25 mm: a section goes to the kink, on it. A smooth haunch, or a kink in
    /// vertices nothing measured, gets none.
    #[test]
    fn a_kink_between_sections_gets_a_section_of_its_own() {
        let kinked = |s: f64| -3.0 - 0.25 * (s - 5.2).max(0.0);
        let mut secs = profile(kinked, true);
        add_kink_sections(&mut secs);
        assert_eq!(secs.len(), 22);
        let k = secs.iter().position(|x| x.station > 5.0 && x.station < 5.5).expect("a section at the kink");
        assert!((secs[k].station - 5.2).abs() < 0.01, "at {}", secs[k].station);
        assert!((secs[k].v[0][1] + 3.0).abs() < 1e-3 && (secs[k].v[N - 1][1] + 3.0).abs() < 1e-3);
        assert!(secs.windows(2).all(|w| w[0].station < w[1].station));

        for (bottom, measured) in
            [(Box::new(|s: f64| -3.0 - 0.01 * s * s) as Box<dyn Fn(f64) -> f64>, true), (Box::new(kinked), false)]
        {
            let mut secs = profile(bottom, measured);
            add_kink_sections(&mut secs);
            assert_eq!(secs.len(), 21, "measured {measured}");
        }
    }

    #[test]
    fn lines_interpolate_in_normal_form() {
        let a = Line2::through([0.0, 1.0], [1.0, 1.0]).unwrap();
        let b = Line2::through([0.0, 3.0], [1.0, 3.0]).unwrap();
        let m = lerp_line(&a, &b, 0.5);
        assert!((m.y_at(5.0).unwrap() - 2.0).abs() < 1e-12);
        // Lines through the origin, given with opposite directions, stay horizontal halfway.
        let (c, d) = (Line2 { p: [-1.0, 0.001], d: [1.0, 0.0] }, Line2 { p: [1.0, -0.001], d: [-1.0, 0.0] });
        let h = lerp_line(&c, &d, 0.5);
        assert!(h.d[1].abs() < 1e-9 && h.y_at(3.0).unwrap().abs() < 1e-9, "{h:?}");
        let v = Line2 { p: [2.0, 0.0], d: [0.0, 1.0] }.mirrored(1.5);
        assert!((v.p[0] - 1.0).abs() < 1e-12);
    }
}
