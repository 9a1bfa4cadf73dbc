//! One `elements.json`, one configuration, the same solids whichever command builds them: `run`, `export`
//! and `inspect` take their modelling options from one place (`model::ModelOptions::from_config`). The
//! configuration used is not the default (`fit.pier.fillets = true`), since a command that builds its own
//! options drifts on exactly such keys (`export` once ignored it).

use crate::common;

use std::path::Path;

fn asbuilt(dir: &Path, args: &[&str]) {
    let o = crate::common::command().arg("--quiet").args(args).current_dir(dir).output().expect("run asbuilt");
    assert!(o.status.success(), "asbuilt {} failed:\n{}", args.join(" "), String::from_utf8_lossy(&o.stderr));
}

/// The geometry of an IFC file: every point list, placement point and face set, in file order, with entity
/// references blanked (property sets, which `run` adds, shift the entity numbers).
fn geometry_lines(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("read IFC");
    text.lines()
        .filter_map(|l| l.split_once('=').map(|(_, rhs)| rhs.to_string()))
        .filter(|rhs| {
            rhs.starts_with("IFCCARTESIANPOINTLIST3D(")
                || rhs.starts_with("IFCCARTESIANPOINT(")
                || rhs.starts_with("IFCTRIANGULATEDFACESET(")
        })
        .map(|rhs| blank_references(&rhs))
        .collect()
}

fn blank_references(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        out.push(c);
        if c == '#' {
            while chars.next_if(char::is_ascii_digit).is_some() {}
        }
    }
    out
}

#[test]
fn run_export_and_inspect_build_the_same_solids_from_one_elements_file() {
    let d = common::scratch("agree", "solids");
    let fillets = "fit.pier.fillets=true";
    asbuilt(&d, &["synth", "--preset", "small", "--step", "0.6", "--out", "s"]);
    asbuilt(&d, &["--set", fillets, "run", "--segmented", "s/segmented", "--out", "run"]);
    asbuilt(&d, &["--set", fillets, "export", "--elements", "run/elements.json", "--out", "export.ifc"]);

    let from_run = geometry_lines(&d.join("run/bridge.ifc"));
    let from_export = geometry_lines(&d.join("export.ifc"));
    assert!(from_run.len() > 10, "the run's IFC holds geometry: {} lines", from_run.len());
    assert_eq!(from_run.len(), from_export.len(), "same number of geometry entities from run and export");
    let first_difference = from_run.iter().zip(&from_export).position(|(a, b)| a != b);
    assert_eq!(first_difference, None, "run and export write the same coordinates");

    // The fillets really are modelled: without the key, export's solids differ.
    asbuilt(&d, &["export", "--elements", "run/elements.json", "--out", "plain.ifc"]);
    assert_ne!(geometry_lines(&d.join("plain.ifc")), from_export, "fit.pier.fillets changes the pier solids");

    // `inspect` builds its reference from the same elements: against the same points it measures what the
    // run measured, to the last digit the report prints.
    let mut scans: Vec<String> = std::fs::read_dir(d.join("s/segmented"))
        .expect("segmented folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ply"))
        .map(|p| p.strip_prefix(&d).expect("inside").display().to_string())
        .collect();
    scans.sort();
    let mut args = vec!["--set", fillets, "inspect", "--model", "run/elements.json", "--out", "inspect", "--scan"];
    args.extend(scans.iter().map(String::as_str));
    asbuilt(&d, &args);
    let read = |p: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.join(p)).expect("report")).expect("json")
    };
    let (by_run, by_inspect) = (read("run/inspect/report.json"), read("inspect/report.json"));
    assert!(by_run["elements"].as_array().is_some_and(|e| e.len() > 3), "the run's report lists its elements");
    for key in ["counts", "bridge_stats", "classes", "elements"] {
        assert_eq!(by_run[key], by_inspect[key], "{key}: run and inspect measure the same deviations");
    }
}
