//! Automatic segmentation measured on `asbuilt synth` truth labels (small preset, several seeds, bearings,
//! outliers), and the segmented folder fed to `asbuilt fit`.

use asbuilt::PointCloud;
use asbuilt::segment::{self, SegmentOptions, truth};
use asbuilt::synth::{self, Preset, SynthOptions};
use std::process::Command;

mod common;
use common::scratch;

/// The scan with its labels taken away, and the truth labels.
fn scene(opts: SynthOptions) -> (PointCloud, Vec<u8>, usize) {
    let s = synth::generate(&SynthOptions { preset: Preset::Small, ..opts }).expect("small preset");
    let truth = s.merged.label().expect("truth labels").to_vec();
    let mut cloud = s.merged.clone();
    cloud.set_label(vec![0; cloud.len()]);
    (cloud, truth, s.params.piers.len())
}

fn check(opts: SynthOptions) {
    let what = format!("seed {} azimuth {} outliers {}", opts.seed, opts.azimuth_deg, opts.outliers);
    let (cloud, truth_labels, piers) = scene(opts);
    let seg = segment::segment(&cloud, &SegmentOptions::default()).expect("segments");
    let scores = truth::compare(&truth_labels, &seg.labels);
    eprintln!("{what}\n{}", truth::table(&scores));
    assert_eq!(seg.report.piers.len(), piers, "{what}: piers found");
    assert_eq!(seg.report.footings.len(), 1, "{what}: footings found");
    for s in &scores {
        let need = match s.class.as_str() {
            "girder" => 0.98,
            c if c.starts_with("pier_") => 0.98,
            "foundation" | "terrain" => 0.95,
            other => panic!("unexpected class {other}"),
        };
        assert!(s.precision >= need && s.recall >= need, "{what}: {} precision {:.4} recall {:.4} (need {need})", s.class, s.precision, s.recall);
    }
    // The input's labels are never read: segmenting the labelled scan gives the same answer.
    let mut labelled = cloud.clone();
    labelled.set_label(truth_labels);
    let again = segment::segment(&labelled, &SegmentOptions::default()).unwrap();
    assert!(again.labels == seg.labels, "{what}: labels of the input changed the result");
}

#[test]
fn small_preset_seed_1_meets_the_accuracy_targets() {
    check(SynthOptions { seed: 1, ..SynthOptions::default() });
}

#[test]
fn other_bearing_with_outliers_meets_the_accuracy_targets() {
    check(SynthOptions { seed: 2, azimuth_deg: 137.0, outliers: 0.01, ..SynthOptions::default() });
}

#[test]
fn third_seed_and_bearing_meet_the_accuracy_targets() {
    check(SynthOptions { seed: 3, azimuth_deg: 291.5, origin_e: 612_345.0, origin_n: 6_512_345.0, ..SynthOptions::default() });
}

#[test]
fn segment_cli_folder_fits_with_the_right_pier_count() {
    let d = scratch("segment", "cli");
    let s = synth::generate(&SynthOptions { preset: Preset::Small, seed: 4, ..SynthOptions::default() }).unwrap();
    asbuilt::cloud::io::write(&d.join("scan.las"), &s.merged, &Default::default()).unwrap();
    let bin = env!("CARGO_BIN_EXE_asbuilt");
    let o = Command::new(bin).args(["--quiet", "segment", "scan.las", "--out", "seg", "--json", "--truth-labels"]).current_dir(&d).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["report"]["piers"].as_array().unwrap().len(), 2);
    for row in v["truth"].as_array().unwrap() {
        assert!(row["recall"].as_f64().unwrap() >= 0.95, "{row}");
    }
    for f in ["girder.ply", "pier_1.ply", "pier_2.ply", "foundation.ply", "terrain.ply", "labelled.las", "segment.json"] {
        assert!(d.join("seg").join(f).is_file(), "{f} written");
    }
    // The labelled cloud carries the segmentation's codes for every input point.
    let labelled = asbuilt::cloud::io::read(&d.join("seg/labelled.las"), &Default::default()).unwrap();
    assert_eq!(labelled.len(), s.merged.len());
    assert!(labelled.label().unwrap().iter().any(|&c| c == segment::code::pier(2)));
    let o = Command::new(bin).args(["--quiet", "fit", "--segmented", "seg", "--out", "elements.json"]).current_dir(&d).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let set: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("elements.json")).unwrap()).unwrap();
    let ids: Vec<&str> = set["elements"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
    assert_eq!(ids.iter().filter(|i| i.starts_with("pier_")).count(), 2, "{ids:?}");
    assert!(ids.iter().any(|i| i.starts_with("footing_")) && ids.iter().any(|i| i.starts_with("terrain_")), "{ids:?}");
    // Same input, same files.
    let first = std::fs::read(d.join("seg/segment.json")).unwrap();
    let o = Command::new(bin).args(["--quiet", "segment", "scan.las", "--out", "seg2"]).current_dir(&d).output().unwrap();
    assert!(o.status.success());
    for f in ["girder.ply", "pier_2.ply", "labelled.las"] {
        assert!(std::fs::read(d.join("seg").join(f)).unwrap() == std::fs::read(d.join("seg2").join(f)).unwrap(), "{f} differs");
    }
    assert!(!first.is_empty());
}

#[test]
fn bare_ground_and_empty_clouds_give_warnings_not_panics() {
    let pts: Vec<[f64; 3]> = (0..10_000).map(|k| [500_000.0 + (k % 100) as f64 * 0.2, 6_600_000.0 + (k / 100) as f64 * 0.2, 150.0 + 0.01 * (k % 100) as f64]).collect();
    let flat = PointCloud::from_world(&pts).unwrap();
    let seg = segment::segment(&flat, &SegmentOptions::default()).unwrap();
    assert!(seg.labels.iter().all(|&c| c == segment::code::TERRAIN));
    assert!(!seg.report.warnings.is_empty());
    let empty = PointCloud::from_world(&[]).unwrap();
    assert!(segment::segment(&empty, &SegmentOptions::default()).unwrap().report.warnings.iter().any(|w| w.contains("empty")));
    let bad = SegmentOptions { cell: 0.0, ..SegmentOptions::default() };
    assert!(segment::segment(&flat, &bad).unwrap_err().to_string().contains("segment.cell"));
}
