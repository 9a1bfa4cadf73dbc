//! glTF 2.0 export read back with the Rust `gltf` crate: node tree and names, one mesh per element with its
//! IFC GlobalId and property sets, POSITION bounds, vertices and triangles equal to the model (turned to
//! Y-up), georeference in the asset extras, .gltf and .glb holding the same data, determinism, and the
//! CLI choosing formats by extension. (The Khronos validator checks the files in tests/python/test_gltf.py.)

use crate::common;

use asbuilt::export::Exporter;
use asbuilt::formats::gltf::{Container, Gltf, y_up};
use asbuilt::ifc::{self, guid};
use asbuilt::model::{self, Model, sample};
use serde_json::Value;
use std::path::Path;

fn options() -> ifc::ExportOptions {
    common::export_options("1970-01-01T00:00:00")
}

fn bytes(m: &Model, container: Container) -> Vec<u8> {
    Gltf { options: options(), container, points: None }.bytes(m, Path::new("bridge.glb")).unwrap()
}

fn extras(e: &gltf::json::Extras) -> Value {
    serde_json::from_str(e.as_ref().expect("extras").get()).unwrap()
}

#[test]
fn node_tree_names_and_extras() {
    let m = common::sample_model();
    let g = gltf::Gltf::from_slice(&bytes(&m, Container::Glb)).unwrap();
    let scene = g.default_scene().expect("default scene");
    let roots: Vec<_> = scene.nodes().collect();
    assert_eq!(roots.len(), 1);
    assert_eq!(roots[0].name(), Some("Sample bridge (Brücke)"));
    let tree: Vec<(String, Vec<String>)> = roots[0]
        .children()
        .map(|n| (n.name().unwrap().to_string(), n.children().map(|c| c.name().unwrap().to_string()).collect()))
        .collect();
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        tree,
        [
            ("Superstructure".to_string(), names(&["Girder segment 1", "Girder segment 2", "Girder segment 3"])),
            ("Substructure".to_string(), names(&["Pier 1", "Pier 2", "Foundation"])),
            ("Terrain".to_string(), names(&["Terrain"])),
        ]
    );
    assert_eq!((g.nodes().count(), g.meshes().count(), g.materials().count(), g.accessors().count()), (11, 7, 2, 14));
    let project = guid::derive(&m.bridge, "project");
    assert_eq!(extras(roots[0].extras())["ifcProjectGlobalId"], Value::from(project.as_str()));
    for (mesh, solid) in g.meshes().zip(&m.solids) {
        assert_eq!(mesh.name(), Some(solid.name.as_str()));
        assert_eq!(mesh.primitives().count(), 1);
        let x = extras(mesh.extras());
        assert_eq!(x["id"], Value::from(solid.id.as_str()));
        assert_eq!(x["ifcGlobalId"], Value::from(guid::derive(&m.bridge, &solid.id).as_str()), "{}", solid.id);
        assert_eq!(x["volume"], serde_json::to_value(solid.quantities.volume).unwrap());
        assert!(x["propertySets"]["Asbuilt_Fit"]["PointsUsed"].as_u64().unwrap() > 0, "{}", solid.id);
    }
    let girder = extras(g.meshes().nth(1).unwrap().extras());
    assert_eq!((girder["ifcClass"].as_str(), girder["class"].as_str()), (Some("IfcBeam"), Some("girder")));
    assert_eq!(girder["propertySets"]["Pset_BeamCommon"]["Status"], serde_json::json!(["EXISTING"]));
    assert_eq!(girder["propertySets"]["Pset_ConcreteElementGeneral"]["StrengthClass"], "C35/45");
    let length = girder["propertySets"]["Qto_BeamBaseQuantities"]["Length"].as_f64().unwrap();
    assert!((length - 50.0).abs() < 1e-9, "{length}");
    let terrain = g.materials().find(|mat| mat.name() == Some("Terrain")).unwrap();
    assert!(terrain.double_sided());
}

/// The first vertex of the first mesh, as stored (Y-up local frame).
fn first_position(g: &gltf::Gltf) -> [f32; 3] {
    let primitive = g.meshes().next().unwrap().primitives().next().unwrap();
    primitive.reader(|_| g.blob.as_deref()).read_positions().unwrap().next().unwrap()
}

#[test]
fn geometry_is_the_model_turned_y_up_near_the_origin() {
    let m = common::sample_model();
    let g = gltf::Gltf::from_slice(&bytes(&m, Container::Glb)).unwrap();
    let blob = g.blob.as_deref().expect("BIN chunk");
    let asset = extras(&g.document.as_json().asset.extras);
    assert_eq!(asset["georeference"]["origin"], serde_json::json!([512346.0, 6612345.0, 248.0]));
    assert_eq!(asset["georeference"]["crs"], "EPSG:25832");
    let mut worst: f64 = 0.0;
    for (mesh, solid) in g.meshes().zip(&m.solids) {
        let p = mesh.primitives().next().unwrap();
        assert_eq!(p.mode(), gltf::mesh::Mode::Triangles);
        assert!(p.get(&gltf::Semantic::Normals).is_none(), "flat shading: no normals");
        let reader = p.reader(|_| Some(blob));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        let body = solid.body.mesh();
        assert_eq!(positions.len(), body.vertices.len(), "{}", solid.id);
        assert_eq!(indices, body.triangles.iter().flatten().copied().collect::<Vec<_>>(), "{}", solid.id);
        for (q, v) in positions.iter().zip(&body.vertices) {
            // glTF (x, y, z) = model (x, z, -y).
            let back = [q[0] as f64, -q[2] as f64, q[1] as f64];
            worst = (0..3).map(|k| (back[k] - v[k]).abs()).fold(worst, f64::max);
            assert!(q.iter().all(|c| c.abs() < 100.0), "{}: {q:?} is not near the origin", solid.id);
        }
        // Accessor min / max are exactly the bounds of the stored values.
        let bb = p.bounding_box();
        let ys: Vec<[f32; 3]> = body.vertices.iter().map(|&v| y_up(v)).collect();
        for k in 0..3 {
            assert_eq!(bb.min[k], ys.iter().map(|q| q[k]).fold(f32::INFINITY, f32::min), "{} min {k}", solid.id);
            assert_eq!(bb.max[k], ys.iter().map(|q| q[k]).fold(f32::NEG_INFINITY, f32::max), "{} max {k}", solid.id);
        }
    }
    // f32 near the origin: ≤ 4 µm off the f64 model (well under the 0.1 mm the model promises).
    assert!(worst < 4e-6, "worst vertex error {worst} m");
    // Back to projected coordinates: the first girder vertex is IP1 of its first fitted section.
    let q = first_position(&g);
    let world = m.frame.to_world([q[0] as f64, -q[2] as f64, q[1] as f64]);
    let set = sample::small_bridge();
    let asbuilt::element::Geometry::GirderSegment(s) = &set.elements[0].geometry else { panic!() };
    let truth = s.sections[0].points[0].p;
    assert!((0..3).all(|k| (world[k] - truth[k]).abs() < 1e-4), "{world:?} vs {truth:?}");
}

/// Standard base64 back to bytes (the embedded buffer's data URI).
fn unbase64(s: &str) -> Vec<u8> {
    let value = |c: u8| {
        b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/".iter().position(|&a| a == c).unwrap() as u32
    };
    let digits: Vec<u32> = s.bytes().filter(|&c| c != b'=').map(value).collect();
    let mut out = Vec::new();
    for chunk in digits.chunks(4) {
        let n = chunk.iter().enumerate().fold(0u32, |n, (i, d)| n | d << (18 - 6 * i));
        out.extend(n.to_be_bytes()[1..chunk.len()].iter());
    }
    out
}

#[test]
fn embedded_gltf_holds_the_glb_data_and_output_is_deterministic() {
    let m = common::sample_model();
    let glb = bytes(&m, Container::Glb);
    assert!(glb == bytes(&m, Container::Glb), "byte-identical");
    let from_glb = gltf::Gltf::from_slice(&glb).unwrap();
    let text = bytes(&m, Container::Embedded);
    assert!(text.starts_with(b"{") && text.ends_with(b"}\n"));
    let mut embedded: Value = serde_json::from_slice(&text).unwrap();
    let uri = embedded["buffers"][0]["uri"].take();
    let data = uri.as_str().unwrap().strip_prefix("data:application/octet-stream;base64,").expect("data URI");
    assert_eq!(unbase64(data), from_glb.blob.clone().unwrap());
    embedded["buffers"][0].as_object_mut().unwrap().remove("uri");
    // The GLB's JSON chunk: length at bytes 12..16, text from byte 20 (space padding is JSON whitespace).
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let chunk: Value = serde_json::from_slice(&glb[20..20 + len]).unwrap();
    assert!(embedded == chunk, "the .gltf JSON differs from the .glb JSON chunk beyond the buffer URI");
}

#[test]
fn a_broken_mesh_is_refused_before_writing() {
    let mut m = common::sample_model();
    if let model::Body::Loft(mesh) = &mut m.solids[3].body {
        mesh.triangles[0].swap(1, 2);
    }
    let d = common::scratch("gltf", "broken");
    let path = d.join("x.glb");
    let err =
        Gltf { options: options(), container: Container::Glb, points: None }.export(&m, &path).unwrap_err().to_string();
    assert!(err.contains("x.glb: cannot describe the model: pier_1: edge "), "{err}");
    assert!(!path.exists());
}

fn bin(dir: &Path, args: &[&str]) -> std::process::Output {
    crate::common::run(args, dir)
}

#[test]
fn cli_writes_every_format_by_extension() {
    let d = common::scratch("gltf", "cli");
    let elements = common::sample_elements();
    let e = elements.to_str().unwrap();
    let o =
        bin(&d, &["export", "--elements", e, "--out", "b.ifc", "--out", "b.glb", "--out", "b.gltf", "--out", "b.usda"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.starts_with("wrote b.ifc, b.glb, b.gltf, b.usda: 3 girder segments (IfcBeam)"), "{stderr}");
    assert!(std::fs::read_to_string(d.join("b.ifc")).unwrap().starts_with("ISO-10303-21;"));
    assert!(std::fs::read_to_string(d.join("b.usda")).unwrap().starts_with("#usda 1.0\n"));
    let glb = std::fs::read(d.join("b.glb")).unwrap();
    assert_eq!(gltf::Gltf::from_slice(&glb).unwrap().meshes().count(), 7);
    let gltf_text: Value = serde_json::from_slice(&std::fs::read(d.join("b.gltf")).unwrap()).unwrap();
    assert_eq!(gltf_text["asset"]["version"], "2.0");
    // The CLI's glTF is the library's for the same options (the default configuration's concrete class C35/45).
    assert!(glb == bytes(&common::sample_model(), Container::Glb), "CLI and library output differ");
}

#[test]
fn cli_refuses_unknown_extensions_and_writes_nothing() {
    let d = common::scratch("gltf", "ext");
    let e = common::sample_elements();
    let e = e.to_str().unwrap();
    let o = bin(&d, &["export", "--elements", e, "--out", "b.glb", "--out", "b.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: --out b.obj: unknown format '.obj' (use .ifc, .glb, .gltf or .usda)"
    );
    let o = bin(&d, &["export", "--elements", e, "--out", "bridge"]);
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim(),
        "error: --out bridge: no extension to choose the format by (use .ifc, .glb, .gltf or .usda)"
    );
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "nothing written");
}

#[test]
fn the_asset_extras_put_an_aligned_model_back_into_projected_coordinates() {
    let m = model::build(
        &sample::small_bridge(),
        &model::ModelOptions { align_to_girder: true, ..model::ModelOptions::default() },
    )
    .unwrap();
    let g = gltf::Gltf::from_slice(&bytes(&m, Container::Glb)).unwrap();
    let geo = extras(&g.document.as_json().asset.extras)["georeference"].clone();
    let angle = geo["rotationDegrees"].as_f64().unwrap();
    assert!((angle - 30.0).abs() < 1e-9, "{angle}");
    let origin: Vec<f64> = geo["origin"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    // What the note in the extras says: world = origin + Rz(rotation) · local, local = (x, -z, y) of glTF.
    let q = first_position(&g);
    let local = [q[0] as f64, -q[2] as f64, q[1] as f64];
    let (s, c) = angle.to_radians().sin_cos();
    let world =
        [origin[0] + c * local[0] - s * local[1], origin[1] + s * local[0] + c * local[1], origin[2] + local[2]];
    let set = sample::small_bridge();
    let asbuilt::element::Geometry::GirderSegment(seg) = &set.elements[0].geometry else { panic!() };
    let truth = seg.sections[0].points[0].p;
    assert!((0..3).all(|k| (world[k] - truth[k]).abs() < 1e-4), "{world:?} vs {truth:?}");
}

/// The deviation layer read back from its own file: one POINTS primitive under the bridge, no more points than asked for,
/// positions the scan's in the Y-up local frame, COLOR_0 the report palette's colours (linear, so back to
/// sRGB they are the palette's bytes), the colour scale in the node's extras.
#[test]
fn deviation_layer_is_a_points_primitive_in_the_report_colours() {
    use asbuilt::formats::gltf::srgb_to_linear;
    use asbuilt::inspect::{self, Reference, html};
    let m = common::sample_model();
    let reference = Reference::from_model(&m);
    // Points on and off the model: vertices of every element pushed up by 0 … 80 mm.
    let mut world = Vec::new();
    for s in &m.solids {
        for (k, v) in s.body.mesh().vertices.iter().enumerate() {
            world.push(m.frame.to_world([v[0], v[1], v[2] + 0.001 * (k % 80) as f64]));
        }
    }
    let cloud = asbuilt::cloud::PointCloud::from_world(&world).unwrap();
    let ins = inspect::inspect(&reference, &cloud, &inspect::InspectOptions::default(), "m", &[]);
    let limit = 700;
    let layer = inspect::output::gltf_layer(&reference, &cloud, &ins, limit).expect("a layer");
    assert!(inspect::output::gltf_layer(&reference, &cloud, &ins, 0).is_none(), "0 = off");
    let exporter = Gltf { options: options(), container: Container::Glb, points: Some(layer.clone()) };
    // The model file holds the model only; the layer is a file of its own.
    let model_glb = gltf::Gltf::from_slice(&exporter.bytes(&m, Path::new("b.glb")).unwrap()).unwrap();
    assert!(
        model_glb
            .meshes()
            .flat_map(|me| me.primitives().collect::<Vec<_>>())
            .all(|p| p.mode() == gltf::mesh::Mode::Triangles)
    );
    assert!(model_glb.nodes().all(|n| n.name() != Some("Deviation (scan)")));
    assert_eq!(asbuilt::formats::gltf::deviation_path(Path::new("out/b.glb")), Path::new("out/b_deviation.glb"));
    let glb = exporter.deviation_bytes(&m, Path::new("b.glb")).unwrap().expect("a layer file");
    let doc = gltf::Gltf::from_slice(&glb).unwrap();
    assert_eq!(doc.meshes().count(), 1, "the layer file holds the layer only");
    let blob = doc.blob.as_deref().expect("BIN chunk");
    let node = doc.nodes().find(|n| n.name() == Some("Deviation (scan)")).expect("layer node");
    let bridge = doc.default_scene().unwrap().nodes().next().unwrap();
    assert!(bridge.children().any(|c| c.index() == node.index()), "the layer hangs under the bridge");
    let prim = node.mesh().unwrap().primitives().next().unwrap();
    assert_eq!(prim.mode(), gltf::mesh::Mode::Points);
    let reader = prim.reader(|_| Some(blob));
    let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let colours: Vec<[f32; 3]> = reader.read_colors(0).unwrap().into_rgb_f32().collect();
    assert_eq!((positions.len(), colours.len()), (limit, limit));
    // Every point of the layer is a scan point; its colour is the palette's for its deviation.
    let by_position: std::collections::HashMap<[u32; 3], usize> =
        (0..cloud.len()).map(|i| (y_up(reference.local_of(&cloud, i)).map(f32::to_bits), i)).collect();
    let tol = |i: usize| {
        inspect::tolerance(
            &ins.report.parameters.tolerances,
            reference.elements[ins.deviations.element[i] as usize].class,
        )
    };
    let mut seen = std::collections::BTreeSet::new();
    for (p, c) in positions.iter().zip(&colours) {
        let i = by_position[&p.map(f32::to_bits)];
        assert!(ins.deviations.compared(i));
        let want = html::colour(ins.deviations.distance[i] / tol(i));
        assert_eq!(*c, want.map(srgb_to_linear), "point {i}");
        seen.insert(want);
    }
    assert!(seen.len() > 5, "the layer shows several colours: {seen:?}");
    let bounds = prim.bounding_box();
    let (lo, hi) = asbuilt::formats::scene::bounds(&positions).unwrap();
    assert_eq!((bounds.min, bounds.max), (lo, hi), "exact accessor bounds");
    let scale = extras(node.extras())["deviationLayer"].clone();
    assert_eq!(scale["units"], "mm");
    assert_eq!(scale["points"], limit);
    assert_eq!(scale["classes"]["girder"]["stops_mm"], serde_json::json!([-60.0, -30.0, 0.0, 30.0, 60.0]));
    assert_eq!(scale["colourMap"][4]["srgb"], serde_json::json!([255.0, 0.0, 0.0]));
}
