//! Shared cross-section machinery of the girder and pier fitters: a section is a closed polygon of `M`
//! face lines; points are partitioned by the nearest face (corners left out), every face is refitted
//! robustly, and a face without enough well-spread points is reported as not measured.

use crate::base::robust::{self, Line2, LineFit, P2};

/// Fewest inlier points for a face to count as measured in a slice.
const MIN_FACE_POINTS: usize = 6;
/// Share of a face's usable length its inliers must cover.
const MIN_COVERAGE: f64 = 0.4;

/// Vertex `v` lies between faces `v-1` and `v`.
pub fn vertex_faces<const M: usize>(v: usize) -> (usize, usize) {
    ((v + M - 1) % M, v)
}

/// The closed polygon of consecutive face lines: vertex `v` is the intersection of faces `v-1` and `v`.
pub fn polygon<const M: usize>(lines: &[Line2; M]) -> Option<[P2; M]> {
    let mut out = [[0.0; 2]; M];
    for (v, o) in out.iter_mut().enumerate() {
        let (a, b) = vertex_faces::<M>(v);
        *o = lines[a].intersect(&lines[b])?;
    }
    Some(out)
}

/// Distance from `q` to segment `a`–`b` and the position along it.
fn segment_dist(q: P2, a: P2, b: P2) -> (f64, f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    if len < 1e-9 {
        return ((q[0] - a[0]).hypot(q[1] - a[1]), 0.0, 0.0);
    }
    let t = ((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len;
    let tc = t.clamp(0.0, len);
    let (px, py) = (a[0] + tc * dx / len, a[1] + tc * dy / len);
    ((q[0] - px).hypot(q[1] - py), t, len)
}

/// Partitions the slice by the nearest face of the current polygon (corner regions left out, points
/// farther than `band` ignored) and refits every face robustly; three rounds with a shrinking band.
pub fn refine<const M: usize>(
    pts: &[P2],
    start: [Line2; M],
    corner: f64,
) -> Option<([Line2; M], [Option<LineFit>; M])> {
    let mut lines = start;
    let mut fits = [None; M];
    for band in [0.25, 0.05, 0.02] {
        let poly = polygon(&lines)?;
        let mut groups: Vec<Vec<P2>> = vec![Vec::new(); M];
        let mut usable = [0.0; M];
        for &q in pts {
            let mut best = (f64::INFINITY, 0usize, 0.0, 0.0);
            for k in 0..M {
                let (d, t, len) = segment_dist(q, poly[k], poly[(k + 1) % M]);
                if d < best.0 {
                    best = (d, k, t, len);
                }
            }
            let (d, k, t, len) = best;
            let ex = corner.min(0.3 * len);
            usable[k] = len - 2.0 * ex;
            if d <= band && t >= ex && t <= len - ex {
                groups[k].push(q);
            }
        }
        for k in 0..M {
            fits[k] = robust::robust_line(&groups[k], Some(lines[k])).filter(|f| covers(f, &groups[k], usable[k]));
            if let Some(f) = fits[k] {
                lines[k] = f.line;
            }
        }
    }
    Some((lines, fits))
}

/// Whether a face fit has enough inliers spread over enough of the face's usable length.
fn covers(f: &LineFit, pts: &[P2], usable: f64) -> bool {
    if f.inliers < MIN_FACE_POINTS || !(usable > 0.0) {
        return false;
    }
    let mut t: Vec<f64> =
        pts.iter().filter(|&&q| f.line.dist(q).abs() <= 3.0 * f.sigma).map(|&q| f.line.along(q)).collect();
    t.sort_by(f64::total_cmp);
    // Covered length: the inliers' extent less its largest gap (points bunched at both ends of a face
    // whose middle is hidden do not make a measured face).
    let gap = t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let covered = t.last().zip(t.first()).map_or(0.0, |(b, a)| b - a) - gap;
    covered / usable >= MIN_COVERAGE
}

/// A line in normal form: angle of its normal and signed offset from the origin along it.
fn normal_form(l: &Line2) -> (f64, f64) {
    let n = [-l.d[1], l.d[0]];
    (n[1].atan2(n[0]), n[0] * l.p[0] + n[1] * l.p[1])
}

/// `l`'s normal form with its normal on the side of angle `t0`: the turn from `t0` (within ±π/2) and the
/// offset. A line's normal may point either way, and lines compared or interpolated in normal form must
/// agree on it.
fn normal_form_near(l: &Line2, t0: f64) -> (f64, f64) {
    let (mut t, mut r) = normal_form(l);
    if (t - t0).cos() < 0.0 {
        t += std::f64::consts::PI;
        r = -r;
    }
    ((t - t0).sin().atan2((t - t0).cos()), r)
}

fn from_normal_form(th: f64, rho: f64) -> Line2 {
    let n = [th.cos(), th.sin()];
    Line2 { p: [n[0] * rho, n[1] * rho], d: [-n[1], n[0]] }
}

/// The line between `a` (t = 0) and `b` (t = 1), interpolated in normal form with both normals on the
/// same side: a line's normal may point either way, and pairing opposite normals would turn the result
/// through a right angle halfway — which happened to lines through the origin, where a sign convention on
/// the offset flips the normal between two slices.
pub fn lerp_line(a: &Line2, b: &Line2, t: f64) -> Line2 {
    let (ta, ra) = normal_form(a);
    let (turn, rb) = normal_form_near(b, ta);
    from_normal_form(ta + t * turn, ra + t * (rb - ra))
}

/// The straight trend along the girder of face `k`'s lines in `kept` (normal angle and offset against
/// station, each a robust line: Tukey weights reject a run of bad slices shorter than half the girder),
/// for a face no slice measured, whose per-slice lines are first guesses from each slice's own envelope.
/// A trend, not a median, so a face on a grade keeps its slope.
pub fn guess_trend<const M: usize>(kept: &[&SliceFit<M>], k: usize) -> Option<(Line2, Line2)> {
    let (t0, _) = normal_form(&kept.first()?.lines[k]);
    let (mut angles, mut offsets) = (Vec::with_capacity(kept.len()), Vec::with_capacity(kept.len()));
    for f in kept {
        let (turn, r) = normal_form_near(&f.lines[k], t0);
        angles.push([f.station, t0 + turn]);
        offsets.push([f.station, r]);
    }
    Some((robust::robust_line(&angles, None)?.line, robust::robust_line(&offsets, None)?.line))
}

/// Face line at `station` on a [`guess_trend`].
pub fn on_trend(trend: &(Line2, Line2), station: f64) -> Option<Line2> {
    Some(from_normal_form(trend.0.y_at(station)?, trend.1.y_at(station)?))
}

/// One slice's fit: a line per face, whether it was measured, and its statistics.
#[derive(Debug, Clone)]
pub struct SliceFit<const M: usize> {
    pub station: f64,
    pub points: usize,
    pub lines: [Line2; M],
    pub fits: [Option<LineFit>; M],
}

impl<const M: usize> SliceFit<M> {
    pub fn measured(&self, k: usize) -> bool {
        self.fits[k].is_some()
    }
    pub fn measured_count(&self) -> usize {
        self.fits.iter().filter(|f| f.is_some()).count()
    }
}

/// Face `k`'s line interpolated between the nearest slices before and after `i` that measured it; where
/// only one side has it, extrapolated from that side's trend ([`extrapolated_line`]) when `trend`, else
/// copied from the nearest. The girder asks for the trend (its deck top runs on a grade for tens of
/// metres beyond the last slice that saw it); the pier does not: its gaps are a few slices at the foot
/// or head, where a trend of sparse slices (the foreign p4 case, ~1 k points a pier) ran a face 0.3 m
/// off where the copy stays within 0.08 m.
pub fn neighbour_line<const M: usize>(kept: &[&SliceFit<M>], i: usize, k: usize, trend: bool) -> Option<Line2> {
    let before = (0..i).rev().find(|&j| kept[j].measured(k));
    let after = (i + 1..kept.len()).find(|&j| kept[j].measured(k));
    match (before, after) {
        (Some(a), Some(b)) => {
            let t = (kept[i].station - kept[a].station) / (kept[b].station - kept[a].station);
            Some(lerp_line(&kept[a].lines[k], &kept[b].lines[k], t))
        }
        (Some(a), None) => Some(if trend { extrapolated_line(kept, i, k, (0..i).rev()) } else { kept[a].lines[k] }),
        (None, Some(b)) => {
            Some(if trend { extrapolated_line(kept, i, k, i + 1..kept.len()) } else { kept[b].lines[k] })
        }
        (None, None) => None,
    }
}

/// Fewest measured slices a trend is taken from.
const TREND_SLICES: usize = 3;

/// Face `k`'s line at slice `i` beyond the last slice that measured it (`side`: the slices on the side
/// that has it, nearest first): the straight-line trend of its normal form along the stations. The run
/// it is fitted to grows from the nearest [`TREND_SLICES`] measured slices outward while the face stays
/// straight along it (every slice's offset within three times the faces' own point scatter of the
/// trend, the tolerance of the straight line) and no longer than the gap it bridges, so a face that
/// curves (a web along a haunch) is only carried on from its nearest straight part. (Requiring the
/// straight run to be as long as the gap, and copying otherwise, was tried: on the foreign p2 case, one
/// girder side unseen over half the span, a section then came out self-intersecting.) A face that runs
/// on at a slope (a deck top on a longitudinal grade, a tapering pier face) keeps its slope across the
/// gap; copying the nearest line instead leaves a 1 % grade 0.2 m off after 20 m. Where even the nearest slices do not lie on a line, or only one slice
/// measured the face, the nearest line is copied.
pub fn extrapolated_line<const M: usize>(
    kept: &[&SliceFit<M>],
    i: usize,
    k: usize,
    side: impl Iterator<Item = usize>,
) -> Line2 {
    let measured: Vec<usize> = side.filter(|&j| kept[j].measured(k)).collect();
    let near = kept[measured[0]];
    let gap = (kept[i].station - near.station).abs();
    // Normal forms aligned with the nearest slice's (a line's normal may point either way).
    let (t0, _) = normal_form(&near.lines[k]);
    let sample = |j: usize| {
        let (turn, r) = normal_form_near(&kept[j].lines[k], t0);
        (kept[j].station, t0 + turn, r)
    };
    let mut scatter: Vec<f64> =
        measured.iter().take(4 * TREND_SLICES).filter_map(|&j| kept[j].fits[k].as_ref().map(|f| f.rms)).collect();
    let tol = 3.0 * crate::base::robust::median(&mut scatter).max(1e-4);
    let mut best: Option<Line2> = None;
    let mut samples: Vec<(f64, f64, f64)> = Vec::new();
    for (n, &j) in measured.iter().enumerate() {
        if n >= TREND_SLICES && (kept[j].station - near.station).abs() > gap {
            break;
        }
        samples.push(sample(j));
        if samples.len() < TREND_SLICES.min(measured.len()).max(2) {
            continue;
        }
        let Some((line, worst)) = trend_at(&samples, kept[i].station) else { break };
        if worst > tol {
            break;
        }
        best = Some(line);
    }
    best.unwrap_or(near.lines[k])
}

/// The normal-form trend of (station, angle, offset) samples at `station`, and the largest offset
/// residual of the samples from it; `None` when the samples share one station.
fn trend_at(samples: &[(f64, f64, f64)], station: f64) -> Option<(Line2, f64)> {
    let n = samples.len() as f64;
    let ms = samples.iter().map(|s| s.0).sum::<f64>() / n;
    let sxx: f64 = samples.iter().map(|s| (s.0 - ms).powi(2)).sum();
    if sxx < 1e-12 {
        return None;
    }
    let fit = |c: fn(&(f64, f64, f64)) -> f64| {
        let m = samples.iter().map(c).sum::<f64>() / n;
        let slope = samples.iter().map(|s| (s.0 - ms) * (c(s) - m)).sum::<f64>() / sxx;
        move |x: f64| m + slope * (x - ms)
    };
    let (th, rho) = (fit(|s| s.1), fit(|s| s.2));
    let worst = samples.iter().map(|s| (rho(s.0) - s.2).abs()).fold(0.0, f64::max);
    Some((from_normal_form(th(station), rho(station)), worst))
}

/// Start lines for refitting a slice that lost faces: the faces the tracked fit measured keep its lines,
/// the others take the fresh guess's (so re-finding a lost face never trades a face already found for a
/// guess that clutter or a neighbouring wall moved). With no tracked fit, the guess.
fn with_lost_faces<const M: usize>(tracked: Option<&SliceFit<M>>, guess: [Line2; M]) -> [Line2; M] {
    match tracked {
        Some(f) => std::array::from_fn(|k| if f.measured(k) { f.lines[k] } else { guess[k] }),
        None => guess,
    }
}

/// When [`track`] looks for faces afresh (a guess from the slice's own envelope) instead of only
/// following the lines of the slice before.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refind {
    /// In every slice that measures fewer faces than the anchor. Along a girder a face hidden over a
    /// support (the soffit behind twin walls or a pier head) is seen again in the next span, where it
    /// may lie far from where it was lost: out of a haunch, the mixed4 preset's soffit rises 1.3 m, and
    /// tracking alone carried the haunch's soffit through the whole end span (312–337 mm RMS over the
    /// inferred girder points on seeds 2 and 3; 7 mm with refinding).
    WhileShort,
    /// Only in a slice that measures fewer faces than the slice before. A pier's face lost near its foot
    /// is lost to the bushes and the ground around it, where a fresh guess takes clutter for a face
    /// (612 mm on an end pier of mixed4 seed 1 when refinding there).
    OnLoss,
}

/// Fits every slice, tracking the face lines outward from the middle slice (which the envelope guess
/// starts, the first slice whose fit measures at least `min_first` faces), so a slice at a ragged end or
/// with a missing face starts from its neighbour's lines; `refind` says when lost faces are looked for
/// afresh.
pub fn track<const M: usize>(
    raw: &[(f64, Vec<P2>)],
    corner: f64,
    min_first: usize,
    refind: Refind,
    mut initial: impl FnMut(&[P2]) -> Option<[Line2; M]>,
) -> Vec<Option<SliceFit<M>>> {
    let n = raw.len();
    let mut out: Vec<Option<SliceFit<M>>> = vec![None; n];
    let fit_from = |i: usize, start: [Line2; M]| {
        let (station, pts) = &raw[i];
        refine(pts, start, corner).map(|(lines, fits)| SliceFit { station: *station, points: pts.len(), lines, fits })
    };
    let mid = n / 2;
    let outward = (0..n)
        .filter_map(|k| if k % 2 == 0 { Some(mid + k / 2) } else { mid.checked_sub(1 + k / 2) })
        .filter(|&i| i < n);
    // The anchor: the first slice from the middle outward whose guess measures `min_first` faces, else
    // (sparse scans) the slice measuring most faces, if that is at least half of them.
    let mut anchor: Option<(usize, SliceFit<M>)> = None;
    for i in outward {
        let Some(f) = initial(&raw[i].1).and_then(|s| fit_from(i, s)) else { continue };
        let enough = f.measured_count() >= min_first;
        if anchor.as_ref().is_none_or(|(_, b)| f.measured_count() > b.measured_count()) {
            anchor = Some((i, f));
        }
        if enough {
            break;
        }
    }
    let anchor = anchor.filter(|(_, f)| 2 * f.measured_count() >= M);
    let Some((a, first)) = anchor else { return out };
    let start = first.lines;
    let full = first.measured_count();
    out[a] = Some(first);
    let forward: Vec<usize> = (a + 1..n).collect();
    let backward: Vec<usize> = (0..a).rev().collect();
    for dir in [forward, backward] {
        let (mut seed, mut had) = (start, M);
        for i in dir {
            let mut best = fit_from(i, seed);
            // A face lost while tracking may just have moved out of the band, or (`Refind::WhileShort`) be
            // hidden here and seen again further on: a fresh guess from this slice's envelope may find it.
            let short = match refind {
                Refind::WhileShort => full,
                Refind::OnLoss => had,
            };
            if best.as_ref().is_none_or(|f| f.measured_count() < short)
                && let Some(guess) = initial(&raw[i].1)
                && let Some(g) = fit_from(i, with_lost_faces(best.as_ref(), guess))
                && best.as_ref().is_none_or(|f| g.measured_count() > f.measured_count())
            {
                best = Some(g);
            }
            if let Some(f) = best {
                (seed, had) = (f.lines, f.measured_count());
                out[i] = Some(f);
            }
        }
    }
    out
}

#[cfg(test)]
mod trend_tests {
    use super::*;
    use crate::base::robust::LineFit;

    /// A slice measuring one face, a horizontal line at height `z` (`measured`), at `station`.
    fn slice(station: f64, z: f64, measured: bool) -> SliceFit<1> {
        let line = Line2 { p: [0.0, z], d: [1.0, 0.0] };
        let fit = LineFit { line, sigma: 0.001, rms: 0.001, inliers: 100, span: [-5.0, 5.0] };
        SliceFit { station, points: 100, lines: [line], fits: [measured.then_some(fit)] }
    }

    #[test]
    fn a_face_on_a_grade_keeps_its_slope_across_a_gap() {
        // Measured from station 0 to 20 on a 1 % grade, then hidden for 10 m.
        let fits: Vec<SliceFit<1>> = (0..=30).map(|k| slice(k as f64, 0.01 * k as f64, k <= 20)).collect();
        let kept: Vec<&SliceFit<1>> = fits.iter().collect();
        let l = neighbour_line(&kept, 30, 0, true).expect("a line");
        let z = l.y_at(0.0).expect("not vertical");
        assert!((z - 0.30).abs() < 1e-6, "extrapolated height {z}, the grade gives 0.30");
    }

    #[test]
    fn a_curving_face_is_carried_on_from_its_straight_part_only() {
        // Flat (z = 0) over stations 0–5, then curving up fast (a haunch) up to station 15; hidden
        // below station 0: the flat part is carried on, the curve does not tilt it.
        let fits: Vec<SliceFit<1>> = (-10..=15)
            .map(|k| {
                let s = k as f64;
                slice(s, if s > 5.0 { 0.02 * (s - 5.0).powi(2) } else { 0.0 }, k >= 0)
            })
            .collect();
        let kept: Vec<&SliceFit<1>> = fits.iter().collect();
        let z = neighbour_line(&kept, 0, 0, true).and_then(|l| l.y_at(0.0)).expect("a line");
        assert!(z.abs() < 1e-6, "carried-on height {z}, the flat part is at 0");
    }
}

#[cfg(test)]
mod track_tests {
    use super::*;

    /// Points every 2 cm along the faces of the rectangle [0, 4] × [bottom, 2]; the bottom face only
    /// when `with_bottom`.
    fn slice_points(bottom: f64, with_bottom: bool) -> Vec<P2> {
        let mut pts = Vec::new();
        for k in 0..=200 {
            let t = k as f64 / 200.0;
            pts.push([4.0, bottom + t * (2.0 - bottom)]);
            pts.push([0.0, bottom + t * (2.0 - bottom)]);
            pts.push([4.0 * t, 2.0]);
            if with_bottom {
                pts.push([4.0 * t, bottom]);
            }
        }
        pts
    }

    /// The bounding box of the points as four face lines (bottom, right, top, left).
    fn envelope(pts: &[P2]) -> Option<[Line2; 4]> {
        let (x0, x1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let (y0, y1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[1]), b.max(p[1])));
        let h = |y: f64, d: f64| Line2 { p: [0.0, y], d: [d, 0.0] };
        let v = |x: f64, d: f64| Line2 { p: [x, 0.0], d: [0.0, d] };
        Some([h(y0, 1.0), v(x1, 1.0), h(y1, -1.0), v(x0, -1.0)])
    }

    #[test]
    fn a_face_hidden_over_a_stretch_is_found_again_where_it_lies_far_off() {
        // Slices 0–2: the bottom face at 0; 3–5: hidden; 6–10: at −1 (a metre off, far outside the band
        // tracking refits within). The anchor is slice 6, the first from the middle with four faces.
        let raw: Vec<(f64, Vec<P2>)> = (0..=10)
            .map(|i| {
                let bottom = if i <= 5 { 0.0 } else { -1.0 };
                (i as f64, slice_points(bottom, !(3..=5).contains(&i)))
            })
            .collect();
        let bottom_at = |fits: &[Option<SliceFit<4>>], i: usize| {
            fits[i].as_ref().filter(|f| f.measured(0)).and_then(|f| f.lines[0].y_at(2.0))
        };
        let refound = track(&raw, 0.05, 4, Refind::WhileShort, envelope);
        for i in 0..=2 {
            let z = bottom_at(&refound, i).expect("bottom face found again");
            assert!(z.abs() < 1e-3, "slice {i}: bottom at {z}, truth 0");
        }
        // Following only, the face lost at slice 5 stays lost: this is what refinding is for.
        let followed = track(&raw, 0.05, 4, Refind::OnLoss, envelope);
        assert!((0..=2).all(|i| bottom_at(&followed, i).is_none()));
        for fits in [&refound, &followed] {
            assert!((6..=10).all(|i| bottom_at(fits, i).is_some_and(|z| (z + 1.0).abs() < 1e-3)));
        }
    }
}
