//! The page's first screen: each class's verdict against its tolerance, the bridge coloured by deviation
//! with its out-of-tolerance clusters marked, the findings and the clusters an inspector goes through.

use super::figures::Marked;
use super::{escape, image_uri, num};
use crate::inspect::class_name;
use crate::inspect::report::{Cluster, Finding, InspectReport, PierTop, RailingGap, Verdict};

/// Clusters listed on the summary; the appendix lists them all.
const SUMMARY_CLUSTERS: usize = 12;

/// A verdict as a badge: pass, fail, or no points.
pub(super) fn badge(v: Option<&Verdict>) -> String {
    match v {
        Some(v) if v.pass => "<span class=\"pass\">pass</span>".into(),
        Some(_) => "<span class=\"fail\">fail</span>".into(),
        None => "<span class=\"none\">no points</span>".into(),
    }
}

/// The verdict table, one row per class, and the line above it that says whether all pass.
pub(super) fn verdicts(r: &InspectReport) -> String {
    let failed: Vec<&str> =
        r.classes.iter().filter(|c| c.verdict.as_ref().is_some_and(|v| !v.pass)).map(|c| class_name(c.class)).collect();
    let overall = if failed.is_empty() {
        format!(
            "<p class=\"overall pass\">Every class passes its tolerance ({}).</p>",
            escape(&r.parameters.tolerances.class)
        )
    } else {
        format!(
            "<p class=\"overall fail\">{} of {} classes fail their tolerance ({}): {}.</p>",
            failed.len(),
            r.classes.len(),
            escape(&r.parameters.tolerances.class),
            failed.join(", ")
        )
    };
    let rows: String = r
        .classes
        .iter()
        .map(|c| {
            let figures = match c.stats.primary() {
                Some(s) => format!(
                    "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} … {}</td>",
                    s.count,
                    num(s.rms_mm, 1),
                    num(s.in_tol_pct, 2),
                    num(s.avg_mm, 1),
                    num(s.p5_mm, 1),
                    num(s.p95_mm, 1)
                ),
                None => "<td>0</td><td></td><td></td><td></td><td></td>".into(),
            };
            let v = c.verdict.as_ref();
            format!(
                "<tr><td>{}</td><td>±{}</td><td>{}</td><td>{}</td>{figures}<td>{}</td><td>{}</td></tr>",
                class_name(c.class),
                c.tolerance_mm,
                c.elements,
                badge(v),
                v.map_or(String::new(), |v| v.loa.clone()),
                v.map_or(0, |v| v.findings_out_of_tolerance)
            )
        })
        .collect();
    format!(
        "{overall}<table class=\"verdicts\"><tr><th>Class</th><th>Tolerance mm</th><th>Elements</th><th>Verdict</th>\
         <th>Points</th><th>RMS mm</th><th>Within tol %</th><th>Mean mm</th><th>p5 … p95 mm</th><th>LOA (95 %)</th>\
         <th>Findings out of tol</th></tr>{rows}</table>\
         <p class=\"note\">A class passes when at least {} % of its points lie within ± its tolerance and no finding on it \
         is out of tolerance. LOA: the finest USIBD band holding 95 % of the |deviations|.{}</p>",
        r.parameters.pass_in_tol_pct,
        if r.parameters.labels_used { " Structural points only (clutter apart by label)." } else { "" }
    )
}

/// The thumbnail as an SVG: the picture with a numbered ring at each cluster's largest gap.
pub(super) fn thumbnail(m: &Marked, alt: &str) -> String {
    let (w, h) = (m.view.width, m.view.height);
    let marks: String = m
        .marks
        .iter()
        .map(|(k, [x, y])| {
            format!(
                "<a href=\"#view3d\" data-flag=\"{k}\"><circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"7\" fill=\"none\" stroke=\"#000\" stroke-width=\"1.5\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{k}</text></a>",
                x + 8.0,
                y - 8.0
            )
        })
        .collect();
    format!(
        "<svg class=\"thumb\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"{alt}\">\
         <image width=\"{w}\" height=\"{h}\" href=\"{}\"/>{marks}</svg>",
        image_uri(&m.view)
    )
}

/// The most severe clusters, each linked to its flag in the 3D view (and its row in the appendix).
pub(super) fn clusters(c: &[Cluster], scattered: u64) -> String {
    if c.is_empty() {
        return format!("<p>No out-of-tolerance cluster ({scattered} out-of-tolerance points scattered).</p>");
    }
    let items: String = c
        .iter()
        .enumerate()
        .take(SUMMARY_CLUSTERS)
        .map(|(k, c)| {
            format!(
                "<li><a href=\"#view3d\" data-flag=\"{}\">{} {}</a>: largest gap {:+.1} mm, {} points over {:.2} × {:.2} m \
                 (<a href=\"#cluster-{}\">row</a>)</li>",
                k + 1,
                k + 1,
                escape(&c.element),
                c.max_gap_mm,
                c.points,
                c.extent_m[0],
                c.extent_m[1],
                k + 1
            )
        })
        .collect();
    let more = c.len().saturating_sub(SUMMARY_CLUSTERS);
    let tail = if more > 0 { format!("<p>{more} more in the appendix.</p>") } else { String::new() };
    format!("<ol class=\"clusters\">{items}</ol>{tail}")
}

/// Missing railings first (a hazard to people), then the findings, most severe first; stretches of railing
/// nobody saw are named, not judged.
pub(super) fn findings(r: &InspectReport) -> String {
    let gap = |g: &RailingGap| {
        format!(
            "<li>{} ({:.1} m; deck edge below seen along {:.0} %)</li>",
            escape(&g.region),
            g.length_m,
            g.deck_edge_seen_pct
        )
    };
    let mut out = String::new();
    if !r.railing_gaps.is_empty() {
        let items: String = r.railing_gaps.iter().map(gap).collect();
        out += &format!("<p><b>Missing railing</b></p><ul>{items}</ul>");
    }
    out += &pier_tops(&r.pier_tops);
    out += &surface_findings(&r.findings);
    if !r.railing_unseen.is_empty() {
        let items: String = r.railing_unseen.iter().map(gap).collect();
        out += &format!("<p>Railing not seen, and the deck edge below it not either (not judged):</p><ul>{items}</ul>");
    }
    out
}

/// Piers standing clear of the soffit (a settled pier), then one line on the others.
fn pier_tops(p: &[PierTop]) -> String {
    if p.is_empty() {
        return String::new();
    }
    let clear: String = p
        .iter()
        .filter(|t| t.clear)
        .map(|t| {
            format!(
                "<li>{} stands {:.0} mm clear of the soffit ({}).{}</li>",
                escape(&t.name),
                t.gap_mm.unwrap_or(0.0),
                escape(&t.sides_text()),
                escape(&t.folded_note())
            )
        })
        .collect();
    let mut out = String::new();
    if !clear.is_empty() {
        out +=
            &format!("<p><b>Pier clear of the soffit</b> (settled, or the girder lifted off it)</p><ul>{clear}</ul>");
    }
    let meets = p.iter().filter(|t| !t.clear && t.gap_mm.is_some()).count();
    let unmeasured: Vec<String> = p.iter().filter(|t| t.gap_mm.is_none()).map(|t| escape(&t.name)).collect();
    let worst = p.iter().filter(|t| !t.clear).filter_map(|t| t.gap_mm).fold(0.0f64, f64::max);
    if meets > 0 {
        out += &format!("<p>{meets} pier top(s) meet the soffit (largest gap {worst:.0} mm).</p>");
    }
    if !unmeasured.is_empty() {
        out += &format!("<p>Pier tops not measured (too few returns under the soffit): {}.</p>", unmeasured.join(", "));
    }
    out
}

fn surface_findings(f: &[Finding]) -> String {
    if f.is_empty() {
        return "<p>No findings: no region of any element is displaced as far and as wide as the findings' rules ask.</p>"
            .into();
    }
    let rows: String = f
        .iter()
        .map(|f| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{:+.1}</td><td>{:+.1}</td><td>±{}</td><td>{}</td></tr>",
                f.rank,
                escape(&f.element),
                escape(&f.region),
                escape(&f.direction),
                f.area_m2,
                f.depth_mm,
                f.max_mm,
                f.tolerance_mm,
                escape(&f.confidence)
            )
        })
        .collect();
    format!(
        "<table><tr><th>#</th><th>Element</th><th>Where</th><th>Kind</th><th>Area m²</th><th>Depth mm</th><th>Max mm</th>\
         <th>Tolerance mm</th><th>Confidence</th></tr>{rows}</table>"
    )
}
