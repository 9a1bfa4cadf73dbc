//! The `asbuilt` binary end to end: exit codes, messages, files written or not written.

use crate::common;
use common::{run, scratch, stderr};

#[test]
fn info_json_prints_full_projected_coordinates() {
    let d = scratch("cli", "info");
    std::fs::write(d.join("a.xyz"), "512345.6789 6612345.6789 250.1234\n512346.6789 6612347.6789 251.1234\n").unwrap();
    let o = run(&["info", "--json", "a.xyz"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["points"], 2);
    assert_eq!(v[0]["format"], "xyz");
    assert_eq!(v[0]["bounds"]["min"][0].as_f64().unwrap(), 512345.6789);
    assert_eq!(v[0]["bounds"]["max"][1].as_f64().unwrap(), 6612347.6789);
    assert!((v[0]["spacing"]["median"].as_f64().unwrap() - 6f64.sqrt()).abs() < 1e-5);
}

#[test]
fn bad_input_names_file_and_line_and_writes_nothing() {
    let d = scratch("cli", "bad");
    std::fs::write(d.join("bad.csv"), "x,y,z\n1,2,3\n4,5,inf\n").unwrap();
    let o = run(&["convert", "bad.csv", "out.xyz"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).trim(), "error: bad.csv:3: not a finite number `inf` in column 3");
    assert!(std::fs::read_dir(&d).unwrap().count() == 1, "nothing but the input is left");
}

#[test]
fn convert_never_overwrites_its_input() {
    let d = scratch("cli", "overwrite");
    std::fs::write(d.join("a.xyz"), "1 2 3\n").unwrap();
    let o = run(&["convert", "a.xyz", "./a.xyz"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("refusing to overwrite input file"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(d.join("a.xyz")).unwrap(), "1 2 3\n");
}

#[test]
fn xyz_conversion_is_lossless_and_deterministic() {
    let d = scratch("cli", "xyz");
    let text = "//x y z intensity\n512345.6789 6612345.6789 250.1234 0.5\n512345.6788 6612345 1e2 1\n";
    std::fs::write(d.join("a.txt"), text).unwrap();
    assert!(run(&["convert", "a.txt", "b.xyz"], &d).status.success());
    assert!(run(&["convert", "b.xyz", "c.xyz"], &d).status.success());
    let b = std::fs::read_to_string(d.join("b.xyz")).unwrap();
    assert_eq!(b, "//x y z intensity\n512345.6789 6612345.6789 250.1234 0.5\n512345.6788 6612345.0000 100.0000 1\n");
    assert_eq!(b, std::fs::read_to_string(d.join("c.xyz")).unwrap());
}

#[test]
fn init_writes_the_template_once() {
    let d = scratch("cli", "init");
    assert!(run(&["init"], &d).status.success());
    let t = std::fs::read_to_string(d.join("asbuilt.toml")).unwrap();
    assert_eq!(t, asbuilt::config::TEMPLATE);
    let again = run(&["init"], &d);
    assert_eq!(again.status.code(), Some(2));
    assert!(stderr(&again).contains("exists; use --force"));
    // The written template is picked up from the folder as the project configuration, and is valid.
    std::fs::write(d.join("a.xyz"), "1 2 3\n").unwrap();
    let o = run(&["info", "a.xyz"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn unknown_config_key_is_an_error_naming_file_line_and_key() {
    let d = scratch("cli", "cfg");
    std::fs::write(d.join("asbuilt.toml"), "[fit.pier]\nslice_spacing = 0.25\nslice_widht = 1\n").unwrap();
    std::fs::write(d.join("a.xyz"), "1 2 3\n").unwrap();
    let o = run(&["info", "a.xyz"], &d);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.starts_with("error: asbuilt.toml:3: unknown field `slice_widht`"), "{e}");
    assert!(e.contains("fit.pier.slice_widht"), "{e}");
}

#[test]
fn committed_config_schema_is_current() {
    let committed: serde_json::Value =
        serde_json::from_str(include_str!("../../../schemas/asbuilt.config.schema.json")).unwrap();
    assert_eq!(
        committed,
        asbuilt::config::schema(),
        "run `asbuilt schema config --out schemas/asbuilt.config.schema.json`"
    );
}

#[test]
fn committed_elements_schema_is_current() {
    let committed: serde_json::Value =
        serde_json::from_str(include_str!("../../../schemas/asbuilt.elements.schema.json")).unwrap();
    assert_eq!(
        committed,
        asbuilt::element::schema(),
        "run `asbuilt schema elements --out schemas/asbuilt.elements.schema.json`"
    );
}

#[test]
fn synth_small_writes_a_labelled_scan_that_info_reads() {
    let d = scratch("cli", "synth");
    let o = run(&["synth", "--preset", "small", "--step", "0.6", "--out", "s", "--json"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = summary["points"].as_u64().unwrap();
    assert!(points > 10_000, "{points}");
    let info = run(&["info", "--json", "--no-spacing", "s/scan.las", "s/segmented/girder.ply"], &d);
    assert!(info.status.success(), "{}", stderr(&info));
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(v[0]["points"].as_u64().unwrap(), points);
    assert_eq!(v[0]["attributes"]["label"], true);
    // Projected coordinates near the synth default origin (E 500000, N 6600000).
    assert!((v[0]["bounds"]["min"][0].as_f64().unwrap() - 500_000.0).abs() < 1_000.0);
    let girder =
        summary["elements"].as_array().unwrap().iter().find(|e| e[0] == "girder").unwrap()[1].as_u64().unwrap();
    assert_eq!(v[1]["points"].as_u64().unwrap(), girder);
}

#[test]
fn run_chains_fit_model_export_and_inspect_on_a_synthetic_scan() {
    let d = scratch("cli", "run");
    let o = run(&["synth", "--preset", "small", "--step", "0.3", "--out", "s"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["run", "--segmented", "s/segmented", "--out", "out", "--json"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let stages: Vec<&str> = report["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(stages, ["fit", "model", "inspect", "export", "bcf"]);
    for f in [
        "elements.json",
        "bridge.ifc",
        "bridge.glb",
        "run.json",
        "inspect/report.json",
        "inspect/deviation.ply",
        "findings.bcf",
    ] {
        assert!(d.join("out").join(f).is_file(), "{f} missing");
    }
    let listed: Vec<String> =
        report["files"].as_array().unwrap().iter().map(|f| f.as_str().unwrap().to_string()).collect();
    assert!(listed.iter().all(|f| d.join(f).is_file()), "{listed:?}");
    // The deviation results went into the IFC, one set per inspected element.
    let text = std::fs::read_to_string(d.join("out/bridge.ifc")).unwrap();
    assert!(text.matches("'Asbuilt_Deviation'").count() >= 4, "deviation property sets missing");
    // run.json has no times, so a second run gives the same bytes.
    let first = std::fs::read(d.join("out/run.json")).unwrap();
    let ifc = std::fs::read(d.join("out/bridge.ifc")).unwrap();
    let xlsx = std::fs::read(d.join("out/characteristic_values.xlsx")).unwrap();
    // The workbook's creation time has whole seconds: a second run a second later must still match.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    assert!(run(&["run", "--segmented", "s/segmented", "--out", "out"], &d).status.success());
    assert_eq!(std::fs::read(d.join("out/run.json")).unwrap(), first);
    assert_eq!(std::fs::read(d.join("out/bridge.ifc")).unwrap(), ifc);
    assert!(
        std::fs::read(d.join("out/characteristic_values.xlsx")).unwrap() == xlsx,
        "the workbook differs between identical runs"
    );
    assert!(!String::from_utf8_lossy(&first).contains("seconds"));
    // --timings records every stage's wall time and their total, and changes nothing else.
    assert!(run(&["run", "--segmented", "s/segmented", "--out", "out", "--timings"], &d).status.success());
    let timed: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("out/run.json")).unwrap()).unwrap();
    let secs: Vec<f64> = timed["stages"].as_array().unwrap().iter().map(|s| s["seconds"].as_f64().unwrap()).collect();
    assert!(secs.len() == 5 && secs.iter().all(|&s| s >= 0.0) && secs[0] > 0.0, "{timed}");
    assert!((timed["total_seconds"].as_f64().unwrap() - secs.iter().sum::<f64>()).abs() < 0.01, "{timed}");
    assert_eq!(std::fs::read(d.join("out/bridge.ifc")).unwrap(), ifc);
    // A run that fails at the last model file (bridge.glb is a folder) replaces none of the outputs: not
    // elements.json nor the workbook beside the older bridge.ifc, and leaves no temporary file.
    std::fs::write(d.join("out/elements.json"), "older\n").unwrap();
    std::fs::remove_file(d.join("out/characteristic_values.xlsx")).unwrap();
    std::fs::remove_file(d.join("out/bridge.glb")).unwrap();
    std::fs::create_dir(d.join("out/bridge.glb")).unwrap();
    let o = run(&["run", "--segmented", "s/segmented", "--out", "out"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("bridge.glb is a folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(d.join("out/elements.json")).unwrap(), "older\n");
    assert!(!d.join("out/characteristic_values.xlsx").exists());
    assert_eq!(std::fs::read(d.join("out/bridge.ifc")).unwrap(), ifc);
    let partial = std::fs::read_dir(d.join("out"))
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().ends_with(".partial"));
    assert!(!partial, "temporary files left");
}

#[test]
fn run_from_a_raw_scan_cleans_segments_fits_and_inspects() {
    let d = scratch("cli", "run-input");
    let o = run(&["synth", "--preset", "small", "--step", "0.3", "--out", "s", "--defect", "railing:right:8:5"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["run", "--input", "s/scan.las", "--out", "out", "--json"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let stages: Vec<&str> = report["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(stages, ["register", "clean", "segment", "fit", "model", "inspect", "export", "bcf"]);
    for f in [
        "segmented/girder.ply",
        "segmented/pier_1.ply",
        "segmented/pier_2.ply",
        "segmented/foundation.ply",
        "segmented/terrain.ply",
        "elements.json",
        "bridge.ifc",
    ] {
        assert!(d.join("out").join(f).is_file(), "{f} missing");
    }
    let set = asbuilt::element::ElementSet::read(&d.join("out/elements.json")).unwrap();
    let piers = set.elements.iter().filter(|e| e.class() == asbuilt::element::ElementClass::Pier).count();
    let footings = set.elements.iter().filter(|e| e.class() == asbuilt::element::ElementClass::Foundation).count();
    assert_eq!((piers, footings), (2, 1));
    // The missing stretch of railing, from segmentation's labels: one gap, where its pieces were taken
    // out, and a BCF topic of its own.
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("s/truth.json")).unwrap()).unwrap();
    let planted = &truth["truth"]["defects"][0];
    let inspection: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("out/inspect/report.json")).unwrap()).unwrap();
    let gaps = inspection["railing_gaps"].as_array().unwrap();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    let xy = |v: &serde_json::Value| [0, 1].map(|k| v[k].as_f64().unwrap());
    let (found, want) = (xy(&gaps[0]["centre"]), xy(&planted["centre"]));
    let off = (found[0] - want[0]).hypot(found[1] - want[1]);
    let length = gaps[0]["length_m"].as_f64().unwrap();
    assert!(gaps[0]["side"] == "right" && off < 0.5, "{} is {off:.2} m off", gaps[0]["region"]);
    assert!((length - planted["length_m"].as_f64().unwrap()).abs() < 0.5, "{length} m for {planted}");
    let bcf = report["stages"].as_array().unwrap().iter().find(|s| s["name"] == "bcf").unwrap()["summary"].clone();
    let topics = format!("{} topics", inspection["findings"].as_array().unwrap().len() + 1);
    assert!(bcf.as_str().unwrap().starts_with(&topics), "{bcf} for {topics}");
    // Poses given for a run from one scan must match it, and --poses needs --input.
    let o = run(&["run", "--segmented", "s/segmented", "--poses", "s/stations.json", "--out", "o2"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

mod commands_agree;
