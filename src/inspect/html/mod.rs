//! report.html: the report for people, from `templates/report.html`. One self-contained page: tables,
//! inline SVG histograms and deviation-coloured plan and elevation as embedded PNG images — no scripts,
//! no fonts, nothing fetched, so it opens the same from a USB stick on a site laptop.

mod charts;
mod palette;
mod raster;
mod tables;

pub use palette::{COLOUR_STOPS, GREY, colour};
pub use raster::{View, png, views};

use super::report::Report;
use charts::{histogram_svg, legend};
use tables::{clusters_html, group_rows, sections_html, table};

/// The page template; `{{name}}` placeholders are filled by [`render`].
pub const TEMPLATE: &str = include_str!("../../../templates/report.html");

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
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
