//! `asbuilt fit --segmented DIR`: kinds from file names, one element set, pier extents tied to the girder
//! soffit and the footing, warnings printed.

use super::support::*;
use asbuilt::PointCloud;
use asbuilt::cloud::io::{self, WriteOptions};
use asbuilt::element::{ElementSet, ExtentSource, Geometry};
use std::path::Path;

fn write(path: &Path, pts: &[[f64; 3]]) {
    let cloud = PointCloud::from_world(pts).expect("finite points");
    io::write(path, &cloud, &WriteOptions { format: None, decimals: 5 }).expect("write cloud");
}

#[test]
fn fit_a_segmented_folder_into_one_element_set() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("asbuilt-fit-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let g = Girder::reference(40.0);
    let scan = GirderScan {
        seed: 8,
        azimuth_deg: 0.0,
        density: 100.0,
        outliers: 0.01,
        railings: true,
        missing_side: false,
        ragged: 0.5,
    };
    write(&dir.join("Girder.xyz"), &girder_cloud(&g, &scan));
    // A pier under the girder at station 20, standing on a footing 3 m high; its points stop 0.4 m below
    // the soffit (shadowed), as scanned.
    let soffit = g.crown - g.depth(20.0);
    let shape = PierShape {
        centre: [20.0, 0.0],
        rotation_deg: 0.0,
        along: [2.2, 2.2],
        across: 5.9,
        height: soffit - 3.0 - 0.4,
    };
    let pier: Vec<[f64; 3]> =
        pier_cloud(&shape, 4, 300.0, false).into_iter().map(|p| [p[0], p[1], p[2] + 3.0]).collect();
    write(&dir.join("pier_3.xyz"), &pier);
    write(&dir.join("FOUNDATION.xyz"), &footing_cloud([20.0, 0.0], 5.5, 3.0, 5.0, 5, 20_000));
    write(&dir.join("railing.xyz"), &[[512345.0, 6612345.0, 260.0]; 3]);
    let out = dir.join("elements.json");
    let xlsx = dir.join("values");
    let o = crate::common::command()
        .arg("fit")
        .arg("--segmented")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .arg("--xlsx")
        .arg(&xlsx)
        .arg("--csv")
        .arg(dir.join("values.csv"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("skipped") && stderr.contains("railing.xyz"), "{stderr}");
    assert!(
        stdout.contains("pier_3") && stdout.contains("footing_1") && stdout.contains("girder_segment_1"),
        "{stdout}"
    );
    assert!(stdout.contains("warning:"), "warnings are printed: {stdout}");
    let set = ElementSet::read(&out).expect("valid elements.json");
    let pier = set
        .elements
        .iter()
        .find_map(|e| if let Geometry::Pier(p) = &e.geometry { Some(p) } else { None })
        .expect("a pier");
    assert_eq!(pier.index, 3);
    assert_eq!(pier.top.source, ExtentSource::GirderSoffit);
    assert_eq!(pier.bottom.source, ExtentSource::Foundation);
    let top_z = pier.axis.origin[2] + pier.top.station * pier.axis.direction[2];
    let bottom_z = pier.axis.origin[2] + pier.bottom.station * pier.axis.direction[2];
    eprintln!("pier bottom {:.4} top {:.4} (truth 253.0, {:.4})", bottom_z, top_z, 250.0 + soffit);
    // The pier reaches the highest soffit over its top section (the girder deepens along it).
    let highest =
        [20.0 - 1.1, 20.0, 20.0 + 1.1].map(|s| g.crown - g.depth(s)).into_iter().fold(f64::NEG_INFINITY, f64::max);
    assert!((top_z - (250.0 + highest)).abs() < 0.01, "top at {top_z:.4}, highest soffit at {:.4}", 250.0 + highest);
    assert!((bottom_z - 253.0).abs() < 0.01, "bottom at {bottom_z:.4}");
    // The girder segment's characteristic values read back from its workbook.
    let seg = set.elements.iter().find(|e| e.id == "girder_segment_1").unwrap();
    let back = asbuilt::fit::table::read_xlsx(&xlsx.join("girder_segment_1.xlsx"), 1).unwrap();
    let (Geometry::GirderSegment(a), Geometry::GirderSegment(b)) = (&seg.geometry, &back.geometry) else { panic!() };
    assert_eq!(a.sections.len(), b.sections.len());
    for (sa, sb) in a.sections.iter().zip(&b.sections) {
        assert!((sa.station - sb.station).abs() < 1e-3, "stations along the crown line");
        for (va, vb) in sa.points.iter().zip(&sb.points) {
            assert!((0..3).all(|k| (va.p[k] - vb.p[k]).abs() < 1e-9) && va.status == vb.status);
        }
    }
    assert!(std::fs::read_to_string(dir.join("values.csv")).unwrap().lines().count() > 9 * a.sections.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn files_without_a_kind_are_refused_with_the_name() {
    let o = crate::common::command().args(["fit", "scan_17.xyz"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("scan_17.xyz: cannot tell the element kind from the name; use --kind"), "{e}");
}

#[test]
fn an_unfittable_footing_is_an_error_by_hand_and_left_out_after_automatic_segmentation() {
    // A hand-segmented folder names its files: a footing cloud of 12 points is the user's error. A folder
    // an automatic segmentation wrote may hold such a fragment (clutter taken for a footing): the fit
    // leaves it out with a warning naming it and keeps the rest.
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("asbuilt-fit-leave-out");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shape = PierShape { centre: [20.0, 0.0], rotation_deg: 0.0, along: [2.2, 2.2], across: 5.9, height: 8.0 };
    write(&dir.join("pier_1.xyz"), &pier_cloud(&shape, 4, 300.0, false));
    write(&dir.join("foundation_2.xyz"), &footing_cloud([40.0, 0.0], 5.5, 3.0, 5.0, 5, 12));
    let files = vec![
        (asbuilt::element::ElementClass::Foundation, dir.join("foundation_2.xyz")),
        (asbuilt::element::ElementClass::Pier, dir.join("pier_1.xyz")),
    ];
    let (read, cfg) = (Default::default(), asbuilt::config::Fit::default());
    let e = asbuilt::fit::fit_files(&files, &read, &cfg, "T", 0).unwrap_err().to_string();
    assert!(e.contains("foundation_2.xyz") && e.contains("at least 20 points"), "{e}");
    let leave = asbuilt::fit::OnFailure::LeaveOutPiersAndFootings;
    let (set, left_out) = asbuilt::fit::fit_files_with(&files, &read, &cfg, ("T", 0), leave).unwrap();
    assert_eq!(set.elements.iter().map(|e| e.id.as_str()).collect::<Vec<_>>(), ["pier_1"]);
    assert_eq!(left_out.len(), 1);
    assert!(left_out[0].contains("foundation_2.xyz") && left_out[0].ends_with("left out of the model"), "{left_out:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
