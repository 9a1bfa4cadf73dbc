//! The statistics tables and the lists of the page.

use super::escape;
use crate::inspect::report::{Cluster, Group, SectionReport};
use crate::inspect::stats::Stats;

pub(super) fn num(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

const STATS_HEAD: &str = "<tr><th>Scope</th><th>Points</th><th>Min</th><th>Max</th><th>Avg</th><th>RMS</th><th>Std Dev</th><th>Var (mm²)</th>\
<th>+Avg</th><th>−Avg</th><th>In Tol %</th><th>Out Tol %</th><th>Over Tol %</th><th>Under Tol %</th><th>p5</th><th>p50</th><th>p95</th><th>p99</th>\
<th>mean |d|</th><th>LOA50 %</th><th>LOA40 %</th><th>LOA30 %</th><th>LOA20 %</th><th>LOA10 %</th></tr>";

pub(super) fn stats_row(scope: &str, s: &Stats) -> String {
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
pub(super) fn group_rows(scope: &str, g: &Group) -> String {
    let parts = [("", &g.all), (" — structural", &g.structural), (" — clutter", &g.clutter)];
    parts.iter().filter_map(|(suffix, s)| s.as_ref().map(|s| stats_row(&format!("{scope}{suffix}"), s))).collect()
}

pub(super) fn table(rows: String) -> String {
    format!("<table>{STATS_HEAD}{rows}</table>")
}

pub(super) fn sections_html(sections: &[SectionReport]) -> String {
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

pub(super) fn clusters_html(c: &[Cluster], scattered: u64) -> String {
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
