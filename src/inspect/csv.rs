//! statistics.csv: every statistics row of report.json in one sheet, for a spreadsheet or a script that
//! wants the full tables without reading JSON. One line per scope (the whole bridge, each class, each
//! element, each 2D compare and each element in it) and population (`all`, `structural`, `clutter`);
//! the figure columns are report.json's field names, in the order of the page's appendix
//! ([`super::stats::COLUMNS`]), at full precision.

use super::class_name;
use super::report::{Group, InspectReport, Verdict};
use super::stats::COLUMNS;

/// The columns before the figures.
const HEAD: &str = "scope,id,name,class,tolerance_mm,population,count";

/// A CSV field: quoted when it holds a separator, a quote or a line break (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// One scope's identification and verdict, repeated on each of its population lines.
struct Scope<'a> {
    scope: &'a str,
    id: &'a str,
    name: &'a str,
    class: &'a str,
    tolerance_mm: Option<f64>,
    verdict: Option<&'a Verdict>,
}

/// The lines of one scope's populations.
fn lines(out: &mut String, s: &Scope, g: &Group) {
    for (population, st) in g.populations() {
        let tol = s.tolerance_mm.map(|t| t.to_string()).unwrap_or_default();
        out.push_str(&format!(
            "{},{},{},{},{tol},{population},{}",
            s.scope,
            field(s.id),
            field(s.name),
            s.class,
            st.count
        ));
        for c in &COLUMNS {
            out.push_str(&format!(",{}", (c.value)(st)));
        }
        let (pass, loa) = match s.verdict {
            Some(v) => (if v.pass { "pass" } else { "fail" }, v.loa.as_str()),
            None => ("", ""),
        };
        out.push_str(&format!(",{pass},{loa}\n"));
    }
}

/// The text of statistics.csv.
pub fn statistics(r: &InspectReport) -> String {
    let fields: String = COLUMNS.iter().map(|c| format!(",{}", c.field)).collect();
    let mut out = format!("{HEAD}{fields},verdict,loa\n");
    let bridge = Scope { scope: "bridge", id: "", name: &r.bridge, class: "", tolerance_mm: None, verdict: None };
    lines(&mut out, &bridge, &r.bridge_stats);
    for c in &r.classes {
        let class = class_name(c.class);
        let s = Scope {
            scope: "class",
            id: class,
            name: class,
            class,
            tolerance_mm: Some(c.tolerance_mm),
            verdict: c.verdict.as_ref(),
        };
        lines(&mut out, &s, &c.stats);
    }
    for e in &r.elements {
        let s = Scope {
            scope: "element",
            id: &e.id,
            name: &e.name,
            class: class_name(e.class),
            tolerance_mm: Some(e.tolerance_mm),
            verdict: e.verdict.as_ref(),
        };
        lines(&mut out, &s, &e.stats);
    }
    for sec in &r.sections {
        let whole = Group { all: sec.stats.clone(), structural: None, clutter: None };
        let s = Scope { scope: "section", id: &sec.name, name: "", class: "", tolerance_mm: None, verdict: None };
        lines(&mut out, &s, &whole);
        for (element, st) in &sec.elements {
            let one = Group { all: Some(st.clone()), structural: None, clutter: None };
            let s = Scope { scope: "section element", id: &sec.name, name: element, ..s };
            lines(&mut out, &s, &one);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_with_separators_are_quoted() {
        assert_eq!(field("pier_1"), "pier_1");
        assert_eq!(field("Bridge, north \"A\""), "\"Bridge, north \"\"A\"\"\"");
    }
}
