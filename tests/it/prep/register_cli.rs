//! `asbuilt register` from the command line: the report, bad input, atomic output, protected inputs.

use crate::common;

use asbuilt::cloud::io::{self, WriteOptions};
use asbuilt::synth::{self, Preset, SynthOptions};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

/// Small synthetic stations in their scanner frames (sphere targets fine-scanned, as `synth --misregister`
/// does) and their rough poses, written once per test run.
fn stations() -> &'static (PathBuf, Vec<PathBuf>, PathBuf) {
    static S: OnceLock<(PathBuf, Vec<PathBuf>, PathBuf)> = OnceLock::new();
    S.get_or_init(|| {
        let dir = common::scratch("cli_register", "stations");
        let s = synth::generate(&SynthOptions {
            preset: Preset::Small,
            misregister: true,
            targets: true,
            points: Some(60_000),
            seed: 2,
            ..SynthOptions::default()
        })
        .unwrap();
        let files: Vec<PathBuf> = s
            .station_clouds
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let f = dir.join(format!("st{}.ply", k + 1));
                io::write(&f, c, &WriteOptions::default()).unwrap();
                f
            })
            .collect();
        let poses = dir.join("poses.json");
        let list: Vec<_> = s.stations.iter().map(|r| &r.pose).collect();
        std::fs::write(&poses, serde_json::to_string(&list).unwrap()).unwrap();
        (dir, files, poses)
    })
}

fn register(args: &[&Path], extra: &[&str]) -> Output {
    crate::common::command().arg("register").args(args).args(extra).arg("--quiet").output().unwrap()
}

/// Registers every station with its rough pose into `out`, `--json` and `extra`; the exit must be 0.
/// Returns the report and stderr.
fn register_all_json(out: &Path, extra: &[&str]) -> (serde_json::Value, String) {
    let (_, files, poses) = stations();
    let mut args: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
    args.extend([Path::new("--poses"), poses.as_path(), Path::new("--out"), out, Path::new("--json")]);
    let o = register(&args, extra);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{stderr}");
    (serde_json::from_slice(&o.stdout).unwrap(), stderr)
}

#[test]
fn json_report_has_rms_and_correction_per_station_and_the_merged_cloud_is_written() {
    let (_, files, _) = stations();
    let dir = common::scratch("cli_register", "json");
    let out = dir.join("merged.ply");
    let (v, _) = register_all_json(&out, &[]);
    let st = v["stations"].as_array().unwrap();
    assert_eq!(st.len(), files.len());
    assert_eq!(st[0]["reference"], true);
    assert_eq!(st[0]["correction"]["distance_mm"], 0.0);
    for s in &st[1..] {
        let c = &s["correction"];
        // Synth offsets every station by 1–5 cm and 0.01–0.05°: every one, the deck station too (tied by
        // the targets), is corrected by millimetres at least, and its target centres meet the others'.
        assert!(c["distance_mm"].as_f64().unwrap() > 1.0 && c["rotation_deg"].as_f64().unwrap() > 0.0, "{s}");
        let rms = s["rms_mm"].as_f64().unwrap();
        assert!(rms > 0.1 && rms < 3.0, "{s}");
        assert!(s["targets_shared"].as_u64().unwrap() >= 3, "{s}");
        assert!(s["target_rms_mm"].as_f64().unwrap() < 0.5, "{s}");
        assert_eq!(c["translation_mm"].as_array().unwrap().len(), 3);
        assert!(s["pose"]["rotation"].is_array() && s["pose"]["translation"].is_array(), "{s}");
    }
    let merged = io::read(&out, &Default::default()).unwrap();
    let total: usize = files.iter().map(|f| io::read(f, &Default::default()).unwrap().len()).sum();
    assert_eq!(merged.len(), total);
    assert!(merged.scalar("station").is_some());
    // Written through a temporary file and renamed: nothing else is left in the folder.
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("merged.ply")]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_targets_the_deck_station_is_held_at_its_initial_pose_with_a_warning() {
    let dir = common::scratch("cli_register", "no_targets");
    let (v, stderr) = register_all_json(&dir.join("merged.ply"), &["--no-targets"]);
    let st = v["stations"].as_array().unwrap();
    assert!(st.iter().all(|s| s["targets_found"] == 0 && s["target_rms_mm"].is_null()), "{v}");
    // The small preset's one deck station (the last) shares only railings and lamp posts with the others.
    let deck = st.last().unwrap();
    assert_eq!(deck["correction"]["distance_mm"], 0.0, "{deck}");
    assert!(stderr.contains(&format!("warning: station {}: only", st.len())), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_station_file_exits_2_naming_it() {
    let (_, files, _) = stations();
    let dir = common::scratch("cli_register", "broken");
    let bad = dir.join("broken_station.ply");
    std::fs::write(&bad, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n").unwrap();
    let out = dir.join("merged.ply");
    let o = register(&[files[0].as_path(), bad.as_path(), Path::new("--out"), out.as_path()], &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("broken_station.ply"), "{stderr}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_output_never_overwrites_a_station() {
    let (_, files, _) = stations();
    let before = std::fs::read(&files[1]).unwrap();
    let o = register(&[files[0].as_path(), files[1].as_path(), Path::new("--out"), files[1].as_path()], &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("st2.ply"), "{stderr}");
    assert_eq!(std::fs::read(&files[1]).unwrap(), before);
}

#[test]
fn a_pose_file_with_the_wrong_count_exits_2_naming_it() {
    let (_, files, _) = stations();
    let dir = common::scratch("cli_register", "poses");
    let poses = dir.join("two_poses.json");
    std::fs::write(&poses, serde_json::to_string(&vec![asbuilt::prep::identity(); 2]).unwrap()).unwrap();
    let out = dir.join("merged.ply");
    let args: Vec<&Path> = vec![
        files[0].as_path(),
        files[1].as_path(),
        files[2].as_path(),
        Path::new("--poses"),
        poses.as_path(),
        Path::new("--out"),
        out.as_path(),
    ];
    let o = register(&args, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("two_poses.json") && stderr.contains("2 poses for 3 stations"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A pose as the 4 × 4 row-major matrix (file → world) PTX, CloudCompare and Cyclone write.
fn matrix(p: &asbuilt::prep::Pose) -> [[f64; 4]; 4] {
    let (r, t) = (p.rotation, p.translation);
    [
        [r[0][0], r[0][1], r[0][2], t[0]],
        [r[1][0], r[1][1], r[1][2], t[1]],
        [r[2][0], r[2][1], r[2][2], t[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

#[test]
fn four_by_four_matrices_register_as_the_same_poses_and_a_projective_one_is_refused() {
    let (_, files, poses) = stations();
    let list: Vec<asbuilt::prep::Pose> = serde_json::from_str(&std::fs::read_to_string(poses).unwrap()).unwrap();
    let dir = common::scratch("cli_register", "matrices");
    let (reference, _) = register_all_json(&dir.join("ref.ply"), &[]);
    // Stations with a `pose` matrix in their scanner frame (the foreign scans' stations.json form) and a bare
    // list of matrices.
    let stations_file = dir.join("stations.json");
    let st: Vec<serde_json::Value> = list
        .iter()
        .enumerate()
        .map(|(k, p)| serde_json::json!({"name": format!("station_{}", k + 1), "frame": "scanner", "pose": matrix(p)}))
        .collect();
    std::fs::write(&stations_file, serde_json::to_string(&serde_json::json!({ "stations": st })).unwrap()).unwrap();
    let list_file = dir.join("matrices.json");
    std::fs::write(&list_file, serde_json::to_string(&list.iter().map(matrix).collect::<Vec<_>>()).unwrap()).unwrap();
    for f in [&stations_file, &list_file] {
        let out = dir.join("m.ply");
        let mut args: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
        args.extend([Path::new("--poses"), f.as_path(), Path::new("--out"), out.as_path(), Path::new("--json")]);
        let o = register(&args, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            v["stations"],
            reference["stations"],
            "{}: registered poses differ from the rotation + translation form",
            f.display()
        );
    }
    // A column-major matrix (translation in the last row) is not a pose.
    let bad = dir.join("column_major.json");
    let cols: Vec<[[f64; 4]; 4]> = list
        .iter()
        .map(|p| {
            let m = matrix(p);
            [0, 1, 2, 3].map(|i| [m[0][i], m[1][i], m[2][i], m[3][i]])
        })
        .collect();
    std::fs::write(&bad, serde_json::to_string(&cols).unwrap()).unwrap();
    let out = dir.join("bad.ply");
    let mut args: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
    args.extend([Path::new("--poses"), bad.as_path(), Path::new("--out"), out.as_path()]);
    let o = register(&args, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("column_major.json") && stderr.contains("last row"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `asbuilt synth` without `--misregister` writes each station in world coordinates (`frame: world`) and
/// still records its scanner pose: registering them with that stations.json starts each at identity, so
/// the corrections are the noise's, not the scanner pose applied a second time.
#[test]
fn synth_stations_already_in_world_start_at_identity() {
    let dir = common::scratch("cli_register", "world_frame");
    let sy = common::bin()
        .args(["synth", "--preset", "small", "--points", "200000", "--seed", "4", "--out"])
        .arg(dir.join("sy"))
        .output()
        .unwrap();
    assert!(sy.status.success(), "{}", String::from_utf8_lossy(&sy.stderr));
    let frames = serde_json::from_slice::<serde_json::Value>(&std::fs::read(dir.join("sy/stations.json")).unwrap())
        .unwrap()["stations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["frame"].as_str().unwrap().to_owned())
        .collect::<Vec<_>>();
    assert!(frames.len() >= 2 && frames.iter().all(|f| f == "world"), "{frames:?}");
    let files: Vec<PathBuf> = (1..=frames.len()).map(|k| dir.join(format!("sy/stations/station_{k}.ply"))).collect();
    let mut args: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
    let (poses, out) = (dir.join("sy/stations.json"), dir.join("merged.ply"));
    args.extend([Path::new("--poses"), poses.as_path(), Path::new("--out"), out.as_path(), Path::new("--json")]);
    let o = register(&args, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for s in v["stations"].as_array().unwrap() {
        assert!(s["correction"]["distance_mm"].as_f64().unwrap() < 10.0, "{s}");
    }
}
