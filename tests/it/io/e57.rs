//! E57 reading through the public API, on files written here with the `e57` crate's writer.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::cloud::io::{ReadOptions, read};
use e57::{E57Writer, Quaternion, Record, RecordValue, Transform, Translation};
use std::f64::consts::PI;
use std::path::Path;

use crate::common;
use common::{Rng, scratch};

type Mat = [[f64; 3]; 3];

fn rot_z(a: f64) -> Mat {
    [[a.cos(), -a.sin(), 0.0], [a.sin(), a.cos(), 0.0], [0.0, 0.0, 1.0]]
}
fn rot_x(a: f64) -> Mat {
    [[1.0, 0.0, 0.0], [0.0, a.cos(), -a.sin()], [0.0, a.sin(), a.cos()]]
}
fn mul(a: Mat, b: Mat) -> Mat {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}
/// `r · p + t`, the independent world position of a scanner-frame point.
fn place(r: Mat, t: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])
}

const T_A: [f64; 3] = [500000.0, 6600000.0, 100.0];
const T_B: [f64; 3] = [500020.5, 6600010.25, 101.5];

/// What the fixture should read back as.
struct Truth {
    world: Vec<[f64; 3]>,
    /// Raw intensity (0–65535) and 8-bit colour of scan A's valid points.
    intensity: Vec<u16>,
    rgb: Vec<[u8; 3]>,
}

/// Scan A: Cartesian with intensity and colour, rotated 30° about z and moved to `T_A`; every 7th point
/// invalid, every 11th direction-only. Scan B: spherical without attributes, rotated 120° about z after 5°
/// about x and moved to `T_B`; every 5th point direction-only, every 13th invalid.
fn write_fixture(path: &Path) -> Truth {
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let mut truth = Truth { world: Vec::new(), intensity: Vec::new(), rgb: Vec::new() };
    let mut w = E57Writer::from_file(path, "asbuilt-test-file").unwrap();

    let proto_a = vec![
        Record::CARTESIAN_X_F64,
        Record::CARTESIAN_Y_F64,
        Record::CARTESIAN_Z_F64,
        Record::CARTESIAN_INVALID_STATE,
        Record::INTENSITY_U16,
        Record::COLOR_RED_U8,
        Record::COLOR_GREEN_U8,
        Record::COLOR_BLUE_U8,
    ];
    let mut a = w.add_pointcloud("scan-a", proto_a).unwrap();
    let half = 15f64.to_radians();
    a.set_transform(Some(Transform {
        rotation: Quaternion { w: half.cos(), x: 0.0, y: 0.0, z: half.sin() },
        translation: Translation { x: T_A[0], y: T_A[1], z: T_A[2] },
    }));
    let r_a = rot_z(30f64.to_radians());
    for i in 0..400 {
        let state = if i % 7 == 3 {
            2
        } else if i % 11 == 5 {
            1
        } else {
            0
        };
        let p = if state == 2 {
            [1e9, -1e9, 1e9]
        } else {
            [rng.range(-30.0, 30.0), rng.range(-30.0, 30.0), rng.range(-5.0, 5.0)]
        };
        let intensity = (rng.u64() % 65536) as u16;
        let rgb = [rng.u64() as u8, rng.u64() as u8, rng.u64() as u8];
        if state == 0 {
            truth.world.push(place(r_a, T_A, p));
            truth.intensity.push(intensity);
            truth.rgb.push(rgb);
        }
        let mut values: Vec<RecordValue> = p.iter().map(|&v| RecordValue::Double(v)).collect();
        values.push(RecordValue::Integer(state));
        values.push(RecordValue::Integer(intensity as i64));
        values.extend(rgb.iter().map(|&c| RecordValue::Integer(c as i64)));
        a.add_point(values).unwrap();
    }
    a.finalize().unwrap();

    let proto_b = vec![
        Record::SPHERICAL_RANGE_F64,
        Record::SPHERICAL_AZIMUTH_F64,
        Record::SPHERICAL_ELEVATION_F64,
        Record::SPHERICAL_INVALID_STATE,
    ];
    let mut b = w.add_pointcloud("scan-b", proto_b).unwrap();
    let (hz, hx) = (60f64.to_radians(), 2.5f64.to_radians());
    // q = q_z(120°) · q_x(5°), multiplied out by hand.
    b.set_transform(Some(Transform {
        rotation: Quaternion {
            w: hz.cos() * hx.cos(),
            x: hz.cos() * hx.sin(),
            y: hz.sin() * hx.sin(),
            z: hx.cos() * hz.sin(),
        },
        translation: Translation { x: T_B[0], y: T_B[1], z: T_B[2] },
    }));
    let r_b = mul(rot_z(120f64.to_radians()), rot_x(5f64.to_radians()));
    for i in 0..300 {
        let state = if i % 5 == 2 {
            1
        } else if i % 13 == 7 {
            2
        } else {
            0
        };
        let (range, az, el) = (rng.range(2.0, 60.0), rng.range(-PI, PI), rng.range(-0.5, 0.8));
        if state == 0 {
            let local = [range * el.cos() * az.cos(), range * el.cos() * az.sin(), range * el.sin()];
            truth.world.push(place(r_b, T_B, local));
        }
        let values = vec![
            RecordValue::Double(range),
            RecordValue::Double(az),
            RecordValue::Double(el),
            RecordValue::Integer(state),
        ];
        b.add_point(values).unwrap();
    }
    b.finalize().unwrap();
    w.finalize().unwrap();
    truth
}

#[test]
fn two_posed_scans_cartesian_and_spherical_read_in_world_coordinates() {
    let dir = scratch("io-e57", "two-scans");
    let path = dir.join("site.e57");
    let truth = write_fixture(&path);
    let c = read(&path, &ReadOptions::default()).unwrap();
    // 400 − 58 invalid − 30 direction-only (the 11th not already 7th) and 300 − 60 − 19.
    assert_eq!(truth.world.len(), 312 + 222);
    assert_eq!(c.len(), truth.world.len());
    assert_eq!(c.frame().origin(), T_A);
    let mut worst = 0f64;
    for (i, t) in truth.world.iter().enumerate() {
        let w = c.world(i);
        for k in 0..3 {
            worst = worst.max((w[k] - t[k]).abs());
        }
    }
    assert!(worst < 1e-5, "worst deviation {worst} m");
    // Scan A's attributes, normalised; scan B has none and is filled with zeros.
    let n_a = truth.intensity.len();
    let intensity = c.intensity().unwrap();
    for (i, &raw) in truth.intensity.iter().enumerate() {
        assert!((intensity[i] - raw as f32 / 65535.0).abs() < 1e-6, "point {i}: {} vs {raw}", intensity[i]);
    }
    assert!(intensity[n_a..].iter().all(|&v| v == 0.0));
    let rgb = c.rgb().unwrap();
    for (i, col) in truth.rgb.iter().enumerate() {
        assert_eq!(rgb[i], col.map(|v| v as u16 * 257), "point {i}");
    }
    assert!(rgb[n_a..].iter().all(|&v| v == [0; 3]));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn corrupt_and_foreign_files_give_clean_errors() {
    let dir = scratch("io-e57", "corrupt");
    let path = dir.join("site.e57");
    write_fixture(&path);
    let good = std::fs::read(&path).unwrap();

    // A flipped byte in the point data: the page checksum catches it.
    let mut bad = good.clone();
    bad[1500] ^= 0x5a;
    let broken = dir.join("broken.e57");
    std::fs::write(&broken, &bad).unwrap();
    let e = read(&broken, &ReadOptions::default()).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}: scan 0: Failed to read E57: Failed to read data packet buffers: Detected invalid checksum \
             (expected: [215, 10, 34, 196], actual: [156, 22, 193, 229]) for page 1",
            broken.display()
        )
    );

    // Cut in half: the file size no longer fits the page layout.
    let cut = dir.join("cut.e57");
    let len = good.len() / 2 + 3;
    std::fs::write(&cut, &good[..len]).unwrap();
    assert_eq!(
        read(&cut, &ReadOptions::default()).unwrap_err().to_string(),
        format!(
            "{}: not a readable E57 file: Failed to read E57: Failed creating paged CRC reader: File appears to be \
             truncated: file size {len} is not a multiple of the page size 1024",
            cut.display()
        )
    );
    // Cut on a page boundary: the XML section is gone.
    std::fs::write(&cut, &good[..4096]).unwrap();
    assert_eq!(
        read(&cut, &ReadOptions::default()).unwrap_err().to_string(),
        format!(
            "{}: not a readable E57 file: Failed to read E57: File appears to be truncated: cannot seek to XML section \
             at offset 19200: File appears to be truncated: offset 19200 is behind end of file",
            cut.display()
        )
    );

    let text = dir.join("text.e57");
    std::fs::write(&text, "1 2 3\n".repeat(200)).unwrap();
    assert_eq!(
        read(&text, &ReadOptions::default()).unwrap_err().to_string(),
        format!(
            "{}: not a readable E57 file: Invalid E57 content: Found unsupported signature in header",
            text.display()
        )
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_scan_without_pose_is_framed_at_its_first_point() {
    let dir = scratch("io-e57", "no-pose");
    let path = dir.join("world.e57");
    let pts = [[512345.6789, 6612345.6789, 250.1234], [512350.0, 6612340.5, 251.0]];
    let mut w = E57Writer::from_file(&path, "asbuilt-test-no-pose").unwrap();
    let mut s = w
        .add_pointcloud("scan", vec![Record::CARTESIAN_X_F64, Record::CARTESIAN_Y_F64, Record::CARTESIAN_Z_F64])
        .unwrap();
    for p in pts {
        s.add_point(p.iter().map(|&v| RecordValue::Double(v)).collect()).unwrap();
    }
    s.finalize().unwrap();
    w.finalize().unwrap();
    let c = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!(c.frame().origin(), [512346.0, 6612346.0, 250.0]);
    assert_eq!(c.world(0), pts[0]);
    assert_eq!(c.world(1), pts[1]);
    assert!(c.intensity().is_none() && c.rgb().is_none());
    std::fs::remove_dir_all(dir).unwrap();
}

/// A scan of no points (the writer leaves its binary section void) reads as 0 points, as libE57Format
/// reads it, and does not stop the other scans of the file from being read.
#[test]
fn a_zero_point_scan_reads_as_no_points() {
    let dir = scratch("io-e57", "zero");
    let path = dir.join("zero.e57");
    let proto = || vec![Record::CARTESIAN_X_F64, Record::CARTESIAN_Y_F64, Record::CARTESIAN_Z_F64];
    let mut w = E57Writer::from_file(&path, "asbuilt-test-zero").unwrap();
    w.add_pointcloud("empty", proto()).unwrap().finalize().unwrap();
    let mut s = w.add_pointcloud("one", proto()).unwrap();
    s.add_point([512345.6789, 6612345.6789, 250.1234].iter().map(|&v| RecordValue::Double(v)).collect()).unwrap();
    s.finalize().unwrap();
    w.finalize().unwrap();
    let c = read(&path, &ReadOptions::default()).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c.world(0), [512345.6789, 6612345.6789, 250.1234]);
    let only = dir.join("only-empty.e57");
    let mut w = E57Writer::from_file(&only, "asbuilt-test-zero").unwrap();
    w.add_pointcloud("empty", proto()).unwrap().finalize().unwrap();
    w.finalize().unwrap();
    assert_eq!(read(&only, &ReadOptions::default()).unwrap().len(), 0);
    std::fs::remove_dir_all(dir).unwrap();
}
