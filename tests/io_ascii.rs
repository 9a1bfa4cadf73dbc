//! ASCII round trips at projected coordinates through the public API.

use asbuilt::cloud::io::{ReadOptions, WriteOptions, read, write};
use asbuilt::cloud::PointCloud;

mod common;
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
