//! report.html: the report for people, from `templates/report.html`. One self-contained page: tables,
//! inline SVG histograms and deviation-coloured plan and elevation as embedded PNG images — no scripts,
//! no fonts, nothing fetched, so it opens the same from a USB stick on a site laptop.

use super::report::{Cluster, Group, Report, SectionReport};
use super::stats::{Histogram, Stats};
use super::{Deviations, Reference, primary};
use crate::cloud::PointCloud;

/// The page template; `{{name}}` placeholders are filled by [`render`].
pub const TEMPLATE: &str = include_str!("../../templates/report.html");

/// Width of the plan and elevation images, px.
const VIEW_WIDTH: usize = 1000;

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The stops of [`colour`]: deviation in units of the tolerance, sRGB 0–255 (linear in between, clamped
/// beyond the ends).
pub const COLOUR_STOPS: [(f64, [f64; 3]); 5] = [
    (-2.0, [0.0, 0.0, 255.0]),
    (-1.0, [0.0, 200.0, 255.0]),
    (0.0, [0.0, 190.0, 0.0]),
    (1.0, [255.0, 220.0, 0.0]),
    (2.0, [255.0, 0.0, 0.0]),
];

/// Colour of a deviation `t` in units of its tolerance: blue (≤ −2) – cyan (−1) – green (0) – yellow (+1)
/// – red (≥ +2), the usual inspection palette.
pub fn colour(t: f64) -> [u8; 3] {
    const STOPS: [(f64, [f64; 3]); 5] = COLOUR_STOPS;
    let t = if t.is_finite() { t.clamp(-2.0, 2.0) } else { 0.0 };
    let k = STOPS.windows(2).position(|w| t <= w[1].0).unwrap_or(3);
    let ((t0, a), (t1, b)) = (STOPS[k], STOPS[k + 1]);
    let f = (t - t0) / (t1 - t0);
    [0, 1, 2].map(|c| (a[c] + f * (b[c] - a[c])).round() as u8)
}

/// Colour of points not compared.
pub const GREY: [u8; 3] = [160, 160, 160];

fn num(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

const STATS_HEAD: &str = "<tr><th>Scope</th><th>Points</th><th>Min</th><th>Max</th><th>Avg</th><th>RMS</th><th>Std Dev</th><th>Var (mm²)</th>\
<th>+Avg</th><th>−Avg</th><th>In Tol %</th><th>Out Tol %</th><th>Over Tol %</th><th>Under Tol %</th><th>p5</th><th>p50</th><th>p95</th><th>p99</th>\
<th>mean |d|</th><th>LOA50 %</th><th>LOA40 %</th><th>LOA30 %</th><th>LOA20 %</th><th>LOA10 %</th></tr>";

fn stats_row(scope: &str, s: &Stats) -> String {
    let cells = [
        s.min_mm,
        s.max_mm,
        s.avg_mm,
        s.rms_mm,
        s.std_dev_mm,
        s.var_mm2,
        s.pos_avg_mm,
        s.neg_avg_mm,
        s.in_tol_pct,
        s.out_tol_pct,
        s.over_tol_pct,
        s.under_tol_pct,
        s.p5_mm,
        s.p50_mm,
        s.p95_mm,
        s.p99_mm,
        s.mean_abs_mm,
        s.loa.loa50_pct,
        s.loa.loa40_pct,
        s.loa.loa30_pct,
        s.loa.loa20_pct,
        s.loa.loa10_pct,
    ];
    let mut row = format!("<tr><td>{}</td><td>{}</td>", escape(scope), s.count);
    for c in cells {
        row.push_str(&format!("<td>{}</td>", num(c, 2)));
    }
    row.push_str("</tr>");
    row
}

/// Rows of a group: all points, then structural and clutter when labels split them.
fn group_rows(scope: &str, g: &Group) -> String {
    let parts = [("", &g.all), (" — structural", &g.structural), (" — clutter", &g.clutter)];
    parts.iter().filter_map(|(suffix, s)| s.as_ref().map(|s| stats_row(&format!("{scope}{suffix}"), s))).collect()
}

fn table(rows: String) -> String {
    format!("<table>{STATS_HEAD}{rows}</table>")
}

/// An inline SVG bar chart of a histogram, tolerance band shaded.
fn histogram_svg(h: &Histogram, tol_mm: f64) -> String {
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

/// A plan or elevation image: each pixel shows the deviation of largest |d / tolerance| that falls in
/// it (defects must not be averaged away), grey where only points not compared fall.
pub struct View {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 8-bit RGB triples, row by row from the top.
    pub rgb: Vec<u8>,
}

/// Horizontal unit direction of the largest spread of the points (the bridge axis, whatever its bearing).
fn principal_direction(pts: &[[f64; 3]]) -> [f64; 2] {
    let n = pts.len().max(1) as f64;
    let (mx, my) = (pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    [angle.cos(), angle.sin()]
}

/// Plan (along × across) and elevation (along × height) of the scan coloured by deviation.
pub fn views(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
) -> [View; 2] {
    let pts: Vec<[f64; 3]> = (0..cloud.len()).map(|i| reference.local_of(cloud, i)).collect();
    // The girder's points give the bridge axis (the terrain around it may spread wider the other way).
    let of_class = |want: Option<crate::element::ElementClass>| -> Vec<[f64; 3]> {
        let keep = |i: usize| {
            primary(d, structural, i) && want.is_none_or(|c| reference.elements[d.element[i] as usize].class == c)
        };
        pts.iter().enumerate().filter(|&(i, _)| keep(i)).map(|(_, p)| *p).collect()
    };
    let girder = of_class(Some(crate::element::ElementClass::Girder));
    let axis_points = if girder.len() >= 2 { girder } else { of_class(None) };
    let [cx, cy] = principal_direction(if axis_points.len() < 2 { &pts } else { &axis_points });
    let along = |p: &[f64; 3]| p[0] * cx + p[1] * cy;
    let across = |p: &[f64; 3]| -p[0] * cy + p[1] * cx;
    let top = raster(&pts, d, structural, tol, &along, &across);
    let side = raster(&pts, d, structural, tol, &along, &|p: &[f64; 3]| p[2]);
    [top, side]
}

fn raster(
    pts: &[[f64; 3]],
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    u: &dyn Fn(&[f64; 3]) -> f64,
    v: &dyn Fn(&[f64; 3]) -> f64,
) -> View {
    let (mut ulo, mut uhi, mut vlo, mut vhi) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        ulo = ulo.min(u(p));
        uhi = uhi.max(u(p));
        vlo = vlo.min(v(p));
        vhi = vhi.max(v(p));
    }
    let width = VIEW_WIDTH;
    let scale = width as f64 / (uhi - ulo).max(1e-6);
    let height = (((vhi - vlo) * scale).ceil() as usize).clamp(40, 600);
    let vscale = (height as f64 / (vhi - vlo).max(1e-6)).min(scale);
    let mut best = vec![f64::NAN; width * height];
    let mut seen = vec![false; width * height];
    for (i, p) in pts.iter().enumerate() {
        if !(u(p).is_finite() && v(p).is_finite()) {
            continue;
        }
        let x = (((u(p) - ulo) * scale) as usize).min(width - 1);
        let y = height - 1 - (((v(p) - vlo) * vscale) as usize).min(height - 1);
        let k = y * width + x;
        seen[k] = true;
        if primary(d, structural, i) {
            let t = d.distance[i] / tol[d.element[i] as usize];
            if best[k].is_nan() || t.abs() > best[k].abs() {
                best[k] = t;
            }
        }
    }
    let rgb = best
        .iter()
        .zip(&seen)
        .flat_map(|(&t, &s)| {
            if !t.is_nan() {
                colour(t)
            } else if s {
                GREY
            } else {
                [255, 255, 255]
            }
        })
        .collect();
    View { width, height, rgb }
}

/// PNG bytes of a view.
pub fn png(v: &View) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, v.width as u32, v.height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Writing into memory cannot fail but for a size mismatch, which the raster rules out.
    if let Ok(mut w) = enc.write_header() {
        let _ = w.write_image_data(&v.rgb);
    }
    out
}

fn legend() -> String {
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

fn sections_html(sections: &[SectionReport]) -> String {
    if sections.is_empty() {
        return "<p>No sections asked for (<code>--station</code>, <code>--height</code>).</p>".into();
    }
    sections
        .iter()
        .map(|s| {
            let mut rows: String = s.stats.as_ref().map(|st| stats_row("section", st)).unwrap_or_default();
            for (e, st) in &s.elements {
                rows.push_str(&stats_row(e, st));
            }
            let gaps: String = s
                .largest_gaps
                .iter()
                .map(|g| {
                    format!(
                        "<tr><td>{}</td><td>{:.1}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}, {:.3}, {:.3}</td></tr>",
                        escape(&g.element), g.deviation_mm, g.offset_m, g.height_m, g.at[0], g.at[1], g.at[2]
                    )
                })
                .collect();
            format!(
                "<h3>{} (slab ±{:.3} m)</h3>{}<h4>Largest gaps</h4><table><tr><th>Element</th><th>Gap mm</th><th>Offset m</th><th>Height m</th><th>E, N, H</th></tr>{gaps}</table>",
                escape(&s.name),
                s.half_width_m,
                if rows.is_empty() { "<p>No points in the slab.</p>".into() } else { table(rows) }
            )
        })
        .collect()
}

fn clusters_html(c: &[Cluster], scattered: u64) -> String {
    let rows: String = c
        .iter()
        .enumerate()
        .map(|(k, c)| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.2} × {:.2} × {:.2}</td><td>{:.3}, {:.3}, {:.3}</td><td>{:.3}, {:.3}, {:.3}</td></tr>",
                k + 1, escape(&c.element), c.points, c.max_gap_mm, c.mean_mm, c.extent_m[0], c.extent_m[1], c.extent_m[2],
                c.centre[0], c.centre[1], c.centre[2], c.max_gap_at[0], c.max_gap_at[1], c.max_gap_at[2]
            )
        })
        .collect();
    format!(
        "<table><tr><th>#</th><th>Element</th><th>Points</th><th>Max gap mm</th><th>Mean mm</th><th>Extent m</th><th>Centre E, N, H</th><th>Max gap at</th></tr>{rows}</table>\
         <p>{} clusters listed; {scattered} out-of-tolerance points in smaller clusters.</p>",
        c.len()
    )
}

/// The filled page.
pub fn render(r: &Report, views: &[View; 2]) -> String {
    let p = &r.parameters;
    let mut classes = String::new();
    let mut histograms = String::new();
    for c in &r.classes {
        let name = format!("{:?}", c.class).to_lowercase();
        classes.push_str(&group_rows(&format!("{name} (±{} mm)", c.tolerance_mm), &c.stats));
        histograms.push_str(&format!(
            "<figure><figcaption>{name}, ±{} mm</figcaption>{}</figure>",
            c.tolerance_mm,
            histogram_svg(&c.histogram, c.tolerance_mm)
        ));
    }
    let elements: String =
        r.elements.iter().map(|e| group_rows(&format!("{} (±{} mm)", e.name, e.tolerance_mm), &e.stats)).collect();
    let img = |v: &View, alt: &str| {
        format!(
            "<img alt=\"{alt}\" width=\"{}\" height=\"{}\" src=\"data:image/png;base64,{}\">",
            v.width,
            v.height,
            crate::base::base64::encode(&png(v))
        )
    };
    let c = &r.counts;
    let counts = format!(
        "{} points read; {} compared; {} not compared (farther than {} m from every element){}.",
        c.total,
        c.compared,
        c.not_compared,
        p.cutoff_m,
        match (c.not_compared_structural, c.not_compared_clutter) {
            (Some(s), Some(k)) => format!(": {s} structural, {k} clutter by label"),
            _ => String::new(),
        }
    );
    let t = &p.tolerances;
    let parameters = format!(
        "<ul><li>Tolerance class: {} — girder ±{} mm, piers ±{} mm, foundation ±{} mm, terrain ±{} mm</li>\
         <li>Cut-off: {} m</li><li>Labels split structural points from clutter: {}</li><li>Sign: {}</li>\
         <li>Clusters: {} m cells, at least {} points</li><li>Scans: {}</li><li>Model: {}</li><li>asbuilt {}</li></ul>",
        escape(&t.class),
        t.girder_mm,
        t.pier_mm,
        t.foundation_mm,
        t.terrain_mm,
        p.cutoff_m,
        if p.labels_used { "yes" } else { "no" },
        escape(&p.sign),
        p.cluster_cell_m,
        p.cluster_min_points,
        escape(&r.scans.join(", ")),
        escape(&r.model),
        escape(&r.tool_version)
    );
    let notes: String = r.notes.iter().map(|n| format!("<li>{}</li>", escape(n))).collect();
    TEMPLATE
        .replace("{{title}}", &escape(&format!("Deviation report — {}", r.bridge)))
        .replace("{{counts}}", &escape(&counts))
        .replace("{{summary}}", &table(group_rows("whole bridge", &r.bridge_stats)))
        .replace("{{classes}}", &table(classes))
        .replace("{{elements}}", &table(elements))
        .replace("{{histograms}}", &histograms)
        .replace("{{legend}}", &legend())
        .replace("{{top_view}}", &img(&views[0], "plan coloured by deviation"))
        .replace("{{side_view}}", &img(&views[1], "elevation coloured by deviation"))
        .replace("{{sections}}", &sections_html(&r.sections))
        .replace("{{clusters}}", &clusters_html(&r.clusters, r.scattered_out_of_tolerance))
        .replace("{{parameters}}", &parameters)
        .replace("{{notes}}", &notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_runs_blue_green_red() {
        assert_eq!(colour(-5.0), [0, 0, 255]);
        assert_eq!(colour(0.0), [0, 190, 0]);
        assert_eq!(colour(2.0), [255, 0, 0]);
        assert_eq!(colour(1.0), [255, 220, 0]);
    }
}
