//! The robustness matrix of issue 18: hostile and ambiguous input through the `asbuilt` binary. Every case
//! asserts the exit code, that the message names the file (and line, record or key) and the reason, and
//! that no input file changed.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

use crate::common;
use common::{Rng, bin, run, scratch, stderr};

/// Every file under `dir` (recursively, links not followed) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let t = e.file_type().unwrap();
            if t.is_dir() {
                todo.push(e.path());
            } else if t.is_file() {
                out.insert(e.path(), std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

/// Runs `args` in `dir`, asserts the exit code and that stderr holds every one of `needles`, and that
/// every file that was there before is unchanged and no temporary file is left.
fn case(dir: &Path, args: &[&str], code: i32, needles: &[&str]) -> Output {
    let before = snapshot(dir);
    let o = run(args, dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    let after = snapshot(dir);
    for (p, bytes) in &before {
        assert_eq!(after.get(p), Some(bytes), "{args:?} changed or removed {}", p.display());
    }
    assert!(after.keys().all(|p| !p.to_string_lossy().ends_with(".partial")), "{args:?} left a temporary file");
    o
}

const Q: &str =
    "500009.6944 6600009.2320 156.9091\n500010.1000 6600011.0000 157.5000\n500012.0000 6600008.5000 158.2500\n";

#[test]
fn outputs_that_are_inputs_through_any_path_are_refused() {
    let d = scratch("robustness", "paths");
    std::fs::write(d.join("q.xyz"), Q).unwrap();
    let refuse = "refusing to overwrite input file";
    case(&d, &["convert", "q.xyz", "sub/../q.xyz", "--decimals", "1"], 2, &[refuse, "q.xyz"]);
    std::fs::create_dir(d.join("seg")).unwrap();
    assert!(run(&["convert", "q.xyz", "seg/pier_2.ply"], &d).status.success());
    case(&d, &["convert", "seg/pier_2.ply", "seg/nonexistent/../pier_2.ply"], 2, &[refuse, "pier_2.ply"]);
    std::os::unix::fs::symlink("q.xyz", d.join("link.xyz")).unwrap();
    std::fs::hard_link(d.join("q.xyz"), d.join("hard.xyz")).unwrap();
    case(&d, &["convert", "q.xyz", "link.xyz", "--decimals", "1"], 2, &[refuse]);
    case(&d, &["convert", "q.xyz", "hard.xyz", "--decimals", "1"], 2, &[refuse]);
    case(&d, &["convert", "link.xyz", "./q.xyz", "--decimals", "1"], 2, &[refuse]);
    assert_eq!(std::fs::read_to_string(d.join("q.xyz")).unwrap(), Q);
    // A different file is written as usual.
    assert!(run(&["convert", "q.xyz", "sub/../r.xyz", "--decimals", "1"], &d).status.success());
    assert!(d.join("r.xyz").is_file());
}

#[test]
fn decimal_commas_are_read_right_or_refused_when_ambiguous() {
    let d = scratch("robustness", "commas");
    std::fs::write(d.join("dc.csv"), "x;y;z\n500009,6944;6600009,2320;156,9091\n500010,1;6600011;157,5\n").unwrap();
    let o = case(&d, &["convert", "dc.csv", "out.xyz"], 0, &[]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read_to_string(d.join("out.xyz")).unwrap(),
        "500009.6944 6600009.2320 156.9091\n500010.1000 6600011.0000 157.5000\n"
    );
    // The same numbers with spaces and no header: commas could be separators (6 columns) or decimals (3).
    std::fs::write(d.join("amb.xyz"), "500009,6944 6600009,2320 156,9091\n").unwrap();
    case(&d, &["info", "amb.xyz"], 2, &["amb.xyz:1: ambiguous commas", "6 columns", "decimal commas 3"]);
    // With a header naming three columns, the decimal reading is the one that fits.
    std::fs::write(d.join("named.xyz"), "x y z\n500009,6944 6600009,2320 156,9091\n").unwrap();
    let o = case(&d, &["info", "--json", "--no-spacing", "named.xyz"], 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["bounds"]["min"][0].as_f64().unwrap(), 500009.6944);
    // `1, 2, 3` is comma-and-space separated, not decimal commas.
    std::fs::write(d.join("spaced.csv"), "1.5, 2.5, 3.5\n4, 5, 6\n").unwrap();
    case(&d, &["info", "--no-spacing", "spaced.csv"], 0, &[]);
    // A header naming x y z over a different number of columns is refused, not assigned by position.
    std::fs::write(d.join("mismatch.csv"), "x,y,z\n1 2 3 4\n").unwrap();
    case(
        &d,
        &["info", "mismatch.csv"],
        2,
        &["mismatch.csv:2: the header names 3 columns (x y z) but this first data line has 4"],
    );
}

#[test]
fn byte_order_marks_empty_and_random_files() {
    let d = scratch("robustness", "text");
    std::fs::write(d.join("bom.xyz"), [&b"\xEF\xBB\xBFx y z intensity\n"[..], b"1 2 3 10\n4 5 6 20\n"].concat())
        .unwrap();
    let o = case(&d, &["info", "--json", "--no-spacing", "bom.xyz"], 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["points"], 2);
    assert_eq!(v[0]["attributes"]["intensity"], true, "the header after the BOM names the columns");
    std::fs::write(d.join("bom2.xyz"), [&b"\xEF\xBB\xBF"[..], b"1 2 3\n4 5 6\n"].concat()).unwrap();
    let o = case(&d, &["info", "--json", "--no-spacing", "bom2.xyz"], 0, &[]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["points"], 2, "the first row after a BOM is data");
    std::fs::write(d.join("empty.xyz"), "").unwrap();
    case(&d, &["info", "empty.xyz"], 2, &["empty.xyz: no data line"]);
    let mut rng = Rng(7);
    let noise: Vec<u8> = (0..4096).map(|_| rng.u64() as u8).collect();
    std::fs::write(d.join("noise.xyz"), noise).unwrap();
    case(&d, &["info", "noise.xyz"], 2, &["noise.xyz"]);
}

#[test]
fn folders_named_like_clouds_are_errors() {
    let d = scratch("robustness", "folders");
    std::fs::create_dir_all(d.join("seg/girder.ply")).unwrap();
    case(&d, &["info", "seg/girder.ply"], 2, &["seg/girder.ply: is a folder, not a point-cloud file"]);
    case(&d, &["fit", "--segmented", "seg", "--out", "e.json"], 2, &["girder.ply: is a folder"]);
    assert!(!d.join("e.json").exists());
}

/// A LAS 1.2 file with the given transforms and raw records, written by the `las` crate (header bounds
/// computed by it).
fn las_with(path: &Path, scale: f64, offsets: [f64; 3], raws: &[[i32; 3]]) {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    let t = |offset| las::Transform { scale, offset };
    b.transforms =
        las::Vector { x: t(offsets[0]), y: t(offsets[1]), z: las::Transform { scale: 0.001, offset: offsets[2] } };
    let mut w = las::Writer::from_path(path, b.into_header().unwrap()).unwrap();
    for r in raws {
        let tr = *w.header().transforms();
        w.write_point(las::Point {
            x: tr.x.direct(r[0]),
            y: tr.y.direct(r[1]),
            z: tr.z.direct(r[2]),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

#[test]
fn geographic_and_zero_scale_las_are_refused() {
    let d = scratch("robustness", "las");
    // Oslo in degrees at 1e-7°: read as metres it would be quantised to 10 µm (1e-5°, ~0.5 m).
    las_with(
        &d.join("geo.las"),
        1e-7,
        [0.0; 3],
        &[[107_500_000, 599_100_000, 10_000], [107_500_123, 599_100_456, 10_500]],
    );
    case(&d, &["info", "geo.las"], 2, &["geo.las: header: coordinates look geographic", "reproject"]);
    las_with(&d.join("zero.las"), 0.001, [500000.0, 6600000.0, 0.0], &[[1, 2, 3], [4, 5, 6]]);
    let mut bytes = std::fs::read(d.join("zero.las")).unwrap();
    // The x scale factor: f64 at byte 131 of the public header block.
    bytes[131..139].copy_from_slice(&0f64.to_le_bytes());
    std::fs::write(d.join("zero.las"), bytes).unwrap();
    case(&d, &["info", "zero.las"], 2, &["zero.las: header: x scale factor 0", "finite, non-zero"]);
}

/// Found by fuzzing (scripts/fuzz las): a scale of 10⁵ m a unit made the exact integer path multiply a
/// raw i32 by 10¹⁰ quanta, which overflows i64 (a panic in debug builds, a wrapped coordinate in release).
#[test]
fn a_huge_scale_las_is_refused_without_overflow() {
    let d = scratch("robustness", "las-scale");
    las_with(&d.join("huge.las"), 0.001, [0.0; 3], &[[i32::MAX, 1, 2], [i32::MIN, 3, 4]]);
    let mut bytes = std::fs::read(d.join("huge.las")).unwrap();
    // The x scale factor: f64 at byte 131 of the public header block.
    bytes[131..139].copy_from_slice(&1.0e5f64.to_le_bytes());
    std::fs::write(d.join("huge.las"), bytes).unwrap();
    case(&d, &["info", "huge.las"], 2, &["huge.las: point 0: coordinates", "split the file"]);
}

/// Found by fuzzing (scripts/fuzz laz): a LAZ file of five points whose fixed chunk size was corrupted to
/// 4 × 10⁹ points made the laz crate's parallel decompressor ask for a buffer of the whole chunk (80 GB),
/// and the process aborted. Its points are one chunk whatever the chunk size, so they read as they are.
#[test]
fn a_laz_chunk_size_beyond_its_points_reads_without_a_huge_allocation() {
    let d = scratch("robustness", "laz-chunk");
    las_with(
        &d.join("five.las"),
        0.001,
        [500000.0, 6600000.0, 0.0],
        &[[1, 2, 3], [4, 5, 6], [7, 8, 9], [9, 8, 7], [6, 5, 4]],
    );
    case(&d, &["convert", "five.las", "five.laz"], 0, &[]);
    let mut bytes = std::fs::read(d.join("five.laz")).unwrap();
    // The LASzip VLR: its user id follows 2 reserved bytes; the chunk size is the u32 at byte 12 of the
    // data, which starts 54 bytes after the VLR.
    let user_id = bytes.windows(14).position(|w| w == b"laszip encoded").unwrap();
    let at = user_id - 2 + 54 + 12;
    assert_eq!(u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()), 50_000, "not the chunk size");
    bytes[at..at + 4].copy_from_slice(&4_000_000_000u32.to_le_bytes());
    std::fs::write(d.join("five.laz"), bytes).unwrap();
    let o = case(&d, &["info", "--json", "five.laz"], 0, &[]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info[0]["points"], 5, "{info}");
}

#[test]
fn config_values_out_of_range_name_the_key() {
    let d = scratch("robustness", "config");
    std::fs::write(d.join("q.xyz"), Q).unwrap();
    for (set, reason) in [
        ("fit.girder.slice_spacing=0", "below the smallest allowed value 0.001"),
        ("fit.girder.slice_spacing=nan", "must be a finite number"),
        ("fit.girder.slice_spacing=1e-9", "below the smallest allowed value"),
        ("tolerances.girder_mm=-30", "-30 is below the smallest allowed value 0.01"),
        ("segment.cell=inf", "must be a finite number"),
    ] {
        let key = set.split('=').next().unwrap();
        case(&d, &["info", "--no-spacing", "q.xyz", "--set", set], 2, &[&format!("key `{key}`"), reason]);
    }
    std::fs::write(d.join("asbuilt.toml"), "[fit.girder]\nslice_spacing = nan\n").unwrap();
    case(&d, &["info", "q.xyz"], 2, &["asbuilt.toml:2: must be a finite number", "(key `fit.girder.slice_spacing`)"]);
    std::fs::write(d.join("asbuilt.toml"), "[fit.girder]\nmin_segment_length = 5.0\nmax_segment_length = 4.0\n")
        .unwrap();
    case(&d, &["info", "q.xyz"], 2, &["asbuilt.toml:3:", "less than min_segment_length"]);
    // The ranges are in the schema `asbuilt schema config` prints.
    let o = run(&["schema", "config"], &d);
    let schema: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(schema["$defs"]["GirderFit"]["properties"]["slice_spacing"]["minimum"], 0.001, "{schema}");
}

#[test]
fn info_over_several_files_reports_each_and_failures_too() {
    let d = scratch("robustness", "info-many");
    std::fs::write(d.join("a.xyz"), Q).unwrap();
    std::fs::write(d.join("bad.xyz"), "1 2 3\n4 5 x\n").unwrap();
    let o = case(
        &d,
        &["info", "--json", "--no-spacing", "a.xyz", "bad.xyz", "a.xyz"],
        2,
        &["1 of 3 files could not be read"],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 3);
    assert_eq!(v[0]["points"], 3);
    assert_eq!(v[1]["file"], "bad.xyz");
    assert_eq!(v[1]["error"], "bad.xyz:2: malformed number `x` in column 3");
    assert_eq!(v[2]["points"], 3);
    let o = case(&d, &["info", "--no-spacing", "a.xyz", "bad.xyz"], 2, &["error: bad.xyz:2: malformed number"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("points      3"));
}

#[test]
fn a_closed_stdout_ends_the_command_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let d = scratch("robustness", "pipe");
    std::fs::write(d.join("a.xyz"), Q).unwrap();
    let mut child = bin()
        .args(["info", "a.xyz", "a.xyz", "a.xyz"])
        .current_dir(&d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.status.success() || o.status.signal() == Some(libc::SIGPIPE), "{:?} {err}", o.status);
}

#[test]
#[allow(unsafe_code)] // Command::pre_exec, to set a file-size limit in the child
fn a_full_disk_while_writing_las_is_an_error_and_leaves_nothing() {
    use std::os::unix::process::CommandExt;
    let d = scratch("robustness", "full");
    let mut text = String::new();
    let mut rng = Rng(3);
    for _ in 0..60_000 {
        text += &format!(
            "{:.4} {:.4} {:.4}\n",
            500000.0 + 50.0 * rng.f01(),
            6600000.0 + 50.0 * rng.f01(),
            100.0 + rng.f01()
        );
    }
    std::fs::write(d.join("big.xyz"), text).unwrap();
    for out in ["out.las", "out.laz", "out.ply"] {
        let before = snapshot(&d);
        let mut cmd = bin();
        cmd.args(["convert", "big.xyz", out]).current_dir(&d);
        // SAFETY: only async-signal-safe calls between fork and exec. A 64 KiB file-size limit stands in for
        // a full disk (writes past it fail with EFBIG once SIGXFSZ is ignored).
        unsafe {
            cmd.pre_exec(|| {
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                let lim = libc::rlimit { rlim_cur: 1 << 16, rlim_max: 1 << 16 };
                libc::setrlimit(libc::RLIMIT_FSIZE, &lim);
                Ok(())
            });
        }
        let o = cmd.output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{out}: {err}");
        assert!(err.contains(out) && !err.contains("panicked"), "{out}: {err}");
        assert_eq!(snapshot(&d), before, "{out}: nothing written, nothing left behind");
    }
}

#[test]
fn a_failing_export_leaves_every_earlier_output_as_it_was() {
    let d = scratch("robustness", "transaction");
    let elements = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json");
    std::fs::copy(&elements, d.join("e.json")).unwrap();
    std::fs::write(d.join("m.ifc"), "old model\n").unwrap();
    std::fs::create_dir(d.join("m.glb")).unwrap();
    case(
        &d,
        &["export", "--elements", "e.json", "--out", "m.ifc", "--out", "m.usda", "--out", "m.glb"],
        2,
        &["m.glb is a folder"],
    );
    assert_eq!(std::fs::read_to_string(d.join("m.ifc")).unwrap(), "old model\n");
    assert!(!d.join("m.usda").exists(), "the usda written before the failure was not moved in");
    // The same export to files succeeds and writes all three.
    std::fs::remove_dir(d.join("m.glb")).unwrap();
    assert!(
        run(&["export", "--elements", "e.json", "--out", "m.ifc", "--out", "m.usda", "--out", "m.glb"], &d)
            .status
            .success()
    );
    assert!(std::fs::read_to_string(d.join("m.ifc")).unwrap().starts_with("ISO-10303-21;"));
    assert!(d.join("m.usda").is_file() && d.join("m.glb").is_file());
}

#[test]
fn stale_partial_files_of_a_killed_run_are_cleaned_by_the_next() {
    let d = scratch("robustness", "stale");
    std::fs::write(d.join("q.xyz"), Q).unwrap();
    // What a SIGKILLed convert leaves: its half-written temporary file, under a PID no process has.
    std::fs::write(d.join(".out.ply.4194305.partial"), "half").unwrap();
    assert!(run(&["convert", "q.xyz", "out.ply"], &d).status.success());
    assert!(!d.join(".out.ply.4194305.partial").exists());
    assert!(d.join("out.ply").is_file());
}

#[test]
fn a_zero_axis_direction_in_elements_json_is_named_not_exported() {
    let d = scratch("robustness", "zero-axis");
    let elements = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(elements).unwrap()).unwrap();
    v["elements"][0]["geometry"]["axis"]["direction"] = serde_json::json!([0.0, 0.0, 0.0]);
    std::fs::write(d.join("e.json"), serde_json::to_string_pretty(&v).unwrap()).unwrap();
    case(
        &d,
        &["export", "--elements", "e.json", "--out", "m.ifc"],
        2,
        &["e.json: key `elements[0].geometry.axis.direction`: the axis direction [0.0, 0.0, 0.0] has no length"],
    );
    assert!(!d.join("m.ifc").exists());
}
