//! ASCII files whose last line has no line end (as many exporters and hand edits leave them): the last point
//! is a point like any other. Every other fixture in the suite ends in `\n`, so a reader that only takes a
//! line once it has seen its `\n` would pass them all and silently drop one point here.

use asbuilt::PointCloud;
use asbuilt::cloud::io::{ReadOptions, read};
use std::path::Path;

use crate::common::{self, scratch};

/// Three points at projected coordinates; the last one distinct in every coordinate, so losing or
/// truncating it shows.
const PTS: [[f64; 3]; 3] =
    [[512345.6789, 6612345.6789, 250.1234], [512346.5, 6612347.25, 251.0], [512399.0001, 6612399.0002, 299.9993]];

fn lines(sep: &str) -> Vec<String> {
    PTS.iter().map(|p| format!("{}{sep}{}{sep}{}", p[0], p[1], p[2])).collect()
}

fn read_text(dir: &Path, name: &str, text: &str) -> PointCloud {
    assert!(!text.ends_with('\n'), "the fixture must end without a line end");
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn assert_all_points(c: &PointCloud, what: &str) {
    assert_eq!(c.len(), PTS.len(), "{what}: point count");
    for (i, p) in PTS.iter().enumerate() {
        let w = c.world(i);
        for k in 0..3 {
            assert!((w[k] - p[k]).abs() < 1e-6, "{what}: point {i} coordinate {k}: {} vs {}", w[k], p[k]);
        }
    }
}

#[test]
fn xyz_txt_csv_and_asc_keep_the_unterminated_last_line() {
    let d = scratch("io-final-line", "ascii");
    for (name, sep, header) in
        [("a.xyz", " ", ""), ("a.txt", "\t", ""), ("a.csv", ",", "x,y,z\n"), ("a.asc", " ", "// x y z\n")]
    {
        for eol in ["\n", "\r\n"] {
            let text = format!("{header}{}", lines(sep).join(eol));
            let c = read_text(&d, name, &text);
            assert_all_points(&c, &format!("{name} with {eol:?} line ends"));
        }
    }
    // A trailing separator or blank but no line end is still the same last point.
    let c = read_text(&d, "b.xyz", &format!("{} ", lines(" ").join("\n")));
    assert_all_points(&c, "trailing space");
}

#[test]
fn pts_keeps_the_unterminated_last_line_and_its_count_matches() {
    let d = scratch("io-final-line", "pts");
    // With intensity and colour, the count line saying 3: a dropped last line would also be a count mismatch.
    let body: Vec<String> =
        lines(" ").iter().enumerate().map(|(i, l)| format!("{l} {} 10 20 {}", -100 * i as i32, 30 + i)).collect();
    for eol in ["\n", "\r\n"] {
        let c = read_text(&d, "a.pts", &format!("3{eol}{}", body.join(eol)));
        assert_all_points(&c, &format!("pts with {eol:?} line ends"));
        assert_eq!(c.intensity().expect("pts intensity")[2], -200.0, "the last point's intensity");
        assert_eq!(c.rgb().expect("pts colours")[2], [10 * 257, 20 * 257, 32 * 257], "the last point's colour");
    }
}

#[test]
fn ptx_keeps_the_unterminated_last_grid_point() {
    let d = scratch("io-final-line", "ptx");
    // One 3 × 1 scan, scanner at the origin with the identity pose: the grid points are the world points.
    let header = "3\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
    let body: Vec<String> = lines(" ").iter().map(|l| format!("{l} 0.5")).collect();
    let c = read_text(&d, "a.ptx", &format!("{header}{}", body.join("\n")));
    assert_all_points(&c, "ptx");
}

#[test]
fn the_binary_converts_an_unterminated_file_whole() {
    let d = scratch("io-final-line", "cli");
    std::fs::write(d.join("a.xyz"), lines(" ").join("\n")).unwrap();
    common::run_ok(&["convert", "a.xyz", "b.xyz", "--decimals", "4"], &d);
    let out = std::fs::read_to_string(d.join("b.xyz")).unwrap();
    assert_eq!(out.lines().filter(|l| !l.starts_with("//")).count(), 3, "{out}");
    assert!(out.ends_with("512399.0001 6612399.0002 299.9993\n"), "{out}");
}
