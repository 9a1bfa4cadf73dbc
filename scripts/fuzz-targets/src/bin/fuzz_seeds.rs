//! Writes the seed corpora of every target into the folder given (one subfolder per target): small valid
//! files of each format written by asbuilt itself (and the `e57` crate for E57), plus the repository's
//! test data. Deterministic, so a campaign can be repeated.
use asbuilt::cloud::PointCloud;
use asbuilt::cloud::io::{WriteOptions, write};
use std::path::{Path, PathBuf};

fn cloud(n: usize, attributes: bool) -> PointCloud {
    let pts: Vec<[f64; 3]> =
        (0..n).map(|i| [500000.0 + (i % 7) as f64 * 0.013, 6600000.0 + (i / 7) as f64 * 0.021, 100.0 + (i % 3) as f64 * 0.3]).collect();
    let mut c = PointCloud::from_world(&pts).expect("in reach");
    if attributes {
        c.set_intensity((0..n).map(|i| (i * 37 % 4096) as f32).collect());
        c.set_rgb((0..n).map(|i| [(i * 257 % 65536) as u16, 0, 65535]).collect());
        c.set_label((0..n).map(|i| (i % 5) as u8).collect());
        c.set_scalar("deviation", (0..n).map(|i| i as f32 * 0.001).collect());
    }
    c
}

fn e57(path: &Path) {
    use e57::{E57Writer, Record, RecordValue};
    let mut w = E57Writer::from_file(path, "asbuilt-fuzz-seed").expect("e57 writer");
    let proto = vec![Record::CARTESIAN_X_F64, Record::CARTESIAN_Y_F64, Record::CARTESIAN_Z_F64, Record::INTENSITY_U16];
    let mut pc = w.add_pointcloud("seed", proto).expect("point cloud");
    for i in 0..40 {
        let v = vec![RecordValue::Double(i as f64 * 0.1), RecordValue::Double(1.0), RecordValue::Double(-0.5), RecordValue::Integer(i)];
        pc.add_point(v).expect("point");
    }
    pc.finalize().expect("finalize");
    w.finalize().expect("finalize");
}

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).expect("usage: fuzz_seeds OUT_DIR"));
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = |t: &str| {
        let d = out.join(t);
        std::fs::create_dir_all(&d).expect("seed folder");
        d
    };
    let w = |p: PathBuf, c: &PointCloud| write(&p, c, &WriteOptions::default()).expect("seed write");
    for (n, attrs) in [(5, false), (60, true)] {
        let c = cloud(n, attrs);
        w(dir("ascii").join(format!("s{n}.xyz")), &c);
        w(dir("ply").join(format!("s{n}.ply")), &c);
        w(dir("las").join(format!("s{n}.las")), &c);
        w(dir("laz").join(format!("s{n}.laz")), &c);
    }
    std::fs::write(dir("ascii").join("header.csv"), "x;y;z;intensity\n500009,6944;6600009,2320;156,9091;12,5\n").unwrap();
    std::fs::write(dir("ascii").join("cc.txt"), "//X,Y,Z,R,G,B\n1.5,2.5,3.5,255,0,10\n").unwrap();
    std::fs::write(dir("ply").join("ascii.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n1 2 3 255 0 0\n4 5 6 0 255 0\n").unwrap();
    std::fs::write(dir("pts").join("a.pts"), "3\n1.0 2.0 3.0 -1200 10 20 30\n1.5 2.5 3.5 -900 40 50 60\n2.0 3.0 4.0 0 70 80 90\n").unwrap();
    std::fs::write(
        dir("ptx").join("a.ptx"),
        "2\n2\n500000 6600000 100\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n500000 6600000 100 1\n1 0 0 0.5\n0 0 0 0.5\n2 1 0 0.25\n1 1 1 0.75\n",
    )
    .unwrap();
    e57(&dir("e57").join("a.e57"));
    for (t, f) in [("elements", "tests/data/elements_small.json"), ("ifc", "tests/data/sectioned_solid_defect.ifc"), ("config", "templates/asbuilt.toml")] {
        let src = repo.join(f);
        std::fs::copy(&src, dir(t).join(src.file_name().unwrap())).expect("test data");
    }
    std::fs::write(dir("config").join("small.toml"), "[fit.girder]\nslice_spacing = 0.25\n[output]\nformats = [\"ifc4\", \"glb\"]\n").unwrap();
    eprintln!("seeds written to {}", out.display());
}
