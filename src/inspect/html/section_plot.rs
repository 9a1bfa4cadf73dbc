//! The 2D compare figures: the points of a section's slab in its plane, coloured by deviation, the
//! model's outline in that plane (the fitted section) drawn over them, and whiskers — needles square to
//! the outline, as long as the deviation times an exaggeration — as Geomagic Control X and Cyclone 3DR
//! draw them, so the shape of a deviation reads at a glance.

use super::escape;
use super::palette::colour;
use crate::inspect::report::SectionReport;
use crate::inspect::section::{self, Edge, Plane};
use crate::inspect::stats::{percentile, round_step};
use crate::inspect::{Deviations, Reference};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The largest figure, px.
const BOX: [f64; 2] = [440.0, 320.0];
/// Margin round the drawing, px.
const MARGIN: f64 = 14.0;
/// Points are thinned to one per cell of this many pixels (the one of largest |deviation|).
const POINT_CELL: f64 = 2.0;
/// One whisker per cell of this many pixels.
const WHISKER_CELL: f64 = 12.0;
/// The whiskers of typical (90th percentile) length reach this share of the figure.
const WHISKER_SHARE: f64 = 0.06;
/// No whisker is drawn longer than this many typical ones.
const WHISKER_CLIP: f64 = 3.0;

/// A 2D compare, ready to draw (plane coordinates, m).
pub struct SectionPlot {
    /// Thinned points: position and deviation in tolerances.
    points: Vec<([f64; 2], f64)>,
    /// Whiskers: foot on the outline, tip, deviation in tolerances.
    whiskers: Vec<([f64; 2], [f64; 2], f64)>,
    /// The model's outline.
    edges: Vec<Edge>,
    /// How many times the whiskers are longer than the deviations.
    exaggeration: f64,
    /// Lower-left and upper-right corners of the drawing.
    lo: [f64; 2],
    hi: [f64; 2],
    /// Metres to pixels.
    scale: f64,
}

/// The closest point of segment `a`–`b` to `q`, and its squared distance.
fn closest(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> ([f64; 2], f64) {
    let (ab, aq) = ([b[0] - a[0], b[1] - a[1]], [q[0] - a[0], q[1] - a[1]]);
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let f = if len2 > 0.0 { ((aq[0] * ab[0] + aq[1] * ab[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let c = [a[0] + f * ab[0], a[1] + f * ab[1]];
    (c, (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2))
}

/// Per grid cell of `cell` m, the point of largest |deviation| (ties: the first), in cell order.
fn thin(pts: &[(u32, [f64; 2])], d: &Deviations, cell: f64) -> Vec<(u32, [f64; 2])> {
    let mut best: BTreeMap<[i64; 2], (u32, [f64; 2])> = BTreeMap::new();
    for &(i, q) in pts {
        let key = q.map(|v| (v / cell).floor() as i64);
        let keep = best.get(&key).is_none_or(|&(j, _)| d.distance[i as usize].abs() > d.distance[j as usize].abs());
        if keep {
            best.insert(key, (i, q));
        }
    }
    best.into_values().collect()
}

/// The figure of section `s`; `t` is each point's deviation in tolerances (NaN for points not drawn).
pub fn plot(s: &SectionReport, reference: &Reference, local: &[[f64; 3]], t: &[f64], d: &Deviations) -> SectionPlot {
    let plane = Plane::new(&reference.frame, s.origin, s.normal);
    let keep = |e: &crate::inspect::ReferenceSolid| section::takes(&s.classes, s.element.as_deref(), e);
    let inside: Vec<(u32, [f64; 2])> = (0..local.len())
        .into_par_iter()
        .filter(|&i| !t[i].is_nan() && keep(&reference.elements[d.element[i] as usize]))
        .filter_map(|i| {
            let (off, q) = plane.place(local[i]);
            (off.abs() <= s.half_width_m).then_some((i as u32, q))
        })
        .collect();
    let edges = section::outline(&plane, reference, &keep);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in inside.iter().map(|p| p.1).chain(edges.iter().flat_map(|e| [e.a, e.b])) {
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    if !(lo[0] <= hi[0]) {
        (lo, hi) = ([-1.0; 2], [1.0; 2]);
    }
    let span = [0, 1].map(|k| (hi[k] - lo[k]).max(0.1));
    let scale = ((BOX[0] - 2.0 * MARGIN) / span[0]).min((BOX[1] - 2.0 * MARGIN) / span[1]);
    let points = thin(&inside, d, POINT_CELL / scale).into_iter().map(|(i, q)| (q, t[i as usize])).collect();
    let sampled = thin(&inside, d, WHISKER_CELL / scale);
    let mut mags: Vec<f64> = sampled.iter().map(|&(i, _)| d.distance[i as usize].abs()).collect();
    let typical = if mags.is_empty() { 0.0 } else { percentile(&mut mags, 90.0) };
    let exaggeration = if typical > 0.0 { round_step(WHISKER_SHARE * span[0].max(span[1]) / typical) } else { 1.0 };
    // A gap far beyond the typical one would cross the whole figure: its whisker stops at this length
    // (the ring marks the largest gap, with its value).
    let longest = WHISKER_CLIP * typical * exaggeration;
    let whiskers = sampled
        .iter()
        .filter_map(|&(i, q)| {
            let near = edges.iter().map(|e| (closest(q, e.a, e.b), e.out)).min_by(|a, b| a.0.1.total_cmp(&b.0.1))?;
            let ((foot, _), out) = near;
            let len = (d.distance[i as usize] * exaggeration).clamp(-longest, longest);
            Some((foot, [foot[0] + out[0] * len, foot[1] + out[1] * len], t[i as usize]))
        })
        .collect();
    SectionPlot { points, whiskers, edges, exaggeration, lo, hi, scale }
}

/// The figure as SVG, captioned with the section's name and figures.
pub fn svg(s: &SectionReport, p: &SectionPlot) -> String {
    let w = ((p.hi[0] - p.lo[0]) * p.scale + 2.0 * MARGIN).ceil();
    let h = ((p.hi[1] - p.lo[1]) * p.scale + 2.0 * MARGIN).ceil();
    let px = |q: [f64; 2]| [MARGIN + (q[0] - p.lo[0]) * p.scale, h - MARGIN - (q[1] - p.lo[1]) * p.scale];
    let rgb = |t: f64| {
        let [r, g, b] = colour(t);
        format!("rgb({r},{g},{b})")
    };
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\"><rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>"
    );
    for &(q, t) in &p.points {
        let [x, y] = px(q);
        out.push_str(&format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"1.2\" fill=\"{}\"/>", rgb(t)));
    }
    let path: String = p
        .edges
        .iter()
        .map(|e| {
            let ([ax, ay], [bx, by]) = (px(e.a), px(e.b));
            format!("M{ax:.1} {ay:.1}L{bx:.1} {by:.1}")
        })
        .collect();
    out.push_str(&format!("<path class=\"outline\" d=\"{path}\" stroke=\"#000\" stroke-width=\"1.2\" fill=\"none\"/>"));
    for &(foot, tip, t) in &p.whiskers {
        let ([ax, ay], [bx, by]) = (px(foot), px(tip));
        out.push_str(&format!(
            "<line x1=\"{ax:.1}\" y1=\"{ay:.1}\" x2=\"{bx:.1}\" y2=\"{by:.1}\" stroke=\"{}\" stroke-width=\"1.5\"/>",
            rgb(t)
        ));
    }
    if let Some(g) = s.largest_gaps.first() {
        let [x, y] = px([g.offset_m, g.height_m]);
        out.push_str(&format!(
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"none\" stroke=\"#000\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{:+.1} mm</text>",
            x + 7.0,
            y - 7.0,
            g.deviation_mm
        ));
    }
    out.push_str("</svg>");
    let figures = match &s.stats {
        Some(st) => format!(
            "{} points, RMS {:.1} mm, {:.2} % within tolerance, largest gap {}; whiskers × {} (at most {} × the typical)",
            st.count,
            st.rms_mm,
            st.in_tol_pct,
            s.largest_gaps.first().map_or("—".to_string(), |g| format!(
                "{:+.1} mm ({})",
                g.deviation_mm,
                escape(&g.element)
            )),
            p.exaggeration,
            WHISKER_CLIP
        ),
        None => "no points in the slab".into(),
    };
    format!(
        "<figure class=\"section\"><figcaption>{}</figcaption>{out}<p class=\"note\">{figures}</p></figure>",
        escape(&s.name)
    )
}
