//! One small card per element: its picture, its figures against its tolerance, its clusters and findings,
//! so an element is judged at a glance; the full rows are in the appendix.

use super::raster::View;
use super::summary::badge;
use super::{escape, image_uri, num};
use crate::inspect::class_name;
use crate::inspect::report::{ElementReport, InspectReport};

/// The card of element `e`.
fn card(r: &InspectReport, e: &ElementReport, picture: &View) -> String {
    let figures = match e.stats.primary() {
        Some(s) => format!(
            "<dl><dt>Points</dt><dd>{}</dd><dt>RMS</dt><dd>{} mm</dd><dt>Mean</dt><dd>{} mm</dd>\
             <dt>p5 … p95</dt><dd>{} … {} mm</dd><dt>Min … max</dt><dd>{} … {} mm</dd>\
             <dt>Within tol</dt><dd>{} %</dd><dt>LOA (95 %)</dt><dd>{}</dd></dl>",
            s.count,
            num(s.rms_mm, 1),
            num(s.avg_mm, 1),
            num(s.p5_mm, 1),
            num(s.p95_mm, 1),
            num(s.min_mm, 1),
            num(s.max_mm, 1),
            num(s.in_tol_pct, 2),
            s.loa.level()
        ),
        None => "<p>No point compared with it.</p>".into(),
    };
    let clusters: Vec<(usize, f64)> =
        r.clusters.iter().enumerate().filter(|(_, c)| c.element == e.id).map(|(k, c)| (k + 1, c.max_gap_mm)).collect();
    let clusters = match clusters.first() {
        None => "no out-of-tolerance cluster".to_string(),
        Some(&(k, gap)) => format!(
            "{} out-of-tolerance cluster{}, the worst <a href=\"#cluster-{k}\">#{k}</a> {gap:+.1} mm",
            clusters.len(),
            if clusters.len() == 1 { "" } else { "s" }
        ),
    };
    let findings = r.findings.iter().filter(|f| f.element == e.id).count();
    format!(
        "<div class=\"card\" id=\"element-{}\"><h3>{} {}</h3><p class=\"sub\">{} · {} · ±{} mm</p>\
         <img alt=\"{} coloured by deviation\" width=\"{}\" height=\"{}\" src=\"{}\">{figures}<p class=\"sub\">{clusters}; {findings} finding{}</p></div>",
        escape(&e.id),
        escape(&e.name),
        badge(e.verdict.as_ref()),
        escape(&e.id),
        class_name(e.class),
        e.tolerance_mm,
        escape(&e.name),
        picture.width,
        picture.height,
        image_uri(picture),
        if findings == 1 { "" } else { "s" }
    )
}

/// Every element's card, in model order.
pub(super) fn cards(r: &InspectReport, pictures: &[View]) -> String {
    let cards: String = r.elements.iter().zip(pictures).map(|(e, p)| card(r, e, p)).collect();
    format!("<div class=\"cards\">{cards}</div>")
}
