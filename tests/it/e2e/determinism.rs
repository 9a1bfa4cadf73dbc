//! Same input, same bytes, whatever the thread count: every file `run` writes (IFC4, IFC 4.3, glTF and GLB,
//! USD, xlsx, csv, elements and run JSON, the inspection report, deviation clouds, BCF) compared byte for
//! byte between a run on one worker thread and one on two. Parallel reductions that sum in a different
//! order, or collect in completion order, show up here as a last-digit difference.

use super::{files, runs};

#[test]
fn every_output_is_byte_identical_with_one_and_with_two_threads() {
    let r = runs();
    let (a, b) = (files(&r.one), files(&r.two));
    let names: Vec<&String> = a.keys().collect();
    assert_eq!(names, b.keys().collect::<Vec<_>>(), "the same files");
    // Not vacuous: every kind of output is there, and none is empty.
    for want in [
        "bridge.ifc",
        "bridge_ifc4x3.ifc",
        "bridge.glb",
        "bridge.gltf",
        "bridge.usda",
        "characteristic_values.xlsx",
        "characteristic_values.csv",
        "elements.json",
        "run.json",
        "inspect/report.json",
        "inspect/report.html",
        "inspect/deviation.ply",
        "findings.bcf",
    ] {
        assert!(a.get(want).is_some_and(|v| !v.is_empty()), "{want} missing or empty in {names:?}");
    }
    let differ: Vec<String> = a
        .iter()
        .filter(|(k, v)| b[*k] != **v)
        .map(|(k, v)| {
            let at = v.iter().zip(&b[k]).position(|(x, y)| x != y).unwrap_or(v.len().min(b[k].len()));
            format!("{k} (from byte {at}, sizes {} / {})", v.len(), b[k].len())
        })
        .collect();
    assert!(differ.is_empty(), "outputs differ between 1 and 2 threads: {differ:?}");
    // The BCF has topics (the planted defects), so its markups and viewpoints were compared too.
    let bcf = super::unzip(&a["findings.bcf"]);
    assert!(bcf.iter().filter(|(n, _)| n.ends_with("viewpoint.bcfv")).count() >= 2, "BCF topics");
}
