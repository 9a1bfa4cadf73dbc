//! Synthetic scans: the scene, the scanner and the outputs, checked on the `small` preset.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::PointCloud;
use asbuilt::cloud::io::{self, Format, ReadOptions};
use asbuilt::synth::{self, Preset, SynthOptions, Synthetic, label};
use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector2, Vector3};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

type V3 = Vector3<f64>;

fn small_opts() -> SynthOptions {
    SynthOptions { preset: Preset::Small, cloud_format: Some(Format::Xyz), ..SynthOptions::default() }
}

/// The default small survey, generated once for the tests that only read it.
fn small() -> &'static Synthetic {
    static S: OnceLock<Synthetic> = OnceLock::new();
    S.get_or_init(|| synth::generate(&small_opts()).expect("small preset"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("asbuilt-synth-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A reference-style preset's rectangular pier.
fn rect(q: &synth::bridge::Pier) -> &synth::bridge::PierParams {
    q.as_rect().expect("a rectangular pier")
}

/// A reference-style preset's one cylindrical foundation.
fn foundation(p: &synth::BridgeParams) -> &synth::bridge::FoundationParams {
    p.footings.first().and_then(|f| f.as_cylinder()).expect("a cylindrical foundation")
}

/// Local (bridge-frame) coordinates and labels of a cloud's points.
fn local_points(s: &Synthetic, c: &PointCloud) -> Vec<(V3, u8)> {
    let labels = c.label().expect("labels");
    (0..c.len()).map(|i| (s.truth.placement.to_local(c.world(i)), labels[i])).collect()
}

#[test]
fn small_scene_has_every_element_labelled_and_segmented() {
    let s = small();
    let names: Vec<&str> = s.segmented.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["girder", "pier_1", "pier_2", "foundation", "terrain"]);
    for (name, c) in &s.segmented {
        assert!(c.len() > 1000, "{name}: only {} points", c.len());
        // Structural points of a segment all belong to it; only clutter and noise may join them.
        let own = c
            .label()
            .unwrap()
            .iter()
            .filter(|&&l| label::element_name(l).is_some())
            .all(|&l| label::element_name(l).as_deref() == Some(name));
        assert!(own, "{name} holds another element's points");
    }
    assert_eq!(s.segmented.iter().map(|(_, c)| c.len()).sum::<usize>(), s.merged.len());
    assert_eq!(s.stations.len(), 5);
    assert_eq!(s.station_clouds.iter().map(PointCloud::len).sum::<usize>(), s.merged.len());
    let labels = s.merged.label().unwrap();
    for code in [label::RAILING, label::LAMP, label::VEGETATION, label::VEHICLE, label::MIXED] {
        let n = labels.iter().filter(|&&l| l == code).count();
        assert!(n > 20, "label {code}: {n} points");
    }
    let mixed = labels.iter().filter(|&&l| l == label::MIXED).count() as f64 / labels.len() as f64;
    assert!(mixed < 0.02, "mixed pixels are {:.1} % of the scan: they belong to edges only", mixed * 100.0);
    assert!(s.merged.intensity().is_some_and(|v| v.iter().all(|i| (0.0..=1.0).contains(i))));
}

/// Least-squares plane through points: unit normal `n`, offset `d` (n·p = d) and RMS distance.
fn fit_plane(pts: &[V3]) -> (V3, f64, f64) {
    let c = pts.iter().sum::<V3>() / pts.len() as f64;
    let cov = pts.iter().fold(Matrix3::zeros(), |m, p| m + (p - c) * (p - c).transpose());
    let e = SymmetricEigen::new(cov);
    let n: V3 = e.eigenvectors.column(e.eigenvalues.imin()).into();
    let rms = (pts.iter().map(|p| (p - c).dot(&n).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
    (n, n.dot(&c), rms)
}

/// Girder points on face `f` (from IP f+1 to IP f+2, cyclic) within `half` metres of `station`,
/// away from the rounded corners: the face is chosen with the section formulas, fitted from the scan.
fn face_points(s: &Synthetic, girder: &[(V3, u8)], station: f64, f: usize, half: f64) -> Vec<V3> {
    let margin = s.params.fillet_radius + 0.05;
    girder
        .iter()
        .filter(|(p, l)| *l == label::GIRDER && (p.x - station).abs() < half)
        .filter(|(p, _)| {
            let sec = s.params.section.sharp_points(p.x);
            let (a, b) = (Vector2::from(sec[f]), Vector2::from(sec[(f + 1) % 9]));
            let (u, q) = (b - a, Vector2::new(p.y, p.z) - a);
            let len = u.norm();
            let t = q.dot(&u) / len;
            let off = (q.x * u.y - q.y * u.x).abs() / len;
            off < 0.02 && t > margin && t < len - margin
        })
        .map(|(p, _)| *p)
        .collect()
}

#[test]
fn truth_sharp_points_agree_with_planes_fitted_to_the_scan() {
    let s = small();
    let girder = local_points(s, &s.segmented[0].1);
    let (mut checked, mut worst, mut rms_range) = (0, 0.0f64, (f64::INFINITY, 0.0f64));
    for station in [6.0, 10.0, 21.0, 24.0] {
        let truth = s.truth.girder.sections.iter().find(|t| (t.station - station).abs() < 1e-9).expect("truth section");
        for ip in [1usize, 2, 8, 9] {
            let faces = [(ip + 7) % 9, ip - 1]; // the faces ending and starting at IP `ip`
            let planes: Vec<(V3, f64, f64)> = faces
                .iter()
                .map(|&f| {
                    let pts = face_points(s, &girder, station, f, 0.3);
                    assert!(pts.len() > 30, "station {station} IP{ip} face {f}: {} points", pts.len());
                    fit_plane(&pts)
                })
                .collect();
            for (_, _, rms) in &planes {
                // Scanner noise is 1.2 mm + 10 ppm along the ray: a plane fit must see about that.
                assert!(*rms > 0.3e-3 && *rms < 3e-3, "station {station} IP{ip}: plane RMS {rms}");
                rms_range = (rms_range.0.min(*rms), rms_range.1.max(*rms));
            }
            // Both planes meet the section plane x = station in a line; the lines meet at the corner.
            let (n1, d1, _) = planes[0];
            let (n2, d2, _) = planes[1];
            let m = Matrix2::new(n1.y, n1.z, n2.y, n2.z);
            let yz = m.lu().solve(&Vector2::new(d1 - n1.x * station, d2 - n2.x * station)).expect("faces not parallel");
            let want = s.truth.placement.to_local(truth.points[ip - 1]);
            assert!((want.x - station).abs() < 1e-6);
            let err = ((yz.x - want.y).powi(2) + (yz.y - want.z).powi(2)).sqrt();
            assert!(
                err < 1.5e-3,
                "station {station} IP{ip}: scan gives ({:.4}, {:.4}), truth ({:.4}, {:.4}): {:.1} mm",
                yz.x,
                yz.y,
                want.y,
                want.z,
                err * 1e3
            );
            worst = worst.max(err);
            checked += 1;
        }
    }
    assert_eq!(checked, 16);
    eprintln!(
        "sharp points from fitted planes: worst {:.2} mm; plane RMS {:.2}–{:.2} mm",
        worst * 1e3,
        rms_range.0 * 1e3,
        rms_range.1 * 1e3
    );
}

#[test]
fn pier_truth_meets_the_soffit_and_the_foundation_and_the_scan_shows_the_flare() {
    let s = small();
    let f = s.truth.foundation.as_ref().expect("foundation");
    let soffit = s.truth.girder.sections.iter().find(|t| t.station == 15.0).unwrap().points[0][2];
    let pts = local_points(s, &s.segmented[1].1);
    for (k, p) in s.truth.piers.iter().enumerate() {
        assert!((p.top_z - soffit).abs() < 1e-9, "pier {k} top {} vs soffit {soffit}", p.top_z);
        assert!((p.bottom_z - f.top_z).abs() < 1e-9 && p.bottom_meets == "foundation");
        // Truth sections cover the solid's visible height: from its bottom to the highest soffit over it.
        let highest = synth::bridge::highest_soffit(&s.params, &s.params.piers[k]) + s.truth.placement.origin[2];
        assert!(highest >= p.top_z);
        assert_eq!(p.sections.len(), synth::bridge::stations(p.bottom_z, highest, 0.25).len());
        assert!((p.sections.last().unwrap().z - highest).abs() < 1e-9);
        let along = |sec: &synth::truth::PierSection| {
            let [a, b] = [sec.corners[0], sec.corners[1]];
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        // 2.4 m at the bottom, 3.6 m where the pier meets the soffit at its centre, flaring on above.
        let t = |z: f64| (z - p.bottom_z) / (p.top_z - p.bottom_z);
        let last = p.sections.last().unwrap();
        assert!(
            (along(&p.sections[0]) - 2.4).abs() < 1e-9
                && (along(last) - rect(&s.params.piers[k]).size_at(t(last.z))[0]).abs() < 1e-9
        );
        assert!((rect(&s.params.piers[k]).size_at(t(p.top_z))[0] - 3.6).abs() < 1e-9);
    }
    // The scanned pier_1 is as wide along the axis as the truth at its bottom and top.
    let (bottom, top) = (f.top_z - s.truth.placement.origin[2], soffit - s.truth.placement.origin[2]);
    let half_extent = |z0: f64, z1: f64| {
        pts.iter()
            .filter(|(p, l)| *l == label::pier(1) && p.z > z0 && p.z < z1)
            .map(|(p, _)| (p.x - 15.0).abs())
            .fold(0.0, f64::max)
    };
    let half_along = |z: f64| rect(&s.params.piers[0]).size_at((z - bottom) / (top - bottom))[0] / 2.0;
    let (lo, hi) = (half_extent(bottom + 0.2, bottom + 0.5), half_extent(top - 0.4, top - 0.1));
    assert!((lo - half_along(bottom + 0.5)).abs() < 0.01, "bottom half-length {lo} vs {}", half_along(bottom + 0.5));
    assert!((hi - half_along(top - 0.1)).abs() < 0.01, "top half-length {hi} vs {}", half_along(top - 0.1));
    assert!(hi - lo > 0.5, "the flare shows in the scan");
}

#[test]
fn clutter_goes_to_the_element_it_touches() {
    let s = small();
    let holds = |name: &str, code: u8| {
        s.segmented
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0, |(_, c)| c.label().unwrap().iter().filter(|&&l| l == code).count())
    };
    let total = |code: u8| s.merged.label().unwrap().iter().filter(|&&l| l == code).count();
    assert_eq!(holds("girder", label::RAILING), total(label::RAILING));
    assert_eq!(holds("girder", label::LAMP), total(label::LAMP));
    assert_eq!(holds("terrain", label::VEHICLE), total(label::VEHICLE));
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() { out.extend(files_under(&p)) } else { out.push(p) }
    }
    out.sort();
    out
}

#[test]
fn outputs_are_byte_identical_for_a_seed_and_read_back() {
    let s = small();
    let (a, b) = (temp_dir("a"), temp_dir("b"));
    let written = synth::write_outputs(s, &a).unwrap();
    synth::write_outputs(&synth::generate(&small_opts()).unwrap(), &b).unwrap();
    let fa = files_under(&a);
    assert_eq!(fa.len(), written.len());
    for f in &fa {
        let rel = f.strip_prefix(&a).unwrap();
        assert!(
            std::fs::read(f).unwrap() == std::fs::read(b.join(rel)).unwrap(),
            "{} differs between runs",
            rel.display()
        );
    }
    let rel: Vec<String> = fa.iter().map(|f| f.strip_prefix(&a).unwrap().to_string_lossy().into_owned()).collect();
    for want in [
        "scan.xyz",
        "stations/station_5.xyz",
        "segmented/pier_2.xyz",
        "stations.json",
        "truth.json",
        "truth/girder.ply",
        "truth/foundation.ply",
        "preview_top.png",
    ] {
        assert!(rel.iter().any(|r| r == want), "{want} missing from {rel:?}");
    }
    // The merged XYZ holds the scan to 0.05 mm (4 decimals) and the labels exactly.
    let back = io::read(&a.join("scan.xyz"), &ReadOptions::default()).unwrap();
    assert_eq!(back.len(), s.merged.len());
    assert_eq!(back.label(), s.merged.label());
    let worst = (0..back.len())
        .step_by(97)
        .map(|i| (0..3).map(|k| (back.world(i)[k] - s.merged.world(i)[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(worst <= 5.1e-5, "XYZ round trip off by {worst} m");
    // truth.json: 61 girder sections of 9 world points at projected coordinates.
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("truth.json")).unwrap()).unwrap();
    let sections = truth["truth"]["girder"]["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 61);
    assert_eq!(sections[0]["points"].as_array().unwrap().len(), 9);
    assert!(sections[0]["points"][0][1].as_f64().unwrap() > 6.5e6);
    assert_eq!(truth["truth"]["piers"].as_array().unwrap().len(), 2);
    // Truth meshes: binary PLY with as many vertices and faces as the in-memory surfaces.
    for (name, mesh) in &s.meshes {
        let bytes = std::fs::read(a.join(format!("truth/{name}.ply"))).unwrap();
        let head = String::from_utf8_lossy(&bytes[..bytes.len().min(400)]).into_owned();
        let want = format!("element vertex {}\n", mesh.vertices.len());
        assert!(
            head.contains(&want) && head.contains(&format!("element face {}\n", mesh.triangles.len())),
            "{name}: {head}"
        );
    }
    // The preview is a real picture with points in it.
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(a.join("preview_side.png")).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.width, 1600);
    assert!(buf.iter().filter(|&&v| v > 0).count() > 10_000);
    // Another seed, another scan.
    let c = temp_dir("c");
    synth::write_outputs(&synth::generate(&SynthOptions { seed: 2, ..small_opts() }).unwrap(), &c).unwrap();
    assert!(std::fs::read(c.join("scan.xyz")).unwrap() != std::fs::read(a.join("scan.xyz")).unwrap());
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn misregistered_stations_are_in_their_own_frames_with_the_recorded_error() {
    let s = small();
    let m = synth::generate(&SynthOptions { misregister: true, ..small_opts() }).unwrap();
    for (k, rec) in m.stations.iter().enumerate() {
        assert_eq!(rec.frame, "station");
        let e = rec.error.as_ref().unwrap();
        let shift = V3::from(e.translation).norm();
        assert!((0.01..=0.05).contains(&e.rotation_deg) && (0.01..=0.05).contains(&shift), "{e:?}");
        let (own, truth) = (&m.station_clouds[k], &s.station_clouds[k]);
        assert_eq!(own.len(), truth.len());
        let mut worst_true = 0.0f64;
        let mut worst_nominal = 0.0f64;
        for i in (0..own.len()).step_by(11) {
            let p = own.world(i);
            assert!(V3::from(p).norm() < 270.0, "station frame coordinates are within range of the scanner");
            let t = V3::from(truth.world(i));
            worst_true = worst_true.max((V3::from(rec.true_pose.apply(p)) - t).norm());
            worst_nominal = worst_nominal.max((V3::from(rec.pose.apply(p)) - t).norm());
        }
        assert!(worst_true < 3e-5, "station {}: true pose maps its file onto the truth to {worst_true} m", k + 1);
        // The registered pose is off by the error: at least the shift, at most shift + range × angle.
        let reach = 270.0 * e.rotation_deg.to_radians();
        assert!(worst_nominal > 0.5 * shift && worst_nominal < shift + reach, "station {}: {worst_nominal} m", k + 1);
    }
    assert_eq!(m.merged.len(), s.merged.len());
}

#[test]
fn missing_side_removes_one_cantilever_edge_over_half_the_span() {
    let s = small();
    let m = synth::generate(&SynthOptions { missing_side: true, ..small_opts() }).unwrap();
    let sec = &s.params.section;
    // 1 cm inside the region's edges: range noise moves returns from just outside across them.
    let edge = -(sec.web_top_half + sec.half_width) / 2.0 - 0.01;
    let half = s.params.length / 2.0;
    let count = |syn: &Synthetic, first_half: bool| {
        local_points(syn, &syn.merged)
            .iter()
            .filter(|(p, l)| {
                *l == label::GIRDER && p.y < edge && if first_half { p.x < half - 0.01 } else { p.x > half + 0.01 }
            })
            .count()
    };
    assert_eq!(count(&m, true), 0);
    assert!(count(s, true) > 1000, "{}", count(s, true));
    assert_eq!(count(&m, false), count(s, false));
}

#[test]
fn unseen_side_hides_the_whole_web_and_cantilever_of_one_side_over_half_the_span() {
    let s = small();
    let m = synth::generate(&SynthOptions { unseen_side: true, ..small_opts() }).unwrap();
    let sec = &s.params.section;
    // Where the right web is widest apart at its foot (the shallowest section) and where its top is:
    // returns between them are the web itself, beyond the top the cantilever.
    let foot = sec.sharp_points(0.0)[0][0];
    let half = s.params.length / 2.0;
    let count = |syn: &Synthetic, first_half: bool, band: (f64, f64)| {
        local_points(syn, &syn.merged)
            .iter()
            .filter(|(p, l)| {
                *l == label::GIRDER
                    && p.y > band.0
                    && p.y < band.1
                    && if first_half { p.x < half - 0.01 } else { p.x > half + 0.01 }
            })
            .count()
    };
    // 1 cm off the region's edges: range noise moves returns across them.
    let web = (-sec.web_top_half + 0.01, -foot - 0.01);
    let cantilever = (f64::NEG_INFINITY, -sec.web_top_half - 0.01);
    for band in [web, cantilever] {
        assert_eq!(count(&m, true, band), 0, "band {band:?}");
        assert!(count(s, true, band) > 500, "the full scan sees band {band:?}: {}", count(s, true, band));
        assert_eq!(count(&m, false, band), count(s, false, band), "the other half changed in band {band:?}");
    }
    // The seen side is untouched.
    let left = (foot + 0.01, f64::INFINITY);
    assert_eq!(count(&m, true, left), count(s, true, left));
}

#[test]
fn point_target_sets_the_step_and_outliers_are_scattered() {
    let m = synth::generate(&SynthOptions { points: Some(150_000), outliers: 0.01, ..small_opts() }).unwrap();
    let n = m.merged.len() as f64;
    assert!((n / 150_000.0 - 1.0).abs() < 0.15, "{n} points for a target of 150000 (step {})", m.angular_step_deg);
    let outliers = m.merged.label().unwrap().iter().filter(|&&l| l == label::OUTLIER).count() as f64 / n;
    assert!((0.007..0.013).contains(&outliers), "outlier share {outliers}");
}

#[test]
fn bad_options_are_refused_with_the_reason() {
    let err = |o: SynthOptions| synth::generate(&o).err().expect("refused").to_string();
    assert_eq!(err(SynthOptions { outliers: 0.7, ..small_opts() }), "synth: outlier share 0.7 is outside 0–0.5");
    assert_eq!(
        err(SynthOptions { angular_step_deg: Some(0.0), ..small_opts() }),
        "synth: angular step 0° is outside 0.005–5°"
    );
    assert_eq!(err(SynthOptions { points: Some(10), ..small_opts() }), "synth: --points 10 is outside 1000–500000000");
    assert_eq!(
        err(SynthOptions { fillet_radius: Some(-0.1), ..small_opts() }),
        "synth: fillet radius -0.1 m is outside 0–1 m"
    );
    assert_eq!(
        err(SynthOptions { origin_e: f64::NAN, ..small_opts() }),
        "synth: origin and azimuth must be finite numbers below 10⁸"
    );
    let mut bridge = synth::BridgeParams::small();
    bridge.terrain.cell = 0.01;
    assert_eq!(
        err(SynthOptions { bridge: Some(bridge), ..small_opts() }),
        "synth: bridge: the terrain grid would have 28800000 cells (at most 4·10⁶)"
    );
    assert_eq!(
        err(SynthOptions { plan_radius: Some(30.0), ..small_opts() }),
        "synth: bridge: plan radius 30 m: |radius| must be at least 48 m (twice the terrain half width) and turn the axis and terrain by at most 90°"
    );
    let mut bridge = synth::BridgeParams::small();
    if let synth::bridge::Pier::Rect(q) = &mut bridge.piers[1] {
        q.across[0] = 0.0;
    }
    assert_eq!(
        err(SynthOptions { bridge: Some(bridge), ..small_opts() }),
        "synth: bridge: pier 2 needs positive sizes"
    );
    // A column moved off the pad it stands on.
    let mut bridge = Preset::Mixed4.bridge();
    if let synth::bridge::Pier::Column(c) = &mut bridge.piers[4] {
        c.offset += 20.0;
    }
    assert_eq!(
        err(SynthOptions { bridge: Some(bridge), ..small_opts() }),
        "synth: bridge: pier 5 stands on a footing but its foot reaches beyond it"
    );
}

#[test]
fn options_round_trip_through_json_and_reject_unknown_keys() {
    let o = SynthOptions { seed: 9, missing_side: true, ..small_opts() };
    let text = serde_json::to_string(&o).unwrap();
    assert_eq!(serde_json::from_str::<SynthOptions>(&text).unwrap(), o);
    let partial: SynthOptions = serde_json::from_str(r#"{"preset": "small", "seed": 4}"#).unwrap();
    assert_eq!(partial, SynthOptions { preset: Preset::Small, seed: 4, ..SynthOptions::default() });
    let e = serde_json::from_str::<SynthOptions>(r#"{"sead": 4}"#).unwrap_err().to_string();
    assert!(e.starts_with("unknown field `sead`"), "{e}");
}

#[test]
fn dade_truth_has_the_reference_bridge_scale() {
    let p = synth::BridgeParams::dade();
    let t = synth::truth::compute(&p, &SynthOptions::default().placement(), &[]);
    let d = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    assert_eq!(t.girder.sections.len(), 261); // every 0.5 m over 130 m
    let mid = t.girder.sections.iter().find(|s| s.station == 65.0).unwrap();
    let end = &t.girder.sections[0];
    assert!((d(mid.points[2], mid.points[6]) - 33.5).abs() < 1e-9, "deck width IP3–IP7");
    assert!(
        (mid.points[4][2] - mid.points[0][2] - 6.7).abs() < 1e-9
            && (end.points[4][2] - end.points[0][2] - 3.2).abs() < 1e-9
    );
    // The crown is the highest point and the section symmetric about it.
    assert!((d(mid.points[4], mid.points[3]) - d(mid.points[4], mid.points[5])).abs() < 1e-9);
    let heights: Vec<f64> = t.piers.iter().map(|p| p.top_z - p.ground_z).collect();
    assert_eq!(heights.len(), 6);
    for (k, h) in heights.iter().enumerate() {
        // Reference (figures.md, Table 4.6): 16.9 / 17.4 at one end, 9.9 mid-span, 13.3 / 13.4 at the other.
        let want = [(15.0, 18.0), (15.0, 18.0), (8.0, 10.5), (8.0, 10.5), (12.5, 15.5), (12.5, 15.5)][k];
        assert!(*h > want.0 && *h < want.1, "pier {} is {h:.2} m tall", k + 1);
    }
    let f = t.foundation.unwrap();
    assert_eq!(f.radius, 5.5);
    assert!((f.top_z - f.ground_z - 3.5).abs() < 1e-9, "visible foundation height");
    // Projected coordinates near the defaults.
    assert!((t.girder.axis[0][0] - 500_000.0).abs() < 1.0 && (t.girder.axis[0][1] - 6_600_000.0).abs() < 1.0);
}

#[test]
fn a_curved_bridge_is_scanned_and_fitted_from_the_command_line() {
    let dir = temp_dir("curved");
    let run =
        |args: &[&str]| crate::common::command().args(args).current_dir(env!("CARGO_TARGET_TMPDIR")).output().unwrap();
    let out = dir.to_str().unwrap();
    let o = run(&["synth", "--preset", "small", "--plan-radius", "-70", "--quiet", "--out", out]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The truth's crown line turns right on the 70 m circle: its chord's sagitta over 30 m is 1.6 m.
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["params"]["plan_radius"], -70.0);
    let crown: Vec<[f64; 2]> = truth["truth"]["girder"]["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let p = &s["points"][4];
            [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]
        })
        .collect();
    let (a, b, m) = (crown[0], crown[crown.len() - 1], crown[crown.len() / 2]);
    let sagitta =
        ((b[0] - a[0]) * (m[1] - a[1]) - (b[1] - a[1]) * (m[0] - a[0])).abs() / (b[0] - a[0]).hypot(b[1] - a[1]);
    assert!((sagitta - 70.0 * (1.0 - (15.0f64 / 70.0).cos())).abs() < 0.01, "sagitta {sagitta}");
    let seg = dir.join("segmented");
    let o = run(&[
        "fit",
        "--segmented",
        seg.to_str().unwrap(),
        "--out",
        dir.join("elements.json").to_str().unwrap(),
        "--truth",
        dir.join("truth.json").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let rms = |what: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().take(2).eq(["girder", what]))
            .unwrap_or_else(|| panic!("{what} in {text}"));
        line.split("RMS").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!(rms("measured") < 5.0 && rms("inferred") < 20.0, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn targets_are_fine_scanned_from_every_station_that_sees_them_and_lie_on_their_spheres() {
    let plain = small();
    let s = synth::generate(&SynthOptions { misregister: true, targets: true, ..small_opts() }).unwrap();
    assert!(plain.truth.targets.is_empty());
    let t = &s.truth.targets;
    assert!(t.len() >= 8, "{} targets", t.len());
    for (k, (rec, cloud)) in s.stations.iter().zip(&s.station_clouds).enumerate() {
        let labels = cloud.label().unwrap();
        let on: Vec<V3> = (0..cloud.len())
            .filter(|&i| labels[i] == label::TARGET)
            .map(|i| V3::from(rec.true_pose.apply(cloud.world(i))))
            .collect();
        // Per target the returns on it: a fine scan gives hundreds, the overview scan alone a handful.
        let per: Vec<usize> = t
            .iter()
            .map(|tg| on.iter().filter(|p| (*p - V3::from(tg.centre)).norm() < 2.0 * tg.radius).count())
            .collect();
        let scanned = per.iter().filter(|&&n| n >= 200).count();
        assert!(scanned >= 3, "station {}: {per:?}", k + 1);
        // Every target return lies on its sphere to the scanner's noise (1.2 mm + 10 ppm, facets 0.05 mm).
        let mut d: Vec<f64> = on
            .iter()
            .map(|p| {
                t.iter().map(|tg| ((p - V3::from(tg.centre)).norm() - tg.radius).abs()).fold(f64::INFINITY, f64::min)
            })
            .collect();
        d.sort_by(f64::total_cmp);
        let p95 = d[d.len() * 95 / 100];
        assert!(p95 < 4e-3, "station {}: 95 % of target returns within {:.2} mm of their sphere", k + 1, p95 * 1e3);
        assert!(rec.points == cloud.len());
    }
}

#[test]
fn synth_misregister_places_targets_unless_told_not_to() {
    let dir = temp_dir("targets-cli");
    let run = |args: &[&str]| crate::common::command().args(args).output().unwrap();
    let count = |sub: &str| -> usize {
        let out = dir.join(sub);
        let o = run(&[
            "synth",
            "--preset",
            "small",
            "--points",
            "40000",
            "--misregister",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .into_iter()
        .chain((sub == "none").then_some("--no-targets"))
        .collect::<Vec<_>>());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let truth: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
        truth["truth"]["targets"].as_array().map_or(0, |a| a.len())
    };
    assert!(count("with") >= 8);
    assert_eq!(count("none"), 0);
    // --no-targets only means something with --misregister.
    let o = run(&["synth", "--preset", "small", "--no-targets", "--out", dir.join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- Field phenomena (`asbuilt synth --field`): full-dome stations over a valley, shrubs, twin walls,
// a van by a pier, sparse scans. Coarse steps keep them fast; every figure is measured on the output.

/// The dade bridge with every field phenomenon, at a 1° step (~50 k merged points).
fn dade_field() -> &'static Synthetic {
    static S: OnceLock<Synthetic> = OnceLock::new();
    S.get_or_init(|| {
        let o = SynthOptions {
            field: synth::Phenomena::ALL,
            angular_step_deg: Some(1.0),
            seed: 2,
            ..SynthOptions::default()
        };
        synth::generate(&o).expect("dade field")
    })
}

fn small_field(density: Option<f64>) -> Synthetic {
    let o =
        SynthOptions { field: synth::Phenomena::ALL, angular_step_deg: Some(0.5), density, seed: 3, ..small_opts() };
    synth::generate(&o).expect("small field")
}

#[test]
fn field_stations_scan_the_whole_dome_uncropped_and_the_merged_scan_is_cropped_to_the_bridge() {
    let s = dade_field();
    let (l, hw) = (s.params.length, s.params.section.half_width);
    let mut union = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for (rec, c) in s.stations.iter().zip(&s.station_clouds) {
        assert_eq!(rec.station.azimuth_deg, [0.0, 360.0]);
        assert_eq!(rec.station.elevation_deg, [-60.0, 90.0]);
        let o = V3::from(rec.station.position);
        let pts = local_points(s, c);
        // All round: returns in every 45° sector of azimuth, and reaching far from the set-up.
        let mut sectors = [0usize; 8];
        let mut far = 0.0f64;
        for (p, _) in &pts {
            let d = p - o;
            sectors[((d.y.atan2(d.x) + std::f64::consts::PI) / (std::f64::consts::PI / 4.0)) as usize % 8] += 1;
            far = far.max(d.x.hypot(d.y));
            union = [union[0].min(p.x), union[1].max(p.x), union[2].min(p.y), union[3].max(p.y)];
        }
        assert!(sectors.iter().all(|&n| n > 100), "station {}: returns per sector {sectors:?}", rec.station.index);
        assert!(far > 150.0, "station {} reaches only {far:.0} m", rec.station.index);
    }
    // Together the stations see the valley: more than 3 bridge lengths along and 2.5 across.
    assert!(union[1] - union[0] > 3.0 * l && union[3] - union[2] > 2.5 * l, "stations cover {union:?}");
    // The merged scan keeps the region of interest: the deck footprint + 15 m.
    let m = 15.0 + 1e-6;
    for (p, _) in local_points(s, &s.merged) {
        assert!(p.x >= -m && p.x <= l + m && p.y.abs() <= hw + m, "merged point {p:?} outside the region of interest");
    }
    let in_stations: usize = s.station_clouds.iter().map(PointCloud::len).sum();
    assert!(s.merged.len() < in_stations / 2, "{} merged of {in_stations}", s.merged.len());
}

#[test]
fn field_valley_rises_towards_both_deck_ends_and_beyond() {
    let s = dade_field();
    let (l, hw) = (s.params.length, s.params.section.half_width);
    let v = s.params.terrain.valley.as_ref().expect("valley");
    let ground = |c: &PointCloud, x: f64| -> f64 {
        let mut z: Vec<f64> = local_points(s, c)
            .iter()
            .filter(|(p, lab)| *lab == label::TERRAIN && (p.x - x).abs() < 6.0 && p.y.abs() < hw)
            .map(|(p, _)| p.z)
            .collect();
        assert!(z.len() > 10, "{} terrain points near x = {x}", z.len());
        z.sort_by(f64::total_cmp);
        z[z.len() / 2]
    };
    let mid = ground(&s.merged, l / 2.0 - 15.0).min(ground(&s.merged, l / 2.0 + 15.0));
    let clearance = s.params.section.soffit(0.0) - mid;
    for end in [0.0, l] {
        let rise = ground(&s.merged, end) - mid;
        // The drawn rise is 20–45 % of the clearance; mounds and the cross fall move it a little.
        assert!(
            rise > 0.5 * v.rise && rise > 0.1 * clearance,
            "ground at x = {end} only {rise:.2} m above mid-span (valley rise {:.2})",
            v.rise
        );
    }
    // Beyond the ends the slopes go on up: seen by the stations, 1.5 bridge lengths beyond them.
    let all: Vec<&PointCloud> = s.station_clouds.iter().collect();
    for (end, out) in [(0.0, -0.6 * l), (l, 1.6 * l)] {
        let mut z: Vec<f64> = all
            .iter()
            .flat_map(|c| local_points(s, c))
            .filter(|(p, lab)| *lab == label::TERRAIN && (p.x - out).abs() < 10.0 && p.y.abs() < hw)
            .map(|(p, _)| p.z)
            .collect();
        assert!(z.len() > 10, "{} terrain points near x = {out}", z.len());
        z.sort_by(f64::total_cmp);
        let beyond = z[z.len() / 2];
        assert!(beyond > ground(&s.merged, end) + 0.5 * v.rise, "valley side at x = {out}: {beyond:.2} m");
    }
}

#[test]
fn field_shrubs_stand_against_pier_feet_and_round_the_foundation() {
    let s = dade_field();
    let pts = local_points(s, &s.merged);
    let veg: Vec<&V3> = pts.iter().filter(|(_, l)| *l == label::VEGETATION).map(|(p, _)| p).collect();
    // Plan distance of a point outside a pier foot's rectangle.
    let near_pier = |q: &synth::bridge::PierParams, p: &V3| {
        let dx = ((p.x - q.station).abs() - q.along[0] / 2.0).max(0.0);
        let dy = ((p.y - q.offset).abs() - q.across[0] / 2.0).max(0.0);
        dx.hypot(dy) < 2.0 && p.z < s.params.terrain.height(p.x, p.y) + 3.5
    };
    let feet: Vec<usize> = s
        .params
        .piers
        .iter()
        .filter(|q| !q.on_foundation())
        .map(|q| veg.iter().filter(|p| near_pier(rect(q), p)).count())
        .collect();
    assert_eq!(feet.len(), 4);
    // At a 1° step (0.5–1 m between returns at these ranges) a shrub gets a few returns per station.
    assert!(
        feet.iter().all(|&n| n > 0) && feet.iter().sum::<usize>() > 15,
        "vegetation points at the end pier feet: {feet:?}"
    );
    let f = foundation(&s.params);
    let round = veg.iter().filter(|p| ((p.x - f.station).hypot(p.y - f.offset) - f.radius) < 3.5).count();
    // Under the deck and behind the walls the foundation's shrubs get few returns at a 1° step, but
    // some; their leaves (the mesh) stand round it in thousands.
    assert!(round > 0, "no vegetation points round the foundation");
    // Leaves, not a closed hull: thousands of facets a beam can pass between.
    let shrubs = s.meshes.iter().find(|(n, _)| n == "shrubs").map(|(_, m)| m).expect("shrub mesh");
    let leaves_round =
        shrubs.vertices.iter().filter(|p| ((p.x - f.station).hypot(p.y - f.offset) - f.radius) < 3.5).count();
    assert!(leaves_round > 1000, "{leaves_round} leaf vertices round the foundation");
    assert!(shrubs.triangles.len() > 10_000, "{} leaf facets", shrubs.triangles.len());
    assert!(veg.len() > 50, "{} vegetation points", veg.len());
}

#[test]
fn field_van_parks_under_the_deck_near_a_pier() {
    let s = dade_field();
    let [x, y, _] = s.params.clutter.van.expect("van");
    assert!(!s.params.clutter.vehicle, "the field van replaces the preset's");
    let van: Vec<V3> =
        local_points(s, &s.merged).into_iter().filter(|(_, l)| *l == label::VEHICLE).map(|(p, _)| p).collect();
    assert!(van.len() > 10, "{} van points", van.len());
    let c = van.iter().sum::<V3>() / van.len() as f64;
    assert!(
        (c.x - x).hypot(c.y - y) < 3.0 && c.y.abs() < s.params.section.half_width,
        "van points centred at {c:?}, van at ({x}, {y})"
    );
    // Near a support: its centre within 12 m of a pier or the foundation.
    let d = s
        .params
        .piers
        .iter()
        .map(|q| (q.station() - x).hypot(q.offset() - y))
        .chain(s.params.footings.iter().map(|f| (f.station() - x).hypot(f.offset() - y)))
        .fold(f64::INFINITY, f64::min);
    assert!(d < 12.0, "van {d:.1} m from the nearest support");
}

#[test]
fn field_twin_walls_stand_close_together_and_flare() {
    let s = small_field(None);
    let f = foundation(&s.params);
    let walls: Vec<Vec<V3>> = ["pier_1", "pier_2"]
        .iter()
        .map(|n| {
            let c = &s.segmented.iter().find(|(m, _)| m == n).expect(n).1;
            local_points(&s, c)
                .into_iter()
                .filter(|(_, l)| label::element_name(*l).as_deref() == Some(*n))
                .map(|(p, _)| p)
                .collect()
        })
        .collect();
    let (q1, q2) = (rect(&s.params.piers[0]), rect(&s.params.piers[1]));
    let gap = (q2.station - q1.station) - q1.along[0];
    assert!(gap > 0.4 * f.radius && gap < 0.6 * f.radius, "gap {gap:.2} m on a {} m foundation", f.radius);
    // Measured from the points: the inner faces, facing each other across the gap.
    let inner1 = walls[0].iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    let inner2 = walls[1].iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    assert!(((inner2 - inner1) - gap).abs() < 0.05, "measured gap {:.3} m, truth {gap:.3} m", inner2 - inner1);
    // Walls across the axis, wider at the top than at the foot.
    let e = synth::bridge::pier_extent(&s.params, &s.params.piers[0]);
    let width = |pts: &[V3], z0: f64, z1: f64| {
        let ys: Vec<f64> = pts.iter().filter(|p| p.z > z0 && p.z < z1).map(|p| p.y).collect();
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) - ys.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let h = e.top - e.bottom;
    for w in &walls {
        let (low, high) = (width(w, e.bottom, e.bottom + 0.25 * h), width(w, e.top - 0.25 * h, e.top - 0.05 * h));
        assert!(
            low > 2.0 * q1.along[0] && high > low + 0.3 * (q1.across[1] - q1.across[0]),
            "wall widths {low:.2} → {high:.2} m"
        );
    }
}

#[test]
fn field_density_scales_the_points_and_the_survey_is_repeatable() {
    let full = small_field(None);
    let quarter = small_field(Some(0.25));
    assert!((quarter.angular_step_deg - 1.0).abs() < 1e-12, "step {}", quarter.angular_step_deg);
    let ratio = quarter.merged.len() as f64 / full.merged.len() as f64;
    assert!((0.2..0.3).contains(&ratio), "quarter density gives {ratio:.3} of the points");
    // Per element too: a quarter of the points on each pier.
    let count = |s: &Synthetic, n: &str| s.segmented.iter().find(|(m, _)| m == n).map_or(0, |(_, c)| c.len()) as f64;
    for n in ["pier_1", "pier_2", "foundation"] {
        let r = count(&quarter, n) / count(&full, n);
        assert!((0.15..0.35).contains(&r), "{n}: {r:.3}");
    }
    let again = small_field(Some(0.25));
    assert_eq!(again.merged.len(), quarter.merged.len());
    assert!(
        (0..again.merged.len()).all(|i| again.merged.world(i) == quarter.merged.world(i)),
        "same options, same points"
    );
    // Off by default, and then absent from the options file.
    let text = serde_json::to_string(&SynthOptions::default()).unwrap();
    assert!(!text.contains("field") && !text.contains("density"), "{text}");
    let err = synth::generate(&SynthOptions { density: Some(0.0), ..small_opts() }).err().expect("refused").to_string();
    assert_eq!(err, "synth: density 0 is outside 0.01–16");
}

// Multi-span layouts (issue 16): the named presets and random layouts.

/// What a layout's truth should hold: spans, rectangular piers, circular columns, cylinders and pads.
#[derive(Debug, PartialEq)]
struct Counts {
    spans: usize,
    rect_piers: usize,
    columns: usize,
    cylinders: usize,
    pads: usize,
}

/// The counts a layout spec implies: an end pier pair at both ends, then per interior support its piers
/// and its footing.
fn expected(spec: &synth::layout::LayoutSpec) -> Counts {
    use synth::layout::{FootingKind, PierSpec};
    let mut c = Counts { spans: spec.spans.len(), rect_piers: 4, columns: 0, cylinders: 0, pads: 0 };
    for s in &spec.supports {
        match s.pier {
            PierSpec::Wall { .. } => c.rect_piers += 1,
            PierSpec::TwinWalls => c.rect_piers += 2,
            PierSpec::Columns { count, .. } => c.columns += count,
        }
        c.cylinders += usize::from(s.footing == FootingKind::Cylinder);
        c.pads += usize::from(s.footing == FootingKind::Rectangle);
    }
    c
}

/// The counts the truth of a survey holds.
fn truth_counts(s: &Synthetic) -> Counts {
    use synth::truth::{FootingShape, PierShape};
    let t = &s.truth;
    let shaped = |shape| t.piers.iter().filter(|p| p.shape == shape).count();
    let footings = t.all_footings();
    let cylinders = footings.iter().filter(|f| matches!(f.shape, FootingShape::Cylinder { .. })).count();
    Counts {
        spans: t.supports.len() - 1,
        rect_piers: shaped(PierShape::Rectangle),
        columns: shaped(PierShape::Circle),
        cylinders,
        pads: footings.len() - cylinders,
    }
}

/// A coarse survey of a layout: a preset, or a random layout drawn from `seed`.
fn layout_survey(preset: Preset, random_seed: Option<u64>) -> Synthetic {
    let opts = SynthOptions {
        preset,
        layout: random_seed.map(|_| synth::LayoutChoice::Random),
        seed: random_seed.unwrap_or(1),
        points: Some(200_000),
        ..small_opts()
    };
    synth::generate(&opts).expect("layout survey")
}

/// Scan points of every pier and every footing, points of each column within a few mm of its truth
/// cylinder, and a haunched girder's soffit deepest over every interior support.
fn check_layout(s: &Synthetic, want: &Counts, what: &str) {
    assert_eq!(&truth_counts(s), want, "{what}: truth counts");
    let t = &s.truth;
    let labels = s.merged.label().unwrap();
    let mut per_label = [0usize; 256];
    for &l in labels {
        per_label[l as usize] += 1;
    }
    let footings = t.all_footings();
    for (name, code) in t.piers.iter().map(|p| (&p.name, p.label)).chain(footings.iter().map(|f| (&f.name, f.label))) {
        assert!(per_label[code as usize] >= 20, "{what}: {name} has {} points", per_label[code as usize]);
        assert!(s.segmented.iter().any(|(n, c)| n == name && !c.is_empty()), "{what}: no segmented {name}");
        assert_eq!(label::element_name(code).as_deref(), Some(name.as_str()));
    }
    // Every support names its own piers and footing, and they name it.
    for (k, sup) in t.supports.iter().enumerate() {
        assert!(!sup.piers.is_empty(), "{what}: support {k} has no pier");
        for name in &sup.piers {
            assert!(t.piers.iter().any(|p| &p.name == name && p.support == Some(k)), "{what}: {name} of support {k}");
        }
        for name in &sup.footings {
            assert!(footings.iter().any(|f| &f.name == name && f.support == Some(k)), "{what}: {name} of support {k}");
        }
        let kind = sup.footing_kind != synth::layout::FootingKind::None;
        assert_eq!(sup.footings.len(), usize::from(kind), "{what}: support {k} footings");
    }
    column_points_lie_on_their_cylinders(s, what);
    if !s.params.section.depth_peaks.is_empty() {
        soffit_is_deepest_over_every_interior_support(s, what);
    }
}

fn column_points_lie_on_their_cylinders(s: &Synthetic, what: &str) {
    let labels = s.merged.label().unwrap();
    for p in s.truth.piers.iter().filter(|p| p.shape == synth::truth::PierShape::Circle) {
        let errors: Vec<f64> = (0..s.merged.len())
            .filter(|&i| labels[i] == p.label)
            .filter_map(|i| {
                let w = s.merged.world(i);
                // The circle below and above the point's height, interpolated.
                let k = p.circles.iter().position(|c| c.z >= w[2])?.max(1);
                let (a, b) = (&p.circles[k - 1], &p.circles[k]);
                let f = ((w[2] - a.z) / (b.z - a.z)).clamp(0.0, 1.0);
                let c = [0, 1].map(|j| a.centre[j] + f * (b.centre[j] - a.centre[j]));
                let r = a.radius + f * (b.radius - a.radius);
                Some((w[0] - c[0]).hypot(w[1] - c[1]) - r)
            })
            .collect();
        assert!(errors.len() >= 20, "{what}: {} has {} points", p.name, errors.len());
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let worst = errors.iter().map(|e| e.abs()).fold(0.0, f64::max);
        let line =
            format!("{what}: {} off its cylinder by {:.2} mm RMS, {:.2} mm at worst", p.name, rms * 1e3, worst * 1e3);
        eprintln!("{line} ({} points)", errors.len());
        assert!(rms < 0.004 && worst < 0.015, "{line}");
    }
}

/// The lowest girder return near each interior support lies well below the lowest return round the
/// middle of both neighbouring spans: the scan shows a haunch over every interior support.
fn soffit_is_deepest_over_every_interior_support(s: &Synthetic, what: &str) {
    let girder: Vec<V3> =
        local_points(s, &s.merged).into_iter().filter(|(_, l)| *l == label::GIRDER).map(|(p, _)| p).collect();
    let lowest = |x: f64| {
        girder.iter().filter(|p| (p.x - x).abs() < 3.0 && p.y.abs() < 1.5).map(|p| p.z).fold(f64::INFINITY, f64::min)
    };
    let sup: Vec<f64> = s.params.supports.iter().map(|q| q.station).collect();
    let rise = 0.3 * (s.params.section.depth_max - s.params.section.depth_min);
    for w in sup.windows(3) {
        let (before, over, after) = (lowest((w[0] + w[1]) / 2.0), lowest(w[1]), lowest((w[1] + w[2]) / 2.0));
        eprintln!(
            "{what}: lowest girder return {over:.2} m over the support at {:.1} m, {before:.2} / {after:.2} m mid-span",
            w[1]
        );
        assert!(
            over < before - rise && over < after - rise,
            "{what}: soffit {over:.2} m over the support at {:.1} m, {before:.2} / {after:.2} m mid-span",
            w[1]
        );
    }
}

#[test]
fn synth_three_span_preset_stands_on_walls_on_pads() {
    let s = layout_survey(Preset::ThreeSpan, None);
    let want = Counts { spans: 3, rect_piers: 6, columns: 0, cylinders: 0, pads: 2 };
    check_layout(&s, &want, "three-span");
    assert!(
        s.params.section.depth_peaks.is_empty()
            && s.truth.girder.sections.iter().all(|g| g.depth == s.params.section.depth_min)
    );
}

#[test]
fn synth_viaduct_preset_stands_on_column_pairs_on_pads() {
    let s = layout_survey(Preset::Viaduct, None);
    check_layout(&s, &Counts { spans: 5, rect_piers: 4, columns: 8, cylinders: 0, pads: 4 }, "viaduct");
}

#[test]
fn synth_mixed4_preset_has_every_support_kind() {
    let s = layout_survey(Preset::Mixed4, None);
    check_layout(&s, &Counts { spans: 4, rect_piers: 7, columns: 3, cylinders: 1, pads: 2 }, "mixed4");
    let names: Vec<&str> = s.segmented.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names.iter().filter(|n| n.starts_with("foundation_")).count(), 3, "{names:?}");
}

/// A random layout's survey holds what its spec draws.
fn check_random(seed: u64) {
    let s = layout_survey(Preset::Small, Some(seed));
    check_layout(&s, &expected(&synth::layout::random(seed)), &format!("random seed {seed}"));
}

/// Seven haunched spans: twin walls on nothing, on a pad and on a cylinder, three columns on pads, a wall
/// on a pad.
#[test]
fn synth_random_layout_seed_1() {
    check_random(1);
}

/// Two spans of constant depth on two columns on a cylinder.
#[test]
fn synth_random_layout_seed_5() {
    check_random(5);
}

/// One span between the end pier pairs.
#[test]
fn synth_random_layout_seed_9() {
    check_random(9);
}

/// `--layout random --seed N` from the command line: the same seed writes the same bytes in every file,
/// another seed another bridge; `--help` teaches the presets and the option.
#[test]
fn synth_random_layout_is_byte_identical_for_a_seed_and_help_teaches_it() {
    let (a, b, c) = (temp_dir("layout-a"), temp_dir("layout-b"), temp_dir("layout-c"));
    for (dir, seed) in [(&a, "5"), (&b, "5"), (&c, "6")] {
        let out = dir.to_str().unwrap();
        crate::common::run_ok(
            &["synth", "--layout", "random", "--seed", seed, "--points", "20000", "--out", out],
            dir.parent().unwrap(),
        );
    }
    let files = files_under(&a);
    assert!(files.iter().any(|f| f.ends_with("segmented/foundation.ply")), "seed 5 has one cylinder: {files:?}");
    for f in &files {
        let rel = f.strip_prefix(&a).unwrap();
        assert!(std::fs::read(f).unwrap() == std::fs::read(b.join(rel)).unwrap(), "{} differs", rel.display());
    }
    let params = |d: &Path| {
        let t: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("truth.json")).unwrap()).unwrap();
        t["params"].clone()
    };
    assert_ne!(params(&a), params(&c), "seeds 5 and 6 draw the same bridge");
    let help = String::from_utf8(crate::common::run_ok(&["synth", "--help"], &a).stdout).unwrap();
    for word in ["three-span", "viaduct", "mixed4", "--layout", "random", "foundation_K"] {
        assert!(help.contains(word), "synth --help does not mention {word}");
    }
}

/// A valley under a layout is levelled round every footing, so each stands embedded in flat ground and
/// shows above it all round.
#[test]
fn synth_valley_levels_the_ground_round_every_footing_of_a_layout() {
    let field = synth::Phenomena { valley: true, ..Default::default() };
    let p = SynthOptions { preset: Preset::Mixed4, field, ..SynthOptions::default() }.bridge_params();
    assert_eq!(p.footings.len(), 3);
    for (k, f) in p.footings.iter().enumerate() {
        let r = f.plan_radius();
        let (x0, y0) = (f.station(), f.offset());
        let ground: Vec<f64> = (0..=20)
            .flat_map(|i| (0..=20).map(move |j| (x0 - r + r * i as f64 / 10.0, y0 - r + r * j as f64 / 10.0)))
            .filter(|&(x, y)| f.holds(x, y, 0.0))
            .map(|(x, y)| p.terrain.height(x, y))
            .collect();
        let (lo, hi) = ground.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
        assert!(hi - lo < 1e-6, "footing {}: ground varies by {:.3} m over it", k + 1, hi - lo);
        let bottom = p.footing_bottom(f);
        assert!(bottom < lo - 0.2 && bottom + f.height() > hi + 0.3, "footing {} not embedded and showing", k + 1);
    }
}
