//! Characteristic values as tables: XLSX in the reference layout (one sheet per intersection point, one
//! row per slice, x/y/z in mm) and CSV out; such XLSX sheets back in as element definitions, so values
//! measured or corrected by hand can enter the pipeline.
//!
//! Girder segments use sheets `IP1`…`IP9`, piers `P1`…`P4`. Columns: slice number, x, y, z (mm, world
//! coordinates), status (`measured` / `inferred`). On reading, x/y/z are found by their header, the
//! status column is optional, and every bad cell is named by sheet and cell (`IP3!C7`).

use crate::element::*;
use crate::error::{Error, Location, Result};
use calamine::{DataType, Reader};
use std::io::Write;
use std::path::Path;

/// The sheets of one element: (sheet name, rows of (station, vertex)).
fn sheets(e: &ElementDef) -> Option<Vec<(String, Vec<Vertex>)>> {
    match &e.geometry {
        Geometry::GirderSegment(g) => {
            Some((0..9).map(|j| (format!("IP{}", j + 1), g.sections.iter().map(|s| s.points[j]).collect())).collect())
        }
        Geometry::Pier(p) => Some((0..4).map(|j| (format!("P{}", j + 1), p.sections.iter().map(|s| s.corners[j]).collect())).collect()),
        _ => None,
    }
}

fn status_name(s: VertexStatus) -> &'static str {
    match s {
        VertexStatus::Measured => "measured",
        VertexStatus::Inferred => "inferred",
    }
}

/// Writes one element's characteristic values as an XLSX workbook; None for kinds without sections.
pub fn write_xlsx(path: &Path, e: &ElementDef) -> Result<Option<()>> {
    let Some(sheets) = sheets(e) else { return Ok(None) };
    let bad = |x: rust_xlsxwriter::XlsxError| Error::Usage(format!("{}: {x}", path.display()));
    let mut wb = rust_xlsxwriter::Workbook::new();
    for (name, rows) in &sheets {
        let ws = wb.add_worksheet();
        ws.set_name(name).map_err(bad)?;
        for (c, h) in ["slice", "x [mm]", "y [mm]", "z [mm]", "status"].iter().enumerate() {
            ws.write_string(0, c as u16, *h).map_err(bad)?;
        }
        for (r, v) in rows.iter().enumerate() {
            let row = r as u32 + 1;
            ws.write_number(row, 0, row as f64).map_err(bad)?;
            for c in 0..3 {
                ws.write_number(row, c as u16 + 1, v.p[c] * 1000.0).map_err(bad)?;
            }
            ws.write_string(row, 4, status_name(v.status)).map_err(bad)?;
        }
    }
    let bytes = wb.save_to_buffer().map_err(bad)?;
    crate::cloud::io::atomic::write_bytes(path, &bytes).map(Some)
}

/// Writes every sectioned element's vertices as one CSV table (long form, metres, full precision).
pub fn write_csv(path: &Path, set: &ElementSet) -> Result<()> {
    let io = |e: std::io::Error| Error::io(path, "write", e);
    crate::cloud::io::atomic::write_with(path, |w| {
        writeln!(w, "element,point,slice,station_m,x_m,y_m,z_m,status").map_err(io)?;
        for e in &set.elements {
            let stations: Vec<f64> = match &e.geometry {
                Geometry::GirderSegment(g) => g.sections.iter().map(|s| s.station).collect(),
                Geometry::Pier(p) => p.sections.iter().map(|s| s.station).collect(),
                _ => continue,
            };
            for (name, rows) in sheets(e).unwrap_or_default() {
                for (r, v) in rows.iter().enumerate() {
                    let [x, y, z] = v.p;
                    writeln!(w, "{},{name},{},{},{x},{y},{z},{}", e.id, r + 1, stations[r], status_name(v.status)).map_err(io)?;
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
    let header: Vec<String> = rows.next().map(|r| r.iter().map(|c| c.as_string().unwrap_or_default().to_lowercase()).collect()).unwrap_or_default();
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
            p[k] = row.get(c).and_then(|v| v.as_f64()).filter(|v| v.is_finite()).ok_or_else(|| {
                Error::input(path, cell(name, r + 1, c), "expected a number (mm)")
            })? / 1000.0;
        }
        let status = match cs.and_then(|c| row.get(c)).and_then(|v| v.as_string()).map(|s| s.to_lowercase()) {
            Some(s) if s == "inferred" => VertexStatus::Inferred,
            Some(s) if s == "measured" || s.is_empty() => VertexStatus::Measured,
            None => VertexStatus::Measured,
            Some(s) => return Err(Error::input(path, cell(name, r + 1, cs.unwrap_or(0)), format!("status `{s}` is neither measured nor inferred"))),
        };
        out.push(Vertex { p, status });
    }
    Ok(out)
}

/// Reads a workbook in the reference layout as one element: a girder segment (sheets IP1–IP9) or a pier
/// (sheets P1–P4). Stations are measured along the crown line (girder) or up from the lowest section
/// (pier); `index` numbers the element.
pub fn read_xlsx(path: &Path, index: u32) -> Result<ElementDef> {
    let mut wb: calamine::Xlsx<_> = calamine::open_workbook(path).map_err(|e| Error::in_file(path, format!("not a readable XLSX workbook: {e}")))?;
    let names = wb.sheet_names();
    let has = |n: &str| names.iter().any(|s| s.eq_ignore_ascii_case(n));
    let (prefix, count) = if has("IP1") { ("IP", 9) } else if has("P1") { ("P", 4) } else {
        return Err(Error::in_file(path, "no sheet IP1 (girder segment) or P1 (pier)"));
    };
    let mut columns = Vec::new();
    for k in 1..=count {
        let want = format!("{prefix}{k}");
        let name = names.iter().find(|s| s.eq_ignore_ascii_case(&want)).cloned().ok_or_else(|| Error::in_file(path, format!("sheet {want} is missing")))?;
        let range = wb.worksheet_range(&name).map_err(|e| Error::in_file(path, format!("sheet {name}: {e}")))?;
        columns.push((name.clone(), read_sheet(path, &name, &range)?));
    }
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
        provenance: Provenance { sources: vec![path.to_path_buf()], method: "characteristic values read from XLSX".into(), parameters: Default::default() },
    };
    let check = ElementSet::new("", 0, vec![e]);
    check.validate().map_err(|(k, r)| Error::in_file(path, format!("{k}: {r}")))?;
    Ok(check.elements.into_iter().next().expect("one element"))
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
            GirderSection { station: (c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1], points: std::array::from_fn(|j| r[j]), fillet_radii: None }
        })
        .collect();
    Geometry::GirderSegment(GirderSegment { index: 1, axis: Axis { origin: a, direction: d }, sections })
}

fn pier_from_rows(n: usize, row: &dyn Fn(usize) -> Vec<Vertex>, index: u32) -> Geometry {
    let centre = |i: usize| -> World { std::array::from_fn(|k| row(i).iter().map(|v| v.p[k]).sum::<f64>() / 4.0) };
    let o = centre(0);
    let sections: Vec<PierSection> = (0..n).map(|i| PierSection { station: centre(i)[2] - o[2], corners: std::array::from_fn(|j| row(i)[j]) }).collect();
    let top = sections.last().map_or(0.0, |s| s.station);
    Geometry::Pier(Pier {
        index,
        axis: Axis { origin: o, direction: [0.0, 0.0, 1.0] },
        sections,
        bottom: Extent { station: 0.0, source: ExtentSource::CloudExtreme },
        top: Extent { station: top, source: ExtentSource::CloudExtreme },
        fillet_radii: None,
    })
}
