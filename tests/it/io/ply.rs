//! PLY reading and writing through the public API, on real files in a temporary folder.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::cloud::io::{ReadOptions, WriteOptions, read, write};
use std::path::Path;

use crate::common;
use common::{Rng, scratch};

fn read_ply(path: &Path) -> asbuilt::Result<PointCloud> {
    read(path, &ReadOptions::default())
}

fn read_err(path: &Path) -> String {
    read_ply(path).unwrap_err().to_string()
}

/// A few thousand points scattered around a projected-coordinate position, with every attribute kind.
fn projected_cloud(n: usize, rgb16: bool) -> (Vec<[f64; 3]>, PointCloud) {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut pts = vec![[512345.6789, 6612345.6789, 250.1234]];
    while pts.len() < n {
        pts.push([
            512345.6789 + (rng.f01() - 0.5) * 100.0,
            6612345.6789 + (rng.f01() - 0.5) * 100.0,
            250.1234 + (rng.f01() - 0.5) * 20.0,
        ]);
    }
    let mut c = PointCloud::from_world(&pts).unwrap();
    c.set_intensity((0..n).map(|_| (rng.f01() * 4095.0 - 2048.0) as f32).collect());
    let channel = |rng: &mut Rng| if rgb16 { (rng.f01() * 65535.0) as u16 } else { (rng.f01() * 255.0) as u16 * 257 };
    c.set_rgb((0..n).map(|_| [channel(&mut rng), channel(&mut rng), channel(&mut rng)]).collect());
    c.set_label((0..n).map(|_| (rng.f01() * 20.0) as u8).collect());
    c.set_scalar("deviation", (0..n).map(|_| (rng.f01() - 0.5) as f32 * 0.01).collect());
    c.set_scalar("nx", (0..n).map(|_| rng.f01() as f32).collect());
    (pts, c)
}

fn assert_same_cloud(pts: &[[f64; 3]], a: &PointCloud, b: &PointCloud) {
    assert_eq!(b.len(), pts.len());
    for (i, p) in pts.iter().enumerate() {
        let w = b.world(i);
        for k in 0..3 {
            assert!((w[k] - p[k]).abs() <= 1e-5, "point {i} axis {k}: {} vs {}", w[k], p[k]);
        }
        assert_eq!(b.world_quanta(i), a.world_quanta(i), "point {i}");
    }
    assert_eq!(b.intensity(), a.intensity());
    assert_eq!(b.rgb(), a.rgb());
    assert_eq!(b.label(), a.label());
    assert_eq!(b.scalars(), a.scalars());
}

#[test]
fn round_trip_keeps_projected_coordinates_and_attributes() {
    let dir = scratch("io-ply", "round_trip");
    for rgb16 in [false, true] {
        let (pts, cloud) = projected_cloud(5000, rgb16);
        let path = dir.join(format!("cloud-{rgb16}.ply"));
        write(&path, &cloud, &WriteOptions::default()).unwrap();
        let back = read_ply(&path).unwrap();
        assert_same_cloud(&pts, &cloud, &back);
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes[..400]);
        let colour = if rgb16 { "property ushort red" } else { "property uchar red" };
        assert!(text.contains(colour), "{text}");
        assert!(text.contains(&format!("comment asbuilt {}\n", asbuilt::VERSION)), "{text}");
    }
}

#[test]
fn writing_is_byte_identical_for_the_same_cloud() {
    let dir = scratch("io-ply", "identical");
    let (_, cloud) = projected_cloud(3000, false);
    let (a, b) = (dir.join("a.ply"), dir.join("b.ply"));
    write(&a, &cloud, &WriteOptions::default()).unwrap();
    write(&b, &cloud, &WriteOptions::default()).unwrap();
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert_eq!(a, b);
    // Header + 3000 records of 3 doubles, float intensity, 3 uchar, uchar label, 2 floats.
    let header = a.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    assert_eq!(a.len() - header, 3000 * (24 + 4 + 3 + 1 + 8));
}

#[test]
fn empty_cloud_round_trips() {
    let dir = scratch("io-ply", "empty");
    let path = dir.join("empty.ply");
    write(&path, &PointCloud::from_world(&[]).unwrap(), &WriteOptions::default()).unwrap();
    assert_eq!(read_ply(&path).unwrap().len(), 0);
}

#[test]
fn hand_written_ascii_with_lists_and_extra_elements() {
    let dir = scratch("io-ply", "ascii");
    let path = dir.join("hand.ply");
    std::fs::write(
        &path,
        "ply\nformat ascii 1.0\ncomment hand written\nelement camera 1\nproperty float f\nproperty list uchar float k\n\
         element vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty list uint8 int32 ids\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float reflectance\nproperty int label\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n\
         35.0 2 0.1 0.2\n\
         512345.6789 6612345.6789 250.1234 2 7 8 255 128 0 0.75 6\n\
         512346.5 6612340.25 251 0 0 0 0 0.5 2\n\
         512344.00001 6612349.99999 249.5 1 9 1 2 3 1 26\n\
         3 0 1 2\n",
    )
    .unwrap();
    let c = read_ply(&path).unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(c.world(0), [512345.6789, 6612345.6789, 250.1234]);
    assert_eq!(c.world(1), [512346.5, 6612340.25, 251.0]);
    assert_eq!(c.world(2), [512344.00001, 6612349.99999, 249.5]);
    assert_eq!(c.rgb().unwrap(), &[[65535, 128 * 257, 0], [0, 0, 0], [257, 514, 771]]);
    assert_eq!(c.intensity().unwrap(), &[0.75, 0.5, 1.0]);
    assert_eq!(c.label().unwrap(), &[6, 2, 26]);
    assert!(c.scalars().is_empty());
}

/// Appends big-endian bytes of each value.
fn be(out: &mut Vec<u8>, f: &[f64]) {
    for v in f {
        out.extend_from_slice(&v.to_be_bytes());
    }
}

#[test]
fn binary_big_endian_built_byte_by_byte() {
    let dir = scratch("io-ply", "big_endian");
    let path = dir.join("be.ply");
    let mut b = b"ply\nformat binary_big_endian 1.0\nobj_info test\n\
        element vertex 2\nproperty double x\nproperty double y\nproperty double z\n\
        property list uchar uint16 ids\nproperty ushort red\nproperty ushort green\nproperty ushort blue\n\
        property short intensity\nproperty float nx\nproperty char offset\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        .to_vec();
    // Vertex 0: two list items.
    be(&mut b, &[500000.12345, 6600000.5, 99.25]);
    b.extend_from_slice(&[2, 0, 1, 0, 2]);
    for c in [1000u16, 2000, 65535] {
        b.extend_from_slice(&c.to_be_bytes());
    }
    b.extend_from_slice(&(-2048i16).to_be_bytes());
    b.extend_from_slice(&0.5f32.to_be_bytes());
    b.push((-3i8) as u8);
    // Vertex 1: empty list.
    be(&mut b, &[500001.0, 6600001.0, 100.0]);
    b.push(0);
    for c in [1u16, 2, 3] {
        b.extend_from_slice(&c.to_be_bytes());
    }
    b.extend_from_slice(&2047i16.to_be_bytes());
    b.extend_from_slice(&(-1.0f32).to_be_bytes());
    b.push(4);
    // The face element, ignored.
    b.push(3);
    for i in [0i32, 1, 0] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    std::fs::write(&path, &b).unwrap();
    let c = read_ply(&path).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(c.world(0), [500000.12345, 6600000.5, 99.25]);
    assert_eq!(c.world(1), [500001.0, 6600001.0, 100.0]);
    assert_eq!(c.rgb().unwrap(), &[[1000, 2000, 65535], [1, 2, 3]]);
    assert_eq!(c.intensity().unwrap(), &[-2048.0, 2047.0]);
    assert_eq!(c.scalar("nx").unwrap(), &[0.5, -1.0]);
    assert_eq!(c.scalar("offset").unwrap(), &[-3.0, 4.0]);
}

/// A binary little-endian file of `n` float-xyz vertices, header text given by the caller.
fn float_ply(header_count: &str, pts: &[[f32; 3]]) -> Vec<u8> {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {header_count}\nproperty float x\nproperty float y\n\
         property float z\nend_header\n"
    )
    .into_bytes();
    for p in pts {
        for v in p {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

#[test]
fn malformed_files_give_exact_errors() {
    let dir = scratch("io-ply", "malformed");
    let file = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let d = dir.display();

    let p = file("magic.ply", b"PLY\nformat ascii 1.0\nend_header\n");
    assert_eq!(read_err(&p), format!("{d}/magic.ply:1: not a PLY file: the first line must be `ply`"));

    let pts: Vec<[f32; 3]> = (0..100).map(|i| [i as f32, 1.0, 2.0]).collect();
    let mut bytes = float_ply("100", &pts);
    bytes.truncate(bytes.len() - 40 * 12 + 5); // cut 5 bytes into vertex 60
    let p = file("truncated.ply", &bytes);
    assert_eq!(
        read_err(&p),
        format!(
            "{d}/truncated.ply: vertex 60: the file ends inside this vertex: the header claims 100 vertices of 12 bytes \
             but only 725 bytes of data follow (truncated file or corrupt header)"
        )
    );

    let p = file("huge.ply", &float_ply("1000000000000", &pts[..3]));
    assert_eq!(
        read_err(&p),
        format!(
            "{d}/huge.ply: vertex 3: the file ends inside this vertex: the header claims 1000000000000 vertices of 12 \
             bytes but only 36 bytes of data follow (truncated file or corrupt header)"
        )
    );

    let p = file(
        "huge_ascii.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n",
    );
    assert_eq!(
        read_err(&p),
        format!(
            "{d}/huge_ascii.ply: header: header claims 1000000000000 vertices but the file holds at most 1 (6 bytes left, \
             at least 6 bytes each): truncated or corrupt"
        )
    );

    let p = file(
        "no_z.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
    );
    assert_eq!(
        read_err(&p),
        format!("{d}/no_z.ply: header: element vertex has no property `z` (x, y and z are required)")
    );

    let p = file(
        "bad_number.ply",
        b"ply\nformat ascii 1.0\ncomment two vertices\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n\
          end_header\n1 2 3\n4 5,5 6\n",
    );
    assert_eq!(read_err(&p), format!("{d}/bad_number.ply:10: vertex 1: malformed number `5,5` for property `y`"));

    let p = file("nan.ply", &float_ply("3", &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, f32::NAN, 9.0]]));
    assert_eq!(read_err(&p), format!("{d}/nan.ply: vertex 2: coordinate y is not finite (NaN)"));

    let p = file("version.ply", b"ply\nformat binary_little_endian 1.1\nend_header\n");
    assert_eq!(read_err(&p), format!("{d}/version.ply:2: unsupported PLY version `1.1` (only 1.0 is defined)"));

    let p = file("format.ply", b"ply\nformat utf8 1.0\nend_header\n");
    assert_eq!(
        read_err(&p),
        format!(
            "{d}/format.ply:2: unknown PLY format `utf8` (expected ascii, binary_little_endian or binary_big_endian)"
        )
    );

    let p = file("type.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n");
    assert_eq!(read_err(&p), format!("{d}/type.ply:4: unknown property type `real`"));

    let p = file(
        "short_line.ply",
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n40 50\n",
    );
    assert_eq!(read_err(&p), format!("{d}/short_line.ply:9: vertex 1: the line ends before property `z`"));
}
