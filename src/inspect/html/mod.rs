//! report.html: the report for people, from `templates/report.html`. One self-contained page — a summary
//! first (verdicts, the bridge coloured by deviation, findings, clusters), an interactive 3D view
//! (templates/viewer.js, inlined with its data), histograms, 2D compares, element cards, the full tables
//! in an appendix — with nothing fetched (no fonts, no libraries, images as data URIs), so it opens the
//! same from a USB stick on a site laptop. The same input gives the same bytes: no time, no randomness.

mod cards;
mod charts;
mod figures;
mod palette;
mod raster;
mod scene;
mod section_plot;
mod summary;
mod tables;

pub use figures::{Figures, Marked, figures};
pub use palette::{COLOUR_STOPS, GREY, colour};
pub use raster::{View, png};

use super::class_name;
use super::report::InspectReport;
use charts::{histogram_svg, legend};
use tables::{clusters_html, group_rows, num, residue_html, sections_html, table};

/// The page template; `{{name}}` placeholders are filled by [`render`].
pub const TEMPLATE: &str = include_str!("../../../templates/report.html");

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A picture as a data URI (PNG, base64).
fn image_uri(v: &View) -> String {
    format!("data:image/png;base64,{}", crate::base::base64::encode(&png(v)))
}

/// A picture as an `<img>`.
fn img(v: &View, alt: &str) -> String {
    format!("<img alt=\"{alt}\" width=\"{}\" height=\"{}\" src=\"{}\">", v.width, v.height, image_uri(v))
}

/// The line under the title: points read, compared, not compared.
fn counts(r: &InspectReport) -> String {
    let c = &r.counts;
    format!(
        "{} points read; {} compared; {} not compared (farther than {} m from every element){}.",
        c.total,
        c.compared,
        c.not_compared,
        r.parameters.cutoff_m,
        match (c.not_compared_structural, c.not_compared_clutter) {
            (Some(s), Some(k)) => format!(": {s} structural, {k} clutter by label"),
            _ => String::new(),
        }
    )
}

/// The parameters of the analysis, as a list.
fn parameters(r: &InspectReport) -> String {
    let p = &r.parameters;
    let t = &p.tolerances;
    format!(
        "<ul><li>Tolerance class: {} — girder ±{} mm, piers ±{} mm, foundation ±{} mm, terrain ±{} mm, other ±{} mm</li>\
         <li>Cut-off: {} m</li><li>Labels split structural points from clutter: {}</li><li>Sign: {}</li>\
         <li>Clusters: {} m cells, at least {} points</li><li>Pass: at least {} % within tolerance, no finding out of tolerance</li>\
         <li>Scans: {}</li><li>Model: {}</li><li>asbuilt {}</li></ul>",
        escape(&t.class),
        t.girder_mm,
        t.pier_mm,
        t.foundation_mm,
        t.terrain_mm,
        t.other_mm,
        p.cutoff_m,
        if p.labels_used { "yes" } else { "no" },
        escape(&p.sign),
        p.cluster_cell_m,
        p.cluster_min_points,
        p.pass_in_tol_pct,
        escape(&r.scans.join(", ")),
        escape(&r.model),
        escape(&r.tool_version)
    )
}

/// The 2D compare figures, side by side.
fn section_figures(r: &InspectReport, f: &Figures) -> String {
    if r.sections.is_empty() {
        return "<p>No 2D compare: the model has no girder stations (an IFC model holds none) and no piers; \
                <code>--station</code> and <code>--height</code> ask for more.</p>"
            .into();
    }
    let figures: String = r.sections.iter().zip(&f.sections).map(|(s, p)| section_plot::svg(s, p)).collect();
    format!(
        "<p class=\"note\">Each girder segment at its mid-station and each pier at its mid-height, then those asked for: \
         the points within the slab coloured by deviation, the model's section in black, whiskers square to it \
         as long as the deviation times the factor given; the ring marks the largest gap.</p><div class=\"sections\">{figures}</div>"
    )
}

/// The filled page.
pub fn render(r: &InspectReport, f: &Figures) -> String {
    let mut classes = String::new();
    let mut histograms = String::new();
    for c in &r.classes {
        let name = class_name(c.class);
        classes.push_str(&group_rows(&format!("{name} (±{} mm)", c.tolerance_mm), &c.stats));
        histograms.push_str(&format!(
            "<figure><figcaption>{name}, ±{} mm</figcaption>{}</figure>",
            c.tolerance_mm,
            histogram_svg(&c.histogram, c.tolerance_mm)
        ));
    }
    let elements: String =
        r.elements.iter().map(|e| group_rows(&format!("{} (±{} mm)", e.name, e.tolerance_mm), &e.stats)).collect();
    let notes: String = r.notes.iter().map(|n| format!("<li>{}</li>", escape(n))).collect();
    TEMPLATE
        .replace("{{title}}", &escape(&format!("Deviation report — {}", r.bridge)))
        .replace("{{counts}}", &escape(&counts(r)))
        .replace("{{verdicts}}", &summary::verdicts(r))
        .replace("{{thumbnail}}", &summary::thumbnail(&f.thumbnail, "the bridge coloured by deviation"))
        .replace("{{legend}}", &legend())
        .replace("{{findings}}", &summary::findings(r))
        .replace("{{cluster_list}}", &summary::clusters(&r.clusters, r.scattered_out_of_tolerance))
        .replace("{{view3d}}", &scene::html(&f.scene))
        .replace("{{histograms}}", &histograms)
        .replace("{{sections}}", &section_figures(r, f))
        .replace("{{section_tables}}", &sections_html(&r.sections))
        .replace("{{cards}}", &cards::cards(r, &f.elements))
        .replace("{{bridge_table}}", &table(group_rows("whole bridge", &r.bridge_stats)))
        .replace("{{classes}}", &table(classes))
        .replace("{{elements}}", &table(elements))
        .replace("{{top_view}}", &img(&f.plan, "plan coloured by deviation"))
        .replace("{{side_view}}", &img(&f.elevation, "elevation coloured by deviation"))
        .replace("{{clusters}}", &clusters_html(&r.clusters, r.scattered_out_of_tolerance))
        .replace("{{residue}}", &residue_html(&r.residue))
        .replace("{{parameters}}", &parameters(r))
        .replace("{{notes}}", &notes)
}
