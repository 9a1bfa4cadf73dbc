//! ASCII round trips at projected coordinates through the public API.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::cloud::PointCloud;
use asbuilt::cloud::io::{ReadOptions, WriteOptions, read, write};

use crate::common;
use common::{Rng, scratch};

#[test]
fn xyz_round_trip_keeps_projected_coordinates_and_attributes() {
    let dir = scratch("io-ascii", "round-trip");
    let mut rng = Rng(12345);
    let mut r = || rng.f01();
    let pts: Vec<[f64; 3]> = (0..5000)
        .map(|_| [512345.6789 + r() * 130.0 - 65.0, 6612345.6789 + r() * 33.0 - 16.0, 250.1234 - r() * 20.0])
        .collect();
    let mut c = PointCloud::from_world(&pts).unwrap();
    c.set_intensity((0..pts.len()).map(|i| i as f32 / 8.0).collect());
    c.set_rgb((0..pts.len()).map(|i| [(i % 256) as u16 * 257, 0, 65535]).collect());
    c.set_scalar("deviation", (0..pts.len()).map(|i| i as f32 * -0.001).collect());
    let path = dir.join("rt.xyz");
    write(&path, &c, &WriteOptions { format: None, decimals: 5 }).unwrap();
    let back = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!(back.len(), pts.len());
    let worst = (0..pts.len())
        .flat_map(|i| (0..3).map(move |k| (i, k)))
        .map(|(i, k)| (back.world(i)[k] - pts[i][k]).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 5.1e-6, "worst error {worst} m");
    // (assert! rather than assert_eq!: a failure should not print 5000 values)
    assert!(back.intensity() == c.intensity(), "intensity differs");
    assert!(back.rgb() == c.rgb(), "colours differ");
    let (a, b) = (back.scalar("deviation").unwrap(), c.scalar("deviation").unwrap());
    let bad = a.iter().zip(b).position(|(x, y)| x != y);
    assert!(bad.is_none(), "scalar differs at {bad:?}: {:?} vs {:?}", bad.map(|k| a[k]), bad.map(|k| b[k]));
    // Lossless at 5 decimals: a second round trip is byte-identical.
    let again = dir.join("rt2.xyz");
    write(&again, &back, &WriteOptions { format: None, decimals: 5 }).unwrap();
    let (t1, t2) = (std::fs::read_to_string(&path).unwrap(), std::fs::read_to_string(&again).unwrap());
    let diff = t1.lines().zip(t2.lines()).find(|(a, b)| a != b);
    assert!(diff.is_none() && t1.len() == t2.len(), "second round trip differs: {diff:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// One line of a million columns parses in linear time: x y z and 999 997 scalar fields. (Assigning the
/// fields one by one searched the fields so far each time: 100 000 columns took 32 s, a million would take
/// an hour.)
#[test]
fn a_million_column_line_parses_in_linear_time() {
    let dir = scratch("io-ascii", "wide");
    let n = 1_000_000;
    let mut line = String::from("500000.5 6600000.25 100.125");
    for i in 3..n {
        line.push(' ');
        line.push_str(&(i % 1000).to_string());
    }
    line.push('\n');
    let path = dir.join("wide.xyz");
    std::fs::write(&path, &line).unwrap();
    let t = std::time::Instant::now();
    let c = read(&path, &ReadOptions::default()).unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert_eq!(c.len(), 1);
    assert_eq!(c.world(0), [500000.5, 6600000.25, 100.125]);
    assert_eq!(c.scalars().len(), n - 3);
    assert_eq!(c.scalars()[0].name, "column_4");
    assert_eq!(c.scalar("column_1000000"), Some(&[999.0f32][..]));
    // Linear work is well under a second even unoptimised; the quadratic assignment was 5·10¹¹ comparisons.
    assert!(secs < 20.0, "{secs:.1} s");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn decimal_comma_files_read_the_same_as_decimal_point_files() {
    let dir = scratch("io-ascii", "decimal-comma");
    let comma = dir.join("comma.csv");
    let point = dir.join("point.xyz");
    std::fs::write(
        &comma,
        "\u{feff}x;y;z;intensity\n500009,6944;6600009,2320;156,9091;12,5\n500010;6600011,75;-0,5;3\n",
    )
    .unwrap();
    std::fs::write(&point, "x y z intensity\n500009.6944 6600009.2320 156.9091 12.5\n500010 6600011.75 -0.5 3\n")
        .unwrap();
    let a = read(&comma, &ReadOptions::default()).unwrap();
    let b = read(&point, &ReadOptions::default()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.world(1), [500010.0, 6600011.75, -0.5]);
    let _ = std::fs::remove_dir_all(&dir);
}
