//! Characteristic values as tables: XLSX in the reference layout (one sheet per intersection point, one
//! row per slice, x/y/z in mm) and CSV out; such XLSX sheets back in as element definitions, so values
//! measured or corrected by hand can enter the pipeline.
//!
//! Girder segments use sheets `IP1`…`IP9`, piers `P1`…`P4`. Columns: slice number, x, y, z (mm, world
//! coordinates), status (`measured` / `inferred`). On reading, x/y/z are found by their header, the
//! status column is optional, and every bad cell is named by sheet and cell (`IP3!C7`).
//!
//! [`write_workbook`] puts a whole run into one workbook (`characteristic_values.xlsx`): an `Index` sheet
//! listing every element (id, name, kind, index, slices and its sheets), then per element the same
//! sheets named `<element id> IP1` … (Excel-safe, ≤ 31 characters, unique); [`read_workbook`] reads
//! it back as element definitions. The CSV names elements and points the same way.

use crate::element::*;
use crate::error::{Error, Location, Result};
use calamine::{DataType, Reader};
use std::io::Write;
use std::path::Path;

/// The sheets of one element: (sheet name, rows of (station, vertex)).
type Sheets = Vec<(String, Vec<Vertex>)>;

/// What the tables hold of one sectioned element.
struct Tabled {
    /// The element's number within its kind.
    number: u32,
    /// The station of each slice, in the order of the sheets' rows.
    stations: Vec<f64>,
    /// One sheet per point of the sections.
    sheets: Sheets,
}

/// The tables of one element; `None` for the kinds the reference layout has no sheets for.
fn tabled(e: &ElementDef) -> Option<Tabled> {
    match &e.geometry {
        Geometry::GirderSegment(g) => Some(Tabled::of(g.index, &g.sections, |s| s.station, |s| &s.points, "IP")),
        Geometry::Pier(p) => Some(Tabled::of(p.index, &p.sections, |s| s.station, |s| &s.corners, "P")),
        Geometry::Column(_) | Geometry::DrumFooting(_) | Geometry::PadFooting(_) | Geometry::Terrain(_) => None,
    }
}

impl Tabled {
    /// The tables of element `number`'s `sections` of `N` points each: one sheet per point, named
    /// `<prefix>1` … `<prefix>N`, one row per section.
    fn of<S, const N: usize>(
        number: u32,
        sections: &[S],
        station: impl Fn(&S) -> f64,
        points: impl Fn(&S) -> &[Vertex; N],
        prefix: &str,
    ) -> Tabled {
        Tabled {
            number,
            stations: sections.iter().map(station).collect(),
            sheets: (0..N)
                .map(|j| (format!("{prefix}{}", j + 1), sections.iter().map(|s| points(s)[j]).collect()))
                .collect(),
        }
    }
}

fn status_name(s: VertexStatus) -> &'static str {
    match s {
        VertexStatus::Measured => "measured",
        VertexStatus::Inferred => "inferred",
    }
}

type XlsxResult<T> = std::result::Result<T, rust_xlsxwriter::XlsxError>;

/// One sheet in the reference layout: slice, x, y, z (mm), status.
fn write_sheet(wb: &mut rust_xlsxwriter::Workbook, name: &str, rows: &[Vertex]) -> XlsxResult<()> {
    let ws = wb.add_worksheet();
    ws.set_name(name)?;
    for (c, h) in ["slice", "x [mm]", "y [mm]", "z [mm]", "status"].iter().enumerate() {
        ws.write_string(0, c as u16, *h)?;
    }
    for (r, v) in rows.iter().enumerate() {
        let row = r as u32 + 1;
        ws.write_number(row, 0, row as f64)?;
        for c in 0..3 {
            ws.write_number(row, c as u16 + 1, v.p[c] * 1000.0)?;
        }
        ws.write_string(row, 4, status_name(v.status))?;
    }
    Ok(())
}

fn save(path: &Path, wb: XlsxResult<rust_xlsxwriter::Workbook>) -> Result<()> {
    // A fixed creation time (1980-01-01, the zip epoch the archive entries carry too): otherwise the
    // workbook records when it was written, and two identical runs give different files.
    let fixed = |mut wb: rust_xlsxwriter::Workbook| -> XlsxResult<Vec<u8>> {
        let date = rust_xlsxwriter::ExcelDateTime::from_ymd(1980, 1, 1)?;
        wb.set_properties(&rust_xlsxwriter::DocProperties::new().set_creation_datetime(&date));
        wb.save_to_buffer()
    };
    let bytes = wb.and_then(fixed).map_err(|x| Error::Usage(format!("{}: {x}", path.display())))?;
    crate::base::atomic::write_bytes(path, &bytes)
}

/// Writes one element's characteristic values as an XLSX workbook; None for kinds without sections.
pub fn write_xlsx(path: &Path, e: &ElementDef) -> Result<Option<()>> {
    let Some(Tabled { sheets, .. }) = tabled(e) else { return Ok(None) };
    let wb = (|| {
        let mut wb = rust_xlsxwriter::Workbook::new();
        for (name, rows) in &sheets {
            write_sheet(&mut wb, name, rows)?;
        }
        Ok(wb)
    })();
    save(path, wb).map(Some)
}

/// Name of the index sheet of a run workbook.
pub const INDEX_SHEET: &str = "Index";

/// Excel's longest sheet name.
const SHEET_NAME_MAX: usize = 31;

/// A sheet name for `point` of element `id`: `<id> <point>`, characters Excel refuses (`[]:*?/\`) and a
/// leading or trailing apostrophe replaced by `_`, the id shortened to fit 31 characters, and `~2`, `~3` …
/// appended until no name in `taken` equals it ignoring case.
fn sheet_name(id: &str, point: &str, taken: &mut Vec<String>) -> String {
    let clean: String = id.chars().map(|c| if "[]:*?/\\".contains(c) { '_' } else { c }).collect();
    let clean = clean.trim_matches('\'').to_string();
    for k in 1.. {
        let tail = if k == 1 { format!(" {point}") } else { format!(" {point}~{k}") };
        let room = SHEET_NAME_MAX.saturating_sub(tail.chars().count());
        let name: String = clean.chars().take(room).collect::<String>() + &tail;
        let lower = name.to_lowercase();
        if lower != INDEX_SHEET.to_lowercase() && lower != "history" && !taken.iter().any(|t| t.to_lowercase() == lower)
        {
            taken.push(name.clone());
            return name;
        }
    }
    unreachable!("some suffix is free")
}

fn kind_name(e: &ElementDef) -> &'static str {
    match e.geometry {
        Geometry::GirderSegment(_) => "girder_segment",
        Geometry::Pier(_) => "pier",
        Geometry::Column(_) => "column",
        Geometry::DrumFooting(_) => "footing",
        Geometry::PadFooting(_) => "pad_footing",
        Geometry::Terrain(_) => "terrain",
    }
}

const INDEX_HEAD: [&str; 5] = ["element", "name", "kind", "index", "slices"];

/// Writes the characteristic values of every sectioned element of `set` into one workbook: the index
/// sheet, then the element's sheets in the reference layout. `false` (nothing written) when no element has
/// sections.
pub fn write_workbook(path: &Path, set: &ElementSet) -> Result<bool> {
    let elements: Vec<(&ElementDef, Tabled)> = set.elements.iter().filter_map(|e| tabled(e).map(|t| (e, t))).collect();
    if elements.is_empty() {
        return Ok(false);
    }
    let mut taken = Vec::new();
    let named: Vec<Vec<(String, &Vec<Vertex>)>> = elements
        .iter()
        .map(|(e, t)| t.sheets.iter().map(|(point, rows)| (sheet_name(&e.id, point, &mut taken), rows)).collect())
        .collect();
    let wb = (|| {
        let mut wb = rust_xlsxwriter::Workbook::new();
        let index = wb.add_worksheet();
        index.set_name(INDEX_SHEET)?;
        for (c, h) in INDEX_HEAD.iter().enumerate() {
            index.write_string(0, c as u16, *h)?;
        }
        let max_sheets = named.iter().map(Vec::len).max().unwrap_or(0);
        for k in 0..max_sheets {
            index.write_string(0, (INDEX_HEAD.len() + k) as u16, format!("sheet {}", k + 1))?;
        }
        for (r, ((e, t), sheets)) in elements.iter().zip(&named).enumerate() {
            let row = r as u32 + 1;
            index.write_string(row, 0, &e.id)?;
            index.write_string(row, 1, &e.name)?;
            index.write_string(row, 2, kind_name(e))?;
            index.write_number(row, 3, f64::from(t.number))?;
            index.write_number(row, 4, sheets.first().map_or(0, |s| s.1.len()) as f64)?;
            for (k, (name, _)) in sheets.iter().enumerate() {
                index.write_string(row, (INDEX_HEAD.len() + k) as u16, name)?;
            }
        }
        for (name, rows) in named.iter().flatten() {
            write_sheet(&mut wb, name, rows)?;
        }
        Ok(wb)
    })();
    save(path, wb).map(|()| true)
}

/// Writes every sectioned element's vertices as one CSV table (long form, metres, full precision).
pub fn write_csv(path: &Path, set: &ElementSet) -> Result<()> {
    let io = |e: std::io::Error| Error::io(path, "write", e);
    crate::base::atomic::write_with(path, |w| {
        writeln!(w, "element,point,slice,station_m,x_m,y_m,z_m,status").map_err(io)?;
        for e in &set.elements {
            let Some(Tabled { stations, sheets, .. }) = tabled(e) else { continue };
            for (name, rows) in sheets {
                for (r, v) in rows.iter().enumerate() {
                    let [x, y, z] = v.p;
                    writeln!(w, "{},{name},{},{},{x},{y},{z},{}", e.id, r + 1, stations[r], status_name(v.status))
                        .map_err(io)?;
                }
            }
        }
        Ok(())
    })
}

fn cell(sheet: &str, row: usize, col: usize) -> Location {
    let letter = (b'A' + col.min(25) as u8) as char;
    Location::Key(format!("{sheet}!{letter}{}", row + 1))
}

/// Reads one sheet's vertices (x, y, z by header, mm → m; status optional).
fn read_sheet(path: &Path, name: &str, range: &calamine::Range<calamine::Data>) -> Result<Vec<Vertex>> {
    let mut rows = range.rows();
    let header: Vec<String> = rows
        .next()
        .map(|r| r.iter().map(|c| c.as_string().unwrap_or_default().to_lowercase()).collect())
        .unwrap_or_default();
    let col = |k: &str| header.iter().position(|h| h.trim_start().starts_with(k));
    let (Some(cx), Some(cy), Some(cz)) = (col("x"), col("y"), col("z")) else {
        return Err(Error::input(path, cell(name, 0, 0), "the first row must name the x, y and z columns"));
    };
    let cs = col("status");
    let mut out = Vec::new();
    for (r, row) in rows.enumerate() {
        if row.iter().all(|c| c.is_empty()) {
            continue;
        }
        let mut p = [0.0; 3];
        for (k, &c) in [cx, cy, cz].iter().enumerate() {
            p[k] = row
                .get(c)
                .and_then(|v| v.as_f64())
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::input(path, cell(name, r + 1, c), "expected a number (mm)"))?
                / 1000.0;
        }
        let status = match cs.and_then(|c| row.get(c)).and_then(|v| v.as_string()).map(|s| s.to_lowercase()) {
            Some(s) if s == "inferred" => VertexStatus::Inferred,
            Some(s) if s == "measured" || s.is_empty() => VertexStatus::Measured,
            None => VertexStatus::Measured,
            Some(s) => {
                return Err(Error::input(
                    path,
                    cell(name, r + 1, cs.unwrap_or(0)),
                    format!("status `{s}` is neither measured nor inferred"),
                ));
            }
        };
        out.push(Vertex { p, status });
    }
    Ok(out)
}

/// Reads a workbook in the reference layout as one element: a girder segment (sheets IP1–IP9) or a pier
/// (sheets P1–P4). Stations are measured along the crown line (girder) or up from the lowest section
/// (pier); `index` numbers the element.
pub fn read_xlsx(path: &Path, index: u32) -> Result<ElementDef> {
    let mut wb = open(path)?;
    let names = wb.sheet_names();
    let has = |n: &str| names.iter().any(|s| s.eq_ignore_ascii_case(n));
    let (prefix, count) = if has("IP1") {
        ("IP", 9)
    } else if has("P1") {
        ("P", 4)
    } else {
        return Err(Error::in_file(path, "no sheet IP1 (girder segment) or P1 (pier)"));
    };
    let wanted: Vec<String> = (1..=count).map(|k| format!("{prefix}{k}")).collect();
    let columns = read_sheets(path, &mut wb, &wanted)?;
    element_from_columns(path, index, columns)
}

fn open(path: &Path) -> Result<calamine::Xlsx<std::io::BufReader<std::fs::File>>> {
    calamine::open_workbook(path).map_err(|e| Error::in_file(path, format!("not a readable XLSX workbook: {e}")))
}

/// The vertices of the named sheets (names matched ignoring case), in order.
fn read_sheets(
    path: &Path,
    wb: &mut calamine::Xlsx<std::io::BufReader<std::fs::File>>,
    wanted: &[String],
) -> Result<Vec<(String, Vec<Vertex>)>> {
    let names = wb.sheet_names();
    let mut columns = Vec::new();
    for want in wanted {
        let name = names
            .iter()
            .find(|s| s.eq_ignore_ascii_case(want))
            .cloned()
            .ok_or_else(|| Error::in_file(path, format!("sheet {want} is missing")))?;
        let range = wb.worksheet_range(&name).map_err(|e| Error::in_file(path, format!("sheet {name}: {e}")))?;
        columns.push((name.clone(), read_sheet(path, &name, &range)?));
    }
    Ok(columns)
}

/// A girder segment (9 columns of vertices) or a pier (4), numbered `index`, checked.
fn element_from_columns(path: &Path, index: u32, columns: Vec<(String, Vec<Vertex>)>) -> Result<ElementDef> {
    let count = columns.len();
    let n = columns[0].1.len();
    if let Some((name, c)) = columns.iter().find(|(_, c)| c.len() != n) {
        return Err(Error::in_file(path, format!("sheet {name} has {} rows, {} has {n}", c.len(), columns[0].0)));
    }
    if n < 2 {
        return Err(Error::in_file(path, format!("needs at least 2 slices, has {n}")));
    }
    let row = |i: usize| -> Vec<Vertex> { columns.iter().map(|c| c.1[i]).collect() };
    let geometry = if count == 9 { girder_from_rows(n, &row) } else { pier_from_rows(n, &row, index) };
    let e = ElementDef {
        id: if count == 9 { format!("girder_segment_{index}") } else { format!("pier_{index}") },
        name: if count == 9 { format!("Girder segment {index}") } else { format!("Pier {index}") },
        geometry: match geometry {
            Geometry::GirderSegment(mut g) => {
                g.index = index;
                Geometry::GirderSegment(g)
            }
            other => other,
        },
        quality: FitQuality::default(),
        provenance: Provenance {
            sources: vec![path.to_path_buf()],
            method: "characteristic values read from XLSX".into(),
            parameters: Default::default(),
        },
    };
    let check = ElementSet::new("", 0, vec![e]);
    check.validate().map_err(|(k, r)| Error::in_file(path, format!("{k}: {r}")))?;
    check
        .elements
        .into_iter()
        .next()
        .ok_or_else(|| Error::internal("workbook element: the one-element set came back empty"))
}

/// Reads a run workbook of [`write_workbook`] back: one element per row of the index sheet, with the id,
/// name and index given there; errors name the index cell or the element's sheet and cell.
pub fn read_workbook(path: &Path) -> Result<Vec<ElementDef>> {
    let mut wb = open(path)?;
    let range = wb
        .worksheet_range(INDEX_SHEET)
        .map_err(|e| Error::in_file(path, format!("no readable sheet {INDEX_SHEET}: {e}")))?;
    let mut out = Vec::new();
    for (r, row) in range.rows().enumerate().skip(1) {
        if row.iter().all(|c| c.is_empty()) {
            continue;
        }
        let text = |c: usize| row.get(c).and_then(|v| v.as_string()).filter(|s| !s.is_empty());
        let need = |c: usize| {
            text(c)
                .ok_or_else(|| Error::input(path, cell(INDEX_SHEET, r, c), format!("expected the {}", INDEX_HEAD[c])))
        };
        let (id, name, kind) = (need(0)?, need(1)?, need(2)?);
        let count = match kind.as_str() {
            "girder_segment" => 9,
            "pier" => 4,
            other => {
                return Err(Error::input(
                    path,
                    cell(INDEX_SHEET, r, 2),
                    format!("kind `{other}` has no characteristic-value sheets"),
                ));
            }
        };
        let index = row
            .get(3)
            .and_then(|v| v.as_f64())
            .filter(|v| *v >= 1.0 && v.fract() == 0.0)
            .ok_or_else(|| Error::input(path, cell(INDEX_SHEET, r, 3), "expected the element's number (1, 2, …)"))?
            as u32;
        let wanted = (0..count)
            .map(|k| {
                text(INDEX_HEAD.len() + k).ok_or_else(|| {
                    Error::input(path, cell(INDEX_SHEET, r, INDEX_HEAD.len() + k), "expected a sheet name")
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let columns = read_sheets(path, &mut wb, &wanted)?;
        let mut e = element_from_columns(path, index, columns)?;
        (e.id, e.name) = (id, name);
        out.push(e);
    }
    Ok(out)
}

fn girder_from_rows(n: usize, row: &dyn Fn(usize) -> Vec<Vertex>) -> Geometry {
    let (a, b) = (row(0)[4].p, row(n - 1)[4].p);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l = dx.hypot(dy).max(1e-12);
    let d = [dx / l, dy / l, 0.0];
    let sections = (0..n)
        .map(|i| {
            let r = row(i);
            let c = r[4].p;
            GirderSection {
                station: (c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1],
                points: std::array::from_fn(|j| r[j]),
                fillet_radii: None,
            }
        })
        .collect();
    Geometry::GirderSegment(GirderSegment { index: 1, axis: Axis { origin: a, direction: d }, sections })
}

fn pier_from_rows(n: usize, row: &dyn Fn(usize) -> Vec<Vertex>, index: u32) -> Geometry {
    let centre = |i: usize| -> World { std::array::from_fn(|k| row(i).iter().map(|v| v.p[k]).sum::<f64>() / 4.0) };
    let o = centre(0);
    let sections: Vec<PierSection> = (0..n)
        .map(|i| PierSection { station: centre(i)[2] - o[2], corners: std::array::from_fn(|j| row(i)[j]) })
        .collect();
    let top = sections.last().map_or(0.0, |s| s.station);
    Geometry::Pier(Pier {
        index,
        axis: Axis { origin: o, direction: [0.0, 0.0, 1.0] },
        sections,
        bottom: Extent { station: 0.0, source: ExtentSource::CloudExtreme },
        top: Extent { station: top, source: ExtentSource::CloudExtreme },
        fillet_radii: None,
        told_fillet: None,
        faces: Default::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sheet_names_are_excel_safe_short_and_unique() {
        let mut taken = Vec::new();
        assert_eq!(sheet_name("girder_segment_1", "IP1", &mut taken), "girder_segment_1 IP1");
        assert_eq!(sheet_name("'a[b]:c*d?e/f\\g'", "P1", &mut taken), "a_b__c_d_e_f_g P1");
        let long = "a_very_long_element_identifier_beyond_31";
        let first = sheet_name(long, "IP9", &mut taken);
        assert_eq!(first, "a_very_long_element_identif IP9");
        let second = sheet_name(&long.to_uppercase(), "IP9", &mut taken);
        assert_eq!(second, "A_VERY_LONG_ELEMENT_IDENT IP9~2");
        assert!(taken.iter().all(|n| n.chars().count() <= 31));
    }
}
