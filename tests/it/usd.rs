//! USDA export checked in Rust: stage metadata, prim tree, mesh points / indices / extents equal to the
//! model, custom attributes with the IFC GlobalIds and typed property values, prim names made valid and
//! unique, determinism. (usd-core opens and validates the file in tests/python/test_usd.py.)

use crate::common;

use asbuilt::export::Exporter;
use asbuilt::formats::scene::bounds;
use asbuilt::formats::usd::Usd;
use asbuilt::ifc::{self, guid};
use asbuilt::model::{self, Model};
use std::path::Path;

fn options() -> ifc::ExportOptions {
    common::export_options("1970-01-01T00:00:00")
}

fn text(m: &Model) -> String {
    Usd { options: options() }.text(m, Path::new("bridge.usda")).unwrap()
}

/// The `def TYPE "NAME"` lines as (indent depth, type, name).
fn prims(t: &str) -> Vec<(usize, String, String)> {
    t.lines()
        .filter_map(|l| {
            let depth = (l.len() - l.trim_start().len()) / 4;
            let rest = l.trim_start().strip_prefix("def ")?;
            let (kind, name) = rest.split_once(" \"")?;
            Some((depth, kind.to_string(), name.split_once('"')?.0.to_string()))
        })
        .collect()
}

/// The text of the mesh prim `name` up to its closing brace.
fn block<'a>(t: &'a str, name: &str) -> &'a str {
    let start = t.find(&format!("def Mesh \"{name}\"")).unwrap_or_else(|| panic!("no mesh {name}"));
    let end = t[start..].find("\n        }\n").unwrap();
    &t[start..start + end]
}

/// The value of attribute `name` (declared with any type) in `block`.
fn value<'a>(block: &'a str, name: &str) -> &'a str {
    block
        .lines()
        .find_map(|l| l.split_once(&format!(" {name} = ")).map(|x| x.1))
        .unwrap_or_else(|| panic!("no attribute {name}"))
}

/// A list of numbers or tuples of numbers, flattened.
fn numbers<T: std::str::FromStr>(v: &str) -> Vec<T>
where
    T::Err: std::fmt::Debug,
{
    v.split(|c: char| "[](), ".contains(c)).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect()
}

#[test]
fn stage_metadata_and_prim_tree() {
    let t = text(&common::sample_model());
    assert!(t.starts_with("#usda 1.0\n(\n    defaultPrim = \"Bridge\"\n    doc = \"As-built model of Sample bridge (Brücke), written by asbuilt "), "{}", &t[..200]);
    assert!(t.contains("\n    metersPerUnit = 1\n    upAxis = \"Z\"\n)\n"));
    let p = |d: usize, k: &str, n: &str| (d, k.to_string(), n.to_string());
    assert_eq!(
        prims(&t),
        [
            p(0, "Xform", "Bridge"),
            p(1, "Xform", "Superstructure"),
            p(2, "Mesh", "girder_segment_1"),
            p(2, "Mesh", "girder_segment_2"),
            p(2, "Mesh", "girder_segment_3"),
            p(1, "Xform", "Substructure"),
            p(2, "Mesh", "pier_1"),
            p(2, "Mesh", "pier_2"),
            p(2, "Mesh", "foundation_1"),
            p(1, "Xform", "Terrain"),
            p(2, "Mesh", "terrain"),
        ]
    );
    assert!(
        t.contains("def Xform \"Bridge\" (\n    displayName = \"Sample bridge (Brücke)\"\n    kind = \"component\"\n)")
    );
    assert!(t.contains("    custom double3 asbuilt:origin = (512346, 6612345, 248)\n"));
    assert!(t.contains("    custom string asbuilt:crs = \"EPSG:25832\"\n"));
    // Balanced braces and parentheses: the layer nests as written.
    assert_eq!(t.matches('{').count(), t.matches('}').count());
}

#[test]
fn meshes_hold_the_model_geometry_and_its_bounds() {
    let m = common::sample_model();
    let t = text(&m);
    for s in &m.solids {
        let b = block(&t, &s.id);
        let mesh = s.body.mesh();
        let points: Vec<f32> = numbers(value(b, "points"));
        let want: Vec<f32> = mesh.vertices.iter().flatten().map(|&c| c as f32).collect();
        assert!(points == want, "{}: points are not the model's vertices as 32-bit floats", s.id);
        let indices: Vec<u32> = numbers(value(b, "faceVertexIndices"));
        assert!(indices == mesh.triangles.iter().flatten().copied().collect::<Vec<_>>(), "{}", s.id);
        let counts: Vec<u32> = numbers(value(b, "faceVertexCounts"));
        assert!(counts.len() == mesh.triangles.len() && counts.iter().all(|&c| c == 3), "{}", s.id);
        let extent: Vec<f32> = numbers(value(b, "extent"));
        let triples: Vec<[f32; 3]> = points.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let (lo, hi) = bounds(&triples).unwrap();
        assert_eq!(extent, [lo, hi].concat(), "{}", s.id);
        assert_eq!(value(b, "subdivisionScheme"), "\"none\"");
        assert_eq!(value(b, "asbuilt:ifcGlobalId"), format!("\"{}\"", guid::derive(&m.bridge, &s.id)));
        assert_eq!(value(b, "asbuilt:name"), format!("\"{}\"", s.name));
        assert!(b.contains(&format!("def Mesh \"{}\" (\n            displayName = \"{}\"\n", s.id, s.name)));
    }
    // Vertices are local: nothing carries the projected offset.
    assert!(!t.contains("512345.") && !t.contains("6612345."));
    assert!(block(&t, "terrain").contains("uniform bool doubleSided = 1"));
    assert!(!block(&t, "pier_1").contains("doubleSided"));
}

#[test]
fn property_sets_become_typed_custom_attributes() {
    let m = common::sample_model();
    let t = text(&m);
    let b = block(&t, "girder_segment_2");
    assert!(b.contains("custom string asbuilt:ifcClass = \"IfcBeam\"\n"));
    assert!(b.contains("custom string asbuilt:class = \"girder\"\n"));
    assert!(b.contains("custom bool asbuilt:Pset_BeamCommon:LoadBearing = 1\n"));
    assert!(b.contains("custom string[] asbuilt:Pset_BeamCommon:Status = [\"EXISTING\"]\n"));
    assert!(b.contains("custom string asbuilt:Pset_ConcreteElementGeneral:StrengthClass = \"C35/45\"\n"));
    assert!(b.contains("custom int64 asbuilt:Asbuilt_Fit:PointsUsed = 252000\n"));
    let volume: f64 = value(b, "asbuilt:Qto_BeamBaseQuantities:NetVolume").parse().unwrap();
    assert_eq!(Some(volume), m.solids[1].quantities.volume, "doubles round-trip exactly");
    let warnings = value(block(&t, "girder_segment_1"), "asbuilt:Asbuilt_Fit:Warnings");
    assert_eq!(warnings, "\"cantilever edge IP6–IP7 inferred from neighbouring slices\"");
}

#[test]
fn prim_names_are_valid_and_unique() {
    let mut m = common::sample_model();
    m.solids[3].id = "1 pier".into();
    m.solids[4].id = "1/pier".into();
    let t = text(&m);
    let names: Vec<String> = prims(&t).into_iter().filter(|p| p.1 == "Mesh").map(|p| p.2).collect();
    assert_eq!(names[3..5], ["_1_pier", "_1_pier_2"]);
    assert_eq!(value(block(&t, "_1_pier_2"), "asbuilt:id"), "\"1/pier\"", "the real id stays an attribute");
}

#[test]
fn output_is_deterministic_and_carries_no_time() {
    let d = common::scratch("usd", "cli");
    let elements = common::sample_elements();
    let run = |epoch: &str, out: &str| {
        let o = crate::common::command()
            .args(["--quiet", "export", "--elements", elements.to_str().unwrap(), "--out", out, "--stamp-time"])
            .current_dir(&d)
            .env("SOURCE_DATE_EPOCH", epoch)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(d.join(out)).unwrap()
    };
    let a = run("0", "a.usda");
    let b = run("1700000000", "b.usda");
    assert!(a == b, "the time must not reach the USD layer");
    assert!(a == text(&common::sample_model()), "CLI and library output differ");
    let e = Usd { options: options() }.export(
        &{
            let mut m = common::sample_model();
            if let model::Body::Loft(mesh) = &mut m.solids[0].body {
                mesh.triangles.pop();
            }
            m
        },
        &d.join("broken.usda"),
    );
    assert!(e.unwrap_err().to_string().contains("broken.usda: cannot describe the model: girder_segment_1: edge "));
    assert!(!d.join("broken.usda").exists());
}
