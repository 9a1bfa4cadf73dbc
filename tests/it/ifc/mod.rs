//! IFC export end to end in Rust: the sample elements file, the written file's structure, determinism,
//! georeferencing numbers, refusal of bad input. (IfcOpenShell re-reads the file in tests/python/test_ifc.py.)

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common::{sample_elements as data, scratch};
use asbuilt::element::ElementSet;
use asbuilt::ifc::{self, Ifc4, Schema};
use asbuilt::model::{self, ModelOptions, sample};
use std::path::Path;

/// tests/data/elements_small.json is the sample builder's output; `ASBUILT_REGENERATE=1` rewrites it.
#[test]
fn sample_elements_file_equals_the_builder() {
    let built = sample::small_bridge();
    if std::env::var_os("ASBUILT_REGENERATE").is_some() {
        built.write(&data()).unwrap();
    }
    let read = ElementSet::read(&data()).unwrap();
    assert_eq!(read, built, "regenerate with ASBUILT_REGENERATE=1 cargo test --test ifc");
}

fn options() -> ifc::ExportOptions {
    crate::common::export_options("2026-01-02T03:04:05")
}

fn document(opts: &ModelOptions) -> (model::Model, String, ifc::IfcReport) {
    let m = model::build(&sample::small_bridge(), opts).unwrap();
    let (text, report) = ifc::document(Schema::Ifc4, &options(), &m, "bridge.ifc").unwrap();
    (m, text, report)
}

/// The quoted 22-character first attribute of every rooted instance.
fn global_ids(text: &str) -> Vec<&str> {
    text.lines()
        .filter_map(|l| l.split_once("=IFC").map(|x| x.1))
        .filter_map(|rest| rest.split_once("('").map(|x| x.1))
        .filter_map(|rest| rest.get(..23).filter(|g| g.ends_with('\'')).map(|g| &g[..22]))
        .collect()
}

fn count(text: &str, keyword: &str) -> usize {
    text.lines().filter(|l| l.split_once('=').is_some_and(|(_, r)| r.starts_with(&format!("{keyword}(")))).count()
}

#[test]
fn document_has_the_bridge_structure() {
    let (_, text, report) = document(&ModelOptions::default());
    for (keyword, n) in [
        ("IFCPROJECT", 1),
        ("IFCSITE", 1),
        ("IFCBUILDING", 1),
        ("IFCBUILDINGSTOREY", 2),
        ("IFCBEAM", 3),
        ("IFCCOLUMN", 2),
        ("IFCFOOTING", 1),
        ("IFCGEOGRAPHICELEMENT", 1),
        ("IFCTRIANGULATEDFACESET", 6),
        ("IFCEXTRUDEDAREASOLID", 1),
        ("IFCMAPCONVERSION", 1),
        ("IFCPROJECTEDCRS", 1),
        ("IFCMATERIAL", 1),
        ("IFCPROPERTYENUMERATION", 1),
    ] {
        assert_eq!(count(&text, keyword), n, "{keyword}");
    }
    assert!(text.contains("IFCBUILDING('") && text.contains(",'Bridge',"), "building typed as bridge");
    assert!(text.contains(",'Girder segment 2',$,'GIRDER_SEGMENT',") && text.contains(",.USERDEFINED.);"));
    assert!(text.contains("IFCPROJECT('") && text.contains("'Sample bridge (Br\\X2\\00FC\\X0\\cke)'"));
    assert!(text.contains("IFCMATERIAL('Concrete','C35/45','concrete');"));
    assert!(text.contains("IFCPROPERTYSINGLEVALUE('StrengthClass',$,IFCLABEL('C35/45'),$);"));
    let names: Vec<&str> = report.elements.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(
        names,
        ["Girder segment 1", "Girder segment 2", "Girder segment 3", "Pier 1", "Pier 2", "Foundation", "Terrain"]
    );
    let containers: Vec<&str> = report.elements.iter().map(|e| e.container.as_str()).collect();
    assert_eq!(
        containers,
        ["Superstructure", "Superstructure", "Superstructure", "Substructure", "Substructure", "Substructure", "Site"]
    );
    assert_eq!(report.elements[5].representation, "SweptSolid");
    // Every line is one instance; ids are consecutive from 1.
    let data: Vec<&str> = text.lines().filter(|l| l.starts_with('#')).collect();
    for (i, l) in data.iter().enumerate() {
        assert!(l.starts_with(&format!("#{}=IFC", i + 1)) && l.ends_with(");"), "{l}");
    }
}

#[test]
fn global_ids_are_unique_valid_and_stable() {
    let (m, text, report) = document(&ModelOptions::default());
    let ids = global_ids(&text);
    assert!(ids.len() > 40, "{}", ids.len());
    let unique: std::collections::BTreeSet<&str> = ids.iter().copied().collect();
    assert_eq!(unique.len(), ids.len(), "GlobalIds are unique");
    assert!(ids.iter().all(|g| asbuilt::ifc::guid::decompress(g).is_some()));
    assert_eq!(report.elements[3].global_id, asbuilt::ifc::guid::derive("Sample bridge (Brücke)", "pier_1"));
    let (again, _) = ifc::document(Schema::Ifc4, &options(), &m, "bridge.ifc").unwrap();
    assert_eq!(again, text, "byte-identical");
}

#[test]
fn geometry_is_local_and_the_offset_is_in_the_map_conversion() {
    let (m, text, report) = document(&ModelOptions::default());
    assert!(text.contains("=IFCMAPCONVERSION(#10,#12,512346.,6612345.,248.,1.,0.,1.);"), "{}", &text[..2000]);
    assert!(text.contains("=IFCPROJECTEDCRS('EPSG:25832',"));
    assert_eq!(report.map_conversion, [512346.0, 6612345.0, 248.0, 1.0, 0.0]);
    // No coordinate in the file is large: every local vertex lies within 100 m of the origin.
    for s in &m.solids {
        assert!(s.body.mesh().vertices.iter().all(|p| p.iter().all(|c| c.abs() < 100.0)), "{}", s.id);
    }
    assert!(
        !text.contains("512345.") && !text.contains("6612345.6"),
        "large coordinates appear only in IfcMapConversion"
    );
    // The first vertex of girder segment 1 is IP1 of its first section, back to world within 1e-9 m.
    let set = sample::small_bridge();
    let asbuilt::element::Geometry::GirderSegment(g) = &set.elements[0].geometry else { panic!() };
    let world = m.frame.to_world(m.solids[0].body.mesh().vertices[0]);
    let truth = g.sections[0].points[0].p;
    assert!((0..3).all(|k| (world[k] - truth[k]).abs() < 1e-9), "{world:?} vs {truth:?}");
}

#[test]
fn aligned_model_writes_the_rotation() {
    let (m, text, report) = document(&ModelOptions { align_to_girder: true, ..ModelOptions::default() });
    let (s, c) = 30f64.to_radians().sin_cos();
    assert!((report.map_conversion[3] - c).abs() < 1e-15 && (report.map_conversion[4] - s).abs() < 1e-15);
    assert!((m.frame.rotation - 30f64.to_radians()).abs() < 1e-15);
    // Along the local x axis now: girder segment 1's axis runs from x ≈ -65 m at y ≈ 0.
    let v = m.solids[0].body.mesh().vertices[4];
    assert!((v[0] + 65.0).abs() < 1.0 && v[1].abs() < 1.0, "{v:?}");
    assert!(text.contains(&format!(
        ",{},{},1.);",
        asbuilt::ifc::step::real(c).unwrap(),
        asbuilt::ifc::step::real(s).unwrap()
    )));
}

#[test]
fn time_stamps_are_iso_8601_utc() {
    assert_eq!(ifc::iso8601(0), "1970-01-01T00:00:00");
    assert_eq!(ifc::iso8601(951_782_400), "2000-02-29T00:00:00");
    assert_eq!(ifc::iso8601(1_700_000_000), "2023-11-14T22:13:20");
    assert_eq!(ifc::iso8601(-1), "1969-12-31T23:59:59");
}

fn bin(dir: &Path, args: &[&str]) -> std::process::Output {
    crate::common::command()
        .arg("--quiet")
        .args(args)
        .current_dir(dir)
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .output()
        .unwrap()
}

#[test]
fn cli_export_writes_the_file_and_report() {
    let d = scratch("ifc", "cli");
    std::fs::copy(data(), d.join("elements.json")).unwrap();
    let o = bin(
        &d,
        &["export", "--elements", "elements.json", "--out", "bridge.ifc", "--report", "report.json", "--epsg", "25833"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.join("bridge.ifc")).unwrap();
    assert!(text.contains("FILE_NAME('bridge.ifc','2023-11-14T22:13:20',"));
    assert!(text.contains("IFCPROJECTEDCRS('EPSG:25833',"), "--epsg wins over the elements file");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["elements"].as_array().unwrap().len(), 7);
    assert_eq!(report["elements"][0]["property_sets"]["Pset_BeamCommon"]["Status"], serde_json::json!(["EXISTING"]));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.starts_with("wrote bridge.ifc: 3 girder segments (IfcBeam), 2 piers (IfcColumn), 1 foundation (IfcFooting), 1 terrain (IfcGeographicElement); 11735.1 m³ concrete"), "{stderr}");
}

#[test]
fn cli_export_refuses_bad_input_and_writes_nothing() {
    let d = scratch("ifc", "bad");
    let mut set = sample::small_bridge();
    if let asbuilt::element::Geometry::Pier(p) = &mut set.elements[4].geometry {
        p.sections[0].corners.swap(0, 1);
    }
    set.write(&d.join("bad.json")).unwrap();
    let o = bin(&d, &["export", "--elements", "bad.json", "--out", "bridge.ifc"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: bad.json: key `elements[4]`: pier_2: the section at station 0.000 m intersects itself (corners out of order?)"
    );
    assert!(!d.join("bridge.ifc").exists());
    std::fs::write(
        d.join("broken.json"),
        "{\"schema_version\": 1, \"bridge\": \"B\", \"epsg\": 0,\n \"tool_version\": \"x\", \"elements\": [{]}",
    )
    .unwrap();
    let o = bin(&d, &["export", "--elements", "broken.json", "--out", "bridge.ifc"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).starts_with("error: broken.json:2: key must be a string"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::copy(data(), d.join("good.json")).unwrap();
    let o = bin(&d, &["export", "--elements", "good.json", "--out", "./good.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite input file"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(std::fs::read(d.join("good.json")).unwrap(), std::fs::read(data()).unwrap());
}

#[test]
fn a_broken_mesh_is_refused_before_writing() {
    let mut m = model::build(&sample::small_bridge(), &ModelOptions::default()).unwrap();
    if let model::Body::Loft(mesh) = &mut m.solids[3].body {
        mesh.triangles[0].swap(1, 2);
    }
    let e = ifc::document(Schema::Ifc4, &options(), &m, "x.ifc").unwrap_err();
    assert!(e.0.starts_with("pier_1: edge ") && e.0.ends_with("not manifold or not consistently oriented"), "{}", e.0);
    let d = scratch("ifc", "broken");
    let err =
        asbuilt::export::Exporter::export(&Ifc4 { options: options() }, &m, &d.join("x.ifc")).unwrap_err().to_string();
    assert!(err.contains("x.ifc: cannot encode IFC: pier_1: edge "), "{err}");
    assert!(!d.join("x.ifc").exists());
}

mod pins;
