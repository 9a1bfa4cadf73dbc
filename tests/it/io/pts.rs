//! Leica PTS and PTX reading through the public API, on real files in a temporary folder.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::cloud::io::{ReadOptions, read};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::common;
use common::scratch;

fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn load(path: &Path) -> asbuilt::Result<PointCloud> {
    read(path, &ReadOptions::default())
}

#[test]
fn pts_with_colours() {
    let dir = scratch("io-pts", "colours");
    let p = write_file(
        &dir,
        "c.pts",
        "3\n512345.6789 6612345.6789 250.1234 -2048 255 0 10\n\
         512346.0001 6612344.5 251 2047 1 2 3\n512340 6612350 249.75 0 0 0 0\n",
    );
    let c = load(&p).unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(c.world(0), [512345.6789, 6612345.6789, 250.1234]);
    assert_eq!(c.world(1), [512346.0001, 6612344.5, 251.0]);
    assert_eq!(c.intensity().unwrap(), &[-2048.0, 2047.0, 0.0]);
    assert_eq!(c.rgb().unwrap(), &[[65535, 0, 2570], [257, 514, 771], [0, 0, 0]]);
}

#[test]
fn pts_without_colours_and_plain_xyz() {
    let dir = scratch("io-pts", "plain");
    let c = load(&write_file(&dir, "i.pts", "2\r\n1.5 2.5 3.5 -12\r\n4 5 6 100\r\n")).unwrap();
    assert_eq!(c.world(1), [4.0, 5.0, 6.0]);
    assert_eq!(c.intensity().unwrap(), &[-12.0, 100.0]);
    assert!(c.rgb().is_none());
    let c = load(&write_file(&dir, "xyz.pts", "2\n1 2 3\n4 5 6\n")).unwrap();
    assert_eq!((c.len(), c.intensity()), (2, None));
    let c = load(&write_file(&dir, "comma.pts", "1\n1.25,2,3,-7\n")).unwrap();
    assert_eq!((c.world(0), c.intensity().unwrap()), ([1.25, 2.0, 3.0], &[-7.0][..]));
}

#[test]
fn pts_count_mismatch() {
    let dir = scratch("io-pts", "mismatch");
    let p = write_file(&dir, "short.pts", "5\n1 2 3 0\n4 5 6 0\n");
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!(
            "{}: the count line claims 5 points but only 2 follow before the end of the file: truncated",
            dir.join("short.pts:1").display()
        )
    );
    // More points than claimed is only a warning: all are read.
    let c = load(&write_file(&dir, "long.pts", "1\n1 2 3 0\n4 5 6 0\n")).unwrap();
    assert_eq!(c.len(), 2);
    let p = write_file(&dir, "bad.pts", "2\n1 2 3 0\n4 five 6 0\n");
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!("{}: malformed number `five` in column 2", dir.join("bad.pts:3").display())
    );
}

#[test]
fn pts_concatenated_blocks_keep_line_numbers_and_attributes() {
    let dir = scratch("io-pts", "blocks");
    let c = load(&write_file(
        &dir,
        "b.pts",
        "2\n500000 6600000 10 1\n500001 6600001 11 2\n1\n500002.5 6600002.5 12 3 10 20 30\n",
    ))
    .unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(c.world(2), [500002.5, 6600002.5, 12.0]);
    assert_eq!(c.intensity().unwrap(), &[1.0, 2.0, 3.0]);
    assert_eq!(c.rgb().unwrap()[2], [2570, 5140, 7710]);
    let p = write_file(&dir, "e.pts", "1\n1 2 3 4\n2\n1 2 3 4\n1 2 x 4\n");
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!("{}: malformed number `x` in column 3", dir.join("e.pts:5").display())
    );
}

/// Rotation about z by `deg` degrees applied to a column vector, then translation: the independent model.
fn pose_world(deg: f64, t: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * p[0] - s * p[1] + t[0], s * p[0] + c * p[1] + t[1], p[2] + t[2]]
}

/// A PTX scan as Leica writes it: the rotation transposed (row vectors) with the translation in the last row.
fn ptx_scan(out: &mut String, deg: f64, t: [f64; 3], cols: usize, rows: usize, lines: &[String]) {
    let (s, c) = deg.to_radians().sin_cos();
    writeln!(out, "{cols}\n{rows}").unwrap();
    writeln!(out, "{} {} {}", t[0], t[1], t[2]).unwrap();
    writeln!(out, "{c} {s} 0\n{} {c} 0\n0 0 1", -s).unwrap();
    writeln!(out, "{c} {s} 0 0\n{} {c} 0 0\n0 0 1 0\n{} {} {} 1", -s, t[0], t[1], t[2]).unwrap();
    for l in lines {
        writeln!(out, "{l}").unwrap();
    }
}

/// Scanner-frame points on a grid, with every fifth cell a missing return.
fn scan_lines(seed: u64, n: usize, rgb: bool) -> (Vec<String>, Vec<[f64; 3]>) {
    let mut lines = Vec::new();
    let mut kept = Vec::new();
    for i in 0..n {
        if i % 5 == 3 {
            lines.push(if rgb { "0 0 0 0.5 0 0 0".into() } else { "0 0 0 0.500000".into() });
            continue;
        }
        let k = (i as u64 * 7919 + seed) % 10007;
        let p = [(k % 97) as f64 * 0.3127 - 15.0, (k % 89) as f64 * 0.2213 - 9.0, (k % 13) as f64 * 0.517 - 2.0];
        let int = (k % 100) as f64 / 100.0;
        lines.push(if rgb {
            format!("{:.6} {:.6} {:.6} {int} {} {} {}", p[0], p[1], p[2], k % 256, (k / 3) % 256, 7)
        } else {
            format!("{:.6} {:.6} {:.6} {int}", p[0], p[1], p[2])
        });
        kept.push([format!("{:.6}", p[0]), format!("{:.6}", p[1]), format!("{:.6}", p[2])].map(|s| s.parse().unwrap()));
    }
    (lines, kept)
}

#[test]
fn ptx_two_scans_with_poses_in_world_coordinates() {
    let dir = scratch("io-pts", "ptx");
    let poses = [(30.0, [500000.0, 6600000.0, 100.0]), (-47.5, [500012.345, 6600021.5, 101.25])];
    let mut text = String::new();
    let mut expected = Vec::new();
    for (s, &(deg, t)) in poses.iter().enumerate() {
        let (lines, kept) = scan_lines(s as u64 + 1, 4 * 25, s == 1);
        ptx_scan(&mut text, deg, t, 4, 25, &lines);
        expected.extend(kept.iter().map(|&p| pose_world(deg, t, p)));
    }
    let c = load(&write_file(&dir, "two.ptx", &text)).unwrap();
    assert_eq!(c.len(), 2 * 80, "missing returns are dropped");
    // The frame: the first returned point rounded to whole metres.
    assert_eq!(c.frame().origin(), expected[0].map(f64::round));
    for (i, e) in expected.iter().enumerate() {
        let w = c.world(i);
        for k in 0..3 {
            assert!((w[k] - e[k]).abs() <= 1e-5, "point {i} axis {k}: {} vs {}", w[k], e[k]);
        }
    }
    // The first scan has no colour: zeros; the second has 8-bit colour scaled to 16 bit.
    let rgb = c.rgb().unwrap();
    assert_eq!(rgb[0], [0, 0, 0]);
    assert_eq!(rgb[80][2], 7 * 257);
    assert!(c.intensity().unwrap().iter().all(|&v| (0.0..1.0).contains(&v)));
}

#[test]
fn ptx_errors_name_the_line() {
    let dir = scratch("io-pts", "ptx_errors");
    let (lines, _) = scan_lines(1, 9, false);
    let mut text = String::new();
    ptx_scan(&mut text, 30.0, [500000.0, 6600000.0, 100.0], 3, 3, &lines[..5]);
    let p = write_file(&dir, "short.ptx", &text);
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!(
            "{}: the scan claims 3 × 3 = 9 points but only 5 lines remain: truncated",
            dir.join("short.ptx:1").display()
        )
    );
    let mut text = String::new();
    ptx_scan(&mut text, 0.0, [1.0, 2.0, 3.0], 3, 3, &lines);
    let text = text.replacen("1 2 3 1\n", "1 2 3\n", 1);
    let p = write_file(&dir, "header.ptx", &text);
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!(
            "{}: expected 4 numbers (row 4 of the transformation matrix), found `1 2 3`",
            dir.join("header.ptx:10").display()
        )
    );
    let mut text = String::new();
    ptx_scan(&mut text, 0.0, [1.0, 2.0, 3.0], 3, 3, &lines);
    let text = text.replacen(&lines[4], "1 2 nan 0.5", 1);
    let p = write_file(&dir, "nan.ptx", &text);
    assert_eq!(
        load(&p).unwrap_err().to_string(),
        format!("{}: not a finite number `nan` in column 3", dir.join("nan.ptx:15").display())
    );
}

/// A scan whose points lie far from its scanner position (here a pose in another frame: scanner at the
/// origin, points in projected coordinates) is read when the points themselves spread little: the frame
/// comes from the first returned point, not the scanner position.
#[test]
fn ptx_points_far_from_the_scanner_are_read() {
    let dir = scratch("io-pts", "ptx-far");
    let path = dir.join("far.ptx");
    let text = "1\n3\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n\
                0 0 0 0.5\n512345.6789 6612345.6789 250.1234 0.5\n512346.6789 6612344.6789 251.1234 0.25\n";
    std::fs::write(&path, text).unwrap();
    let c = asbuilt::cloud::io::read(&path, &asbuilt::cloud::io::ReadOptions::default()).unwrap();
    assert_eq!(c.len(), 2, "the 0 0 0 cell is no return");
    let w = c.world(1);
    for (k, want) in [512346.6789, 6612344.6789, 251.1234].iter().enumerate() {
        assert!((w[k] - want).abs() < 6e-6, "axis {k}: {}", w[k]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
