//! Deviation analysis: hand-computed cases through the public API, agreement with the simulated noise of
//! a synthetic scan, the command line end to end, and the committed report schema.

use crate::common;

use asbuilt::PointCloud;
use asbuilt::base::mesh::Mesh;
use asbuilt::cloud::io;
use asbuilt::element::ElementClass;
use asbuilt::inspect::{self, InspectOptions, Reference, ReferenceSolid};
use asbuilt::model::LocalFrame;
use asbuilt::synth::{self, Preset, SynthOptions, label};
use std::path::Path;

/// A box [x0, x1] × [y0, y1] × [z0, z1] as 12 outward triangles.
fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Mesh {
    let v: Vec<[f64; 3]> =
        (0..8).map(|i| [[lo[0], hi[0]][i & 1], [lo[1], hi[1]][(i >> 1) & 1], [lo[2], hi[2]][(i >> 2) & 1]]).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    Mesh { vertices: v, triangles: quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect() }
}

/// A pier-like box standing at projected coordinates, in a local frame with a whole-metre origin.
fn box_reference() -> Reference {
    Reference {
        bridge: "Box".into(),
        frame: LocalFrame { origin: [512_000.0, 6_612_000.0, 250.0], rotation: 0.0 },
        elements: vec![ReferenceSolid {
            id: "pier_1".into(),
            name: "Pier 1".into(),
            class: ElementClass::Pier,
            mesh: cuboid([0.0; 3], [2.0, 1.0, 4.0]),
        }],
        alignment: None,
    }
}

fn cloud_at(reference: &Reference, local: &[[f64; 3]]) -> PointCloud {
    let world: Vec<[f64; 3]> = local.iter().map(|p| reference.frame.to_world(*p)).collect();
    PointCloud::from_world(&world).unwrap()
}

#[test]
fn hand_computed_points_around_a_box_at_projected_coordinates() {
    let r = box_reference();
    let pts = [
        [1.0, 0.5, 4.010],   // 10 mm above the top
        [1.0, -0.020, 2.0],  // 20 mm in front of the y = 0 face
        [1.0, 0.5, 3.970],   // 30 mm below the top, inside: exactly at the tolerance
        [2.030, 0.5, 2.0],   // 30 mm beyond x = 2: at the tolerance
        [2.040, 0.5, 2.0],   // 40 mm: over
        [1.0, 0.5, 2.0],     // centre: 0.5 m inside (nearest the y faces): under
        [2.24, 1.32, 2.0],   // beyond the vertical edge x = 2, y = 1 by 0.4 m (3-4-5): over
        [2.0, 0.5, 5.0],     // 1 m above: not compared
        [2.003, 1.004, 4.0], // beyond the edge by 5 mm (3-4-5)
    ];
    let cloud = cloud_at(&r, &pts);
    let index = r.index();
    let d = inspect::deviations(&r, &index, &cloud, 0.5);
    let want = [0.010, 0.020, -0.030, 0.030, 0.040, -0.5, 0.4, f64::NAN, 0.005];
    for (k, (&got, &w)) in d.distance.iter().zip(&want).enumerate() {
        if w.is_nan() {
            assert!(got.is_nan() && !d.compared(k), "point {k}: {got}");
        } else {
            assert!((got - w).abs() < 1e-9, "point {k}: {got} vs {w}");
        }
    }
    let rep = inspect::analyse(&r, &cloud, &d, None, &InspectOptions::default(), "box", &[]);
    assert_eq!((rep.counts.total, rep.counts.compared, rep.counts.not_compared), (9, 8, 1));
    let s = rep.elements[0].stats.all.as_ref().unwrap();
    assert_eq!((s.in_tol_count, s.over_tol_count, s.under_tol_count), (5, 2, 1));
    assert_eq!(s.count, 8);
    assert!((s.max_mm - 400.0).abs() < 1e-6 && (s.min_mm + 500.0).abs() < 1e-6);
    assert!(rep.bridge_stats.structural.is_none(), "no labels, no split");
}

#[test]
fn labels_split_structural_points_from_clutter_and_clusters_locate_a_bulge() {
    let r = box_reference();
    // A 10 × 10 grid of points on the top, a 3 × 3 patch of it raised 80 mm; 5 clutter points 0.2 m above.
    let mut pts = Vec::new();
    let mut labels = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            let bulge = (3..6).contains(&i) && (3..6).contains(&j);
            pts.push([0.1 + 0.2 * i as f64, 0.05 + 0.1 * j as f64, if bulge { 4.08 } else { 4.0 }]);
            labels.push(label::pier(1));
        }
    }
    for k in 0..5 {
        pts.push([0.2 + 0.3 * k as f64, 0.5, 4.2]);
        labels.push(label::RAILING);
    }
    let mut cloud = cloud_at(&r, &pts);
    cloud.set_label(labels);
    let opts = InspectOptions { cluster_min_points: 5, ..InspectOptions::default() };
    let ins = inspect::inspect(&r, &cloud, &opts, "box", &[]);
    let g = &ins.report.bridge_stats;
    let (s, c) = (g.structural.as_ref().unwrap(), g.clutter.as_ref().unwrap());
    assert_eq!((s.count, c.count, g.all.as_ref().unwrap().count), (100, 5, 105));
    assert!((c.avg_mm - 200.0).abs() < 1e-6 && (c.std_dev_mm).abs() < 1e-6);
    assert_eq!(s.over_tol_count, 9);
    assert!((s.max_mm - 80.0).abs() < 1e-6 && (s.p50_mm).abs() < 1e-6);
    // The clutter is out of tolerance too, but only structural points make clusters.
    assert_eq!(ins.report.clusters.len(), 1, "{:?}", ins.report.clusters);
    let cl = &ins.report.clusters[0];
    assert_eq!((cl.points, cl.element.as_str()), (9, "pier_1"));
    assert!((cl.max_gap_mm - 80.0).abs() < 1e-6 && (cl.mean_mm - 80.0).abs() < 1e-6);
    let centre = r.frame.to_world([0.9, 0.45, 4.08]);
    assert!((0..3).all(|k| (cl.centre[k] - centre[k]).abs() < 1e-6), "{:?} vs {centre:?}", cl.centre);
    assert!((cl.extent_m[0] - 0.4).abs() < 1e-6 && (cl.extent_m[1] - 0.2).abs() < 1e-6);
    // The histogram holds the structural points only, its range following them: 91 at 0, the 9 at +80 mm
    // within it too (the clutter at +200 mm is not in it).
    let h = &ins.report.classes[0].histogram;
    assert_eq!((h.counts.iter().sum::<u64>(), h.above, h.below), (100, 0, 0));
    assert!(h.lo_mm <= 0.0 && (80.0..120.0).contains(&h.hi_mm), "{h:?}");
}

/// Points on the box's start face (x = 0) from its vertical edge at y = 0 across 0.8 m, z 1–3 m, `step` apart
/// (across, up), with ±5 mm of deterministic noise; `corner(y, z)` moves the point at (y, z), where it returns one. The side
/// face beyond the edge is not seen (from a station in front of the start face).
fn corner_scan(step: [f64; 2], corner: impl Fn(f64, f64) -> Option<[f64; 3]>) -> Vec<[f64; 3]> {
    let mut state = 12345u64;
    let mut noise = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01
    };
    let mut pts = Vec::new();
    for k in 0..=(2.0 / step[1]).round() as usize {
        let z = 1.0 + step[1] * k as f64;
        for j in 0..=(0.8 / step[0]).round() as usize {
            let y = step[0] * j as f64;
            pts.push(corner(y, z).unwrap_or([0.0, y, z]));
        }
    }
    pts.iter().map(|p| [p[0] + noise(), p[1] + noise(), p[2]]).collect()
}

/// The structure's corner rounded (radius 0.2 m) where the model's is sharp: a strip along the edge up to 59 mm
/// deep, 2 m long (the foreign p3's rounded pier corners made such strips, 38 mm deep). It is no finding (a rounded corner follows the arc); a flat-floored spall of the same
/// corner, 40 mm deep over 0.35 × 0.6 m, is one.
#[test]
fn a_rounded_corner_the_model_leaves_sharp_is_no_finding_but_a_corner_spall_is() {
    let r = box_reference();
    let radius = 0.2;
    // On the arc: the start face's points within the radius of the edge, moved onto it toward its centre
    // (radius, radius), which spreads them from the arc's 45° point to where it meets the face.
    let arc = |p: [f64; 3]| -> [f64; 3] {
        let (cx, cy) = (radius, radius);
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        let l = dx.hypot(dy);
        [cx + dx / l * radius, cy + dy / l * radius, p[2]]
    };
    // Sparse and noisy, as the foreign strips were (14 points over 0.1 m²): densely sampled with little
    // noise, the arc's depth changes too much within a cell of the region, which is then taken for clutter.
    let step = [0.03, 0.08];
    let rounded: Vec<[f64; 3]> = corner_scan(step, |_, _| None)
        .into_iter()
        .map(|p| if p[0] < radius && p[1] < radius { arc(p) } else { p })
        .collect();
    let ins = inspect::inspect(&r, &cloud_at(&r, &rounded), &InspectOptions::default(), "box", &[]);
    assert!(ins.report.findings.is_empty(), "{:#?}", ins.report.findings);
    let line = ins.report.residue.iter().find(|l| l.element == "pier_1").expect("a residue line for the corner");
    assert!(line.rounded_corners >= 1 && line.summary.contains("rounded"), "{line:?}");

    let spall = corner_scan(step, |y, z| (y <= 0.35 && (1.5..=2.1).contains(&z)).then_some([0.04, y, z]));
    let ins = inspect::inspect(&r, &cloud_at(&r, &spall), &InspectOptions::default(), "box", &[]);
    let f = &ins.report.findings;
    assert_eq!(f.len(), 1, "{f:#?}");
    assert_eq!((f[0].direction.as_str(), f[0].face.as_str()), ("recess", "start face"));
    assert!((f[0].depth_mm + 40.0).abs() < 2.0 && (f[0].area_m2 / 0.21 - 1.0).abs() < 0.3, "{:?}", f[0]);
}

#[test]
fn section_slab_lists_the_largest_gaps() {
    let r = box_reference();
    // Points on the x = 2 face at heights 0.5 … 3.5 m, one 60 mm proud at 2.5 m; a horizontal slab at
    // H = 252.5 (local z = 2.5) takes only the points within ±5 cm of it.
    let pts: Vec<[f64; 3]> = (0..7).map(|k| [if k == 4 { 2.06 } else { 2.0 }, 0.5, 0.5 + 0.5 * k as f64]).collect();
    let cloud = cloud_at(&r, &pts);
    let opts = InspectOptions { slabs: vec![inspect::Slab::pier_height(252.5, 0.05)], ..InspectOptions::default() };
    let ins = inspect::inspect(&r, &cloud, &opts, "box", &[]);
    let sec = &ins.report.sections[0];
    assert_eq!(sec.stats.as_ref().unwrap().count, 1);
    let gap = &sec.largest_gaps[0];
    assert!((gap.deviation_mm - 60.0).abs() < 1e-6 && gap.element == "pier_1");
    let at = r.frame.to_world([2.06, 0.5, 2.5]);
    assert!((0..3).all(|k| (gap.at[k] - at[k]).abs() < 1e-6));
}

/// The nearest-element search against the truth surfaces of a synthetic scan gives back the simulated
/// noise: range noise σ = 1.2 mm + 10 ppm·range along the ray, i.e. σ·|cos θ| along the surface normal.
#[test]
fn synthetic_scan_deviations_agree_with_the_simulated_noise() {
    let t0 = std::time::Instant::now();
    let opts = SynthOptions { preset: Preset::Small, angular_step_deg: Some(0.4), ..SynthOptions::default() };
    let s = synth::generate(&opts).unwrap();
    let pl = s.truth.placement;
    let structural = synth::accuracy::element_class;
    let elements: Vec<ReferenceSolid> = s
        .meshes
        .iter()
        .filter_map(|(name, m)| {
            let class = structural(name)?;
            let mesh =
                Mesh { vertices: m.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(), triangles: m.triangles.clone() };
            Some(ReferenceSolid { id: name.clone(), name: name.clone(), class, mesh })
        })
        .collect();
    assert_eq!(elements.len(), 2 + s.params.piers.len() + s.params.footings.len());
    // Placement: local x along the bearing (clockwise from north) = 90° − bearing counter-clockwise from east.
    let frame = LocalFrame { origin: pl.origin, rotation: (90.0 - pl.azimuth_deg).to_radians() };
    let reference = Reference { bridge: "small".into(), frame, elements, alignment: None };
    let ins = inspect::inspect(&reference, &s.merged, &InspectOptions::default(), "truth", &["synth".into()]);
    let d = &ins.deviations;
    let labels = s.merged.label().unwrap();
    // Station of every point: the merged scan is the stations in order.
    let station: Vec<[f64; 3]> =
        s.stations.iter().flat_map(|r| std::iter::repeat_n(r.true_pose.translation, r.points)).collect();
    assert_eq!(station.len(), s.merged.len());
    let index = reference.index();
    let (mut sum, mut sum2, mut expected2, mut n) = (0.0, 0.0, 0.0, 0usize);
    for i in 0..s.merged.len() {
        if label::element_name(labels[i]).is_none() {
            continue;
        }
        assert!(d.compared(i), "structural point {i} not compared");
        let p = reference.local_of(&s.merged, i);
        let (near, _) = index.nearest(p, 0.5, None).unwrap();
        let e = &reference.elements[near.element as usize];
        let t = e.mesh.triangles[near.triangle as usize].map(|k| e.mesh.vertices[k as usize]);
        let (u, v) = ([0, 1, 2].map(|k| t[1][k] - t[0][k]), [0, 1, 2].map(|k| t[2][k] - t[0][k]));
        let nrm = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let w = s.merged.world(i);
        let ray = [0, 1, 2].map(|k| w[k] - station[i][k]);
        let range = ray.iter().map(|c| c * c).sum::<f64>().sqrt();
        let nn = nrm.iter().map(|c| c * c).sum::<f64>().sqrt();
        let ray_local = frame.dir_to_local(ray);
        let cos = (0..3).map(|k| ray_local[k] * nrm[k]).sum::<f64>().abs() / (range * nn);
        let sigma = 0.0012 + 10e-6 * range;
        expected2 += (sigma * cos).powi(2);
        sum += d.distance[i];
        sum2 += d.distance[i] * d.distance[i];
        n += 1;
    }
    let nf = n as f64;
    let (avg, std) = (sum / nf, (sum2 / nf - (sum / nf).powi(2)).sqrt());
    let expected = (expected2 / nf).sqrt();
    eprintln!(
        "{n} structural points: avg {:.4} mm, std {:.4} mm, expected σ⊥ {:.4} mm ({:.1} s)",
        avg * 1e3,
        std * 1e3,
        expected * 1e3,
        t0.elapsed().as_secs_f64()
    );
    assert!(n > 10_000, "{n} points");
    assert!(avg.abs() < 0.0005, "avg {avg}");
    assert!((std / expected - 1.0).abs() < 0.10, "std {std} vs expected {expected}");
    // The report's structural figures are the same numbers.
    let rs = ins.report.bridge_stats.structural.as_ref().unwrap();
    assert_eq!(rs.count as usize, n);
    assert!((rs.avg_mm - avg * 1e3).abs() < 1e-6 && (rs.std_dev_mm - std * 1e3).abs() < 1e-6);
    assert!(rs.in_tol_pct > 99.9, "{}", rs.in_tol_pct);
}

/// Points on the outer faces of the sample bridge's model, pushed off along the face normal by a known
/// amount per class, labelled like a segmented scan; plus clutter near and far.
fn offset_scan(m: &asbuilt::model::Model) -> (PointCloud, Vec<f64>) {
    let offset = |c: ElementClass| match c {
        ElementClass::Girder => 0.005,
        ElementClass::Pier => -0.008,
        ElementClass::Foundation => 0.020,
        ElementClass::Terrain => 0.040,
        ElementClass::Other => unreachable!("the sample model has no 'other' element"),
    };
    let code = |c: ElementClass| match c {
        ElementClass::Girder => label::GIRDER,
        ElementClass::Pier => label::pier(1),
        ElementClass::Foundation => label::FOUNDATION,
        ElementClass::Terrain => label::TERRAIN,
        ElementClass::Other => unreachable!("the sample model has no 'other' element"),
    };
    let mut rng = common::Rng(7);
    let (mut world, mut labels, mut want) = (Vec::new(), Vec::new(), Vec::new());
    for s in &m.solids {
        let mesh = s.body.mesh();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
            let (u, v) = ([0, 1, 2].map(|k| b[k] - a[k]), [0, 1, 2].map(|k| c[k] - a[k]));
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let len = n.iter().map(|x| x * x).sum::<f64>().sqrt();
            let n = n.map(|x| x / len);
            // Outer faces only: no girder junction or end caps, no pier tops / bottoms, no footing caps.
            let horizontal_axis_face = s.class == ElementClass::Girder && n[2].abs() < 0.2 && {
                let along = [0.866_025_403_784_438_6, 0.5];
                (n[0] * along[0] + n[1] * along[1]).abs() > 0.9
            };
            let cap = matches!(s.class, ElementClass::Pier | ElementClass::Foundation) && n[2].abs() > 0.9;
            if horizontal_axis_face || cap {
                continue;
            }
            let count = (len / 2.0 / 0.5).ceil() as usize; // about one point per 0.5 m²
            for _ in 0..count {
                let (mut x, mut y) = (rng.f01(), rng.f01());
                if x + y > 1.0 {
                    (x, y) = (1.0 - x, 1.0 - y);
                }
                let d = offset(s.class);
                let p = [0, 1, 2].map(|k| a[k] + x * u[k] + y * v[k] + d * n[k]);
                world.push(m.frame.to_world(p));
                labels.push(code(s.class));
                want.push(d);
            }
        }
    }
    // Clutter: railings 0.2 m above the deck (compared, as clutter) and birds 3 m above (not compared).
    let mid = asbuilt::model::sample::MID;
    for (k, h) in [0.2, 3.0].into_iter().enumerate() {
        for j in 0..50 {
            world.push([mid[0] + 0.5 * j as f64 * 0.866, mid[1] + 0.5 * j as f64 * 0.5, mid[2] + 0.5 * k as f64 + h]);
            labels.push(label::RAILING);
            want.push(f64::NAN);
        }
    }
    let mut cloud = PointCloud::from_world(&world).unwrap();
    cloud.set_label(labels);
    (cloud, want)
}

fn bin(args: &[&str], dir: &Path) -> std::process::Output {
    crate::common::run(args, dir)
}

/// The sample bridge's model and [`offset_scan`] of it, written as `dir`/scan.las; the elements file path.
fn sample_scan(dir: &Path) -> (asbuilt::model::Model, PointCloud, Vec<f64>, String) {
    let elements = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/elements_small.json");
    let set = asbuilt::element::ElementSet::read(&elements).unwrap();
    let model = asbuilt::model::build(&set, &Default::default()).unwrap();
    let (cloud, want) = offset_scan(&model);
    io::write(&dir.join("scan.las"), &cloud, &Default::default()).unwrap();
    (model, cloud, want, elements.to_str().unwrap().to_string())
}

#[test]
fn command_line_writes_report_and_deviation_clouds() {
    let dir = common::scratch("inspect", "cli");
    let (model, cloud, want, el) = sample_scan(&dir);
    let o = bin(
        &[
            "inspect",
            "--model",
            &el,
            "--scan",
            "scan.las",
            "--out",
            "out",
            "--station",
            "20",
            "--height",
            "252",
            "--json",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["counts"]["total"], cloud.len());
    let report: inspect::InspectReport =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(report.counts.not_compared, 50);
    assert_eq!((report.counts.not_compared_structural, report.counts.not_compared_clutter), (Some(0), Some(50)));
    let clutter = report.bridge_stats.clutter.as_ref().unwrap();
    assert_eq!(clutter.count, 50);
    for (c, mm) in report.classes.iter().zip([5.0, -8.0, 20.0, 40.0]) {
        let s = c.stats.structural.as_ref().unwrap();
        // Coordinates are stored in 10 µm steps: a point's deviation is exact to ≤ 9 µm.
        assert!(
            (s.p50_mm - mm).abs() < 0.01 && (s.avg_mm - mm).abs() < 0.5,
            "{:?}: p50 {} avg {} (want {mm})",
            c.class,
            s.p50_mm,
            s.avg_mm
        );
    }
    assert_eq!(report.elements.len(), model.solids.len());
    // The two asked for, then each girder segment at its mid-station and each pier at its mid-height.
    let girders = model.solids.iter().filter(|s| s.class == asbuilt::element::ElementClass::Girder).count();
    let piers: Vec<&str> = model
        .solids
        .iter()
        .filter(|s| s.class == asbuilt::element::ElementClass::Pier)
        .map(|s| s.id.as_str())
        .collect();
    assert_eq!(report.sections.len(), 2 + girders + piers.len());
    let defaults = &report.sections[2 + girders..];
    assert!(defaults.iter().zip(&piers).all(|(s, p)| s.element.as_deref() == Some(*p) && s.stats.is_some()));
    assert!(defaults.iter().all(|s| s.largest_gaps.iter().all(|g| Some(&g.element) == s.element.as_ref())));
    let girder_section = &report.sections[0];
    assert!((girder_section.stats.as_ref().unwrap().p50_mm - 5.0).abs() < 0.01, "{girder_section:?}");
    assert!(report.clusters.is_empty(), "all offsets are within tolerance: {:?}", report.clusters);

    // deviation.ply: the signed deviation per point as `scalar_deviation` (m), NaN where not compared.
    let ply = io::read(&dir.join("out/deviation.ply"), &Default::default()).unwrap();
    let dev = ply.scalar("scalar_deviation").expect("scalar_deviation read back");
    assert_eq!(ply.len(), cloud.len());
    let exact = dev.iter().zip(&want).filter(|(d, w)| w.is_finite() && (**d as f64 - **w).abs() < 1e-5).count();
    let structural = want.iter().filter(|w| w.is_finite()).count();
    assert!(exact as f64 > 0.99 * structural as f64, "{exact} of {structural} exact");
    assert!(dev[dev.len() - 1].is_nan() && ply.rgb().unwrap()[dev.len() - 1] == [160 * 257; 3]);
    // deviation.las: the same colours and labels, the deviation as the extra bytes field `deviation`.
    let las = io::read(&dir.join("out/deviation.las"), &Default::default()).unwrap();
    assert_eq!(las.rgb(), ply.rgb());
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(las.scalar("deviation").expect("extra bytes read back")), bits(dev));
    assert_eq!(las.label(), cloud.label());

    let html = std::fs::read_to_string(dir.join("out/report.html")).unwrap();
    assert!(
        html.contains("data:image/png;base64,iVBOR") && html.contains("<svg"),
        "embedded plan/elevation and histograms"
    );
    // Self-contained: the 3D view's script and data are inline, nothing is loaded from anywhere.
    assert!(
        !html.contains("{{")
            && !html.contains("<script src")
            && !html.contains("src=\"http")
            && !html.contains("href=\"http")
            && !html.contains("import(")
            && html.contains("<div id=\"view3d\"")
    );
    assert!(html.contains("NPRA R762 class B") && html.contains("Girder segment 1"));
    assert_eq!(html.matches("<figure class=\"section\">").count(), report.sections.len(), "a figure per 2D compare");
    // The summary comes first: each class's verdict before any full table.
    let (summary, appendix) = (html.find("id=\"summary\"").unwrap(), html.find("id=\"appendix\"").unwrap());
    assert!(summary < appendix && html[..appendix].matches("<span class=\"pass\">").count() >= 4);
    for c in &report.classes {
        let v = c.verdict.as_ref().expect("every class has points");
        assert!(v.pass && v.findings_out_of_tolerance == 0 && v.loa.starts_with("LOA"), "{c:?}");
    }

    // statistics.csv: report.json's rows, one per scope and population, every line as wide as the header.
    let csv = std::fs::read_to_string(dir.join("out/statistics.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == rows[0].len()), "{csv}");
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    let girder = rows.iter().find(|r| r[0] == "class" && r[1] == "girder" && r[col("population")] == "structural");
    let want = report.classes[0].stats.structural.as_ref().unwrap();
    let girder = girder.expect("the girder class's structural row");
    assert_eq!(girder[col("rms_mm")].parse::<f64>().unwrap(), want.rms_mm);
    assert_eq!((girder[col("verdict")], girder[col("count")]), ("pass", want.count.to_string().as_str()));
    let populations = |g: &inspect::report::Group| g.populations().count();
    let scopes = populations(&report.bridge_stats)
        + report.classes.iter().map(|c| populations(&c.stats)).sum::<usize>()
        + report.elements.iter().map(|e| populations(&e.stats)).sum::<usize>()
        + report.sections.iter().map(|s| s.stats.iter().count() + s.elements.len()).sum::<usize>();
    assert_eq!(rows.len(), 1 + scopes);
}

/// The same synthetic scan compared with elements.json and with the bridge.ifc exported from it gives the
/// same figures: the IFC reader recovers ids, classes and the very surfaces (the footing's cylinder is
/// tessellated by the same rule), in the frame of IfcMapConversion.
#[test]
fn command_line_reads_the_exported_ifc_as_the_model() {
    let dir = common::scratch("inspect", "ifc");
    let (_, _, _, el) = sample_scan(&dir);
    let el = el.as_str();
    for args in [
        &["export", "--elements", el, "--out", "bridge.ifc"][..],
        &["export", "--elements", el, "--out", "turned.ifc", "--align-to-girder"],
    ] {
        let o = bin(args, &dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let report = |model: &str, out: &str| -> inspect::InspectReport {
        let o = bin(&["inspect", "--model", model, "--scan", "scan.las", "--out", out, "--height", "252"], &dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(o.stderr.is_empty(), "no warnings: {}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(dir.join(out).join("report.json")).unwrap()).unwrap()
    };
    let want = report(el, "json");
    for (ifc, out) in [("bridge.ifc", "ifc"), ("turned.ifc", "turned")] {
        let got = report(ifc, out);
        assert_eq!(got.counts.compared, want.counts.compared, "{ifc}");
        assert_eq!(got.classes.len(), 4);
        for (g, w) in got.classes.iter().zip(&want.classes) {
            assert_eq!(g.class, w.class);
            let (g, w) = (g.stats.structural.as_ref().unwrap(), w.stats.structural.as_ref().unwrap());
            assert_eq!(g.count, w.count, "{ifc} {:?}", w);
            assert!((g.rms_mm - w.rms_mm).abs() < 0.01 && (g.avg_mm - w.avg_mm).abs() < 0.01, "{ifc}: {g:?} vs {w:?}");
        }
        let ids = |r: &inspect::InspectReport| {
            r.elements.iter().map(|e| (e.id.clone(), e.name.clone(), e.class)).collect::<Vec<_>>()
        };
        assert_eq!(ids(&got), ids(&want), "{ifc}: ids, names and classes recovered");
    }
    let o = bin(&["inspect", "--model", "bridge.ifc", "--scan", "scan.las", "--out", "x", "--station", "20"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--station needs"));
}

#[test]
fn command_line_names_the_line_of_a_corrupt_ifc_and_refuses_bad_lengths() {
    let dir = common::scratch("inspect", "refuse");
    std::fs::write(dir.join("a.xyz"), "1 2 3\n").unwrap();
    let head = "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n";
    std::fs::write(
        dir.join("bridge.ifc"),
        format!("{head}#1=IFCCARTESIANPOINT((0.,0.,0.));\n#2=IFCDIRECTION((1.,,0.));\nENDSEC;\nEND-ISO-10303-21;\n"),
    )
    .unwrap();
    let o = bin(&["inspect", "--model", "bridge.ifc", "--scan", "a.xyz", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.trim(), "error: bridge.ifc:7: expected a value, found ','");
    std::fs::write(
        dir.join("empty.ifc"),
        format!("{head}#1=IFCBEAM('g',$,'Girder',$,$,$,#9,'g1',$);\nENDSEC;\nEND-ISO-10303-21;\n"),
    )
    .unwrap();
    let o = bin(&["inspect", "--model", "empty.ifc", "--scan", "a.xyz", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("error: empty.ifc: no usable element")
            && e.contains("#1 IFCBEAM 'Girder' left out: #9 is referenced but not defined"),
        "{e}"
    );
    let o = bin(&["inspect", "--model", "bridge.ifc", "--scan", "a.xyz", "--out", "out", "--cutoff=-1"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--cutoff (-1)"));
    assert!(!dir.join("out").exists());
}

/// `schemas/asbuilt.report.schema.json` is the schema of the report types (rewrite it with
/// `ASBUILT_BLESS=1 cargo test --test inspect report_schema`).
#[test]
fn report_schema_is_committed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/asbuilt.report.schema.json");
    let schema = inspect::schema();
    if std::env::var_os("ASBUILT_BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&schema).unwrap() + "\n").unwrap();
    }
    let committed: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(committed, schema, "report types changed: rewrite the schema with ASBUILT_BLESS=1");
}

#[test]
fn ground_classified_scans_are_not_split_by_label() {
    // An ordinary ASPRS classification (ground 2, the rest unclassified 1) says nothing about clutter.
    let r = box_reference();
    let mut cloud = cloud_at(&r, &[[1.0, 0.5, 4.01], [1.0, 0.5, 4.02]]);
    cloud.set_label(vec![label::TERRAIN, 1]);
    assert!(inspect::structural_mask(&cloud, true).is_none());
    cloud.set_label(vec![label::pier(1), 1]);
    assert_eq!(inspect::structural_mask(&cloud, true), Some(vec![true, false]));
    assert!(inspect::structural_mask(&cloud, false).is_none());
}

/// The truth surfaces of a synthetic survey (as scanned: with any settled pier moved) as the reference.
/// The truth meshes of a synthetic survey as the reference, in a frame that is not turned to the bridge
/// (asbuilt's models are not, unless asked): local x is grid East, so the bridge (bearing 48°) runs across it.
fn truth_reference(s: &synth::Synthetic) -> Reference {
    let class = synth::accuracy::element_class;
    let pl = s.truth.placement;
    let elements = s
        .meshes
        .iter()
        .filter_map(|(name, m)| {
            let vertices = m
                .vertices
                .iter()
                .map(|v| {
                    let w = pl.to_world(v);
                    [0, 1, 2].map(|k| w[k] - pl.origin[k])
                })
                .collect();
            let mesh = Mesh { vertices, triangles: m.triangles.clone() };
            Some(ReferenceSolid { id: name.clone(), name: name.clone(), class: class(name)?, mesh })
        })
        .collect();
    Reference {
        bridge: "small".into(),
        frame: LocalFrame { origin: pl.origin, rotation: 0.0 },
        elements,
        alignment: None,
    }
}

/// Findings on the small synthetic bridge against its truth surfaces, three seeds: none without defects
/// (mixed pixels at every edge, railings, lamp posts, bushes and a vehicle in the scan), and with planted
/// defects each spall and bulge of ≥ 0.1 m² and ≥ 20 mm found once on its element, with its direction,
/// area within 30 % and depth within 5 mm, and nothing else (a settled pier moves parallel to its faces
/// and is no surface deviation); the missing railing found as a railing gap where it was taken out.
#[test]
fn planted_defects_are_found_and_a_sound_bridge_has_no_findings() {
    let t0 = std::time::Instant::now();
    let defects: Vec<synth::defects::Defect> = [
        "spall:girder:left:8:0.4:40",
        "spall:girder:underside:24:0.25:25",
        "bulge:pier_1:left:2:0.3:30",
        "railing:left:20:4",
        "settle:pier_2:30",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    for seed in [1, 2, 3] {
        for planted in [false, true] {
            let opts = SynthOptions {
                preset: Preset::Small,
                seed,
                angular_step_deg: Some(0.3),
                defects: if planted { defects.clone() } else { Vec::new() },
                ..SynthOptions::default()
            };
            let s = synth::generate(&opts).unwrap();
            let reference = truth_reference(&s);
            let r =
                inspect::inspect(&reference, &s.merged, &InspectOptions::default(), "truth", &["synth".into()]).report;
            let summary: Vec<String> = r
                .findings
                .iter()
                .map(|f| format!("{} {} {:.3} m² {:+.1} mm", f.element, f.region, f.area_m2, f.depth_mm))
                .collect();
            eprintln!("seed {seed}, defects planted {planted}: {} findings {summary:?}", r.findings.len());
            let surface: Vec<_> =
                s.truth.defects.iter().filter(|p| p.area_m2 >= 0.1 && p.depth_mm.abs() >= 20.0).collect();
            assert_eq!(s.truth.defects.len(), if planted { defects.len() } else { 0 });
            assert_eq!(r.findings.len(), surface.len(), "seed {seed}, planted {planted}: {summary:#?}");
            for p in surface {
                let dist = |f: &inspect::report::Finding| {
                    (0..3).map(|k| (f.centre[k] - p.centre[k]).powi(2)).sum::<f64>().sqrt()
                };
                let f = r
                    .findings
                    .iter()
                    .filter(|f| f.element == p.element && dist(f) < p.area_m2.sqrt())
                    .min_by(|a, b| dist(a).total_cmp(&dist(b)));
                let f = f.unwrap_or_else(|| panic!("seed {seed}: {:?} not found: {summary:#?}", p.defect));
                assert_eq!(f.direction, if p.depth_mm > 0.0 { "bulge" } else { "recess" });
                assert!(
                    (f.area_m2 / p.area_m2 - 1.0).abs() <= 0.3,
                    "seed {seed}: area {} vs planted {}",
                    f.area_m2,
                    p.area_m2
                );
                assert!(
                    (f.depth_mm - p.depth_mm).abs() <= 5.0,
                    "seed {seed}: depth {} vs planted {}",
                    f.depth_mm,
                    p.depth_mm
                );
                assert!(f.confidence == "high" && f.severity > 0.0);
                // Named in the bridge's terms, though the frame runs at 42° to the bridge: the planted face,
                // and on the girder a chainage range holding the planted centre.
                let (face, at) = match &p.defect {
                    synth::defects::Defect::Spall { face, at, .. } | synth::defects::Defect::Bulge { face, at, .. } => {
                        (face.as_str(), *at)
                    }
                    _ => unreachable!("only spalls and bulges have an area"),
                };
                let named = match face {
                    "left" | "right" => format!("{face} side"),
                    "start" | "end" => format!("{face} face"),
                    f => f.to_string(),
                };
                assert_eq!(f.face, named, "seed {seed}: {}", f.region);
                if p.element == "girder" {
                    let range = f.region.rsplit("chainage ").next().unwrap().trim_end_matches(" m");
                    let (a, b) = range.split_once('–').unwrap();
                    let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
                    let half = p.area_m2.sqrt() / 2.0;
                    assert!(
                        a < at && at < b && (a - (at - half)).abs() < 0.2 && (b - (at + half)).abs() < 0.2,
                        "seed {seed}: {} for a patch at {at} m",
                        f.region
                    );
                }
            }
            // The missing railing: one gap, on its side, where the pieces wholly inside the asked-for stretch
            // were taken out, as long as they reached.
            let railing: Vec<_> =
                s.truth.defects.iter().filter(|p| matches!(p.defect, synth::defects::Defect::Railing { .. })).collect();
            let gaps: Vec<String> = r.railing_gaps.iter().map(|g| g.region.clone()).collect();
            eprintln!(
                "  railing gaps {gaps:?}, unseen {:?}",
                r.railing_unseen.iter().map(|g| &g.region).collect::<Vec<_>>()
            );
            assert_eq!(r.railing_gaps.len(), railing.len(), "seed {seed}: {gaps:?}");
            for p in railing {
                let synth::defects::Defect::Railing { side, .. } = &p.defect else { unreachable!() };
                let g = &r.railing_gaps[0];
                let off = (0..2).map(|k| (g.centre[k] - p.centre[k]).powi(2)).sum::<f64>().sqrt();
                assert_eq!(&g.side, side, "seed {seed}: {}", g.region);
                assert!(off < 0.3, "seed {seed}: {} is {off:.2} m from the removed stretch's centre", g.region);
                assert!(
                    (g.length_m - p.length_m).abs() < 0.3,
                    "seed {seed}: {} for {:.2} m taken out",
                    g.region,
                    p.length_m
                );
                assert!(g.deck_edge_seen_pct >= 80.0);
            }
            // The settled pier stands clear of the soffit by what it sank; every other pier meets it.
            let settled: Vec<_> =
                s.truth.defects.iter().filter(|p| matches!(p.defect, synth::defects::Defect::Settle { .. })).collect();
            let tops: Vec<String> =
                r.pier_tops.iter().map(|t| format!("{} {:?} mm clear {}", t.element, t.gap_mm, t.clear)).collect();
            eprintln!("  pier tops {tops:?}");
            assert_eq!(r.pier_tops.len(), 2, "seed {seed}: {tops:?}");
            for t in &r.pier_tops {
                let sank = settled.iter().find(|p| p.element == t.element);
                assert_eq!(t.clear, sank.is_some(), "seed {seed}: {tops:?}");
                if let Some(p) = sank {
                    let gap = t.gap_mm.unwrap();
                    assert!((gap + p.depth_mm).abs() <= 5.0, "seed {seed}: {gap:.1} mm for {} mm", -p.depth_mm);
                    // A clear pier was measured: the scan's soffit says how small a gap it can tell.
                    let res = t.resolution_mm.unwrap();
                    assert!(res >= 5.0 && res < gap, "seed {seed}: resolution {res:.1} mm for a {gap:.1} mm gap");
                }
            }
            // Ranked by severity; the residue is one line per element.
            assert!(r.findings.windows(2).all(|w| w[0].severity >= w[1].severity));
            let mut ids: Vec<&str> = r.residue.iter().map(|l| l.element.as_str()).collect();
            ids.dedup();
            assert_eq!(ids.len(), r.residue.len());
        }
    }
    eprintln!("six synthetic surveys inspected in {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn defect_specs_parse_or_say_why_not() {
    use synth::defects::Defect;
    assert!(matches!("spall:girder:left:8:0.4:40".parse::<Defect>(), Ok(Defect::Spall { depth_mm: 40.0, .. })));
    assert!("spall:girder:sideways:8:0.4:40".parse::<Defect>().unwrap_err().contains("face"));
    assert!("bulge:pier_1:left:2:0.3".parse::<Defect>().unwrap_err().contains("expected"));
    assert!("crack:girder".parse::<Defect>().unwrap_err().contains("unknown defect"));
    assert!("settle:pier_1:-3".parse::<Defect>().is_err());
    let opts = SynthOptions {
        preset: Preset::Small,
        angular_step_deg: Some(1.0),
        defects: vec!["spall:pier_9:left:2:0.3:30".parse().unwrap()],
        ..SynthOptions::default()
    };
    assert!(synth::generate(&opts).err().unwrap().to_string().contains("pier_9"));
}

/// A model another tool might write, in `unit` (metres per file unit, with its IFC unit entity): an IfcBeam
/// extruded from an IfcRectangleProfileDef (400 × 800 mm, 5 m long, at x = 10 m: meshed by the geometry
/// kernel) and an IfcRailing as a 1 m IfcTriangulatedFaceSet cube at y = 5 m (read by asbuilt itself),
/// georeferenced by an IfcMapConversion in metres turned 30°, whose Scale takes the file unit to the metre.
fn foreign_ifc(unit: f64, unit_entity: &str) -> String {
    let u = |mm: f64| asbuilt::ifc::step::real(mm * 1e-3 / unit).unwrap();
    let cube: Vec<String> = (0..8)
        .map(|k| {
            format!(
                "({},{},{})",
                u(1000.0 * (k & 1) as f64),
                u(5000.0 + 1000.0 * (k >> 1 & 1) as f64),
                u(1000.0 * (k >> 2) as f64)
            )
        })
        .collect();
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    format!(
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('f.ifc','',(''),(''),'','','');\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
         #1={unit_entity}\n#2=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);\n#3=IFCUNITASSIGNMENT((#1,#2));\n\
         #4=IFCCARTESIANPOINT((0.,0.,0.));\n#5=IFCAXIS2PLACEMENT3D(#4,$,$);\n\
         #6=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#5,$);\n\
         #7=IFCPROJECT('0aBCdEfGhIjKlMnOpQrSt0',$,'Foreign bridge',$,$,$,$,(#6),#3);\n\
         #8=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n#9=IFCPROJECTEDCRS('EPSG:25832',$,$,$,$,$,#8);\n\
         #10=IFCMAPCONVERSION(#6,#9,512345.678,6612345.432,100.,{c},{s},{scale});\n\
         #20=IFCCARTESIANPOINT(({x},0.,0.));\n#21=IFCAXIS2PLACEMENT3D(#20,$,$);\n#22=IFCLOCALPLACEMENT($,#21);\n\
         #23=IFCRECTANGLEPROFILEDEF(.AREA.,$,$,{w},{h});\n#24=IFCDIRECTION((0.,0.,1.));\n\
         #25=IFCEXTRUDEDAREASOLID(#23,$,#24,{d});\n#26=IFCSHAPEREPRESENTATION(#6,'Body','SweptSolid',(#25));\n\
         #27=IFCPRODUCTDEFINITIONSHAPE($,$,(#26));\n#28=IFCBEAM('1aBCdEfGhIjKlMnOpQrSt1',$,'Main girder',$,$,#22,#27,'G1',$);\n\
         #30=IFCCARTESIANPOINTLIST3D(({cube}),$);\n\
         #31=IFCTRIANGULATEDFACESET(#30,$,.T.,((1,3,2),(2,3,4),(5,6,7),(6,8,7),(1,2,5),(2,6,5),(3,7,4),(4,7,8),(1,5,3),(3,5,7),(2,4,6),(4,8,6)),$);\n\
         #32=IFCSHAPEREPRESENTATION(#6,'Body','Tessellation',(#31));\n#33=IFCPRODUCTDEFINITIONSHAPE($,$,(#32));\n\
         #34=IFCLOCALPLACEMENT($,#5);\n#35=IFCRAILING('1aBCdEfGhIjKlMnOpQrSt2',$,'Parapet',$,$,#34,#33,$,$);\n\
         ENDSEC;\nEND-ISO-10303-21;\n",
        scale = asbuilt::ifc::step::real(unit).unwrap(),
        x = u(10000.0),
        w = u(400.0),
        h = u(800.0),
        d = u(5000.0),
        cube = cube.join(","),
    )
}

/// Scan points `out` metres off the beam's top and the cube's top, in map coordinates (the 30° turn and the
/// false origin applied here by hand), as XYZ text.
fn foreign_scan(out_beam: f64, out_cube: f64) -> String {
    foreign_scan_scaled(out_beam, out_cube, 1.0)
}

/// [`foreign_scan`] for a map whose heights are `fz` times the model's (IfcMapConversionScaled.FactorZ).
fn foreign_scan_scaled(out_beam: f64, out_cube: f64, fz: f64) -> String {
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let mut text = String::new();
    let mut put = |x: f64, y: f64, z: f64| {
        text += &format!("{:.5} {:.5} {:.5}\n", 512345.678 + c * x - s * y, 6612345.432 + s * x + c * y, 100.0 + z);
    };
    for i in 0..20 {
        for j in 0..20 {
            let (a, b) = (i as f64 / 19.0, j as f64 / 19.0);
            put(9.85 + 0.3 * a, -0.35 + 0.7 * b, 5.0 * fz + out_beam);
            put(0.05 + 0.9 * a, 5.05 + 0.9 * b, fz + out_cube);
        }
    }
    text
}

/// A model in millimetres and the same in inches, extruded profile and face set, georeferenced with a Scale
/// to the map's metres, give the deviations planted in the scan (5 mm over the beam, −3 mm into the cube),
/// with the beam compared as a girder and the railing as "other".
#[test]
fn foreign_ifc_in_millimetres_and_inches_reads_in_its_units() {
    let dir = common::scratch("inspect", "foreign_units");
    std::fs::write(dir.join("scan.xyz"), foreign_scan(0.005, -0.003)).unwrap();
    let models = [
        ("mm.ifc", 1e-3, "IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);".to_string()),
        (
            "inch.ifc",
            0.0254,
            "IFCCONVERSIONBASEDUNIT(#40,.LENGTHUNIT.,'INCH',#41);\n#40=IFCDIMENSIONALEXPONENTS(1,0,0,0,0,0,0);\n\
             #41=IFCMEASUREWITHUNIT(IFCLENGTHMEASURE(0.0254),#8);"
                .to_string(),
        ),
    ];
    for (name, unit, entity) in models {
        std::fs::write(dir.join(name), foreign_ifc(unit, &entity)).unwrap();
        let out = format!("out_{name}");
        let o = bin(&["inspect", "--model", name, "--scan", "scan.xyz", "--out", &out, "--cutoff", "0.05"], &dir);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(o.stderr.is_empty(), "{name}: no warnings: {}", String::from_utf8_lossy(&o.stderr));
        let r: inspect::InspectReport =
            serde_json::from_str(&std::fs::read_to_string(dir.join(&out).join("report.json")).unwrap()).unwrap();
        assert_eq!(r.counts.compared, 800, "{name}");
        let by: Vec<(&str, ElementClass, f64, f64)> = r
            .elements
            .iter()
            .map(|e| {
                (e.id.as_str(), e.class, e.stats.all.as_ref().unwrap().avg_mm, e.stats.all.as_ref().unwrap().std_dev_mm)
            })
            .collect();
        assert_eq!(by.len(), 2, "{name}: {by:?}");
        let (beam, rail) = (by[0], by[1]);
        assert_eq!((beam.0, beam.1), ("G1", ElementClass::Girder), "{name}");
        assert_eq!((rail.0, rail.1), ("1aBCdEfGhIjKlMnOpQrSt2", ElementClass::Other), "{name}");
        assert!((beam.2 - 5.0).abs() < 0.01 && beam.3 < 0.01, "{name}: beam {beam:?}");
        assert!((rail.2 + 3.0).abs() < 0.01 && rail.3 < 0.01, "{name}: railing {rail:?}");
        assert!(r.classes.iter().any(|c| c.class == ElementClass::Other), "{name}: the 'other' class is reported");
    }
}

/// What the geometry kernel cannot mesh is named: the element, its body's representation type, the item and
/// its profile (buildingSMART's fixed-reference-swept-area-solid.ifc, an IfcFixedReferenceSweptAreaSolid of an
/// IfcDerivedProfileDef along an alignment).
#[test]
fn foreign_ifc_names_what_could_not_be_read() {
    let dir = common::scratch("inspect", "foreign_unread");
    std::fs::write(dir.join("a.xyz"), "1 2 3\n").unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/foreign/fixed-reference-swept-area-solid.ifc");
    let o = bin(&["inspect", "--model", model.to_str().unwrap(), "--scan", "a.xyz", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no usable element")
            && e.contains("#107 IFCBUILTELEMENT 'SimpleProfile' left out: body #122 'AdvancedSweptSolid': #113 IFCFIXEDREFERENCESWEPTAREASOLID of IFCDERIVEDPROFILEDEF"),
        "{e}"
    );
    assert!(!dir.join("out").exists());
    // A file whose shapes are all on non-elements says what it holds.
    let spaces = foreign_ifc(1.0, "IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);")
        .replace("IFCBEAM(", "IFCSPACE(")
        .replace("IFCRAILING(", "IFCANNOTATION(");
    std::fs::write(dir.join("spaces.ifc"), spaces).unwrap();
    let o = bin(&["inspect", "--model", "spaces.ifc", "--scan", "a.xyz", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("no physical element (IfcElement) with a shape, only 1 IFCANNOTATION, 1 IFCSPACE"), "{e}");
    assert!(!dir.join("out").exists());
}

/// IFC2X3 has no IfcMapConversion: Revit and the buildingSMART georeferencing guide write the property sets
/// ePSet_MapConversion and ePSet_ProjectedCRS on the project instead. The same beam in millimetres, so
/// georeferenced, gives the same +5 mm.
#[test]
fn foreign_ifc2x3_reads_the_map_conversion_property_set() {
    let dir = common::scratch("inspect", "foreign_2x3");
    std::fs::write(dir.join("scan.xyz"), foreign_scan(0.005, -0.003)).unwrap();
    let ifc4 = foreign_ifc(1e-3, "IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);");
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let pset = format!(
        "#9=IFCPROPERTYSINGLEVALUE('MapUnit',$,IFCLABEL('METRE'),$);\n\
         #11=IFCPROPERTYSET('1aBCdEfGhIjKlMnOpQrSt4',$,'ePSet_ProjectedCRS',$,(#9,#12));\n\
         #12=IFCPROPERTYSINGLEVALUE('Name',$,IFCLABEL('EPSG:25832'),$);\n\
         #13=IFCPROPERTYSINGLEVALUE('Eastings',$,IFCLENGTHMEASURE(512345.678),$);\n\
         #14=IFCPROPERTYSINGLEVALUE('Northings',$,IFCLENGTHMEASURE(6612345.432),$);\n\
         #15=IFCPROPERTYSINGLEVALUE('OrthogonalHeight',$,IFCLENGTHMEASURE(100.),$);\n\
         #16=IFCPROPERTYSINGLEVALUE('XAxisAbscissa',$,IFCREAL({c}),$);\n\
         #17=IFCPROPERTYSINGLEVALUE('XAxisOrdinate',$,IFCREAL({s}),$);\n\
         #18=IFCPROPERTYSINGLEVALUE('Scale',$,IFCREAL(0.001),$);\n\
         #19=IFCPROPERTYSET('1aBCdEfGhIjKlMnOpQrSt5',$,'ePSet_MapConversion',$,(#13,#14,#15,#16,#17,#18));\n\
         #36=IFCRELDEFINESBYPROPERTIES('1aBCdEfGhIjKlMnOpQrSt6',$,$,$,(#7),#19);\n"
    );
    let text: String = ifc4
        .replace("FILE_SCHEMA(('IFC4'))", "FILE_SCHEMA(('IFC2X3'))")
        .lines()
        .filter(|l| {
            !l.starts_with("#9=") && !l.starts_with("#10=") && !(30..=35).any(|k| l.starts_with(&format!("#{k}=")))
        })
        .map(String::from)
        .collect::<Vec<_>>()
        .join("\n")
        .replace("#20=", &format!("{pset}#20="));
    assert!(!text.contains("IFCMAPCONVERSION") && !text.contains("IFCTRIANGULATEDFACESET"));
    std::fs::write(dir.join("m.ifc"), text).unwrap();
    let o = bin(&["inspect", "--model", "m.ifc", "--scan", "scan.xyz", "--out", "out", "--cutoff", "0.05"], &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "no warnings: {}", String::from_utf8_lossy(&o.stderr));
    let r: inspect::InspectReport =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out").join("report.json")).unwrap()).unwrap();
    // The cube's points are 5 m from the beam, beyond the cut-off.
    assert_eq!((r.counts.compared, r.elements.len()), (400, 1));
    let beam = r.elements[0].stats.all.as_ref().unwrap();
    assert!((beam.avg_mm - 5.0).abs() < 0.01 && beam.std_dev_mm < 0.01, "{beam:?}");
}

/// IfcMapConversionScaled (IFC 4.3) scales the grid per axis: with FactorZ 1.001 the beam's top is 5 mm higher
/// in the map than its model height, and the scan planted 5 mm over that reads +5 mm (0 if the factor were lost).
#[test]
fn foreign_ifc_map_conversion_scaled_applies_its_factors() {
    let dir = common::scratch("inspect", "foreign_scaled");
    std::fs::write(dir.join("scan.xyz"), foreign_scan_scaled(0.005, -0.003, 1.001)).unwrap();
    let text = foreign_ifc(1e-3, "IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);")
        .replace("FILE_SCHEMA(('IFC4'))", "FILE_SCHEMA(('IFC4X3_ADD2'))");
    let line = text.lines().find(|l| l.starts_with("#10=IFCMAPCONVERSION(")).unwrap();
    let scaled = line.replace("IFCMAPCONVERSION(", "IFCMAPCONVERSIONSCALED(").replace(");", ",1.,1.,1.001);");
    std::fs::write(dir.join("m.ifc"), text.replace(line, &scaled)).unwrap();
    let o = bin(&["inspect", "--model", "m.ifc", "--scan", "scan.xyz", "--out", "out", "--cutoff", "0.05"], &dir);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: inspect::InspectReport =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out").join("report.json")).unwrap()).unwrap();
    assert_eq!(r.counts.compared, 800);
    let avg: Vec<f64> = r.elements.iter().map(|e| e.stats.all.as_ref().unwrap().avg_mm).collect();
    assert!((avg[0] - 5.0).abs() < 0.01 && (avg[1] + 3.0).abs() < 0.01, "{avg:?}");
}
