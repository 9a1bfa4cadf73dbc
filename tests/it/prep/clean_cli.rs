//! `asbuilt clean` end to end: a real synthetic scan with injected outliers, through the binary.

use crate::common;

use asbuilt::cloud::PointCloud;
use asbuilt::cloud::io::{self, ReadOptions, WriteOptions};
use asbuilt::synth::{self, Preset, SynthOptions};
use common::{Rng, scratch};
use std::path::Path;
use std::process::Output;

/// Label of the injected outliers (no synth class uses it).
const INJECTED: u8 = 99;

/// The small synthetic bridge (≈ 60 000 points) plus 150 isolated points 3–15 m above it, labelled 99.
fn scan_with_outliers(path: &Path) -> PointCloud {
    let s = synth::generate(&SynthOptions { preset: Preset::Small, points: Some(60_000), ..SynthOptions::default() })
        .unwrap();
    let c = &s.merged;
    let b = c.bounds().unwrap();
    let mut pts: Vec<[f64; 3]> = (0..c.len()).map(|i| c.world(i)).collect();
    let mut labels = c.label().unwrap().to_vec();
    let mut rng = Rng(5);
    for _ in 0..150 {
        pts.push([rng.range(b.min[0], b.max[0]), rng.range(b.min[1], b.max[1]), b.max[2] + rng.range(3.0, 15.0)]);
        labels.push(INJECTED);
    }
    let mut cloud = PointCloud::from_world(&pts).unwrap();
    cloud.set_label(labels);
    io::write(path, &cloud, &WriteOptions::default()).unwrap();
    io::read(path, &ReadOptions::default()).unwrap()
}

fn clean(args: &[&str]) -> Output {
    crate::common::command().arg("clean").args(args).output().unwrap()
}

fn count(cloud: &PointCloud, f: impl Fn(u8) -> bool) -> usize {
    cloud.label().unwrap().iter().filter(|&&l| f(l)).count()
}

#[test]
fn injected_outliers_go_the_bridge_stays_and_the_report_adds_up() {
    let dir = scratch("cli_clean", "outliers");
    let (input, out) = (dir.join("scan.las"), dir.join("clean.las"));
    let scan = scan_with_outliers(&input);
    let before = std::fs::read(&input).unwrap();
    let o = clean(&[
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--sor",
        "16,3",
        "--min-cluster",
        "0.5,20",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json prints JSON");
    let cleaned = io::read(&out, &ReadOptions::default()).unwrap();

    // Every injected outlier removed; the structure (all but synth's own outlier class 18) kept.
    assert_eq!(count(&cleaned, |l| l == INJECTED), 0);
    let structure = |l: u8| l != INJECTED && l != 18;
    let kept = count(&cleaned, structure) as f64 / count(&scan, structure) as f64;
    assert!(kept > 0.99, "kept {:.2} % of the structure: {}", kept * 100.0, String::from_utf8_lossy(&o.stdout));

    // The report: the file's counts, steps in order, removals adding up.
    assert_eq!(report["input"].as_u64(), Some(scan.len() as u64));
    assert_eq!(report["output"].as_u64(), Some(cleaned.len() as u64));
    let steps = report["steps"].as_array().unwrap();
    let names: Vec<&str> = steps.iter().map(|s| s["step"].as_str().unwrap()).collect();
    assert_eq!(names, ["statistical", "min_cluster"]);
    let removed: u64 = steps.iter().map(|s| s["removed"].as_u64().unwrap()).sum();
    assert_eq!(scan.len() as u64 - removed, cleaned.len() as u64);
    assert_eq!(steps[1]["before"].as_u64(), Some(scan.len() as u64 - steps[0]["removed"].as_u64().unwrap()));
    assert!(steps[0]["threshold"].as_f64().unwrap() > 0.0);
    assert!(steps[0]["removed"].as_u64().unwrap() >= 150, "{report}");

    // The input is untouched, and a second run writes the same bytes.
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let again = dir.join("again.las");
    assert!(
        clean(&[input.to_str().unwrap(), "--out", again.to_str().unwrap(), "--sor", "16,3", "--min-cluster", "0.5,20"])
            .status
            .success()
    );
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&out).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_input_is_never_overwritten() {
    let dir = scratch("cli_clean", "overwrite");
    let input = dir.join("scan.xyz");
    std::fs::write(&input, "0 0 0\n1 0 0\n0 1 0\n1 1 0\n").unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = clean(&[input.to_str().unwrap(), "--out", input.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite input"));
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_input_file_exits_2_naming_it() {
    let dir = scratch("cli_clean", "bad");
    let input = dir.join("broken_scan.las");
    std::fs::write(&input, b"LASF but not really a LAS file").unwrap();
    let o = clean(&[input.to_str().unwrap(), "--out", dir.join("out.las").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("broken_scan.las"), "{e}");
    assert!(!dir.join("out.las").exists());
    // Bad parameters are refused before reading, naming the flag.
    let o = clean(&[input.to_str().unwrap(), "--out", dir.join("out.las").to_str().unwrap(), "--sor", "16"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sor"));
    let _ = std::fs::remove_dir_all(&dir);
}
