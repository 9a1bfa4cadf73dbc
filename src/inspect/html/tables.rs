//! The statistics tables and the lists of the page.

use super::escape;
use crate::inspect::report::{Cluster, Group, Residue, SectionReport};
use crate::inspect::stats::{COLUMNS, Stats};

pub(super) fn num(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

/// The heading row of a statistics table.
fn stats_head() -> String {
    let cells: String = COLUMNS.iter().map(|c| format!("<th>{}</th>", escape(c.heading))).collect();
    format!("<tr><th>Scope</th><th>Points</th>{cells}</tr>")
}

pub(super) fn stats_row(scope: &str, s: &Stats) -> String {
    let cells: String = COLUMNS.iter().map(|c| format!("<td>{}</td>", num((c.value)(s), 2))).collect();
    format!("<tr><td>{}</td><td>{}</td>{cells}</tr>", escape(scope), s.count)
}

/// Rows of a group: all points, then structural and clutter when labels split them.
pub(super) fn group_rows(scope: &str, g: &Group) -> String {
    g.populations()
        .map(|(population, s)| {
            let suffix = if population == "all" { String::new() } else { format!(" — {population}") };
            stats_row(&format!("{scope}{suffix}"), s)
        })
        .collect()
}

pub(super) fn table(rows: String) -> String {
    format!("<table>{}{rows}</table>", stats_head())
}

pub(super) fn sections_html(sections: &[SectionReport]) -> String {
    if sections.is_empty() {
        return "<p>No 2D compare.</p>".into();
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

pub(super) fn clusters_html(c: &[Cluster], scattered: u64) -> String {
    let rows: String = c
        .iter()
        .enumerate()
        .map(|(k, c)| {
            format!(
                "<tr id=\"cluster-{}\"><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.2} × {:.2} × {:.2}</td><td>{:.3}, {:.3}, {:.3}</td><td>{:.3}, {:.3}, {:.3}</td></tr>",
                k + 1, k + 1, escape(&c.element), c.points, c.max_gap_mm, c.mean_mm, c.extent_m[0], c.extent_m[1], c.extent_m[2],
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

/// The out-of-tolerance points in no finding, one line per element.
pub(super) fn residue_html(residue: &[Residue]) -> String {
    if residue.is_empty() {
        return String::new();
    }
    let items: String = residue.iter().map(|l| format!("<li>{}</li>", escape(&l.summary))).collect();
    format!("<p>Out-of-tolerance points in no finding:</p><ul>{items}</ul>")
}
