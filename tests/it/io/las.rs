//! LAS / LAZ reading and writing through the public API, on files generated here.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::cloud::PointCloud;
use asbuilt::cloud::io::{ReadOptions, WriteOptions, read, write};
use std::path::{Path, PathBuf};

use crate::common;
use common::{Rng, scratch};

const CENTRE: [f64; 3] = [512345.6789, 6612345.6789, 250.1234];

/// The anchor point plus `n` random points within ±60 m (±8 m vertically), with attributes.
fn projected_cloud(n: usize, max_label: u64) -> (Vec<[f64; 3]>, PointCloud) {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut pts = vec![CENTRE];
    for _ in 0..n {
        pts.push([CENTRE[0] + 60.0 * rng.signed(), CENTRE[1] + 60.0 * rng.signed(), CENTRE[2] + 8.0 * rng.signed()]);
    }
    let mut cloud = PointCloud::from_world(&pts).unwrap();
    let m = pts.len();
    cloud.set_intensity((0..m).map(|_| (rng.u64() % 65536) as f32).collect());
    cloud.set_rgb((0..m).map(|_| [rng.u64() as u16, rng.u64() as u16, rng.u64() as u16]).collect());
    cloud.set_label((0..m).map(|_| (1 + rng.u64() % max_label) as u8).collect());
    (pts, cloud)
}

fn read_default(path: &Path) -> asbuilt::error::Result<PointCloud> {
    read(path, &ReadOptions::default())
}

fn assert_same_cloud(truth: &[[f64; 3]], written: &PointCloud, back: &PointCloud) {
    assert_eq!(back.len(), truth.len());
    for (i, p) in truth.iter().enumerate() {
        let w = back.world(i);
        for k in 0..3 {
            assert!((w[k] - p[k]).abs() < 1e-5, "point {i} axis {k}: {} vs {}", w[k], p[k]);
        }
        // The cloud's own quanta survive exactly (scale 10 µm, offset = frame origin).
        assert_eq!(back.world_quanta(i), written.world_quanta(i), "point {i}");
    }
    assert_eq!(back.intensity(), written.intensity());
    assert_eq!(back.rgb(), written.rgb());
    assert_eq!(back.label(), written.label());
}

fn round_trip(ext: &str) {
    let dir = scratch("io-las", &format!("round-trip-{ext}"));
    let (truth, cloud) = projected_cloud(3000, 31);
    let path = dir.join(format!("cloud.{ext}"));
    write(&path, &cloud, &WriteOptions::default()).unwrap();
    let back = read_default(&path).unwrap();
    assert_same_cloud(&truth, &cloud, &back);
    // Origin: the header bounds centre rounded to whole metres, near the anchor.
    let o = back.frame().origin();
    for k in 0..3 {
        assert_eq!(o[k], o[k].round());
        assert!((o[k] - CENTRE[k]).abs() < 61.0);
    }
    let reader = las::Reader::from_path(&path).unwrap();
    let h = reader.header();
    assert_eq!(h.version(), las::Version::new(1, 4));
    assert_eq!(h.point_format().to_u8().unwrap() & 0x3f, 2);
    assert_eq!(h.point_format().is_compressed, ext == "laz");
    assert_eq!(h.generating_software(), format!("asbuilt {}", env!("CARGO_PKG_VERSION")));
    assert!(h.date().is_none());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn las_round_trip_keeps_projected_coordinates_and_attributes() {
    round_trip("las");
}

#[test]
fn laz_round_trip_keeps_projected_coordinates_and_attributes() {
    round_trip("laz");
}

#[test]
fn labels_above_31_are_written_as_point_format_7() {
    let dir = scratch("io-las", "format7");
    let (truth, cloud) = projected_cloud(500, 200);
    assert!(cloud.label().unwrap().iter().any(|&l| l > 31));
    let path = dir.join("classes.las");
    write(&path, &cloud, &WriteOptions::default()).unwrap();
    assert_eq!(las::Reader::from_path(&path).unwrap().header().point_format().to_u8().unwrap(), 7);
    assert_same_cloud(&truth, &cloud, &read_default(&path).unwrap());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn clouds_without_colour_or_labels_stay_without_them() {
    let dir = scratch("io-las", "plain");
    let cloud = PointCloud::from_world(&[[500000.25, 6600000.5, 100.0], [500001.0, 6600001.0, 101.0]]).unwrap();
    let path = dir.join("plain.las");
    write(&path, &cloud, &WriteOptions::default()).unwrap();
    assert_eq!(las::Reader::from_path(&path).unwrap().header().point_format().to_u8().unwrap(), 0);
    let back = read_default(&path).unwrap();
    assert_eq!(back.world(0), [500000.25, 6600000.5, 100.0]);
    assert!(back.intensity().is_none() && back.rgb().is_none() && back.label().is_none());
    for ext in ["las", "laz"] {
        let empty = dir.join(format!("empty.{ext}"));
        write(&empty, &PointCloud::empty(cloud.frame()), &WriteOptions::default()).unwrap();
        assert!(read_default(&empty).unwrap().is_empty());
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn constant_points_compress_beyond_any_ratio_and_still_read() {
    let dir = scratch("io-las", "constant");
    let n = 300_000;
    let cloud = PointCloud::from_world(&vec![[500000.5, 6600000.5, 100.25]; n]).unwrap();
    let path = dir.join("same.laz");
    write(&path, &cloud, &WriteOptions::default()).unwrap();
    let len = std::fs::metadata(&path).unwrap().len() as usize;
    assert!(n / len > 50, "{n} points in {len} bytes");
    let back = read_default(&path).unwrap();
    assert_eq!(back.len(), n);
    assert_eq!(back.world(n - 1), [500000.5, 6600000.5, 100.25]);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn writing_twice_gives_identical_bytes() {
    let dir = scratch("io-las", "identical");
    let (_, cloud) = projected_cloud(2000, 31);
    for ext in ["las", "laz"] {
        let a = dir.join(format!("a.{ext}"));
        let b = dir.join(format!("b.{ext}"));
        write(&a, &cloud, &WriteOptions::default()).unwrap();
        write(&b, &cloud, &WriteOptions::default()).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{ext}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A LAS 1.2, format 3 file written by the `las` crate with millimetre scale and a non-round offset.
fn write_las12(path: &Path, raws: &[[i32; 3]]) {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(3).unwrap();
    b.transforms = las::Vector {
        x: las::Transform { scale: 0.001, offset: 512000.5 },
        y: las::Transform { scale: 0.001, offset: 6612000.25 },
        z: las::Transform { scale: 0.001, offset: -10.0 },
    };
    let header = b.into_header().unwrap();
    let mut w = las::Writer::from_path(path, header).unwrap();
    for (i, r) in raws.iter().enumerate() {
        let t = w.header().transforms();
        let p = las::Point {
            x: t.x.direct(r[0]),
            y: t.y.direct(r[1]),
            z: t.z.direct(r[2]),
            intensity: 100 * i as u16,
            classification: las::point::Classification::Ground,
            gps_time: Some(1000.0 + i as f64),
            color: Some(las::Color::new(i as u16, 2 * i as u16, 65535)),
            ..Default::default()
        };
        w.write_point(p).unwrap();
    }
    w.close().unwrap();
}

#[test]
fn las12_with_millimetre_scale_reads_back_exactly() {
    let dir = scratch("io-las", "las12");
    let raws = [[345_678, 345_679, 260_123], [-1, 0, 1], [400_000, -300_000, 12_345], [2_000_000, 1_999_999, 0]];
    let path = dir.join("old.las");
    write_las12(&path, &raws);
    let c = read_default(&path).unwrap();
    assert_eq!(c.len(), raws.len());
    let offsets_q = [51_200_050_000i64, 661_200_025_000, -1_000_000];
    for (i, r) in raws.iter().enumerate() {
        let want = [0, 1, 2].map(|k| r[k] as i64 * 100 + offsets_q[k]);
        assert_eq!(c.world_quanta(i), want, "point {i}");
    }
    assert_eq!(c.world(0), [512346.178, 6612345.929, 250.123]);
    assert_eq!(c.intensity().unwrap(), &[0.0, 100.0, 200.0, 300.0]);
    assert_eq!(c.label().unwrap(), &[2, 2, 2, 2]);
    assert_eq!(c.rgb().unwrap()[3], [3, 6, 65535]);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn points_out_of_reach_are_named() {
    let dir = scratch("io-las", "reach");
    let path = dir.join("wide.las");
    // Bounds centre 22.5 km from the first point: the frame falls back to the first point, and the
    // third point, 45 km away, is out of reach.
    write_las12(&path, &[[0, 0, 0], [1000, 0, 0], [45_000_000, 0, 0]]);
    assert_eq!(
        read_default(&path).unwrap_err().to_string(),
        format!(
            "{}: point 2: coordinates (557000.500, 6612000.250, -10.000) are not finite or lie more than 21475 m from \
             the cloud origin (512001, 6612000, -10); split the file",
            path.display()
        )
    );
    std::fs::remove_dir_all(dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Malformed files
// ---------------------------------------------------------------------------------------------

fn written(dir: &Path, name: &str, n: usize) -> (PathBuf, Vec<u8>) {
    let (_, cloud) = projected_cloud(n - 1, 31);
    let path = dir.join(name);
    write(&path, &cloud, &WriteOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

fn error_of(path: &Path) -> String {
    read_default(path).unwrap_err().to_string()
}

#[test]
fn truncated_las_is_refused_before_reading_points() {
    let dir = scratch("io-las", "truncated");
    let (path, bytes) = written(&dir, "cut.las", 1000);
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), offset + 1000 * 26);
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    assert_eq!(
        error_of(&path),
        format!(
            "{}: header: header claims 1000 points but the file holds at most 999 ({} bytes left, at least 26 bytes \
             each): truncated or corrupt",
            path.display(),
            1000 * 26 - 10
        )
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_header_claiming_a_trillion_points_is_refused() {
    let dir = scratch("io-las", "trillion");
    for name in ["big.las", "big.laz"] {
        let (path, mut bytes) = written(&dir, name, 100);
        // LAS 1.4: legacy count (byte 107, u32) zero, the 64-bit count at byte 247.
        bytes[107..111].copy_from_slice(&0u32.to_le_bytes());
        bytes[247..255].copy_from_slice(&1_000_000_000_000u64.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let len = bytes.len() as u64;
        let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as u64;
        let want = if name.ends_with("las") {
            format!(
                "{}: header: header claims 1000000000000 points but the file holds at most 100 ({} bytes left, at least \
                 26 bytes each): truncated or corrupt",
                path.display(),
                len - offset
            )
        } else {
            let (available, chunks) = (len - offset, (len - offset) / 20);
            format!(
                "{}: header: header claims 1000000000000 points but {available} bytes of LAZ point data hold at most {} \
                 ({chunks} chunks of 50000): truncated or corrupt",
                path.display(),
                chunks * 50000
            )
        };
        assert_eq!(error_of(&path), want);
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn truncated_or_corrupt_laz_gives_a_clean_error() {
    let dir = scratch("io-las", "truncated-laz");
    let (path, bytes) = written(&dir, "cut.laz", 200_000);
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let table = i64::from_le_bytes(bytes[offset..offset + 8].try_into().unwrap());
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_eq!(
        error_of(&path),
        format!("{}: header: LAZ chunk table offset {table} lies past the end of the file: truncated", path.display())
    );
    // A chunk table claiming 4 billion chunks: refused before the decompressor allocates the table.
    let mut huge = bytes.clone();
    let at = table as usize + 4;
    huge[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(&path, &huge).unwrap();
    let available = bytes.len() - offset;
    assert_eq!(
        error_of(&path),
        format!(
            "{}: header: LAZ chunk table claims 4294967295 chunks but {available} bytes of point data hold at most {}: corrupt",
            path.display(),
            available / 20
        )
    );
    // Garbage in the middle of the compressed points: an error naming the file, not a panic.
    let mut bad = bytes.clone();
    let mid = offset + (bytes.len() - offset) / 2;
    for (k, b) in bad[mid..mid + 4096].iter_mut().enumerate() {
        *b = (k * 7919 % 251) as u8;
    }
    std::fs::write(&path, &bad).unwrap();
    // The error names the chunk it happened in, not point 0: the garbage lies in the second half of the
    // data, past the first of the four 50 000-point chunks. (A release build's decoder may instead
    // decode garbage points, which the bounds check then names.)
    let e = error_of(&path);
    let point: u64 = e
        .strip_prefix(&format!("{}: point ", path.display()))
        .and_then(|r| r.split(':').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no point named: {e}"));
    assert!(point >= 50_000, "{e}");
    assert!(e.contains("in LAZ chunk") || e.contains("outside the header's bounds"), "{e}");
    if let Some(rest) = e.split("in LAZ chunk ").nth(1) {
        let chunk: u64 = rest.split(' ').next().unwrap().parse().unwrap();
        assert!(rest.contains(&format!("(points {}–{})", chunk * 50_000, chunk * 50_000 + 49_999)), "{e}");
        assert_eq!(point, chunk * 50_000, "{e}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_las_point_outside_the_header_bounds_is_named() {
    let dir = scratch("io-las", "bounds");
    let path = dir.join("bad.las");
    write_las12(&path, &[[0, 0, 0], [1000, 2000, 3000], [500, 500, 500]]);
    let mut bytes = std::fs::read(&path).unwrap();
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let stride = u16::from_le_bytes(bytes[105..107].try_into().unwrap()) as usize;
    // Point 2's z: 5 km higher, far outside the bounds (−10 … −7 m) but well within the frame's reach.
    let at = offset + 2 * stride + 8;
    bytes[at..at + 4].copy_from_slice(&5_000_000i32.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(
        error_of(&path),
        format!(
            "{}: point 2: coordinates (512001.000, 6612000.750, 4990.000) lie outside the header's bounds \
             (512000.500…512001.500, 6612000.250…6612002.250, -10.000…-7.000): corrupt point data, or a writer that left \
             wrong bounds",
            path.display()
        )
    );
    // A point one scale step beyond the bounds is within the tolerance (writers round the bounds).
    let mut edge = std::fs::read(&path).unwrap();
    edge[at..at + 4].copy_from_slice(&3001i32.to_le_bytes());
    std::fs::write(&path, &edge).unwrap();
    assert_eq!(read_default(&path).unwrap().len(), 3);
    std::fs::remove_dir_all(dir).unwrap();
}

/// Single-byte corruptions all over the compressed points: whatever the decoder makes of them, a cloud
/// that is returned holds no point outside the header's bounds (LAZ has no checksum: a flipped byte can
/// decode to points kilometres away, which the bounds check must catch).
#[test]
fn corrupt_laz_never_yields_points_outside_the_header_bounds() {
    let dir = scratch("io-las", "corrupt-laz");
    let (path, bytes) = written(&dir, "c.laz", 20_000);
    let offset = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
    let header = las::Reader::from_path(&path).unwrap().header().clone();
    let b = header.bounds();
    let (lo, hi) = ([b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]);
    let (mut refused, mut read) = (0, 0);
    let tries = 60;
    for k in 0..tries {
        let mut bad = bytes.clone();
        // Past the chunk-table offset (8 bytes) and the first raw point, up to the chunk table at the end.
        let at = offset + 8 + 30 + k * (bytes.len() - offset - 200) / tries;
        bad[at] ^= 0x5A;
        std::fs::write(&path, &bad).unwrap();
        match read_default(&path) {
            Ok(c) => {
                read += 1;
                for i in 0..c.len() {
                    let w = c.world(i);
                    for a in 0..3 {
                        assert!(
                            w[a] >= lo[a] - 4.1e-5 && w[a] <= hi[a] + 4.1e-5,
                            "byte {at}: point {i} axis {a} = {} outside {}…{}",
                            w[a],
                            lo[a],
                            hi[a]
                        );
                    }
                }
            }
            Err(e) => {
                refused += 1;
                let e = e.to_string();
                assert!(e.starts_with(&path.display().to_string()), "{e}");
            }
        }
    }
    assert_eq!(refused + read, tries);
    assert!(refused > 0, "no corruption was noticed at all");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn not_a_las_file_and_unknown_versions_are_named() {
    let dir = scratch("io-las", "not-las");
    let text = dir.join("text.las");
    std::fs::write(&text, "1 2 3\n4 5 6\n").unwrap();
    assert_eq!(error_of(&text), format!("{}: not a LAS/LAZ file (no `LASF` signature)", text.display()));
    let empty = dir.join("empty.las");
    std::fs::write(&empty, "").unwrap();
    assert_eq!(error_of(&empty), format!("{}: empty file, not a LAS/LAZ file", empty.display()));
    let short = dir.join("short.las");
    std::fs::write(&short, b"LASF\0\0\0\0").unwrap();
    assert_eq!(
        error_of(&short),
        format!("{}: header: file ends inside the LAS header or its records: truncated", short.display())
    );
    let (path, mut bytes) = written(&dir, "future.las", 10);
    bytes[25] = 5;
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(error_of(&path), format!("{}: header: LAS version 1.5 is not supported (1.0–1.4 are)", path.display()));
    std::fs::remove_dir_all(dir).unwrap();
}

/// Scalar fields go out as LAS 1.4 extra bytes (f32, Extra Bytes VLR) and come back bit for bit, NaN
/// included, in LAS and LAZ; the PLY prefix `scalar_` is dropped from the LAS name.
#[test]
fn scalar_fields_round_trip_as_extra_bytes() {
    let dir = scratch("io_las", "extra_bytes");
    let (_, mut cloud) = projected_cloud(3000, 31);
    let mut rng = Rng(11);
    let dev: Vec<f32> =
        (0..cloud.len()).map(|i| if i % 97 == 0 { f32::NAN } else { (0.05 * rng.signed()) as f32 }).collect();
    let other: Vec<f32> = (0..cloud.len()).map(|_| (1e6 * rng.signed()) as f32).collect();
    cloud.set_scalar("scalar_deviation", dev.clone());
    cloud.set_scalar("range", other.clone());
    for ext in ["las", "laz"] {
        let path = dir.join(format!("extra.{ext}"));
        write(&path, &cloud, &WriteOptions::default()).unwrap();
        let back = read_default(&path).unwrap();
        let names: Vec<&str> = back.scalars().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["deviation", "range"], "{ext}");
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(back.scalar("deviation").unwrap()), bits(&dev), "{ext}");
        assert_eq!(bits(back.scalar("range").unwrap()), bits(&other), "{ext}");
        assert_eq!(back.rgb(), cloud.rgb());
        assert_eq!(back.label(), cloud.label());
        assert_eq!(back.raw(), cloud.raw());
    }
}

/// A header whose VLR count claims more records than fit before the points (a writer bug) is read with
/// the records that do fit, as laspy reads it, in LAS and LAZ alike.
#[test]
fn a_vlr_count_beyond_the_point_data_is_read_as_laspy_does() {
    let dir = scratch("io-las", "vlr-count");
    for name in ["v.las", "v.laz"] {
        let (path, mut bytes) = written(&dir, name, 500);
        let good = read_default(&path).unwrap();
        let count = u32::from_le_bytes(bytes[100..104].try_into().unwrap());
        bytes[100..104].copy_from_slice(&(count + 3).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(read_default(&path).unwrap(), good, "{name}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
