//! Characteristic values through XLSX (reference layout) and CSV: exact round trip of fitted vertices and
//! their status, errors naming sheet and cell.

use super::support::*;
use asbuilt::config::PierFit;
use asbuilt::element::{ElementSet, Geometry, VertexStatus};
use asbuilt::fit::{Fitter, Points, pier::PierFitter, table};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("asbuilt-fit-table-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn pier_values_round_trip_through_xlsx_and_csv() {
    let shape = PierShape { centre: [3.0, -2.0], rotation_deg: 30.0, along: [5.9, 5.9], across: 2.2, height: 6.0 };
    let cfg = PierFit::default();
    let mut e = PierFitter { cfg: &cfg, prior_fillet: None }
        .fit(&Points::from_world(&pier_cloud(&shape, 3, 300.0, false)), 2)
        .unwrap()
        .remove(0);
    if let Geometry::Pier(p) = &mut e.geometry {
        p.sections[1].corners[2].status = VertexStatus::Inferred;
    }
    let dir = tmp("rt");
    let x = dir.join("pier_2.xlsx");
    assert_eq!(table::write_xlsx(&x, &e).unwrap(), Some(()));
    let back = table::read_xlsx(&x, 2).unwrap();
    let (Geometry::Pier(a), Geometry::Pier(b)) = (&e.geometry, &back.geometry) else { panic!("piers") };
    assert_eq!(a.sections.len(), b.sections.len());
    for (sa, sb) in a.sections.iter().zip(&b.sections) {
        for (va, vb) in sa.corners.iter().zip(&sb.corners) {
            assert_eq!(va.status, vb.status);
            for k in 0..3 {
                assert!((va.p[k] - vb.p[k]).abs() < 1e-9, "{:?} vs {:?}", va.p, vb.p);
            }
        }
    }
    assert_eq!(back.id, "pier_2");
    let csv = dir.join("values.csv");
    table::write_csv(&csv, &ElementSet::new("T", 0, vec![e.clone()])).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "element,point,slice,station_m,x_m,y_m,z_m,status");
    assert_eq!(lines.len(), 1 + 4 * a.sections.len());
    let f: Vec<&str> = lines[1].split(',').collect();
    assert_eq!((f[0], f[1], f[2]), ("pier_2", "P1", "1"));
    assert_eq!(f[4].parse::<f64>().unwrap(), a.sections[0].corners[0].p[0]);
    assert!(text.contains(",P3,2,") && text.lines().any(|l| l.contains(",P3,2,") && l.ends_with(",inferred")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_cells_are_named_by_sheet_and_cell() {
    let dir = tmp("bad");
    let path = dir.join("girder_segment_1.xlsx");
    let mut wb = rust_xlsxwriter::Workbook::new();
    for k in 1..=9 {
        let ws = wb.add_worksheet();
        ws.set_name(format!("IP{k}")).unwrap();
        for (c, h) in ["slice", "x [mm]", "y [mm]", "z [mm]"].iter().enumerate() {
            ws.write_string(0, c as u16, *h).unwrap();
        }
        for r in 1..=3u32 {
            ws.write_number(r, 0, r as f64).unwrap();
            ws.write_number(r, 1, 512345000.0 + 1000.0 * r as f64).unwrap();
            if k == 3 && r == 2 {
                ws.write_string(r, 2, "n/a").unwrap();
            } else {
                ws.write_number(r, 2, 6612345000.0 + 100.0 * k as f64).unwrap();
            }
            ws.write_number(r, 3, 250000.0).unwrap();
        }
    }
    wb.save(&path).unwrap();
    let e = table::read_xlsx(&path, 1).unwrap_err().to_string();
    assert!(e.contains("girder_segment_1.xlsx") && e.contains("IP3!C3") && e.contains("expected a number (mm)"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// One workbook for a run: an Index sheet, then per element its sheets named `<id> IP1` …, read back as
/// the same element definitions (ids, names, numbers, vertices, status); the CSV names the same points.
#[test]
fn run_workbook_round_trips_every_sectioned_element() {
    use asbuilt::model::sample;
    let mut set = sample::small_bridge();
    if let Geometry::Pier(p) =
        &mut set.elements.iter_mut().find(|e| matches!(e.geometry, Geometry::Pier(_))).unwrap().geometry
    {
        p.sections[0].corners[3].status = VertexStatus::Inferred;
    }
    let dir = tmp("workbook");
    let path = dir.join("characteristic_values.xlsx");
    assert!(table::write_workbook(&path, &set).unwrap());
    let sectioned: Vec<_> =
        set.elements.iter().filter(|e| matches!(e.geometry, Geometry::GirderSegment(_) | Geometry::Pier(_))).collect();
    let back = table::read_workbook(&path).unwrap();
    assert_eq!(back.len(), sectioned.len());
    let vertices = |e: &asbuilt::element::ElementDef| -> (u32, Vec<f64>, Vec<asbuilt::element::Vertex>) {
        match &e.geometry {
            Geometry::GirderSegment(g) => (
                g.index,
                g.sections.iter().map(|s| s.station - g.sections[0].station).collect(),
                g.sections.iter().flat_map(|s| s.points).collect(),
            ),
            Geometry::Pier(p) => (p.index, vec![], p.sections.iter().flat_map(|s| s.corners).collect()),
            _ => unreachable!(),
        }
    };
    for (a, b) in sectioned.iter().zip(&back) {
        assert_eq!((&a.id, &a.name, a.class()), (&b.id, &b.name, b.class()));
        let ((ia, sa, va), (ib, sb, vb)) = (vertices(a), vertices(b));
        assert_eq!(ia, ib, "{}", a.id);
        assert_eq!(va.len(), vb.len());
        for (x, y) in va.iter().zip(&vb) {
            assert_eq!(x.status, y.status);
            assert!((0..3).all(|k| (x.p[k] - y.p[k]).abs() < 1e-9), "{}: {:?} vs {:?}", a.id, x.p, y.p);
        }
        for (x, y) in sa.iter().zip(&sb) {
            assert!((x - y).abs() < 1e-3, "{}: stations along the crown line {x} vs {y}", a.id);
        }
    }
    use calamine::Reader;
    let wb: calamine::Xlsx<_> = calamine::open_workbook(&path).unwrap();
    let names = wb.sheet_names();
    assert_eq!(names[0], "Index");
    assert_eq!(names[1], "girder_segment_1 IP1");
    assert_eq!(names.len(), 1 + 9 * 3 + 4 * 2);
    assert!(names.iter().all(|n| n.chars().count() <= 31));
    // The CSV names the same element / point pairs as the sheets.
    let csv = dir.join("characteristic_values.csv");
    table::write_csv(&csv, &set).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let pairs: std::collections::BTreeSet<String> = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{} {}", f[0], f[1])
        })
        .collect();
    let sheets: std::collections::BTreeSet<String> = names[1..].iter().cloned().collect();
    assert_eq!(pairs, sheets);
    // A broken index row is named by its cell.
    let mut wb = rust_xlsxwriter::Workbook::new();
    let ws = wb.add_worksheet();
    ws.set_name("Index").unwrap();
    for (c, v) in ["element", "name", "kind", "index", "slices"].iter().enumerate() {
        ws.write_string(0, c as u16, *v).unwrap();
    }
    ws.write_string(1, 0, "x").unwrap();
    ws.write_string(1, 1, "X").unwrap();
    ws.write_string(1, 2, "bearing").unwrap();
    let bad = dir.join("bad.xlsx");
    wb.save(&bad).unwrap();
    let e = table::read_workbook(&bad).unwrap_err().to_string();
    assert!(e.contains("Index!C2") && e.contains("bearing"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
