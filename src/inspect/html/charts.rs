//! Inline SVG charts: the class histograms and the colour scale.

use super::palette::colour;
use crate::inspect::stats::{Histogram, round_step};

/// Decimals that print a round step (and its multiples) exactly: 2 for 0.25, 1 for 0.5, 0 for 5.
fn decimals(step: f64) -> usize {
    (0..6)
        .find(|&d| {
            let v = step * 10f64.powi(d as i32);
            (v - v.round()).abs() < 1e-6
        })
        .unwrap_or(6)
}

/// An inline SVG bar chart of a histogram: bars in the palette, the tolerance marked (a dashed line where it
/// falls in the range, an arrow at the edge towards it where it lies beyond), and the points beyond the
/// range counted at each end.
pub(super) fn histogram_svg(h: &Histogram, tol_mm: f64) -> String {
    let (w, ht, pad) = (480.0, 150.0, 46.0);
    let max = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let x = |mm: f64| pad + (mm - h.lo_mm) / (h.hi_mm - h.lo_mm) * (w - 2.0 * pad);
    let mut s = format!(
        "<svg class=\"histogram\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\" viewBox=\"0 0 {w} {}\">",
        ht + 34.0,
        ht + 34.0
    );
    s.push_str(&format!("<line x1=\"{pad}\" y1=\"{ht}\" x2=\"{}\" y2=\"{ht}\" stroke=\"#888\"/>", w - pad));
    for (k, &c) in h.counts.iter().enumerate() {
        let lo = h.lo_mm + k as f64 * h.bin_mm;
        let bh = c as f64 / max * (ht - 14.0);
        let [r, g, b] = colour((lo + h.bin_mm / 2.0) / tol_mm);
        s.push_str(&format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"rgb({r},{g},{b})\"><title>{:.2}…{:.2} mm: {c}</title></rect>",
            x(lo),
            ht - bh,
            (x(lo + h.bin_mm) - x(lo) - 0.5).max(0.5),
            lo,
            lo + h.bin_mm
        ));
    }
    let step = round_step((h.hi_mm - h.lo_mm) / 6.0);
    let dec = decimals(step);
    let first = (h.lo_mm / step).ceil() as i64;
    for k in first..=(h.hi_mm / step + 1e-9).floor() as i64 {
        let t = k as f64 * step;
        s.push_str(&format!(
            "<line x1=\"{0:.1}\" y1=\"{ht}\" x2=\"{0:.1}\" y2=\"{1}\" stroke=\"#888\"/><text x=\"{0:.1}\" y=\"{2}\" font-size=\"11\" text-anchor=\"middle\">{3:.4$}</text>",
            x(t),
            ht + 4.0,
            ht + 15.0,
            if k == 0 { 0.0 } else { t },
            dec
        ));
    }
    for sign in [-1.0, 1.0] {
        let limit = sign * tol_mm;
        if (h.lo_mm..=h.hi_mm).contains(&limit) {
            s.push_str(&format!(
                "<line class=\"tol\" x1=\"{0:.1}\" y1=\"0\" x2=\"{0:.1}\" y2=\"{ht}\" stroke=\"#c00\" stroke-dasharray=\"4 3\"/>\
                 <text x=\"{0:.1}\" y=\"10\" font-size=\"10\" fill=\"#c00\" text-anchor=\"middle\">{limit:+} tol</text>",
                x(limit)
            ));
        } else {
            let (ex, anchor, arrow) = if sign < 0.0 { (2.0, "start", "←") } else { (w - 2.0, "end", "→") };
            s.push_str(&format!(
                "<text class=\"tol\" x=\"{ex}\" y=\"12\" font-size=\"10\" fill=\"#c00\" text-anchor=\"{anchor}\">{}tol {limit:+} mm{}</text>",
                if sign < 0.0 { arrow } else { "" },
                if sign > 0.0 { arrow } else { "" }
            ));
        }
    }
    for (count, ex, anchor, what) in [(h.below, 2.0, "start", "below"), (h.above, w - 2.0, "end", "above")] {
        s.push_str(&format!(
            "<text class=\"beyond\" x=\"{ex}\" y=\"{}\" font-size=\"11\" text-anchor=\"{anchor}\"><tspan font-weight=\"bold\">{count}</tspan> {what}</text>",
            ht - 4.0
        ));
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">deviation, mm · {:.3$} mm bins · range from the data</text></svg>",
        w / 2.0,
        ht + 30.0,
        h.bin_mm,
        decimals(h.bin_mm)
    ));
    s
}

pub(super) fn legend() -> String {
    let stops: String = (0..=40)
        .map(|k| {
            let t = -2.0 + k as f64 * 0.1;
            let [r, g, b] = colour(t);
            format!("<rect x=\"{}\" y=\"0\" width=\"8\" height=\"14\" fill=\"rgb({r},{g},{b})\"/>", 20 + k * 8)
        })
        .collect();
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"380\" height=\"32\">{stops}\
         <text x=\"20\" y=\"28\" font-size=\"11\">−2·tol</text><text x=\"100\" y=\"28\" font-size=\"11\">−tol</text>\
         <text x=\"180\" y=\"28\" font-size=\"11\">0</text><text x=\"260\" y=\"28\" font-size=\"11\">+tol</text>\
         <text x=\"330\" y=\"28\" font-size=\"11\">+2·tol</text></svg>"
    )
}
