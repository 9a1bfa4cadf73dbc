//! Inline SVG charts: the class histograms and the colour scale.

use super::palette::colour;
use crate::inspect::stats::Histogram;

/// An inline SVG bar chart of a histogram, tolerance band shaded.
pub(super) fn histogram_svg(h: &Histogram, tol_mm: f64) -> String {
    let (w, ht, pad) = (480.0, 160.0, 24.0);
    let max = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let x = |mm: f64| pad + (mm - h.lo_mm) / (h.hi_mm - h.lo_mm) * (w - 2.0 * pad);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\" viewBox=\"0 0 {w} {}\">",
        ht + 30.0,
        ht + 30.0
    );
    s.push_str(&format!(
        "<rect x=\"{:.1}\" y=\"0\" width=\"{:.1}\" height=\"{ht}\" fill=\"#e8f5e8\"/>",
        x(-tol_mm),
        x(tol_mm) - x(-tol_mm)
    ));
    for (k, &c) in h.counts.iter().enumerate() {
        let lo = h.lo_mm + k as f64 * h.bin_mm;
        let bh = c as f64 / max * (ht - 10.0);
        let [r, g, b] = colour((lo + h.bin_mm / 2.0) / tol_mm);
        s.push_str(&format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"rgb({r},{g},{b})\"><title>{:.1}…{:.1} mm: {c}</title></rect>",
            x(lo),
            ht - bh,
            (x(lo + h.bin_mm) - x(lo) - 0.5).max(0.5),
            lo,
            lo + h.bin_mm
        ));
    }
    for mm in [h.lo_mm, -tol_mm, 0.0, tol_mm, h.hi_mm] {
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">{mm:.0}</text>",
            x(mm),
            ht + 14.0
        ));
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">mm ({} below, {} above the range)</text></svg>",
        w / 2.0,
        ht + 28.0,
        h.below,
        h.above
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
