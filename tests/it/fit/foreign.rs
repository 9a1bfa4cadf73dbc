//! Fitting hand-segmented clouds of a bridge asbuilt did not generate (the shared foreign-scans case
//! p1 and p3: an independent simulator's scanner, terrain and vegetation) against that simulator's truth:
//! the footing's top, the terrain's cover of the region of interest, and where the piers end below.
//! Reads `../shared/foreign-scans` beside the crate (or `$ASBUILT_FOREIGN_SCANS`) and skips, saying
//! why, when it is absent. p1's girder cloud (1.5 M points) is left out to keep the test fast; p2's is fitted,
//! as it is seen from one side only over half its span.

// Test code: a failed unwrap is a failed test with its message (clippy.toml allows it in #[test]s,
// not in the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use asbuilt::config::Fit;
use asbuilt::element::ElementClass;
use asbuilt::element::{ElementDef, ExtentSource, FaceSight, Geometry};
use asbuilt::fit::terrain::{Roi, Surroundings, height_at};
use asbuilt::fit::{Points, fit_points, fit_points_among, pier};
use std::path::{Path, PathBuf};

fn case_dir(case: &str) -> Option<PathBuf> {
    let root = std::env::var_os("ASBUILT_FOREIGN_SCANS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/foreign-scans"));
    let dir = root.join(case);
    if dir.join("truth.json").is_file() && dir.join("segmented").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: no foreign-scans case at {} (set ASBUILT_FOREIGN_SCANS or place shared/ beside the crate)",
            dir.display()
        );
        None
    }
}

/// The case's truth.json.
fn truth_of(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).expect("truth.json")).expect("truth JSON")
}

fn points(dir: &Path, name: &str) -> Points {
    let cloud = asbuilt::cloud::io::read(&dir.join("segmented").join(format!("{name}.laz")), &Default::default())
        .expect("a readable cloud");
    Points::from_cloud(&cloud)
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("a number")
}

/// The truth's region of interest (a rectangle given by its four world corners) as a [`Roi`].
fn truth_roi(truth: &serde_json::Value) -> Roi {
    let c: Vec<[f64; 2]> = truth["roi"]["world_polygon_xy"]
        .as_array()
        .expect("ROI corners")
        .iter()
        .map(|p| [num(&p[0]), num(&p[1])])
        .collect();
    let (dx, dy) = (c[1][0] - c[0][0], c[1][1] - c[0][1]);
    let l = dx.hypot(dy);
    let d = [dx / l, dy / l];
    // The fourth corner's side of the first edge gives the sign of the across extent.
    let t3 = -(c[3][0] - c[0][0]) * d[1] + (c[3][1] - c[0][1]) * d[0];
    Roi { o: c[0], d, s: (0.0, l), t: (t3.min(0.0), t3.max(0.0)) }
}

#[test]
fn foreign_p1_footing_terrain_and_pier_feet() {
    let Some(dir) = case_dir("p1") else { return };
    let truth = truth_of(&dir);
    let cfg = Fit::default();
    let mut elements: Vec<ElementDef> = Vec::new();

    // Footing: its top face at the truth's, though vegetation and stray returns lie above it.
    let f = fit_points(ElementClass::Foundation, &points(&dir, "foundation"), 1, Path::new("foundation"), &cfg)
        .expect("a footing");
    let Geometry::DrumFooting(fd) = &f[0].geometry else { panic!("not a footing") };
    let top = num(&truth["foundation"]["zmax"]);
    assert!((fd.z_max - top).abs() < 0.005, "footing top {:.4} m, truth {top:.4} m", fd.z_max);
    elements.extend(f);

    // Terrain: the TIN covers the whole region of interest, the parts no ground point reached included,
    // and meets the footing at the ground, though the footing's own wall hides the ground beside it
    // from most stations.
    let roi = truth_roi(&truth);
    let around = Surroundings { roi: Some(roi), ..Surroundings::of(&elements, &cfg) };
    let t = fit_points_among(ElementClass::Terrain, &points(&dir, "terrain"), 1, Path::new("terrain"), &cfg, &around)
        .expect("a terrain");
    let Geometry::Terrain(tin) = &t[0].geometry else { panic!("not a terrain") };
    let (centre, radius) = (&truth["foundation"]["centre_xy"], num(&truth["foundation"]["radius"]));
    let ground = num(&truth["foundation"]["ground_level"]);
    let worst = (0..36)
        .filter_map(|k| {
            let a = (k as f64 * 10.0).to_radians();
            let r = radius + 0.01;
            height_at(tin, [num(&centre[0]) + r * a.cos(), num(&centre[1]) + r * a.sin()]).map(|z| (z - ground).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("p1 terrain beside the footing: up to {:.0} mm off the ground level", worst * 1e3);
    assert!(worst < 0.03, "the terrain beside the footing lies up to {:.0} mm off the ground level", worst * 1e3);
    let (mut inside, mut covered) = (0usize, 0usize);
    let step = 2.0;
    let (ns, nt) = (((roi.s.1 - roi.s.0) / step) as usize, ((roi.t.1 - roi.t.0) / step) as usize);
    for i in 0..=ns {
        for j in 0..=nt {
            // Half a metre inside the outline: sliver triangles peeled off the edge may leave a seam.
            let s = (roi.s.0 + 0.5 + i as f64 * step).min(roi.s.1 - 0.5);
            let tt = (roi.t.0 + 0.5 + j as f64 * step).min(roi.t.1 - 0.5);
            let xy = [roi.o[0] + s * roi.d[0] - tt * roi.d[1], roi.o[1] + s * roi.d[1] + tt * roi.d[0]];
            inside += 1;
            covered += usize::from(height_at(tin, xy).is_some());
        }
    }
    let share = covered as f64 / inside as f64;
    assert!(share > 0.998, "the TIN covers {:.2} % of the region of interest", share * 100.0);
    elements.extend(t);

    // Piers: each reaches down to the ground or the footing it stands on (no gap under it), and not
    // below where the truth buries it.
    elements.extend(fit_truth_piers(&dir, &truth, &cfg));
    pier::attach_extents(&mut elements);
    for p in truth["piers"].as_array().expect("piers") {
        let name = p["name"].as_str().expect("a pier name");
        let e = elements.iter().find(|e| e.id == name).expect("the fitted pier");
        let Geometry::Pier(pd) = &e.geometry else { panic!("not a pier") };
        let bottom = pd.axis.origin[2] + pd.bottom.station * pd.axis.direction[2];
        let (ground_max, buried) = (num(&p["z_ground_max"]), num(&p["z_mesh_bottom"]));
        assert!(
            bottom <= ground_max + 0.02 && bottom >= buried,
            "{name}: bottom at {bottom:.3} m, the ground reaches {ground_max:.3} m, the truth solid {buried:.3} m"
        );
    }
}

/// The truth's girder centreline in plan: its start and unit direction.
fn truth_axis(truth: &serde_json::Value) -> ([f64; 2], [f64; 2]) {
    let g = &truth["girder"];
    let (s, e) = (&g["start_xy"], &g["end_xy"]);
    let (s, e) = ([num(&s[0]), num(&s[1])], [num(&e[0]), num(&e[1])]);
    let l = (e[0] - s[0]).hypot(e[1] - s[1]);
    (s, [(e[0] - s[0]) / l, (e[1] - s[1]) / l])
}

/// p2's girder is seen from one side only over half its span. Its fitted sections must stay on the
/// truth's straight axis there: with no section centres over that half, the axis was extrapolated with its
/// end curvature and the deck drifted 1.2 m aside (and a section crossed itself, so `run` stopped). The
/// bound is the case's registration error (2–5 cm on 7 stations, its README) with margin; the web tops,
/// where a web meets its cantilever, are at the same offset from the axis in every truth section.
#[test]
fn foreign_p2_one_sided_girder_stays_on_its_axis() {
    let Some(dir) = case_dir("p2") else { return };
    let truth = truth_of(&dir);
    let (o, d) = truth_axis(&truth);
    let lateral = |p: [f64; 3]| -(p[0] - o[0]) * d[1] + (p[1] - o[1]) * d[0];
    let web_top = lateral(std::array::from_fn(|k| num(&truth["girder"]["slices"][0]["points"][1][k]))).abs();
    let set = fit_points(ElementClass::Girder, &points(&dir, "girder"), 1, Path::new("girder"), &Fit::default())
        .expect("the girder fits");
    let mut worst = (0.0f64, 0.0f64);
    for e in &set {
        let Geometry::GirderSegment(g) = &e.geometry else { continue };
        for s in &g.sections {
            let (a, b) = (lateral(s.points[1].p), lateral(s.points[7].p));
            let centre = (a + b) / 2.0;
            let half = (a - b).abs() / 2.0;
            worst = (worst.0.max(centre.abs()), worst.1.max((half - web_top).abs()));
            assert!(centre.abs() < 0.1, "{}: section at {:.1} m is {centre:.3} m off the axis", e.id, s.station);
            assert!((half - web_top).abs() < 0.1, "{}: web tops {half:.3} m from the axis, truth {web_top:.3}", e.id);
        }
    }
    // Every section lofts: none crosses itself.
    let model = asbuilt::model::build(
        &asbuilt::element::ElementSet::new("p2", 25832, set),
        &asbuilt::model::ModelOptions::default(),
    );
    assert!(model.is_ok(), "the fitted girder does not model: {:?}", model.err());
    eprintln!("p2 girder: worst centre offset {:.3} m, worst web-top half width error {:.3} m", worst.0, worst.1);
}

/// The truth's pier or footing record named `name`.
/// Every pier the truth lists, fitted from its hand-segmented cloud.
fn fit_truth_piers(dir: &Path, truth: &serde_json::Value, cfg: &Fit) -> Vec<ElementDef> {
    let mut out = Vec::new();
    for p in truth["piers"].as_array().expect("piers") {
        let name = p["name"].as_str().expect("a pier name");
        let index: u32 = name.trim_start_matches("pier_").parse().expect("a pier number");
        out.extend(fit_points(ElementClass::Pier, &points(dir, name), index, Path::new(name), cfg).expect("a pier"));
    }
    out
}

fn truth_named<'a>(truth: &'a serde_json::Value, list: &str, name: &str) -> &'a serde_json::Value {
    truth[list].as_array().expect("a list").iter().find(|p| p["name"] == name).expect("a truth record")
}

#[test]
fn foreign_p3_circular_columns_and_rectangular_footings() {
    // p3: four spans on mixed supports; three circular columns stand on a rectangular footing, a wall on
    // another, twin walls on a cylinder. Each pier and footing is told round or rectangular from its own
    // slices, and the columns stand on the footing's top.
    let Some(dir) = case_dir("p3") else { return };
    let truth = truth_of(&dir);
    let cfg = Fit::default();
    let mut elements: Vec<ElementDef> = Vec::new();
    for f in truth["foundations"].as_array().expect("foundations") {
        let name = f["name"].as_str().expect("a name");
        let index: u32 = name.trim_start_matches("foundation_").parse().expect("a number");
        let fitted =
            fit_points(ElementClass::Foundation, &points(&dir, name), index, Path::new(name), &cfg).expect("a footing");
        let top = num(&f["zmax"]);
        match (&fitted[0].geometry, f["type"].as_str()) {
            (Geometry::DrumFooting(c), Some("cylinder")) => {
                let r = c.circles.iter().map(|c| c.radius).sum::<f64>() / c.circles.len() as f64;
                assert!((r - num(&f["radius"])).abs() < 0.005, "{name}: radius {r:.4} m, truth {}", f["radius"]);
                assert!((c.z_max - top).abs() < 0.005, "{name}: top {:.4} m, truth {top:.4} m", c.z_max);
            }
            (Geometry::PadFooting(p), Some("rect")) => {
                for t in f["corners_xy"].as_array().expect("corners") {
                    let (x, y) = (num(&t[0]), num(&t[1]));
                    let d = p.corners.iter().map(|c| (c[0] - x).hypot(c[1] - y)).fold(f64::INFINITY, f64::min);
                    assert!(d < 0.01, "{name}: the nearest fitted corner is {:.1} mm from the truth's", d * 1e3);
                }
                assert!((p.z_max - top).abs() < 0.005, "{name}: top {:.4} m, truth {top:.4} m", p.z_max);
            }
            (g, kind) => panic!("{name}: a {kind:?} footing fitted as {}", serde_json::to_value(g).unwrap()["kind"]),
        }
        elements.extend(fitted);
    }
    elements.extend(fit_truth_piers(&dir, &truth, &cfg));
    pier::attach_extents(&mut elements);
    for e in elements.iter().filter(|e| e.id.starts_with("pier_")) {
        let t = truth_named(&truth, "piers", &e.id);
        match (&e.geometry, t["shape"].as_str()) {
            (Geometry::Column(c), Some("circle")) => {
                let (r, centre) = (num(&t["radius"]), [num(&t["centre_xy"][0]), num(&t["centre_xy"][1])]);
                for s in &c.sections {
                    let off = (s.centre.p[0] - centre[0]).hypot(s.centre.p[1] - centre[1]);
                    assert!(off < 0.005, "{}: a circle centre {:.1} mm off the truth axis", e.id, off * 1e3);
                    assert!((s.radius - r).abs() < 0.003, "{}: radius {:.4} m, truth {r:.4} m", e.id, s.radius);
                }
                let bottom = c.axis.origin[2] + c.bottom.station * c.axis.direction[2];
                let footing = num(&truth_named(&truth, "foundations", t["foundation"].as_str().unwrap())["zmax"]);
                assert_eq!(c.bottom.source, ExtentSource::Foundation, "{}", e.id);
                assert!((bottom - footing).abs() < 0.005, "{}: foot {bottom:.4} m, footing top {footing:.4} m", e.id);
            }
            (Geometry::Pier(_), Some("rect")) => {}
            (g, shape) => panic!("{}: a {shape:?} pier fitted as {}", e.id, serde_json::to_value(g).unwrap()["kind"]),
        }
    }
}

#[test]
fn foreign_p3_wide_deck_edges_are_measured_where_they_are() {
    // p3's deck is 34 m wide: its 0.39 m edge faces get a handful of points in a 0.1 m slice of a thousand,
    // too few to fit, and were inferred 0.2-1.7 m inside the edge. Thicker slabs measure them.
    let Some(dir) = case_dir("p3") else { return };
    let truth = truth_of(&dir);
    let (o, d) = truth_axis(&truth);
    let lateral = |p: [f64; 3]| -(p[0] - o[0]) * d[1] + (p[1] - o[1]) * d[0];
    let edge = num(&truth["girder"]["deck_width"]) / 2.0;
    let set = fit_points(ElementClass::Girder, &points(&dir, "girder"), 1, Path::new("girder"), &Fit::default())
        .expect("the girder fits");
    let mut worst = 0.0f64;
    for e in &set {
        let Geometry::GirderSegment(g) = &e.geometry else { continue };
        for s in &g.sections {
            for k in [2, 3, 5, 6] {
                let off = lateral(s.points[k].p).abs() - edge;
                worst = worst.max(off.abs());
                assert!(
                    off.abs() < 0.02,
                    "{}: IP{} at {:.1} m is {:.0} mm off the deck edge",
                    e.id,
                    k + 1,
                    s.station,
                    off * 1e3
                );
            }
        }
    }
    eprintln!("p3 girder: worst deck edge offset {:.1} mm", worst * 1e3);
}

#[test]
fn foreign_p3_merged_scan_segments_into_every_pier_and_footing() {
    // p3's merged scan as `run --input` takes it: cleaned with the default filters, then segmented. The
    // far piers and walls are sampled coarser than the small-cluster filter's link radius, the deck top
    // is out of sight over most of its 34 m width, and a pad under three columns spans its support:
    // every one of the 10 piers and 3 footings (two pads and a drum) must come out, each footing with
    // its shape, as its own cloud.
    let Some(dir) = case_dir("p3") else { return };
    let merged = asbuilt::cloud::io::read(&dir.join("merged.laz"), &Default::default()).expect("merged.laz");
    let cfg = asbuilt::config::Config::default();
    let cleaned = asbuilt::prep::clean(&merged, &asbuilt::prep::CleanOptions::from_config(&cfg.clean)).expect("clean");
    let removed = merged.len() - cleaned.cloud.len();
    assert!(removed * 50 < merged.len(), "cleaning removed {removed} of {} points", merged.len());
    let seg = asbuilt::segment::segment(&cleaned.cloud, &cfg.segment).expect("segmentation");
    assert_eq!(seg.report.piers.len(), 10, "piers found: {:?}", seg.report.warnings);
    let mut shapes: Vec<&str> = seg.report.footings.iter().map(|f| f.shape).collect();
    shapes.sort_unstable();
    assert_eq!(shapes, ["circle", "rectangle", "rectangle"], "footings found: {:?}", seg.report.warnings);
    // Each pad's outline lies on its truth corners, though bushes stand beyond some of its faces.
    let truth: serde_json::Value = truth_of(&dir);
    for f in seg.report.footings.iter().filter_map(|f| f.corners) {
        let c = [(f[0][0] + f[2][0]) / 2.0, (f[0][1] + f[2][1]) / 2.0];
        let t = truth["foundations"]
            .as_array()
            .expect("foundations")
            .iter()
            .filter(|t| t["type"] == "rect")
            .min_by(|a, b| {
                let d = |t: &&serde_json::Value| (num(&t["centre_xy"][0]) - c[0]).hypot(num(&t["centre_xy"][1]) - c[1]);
                d(a).total_cmp(&d(b))
            })
            .expect("a truth pad");
        for q in t["corners_xy"].as_array().expect("corners") {
            let d = f.iter().map(|p| (p[0] - num(&q[0])).hypot(p[1] - num(&q[1]))).fold(f64::INFINITY, f64::min);
            assert!(d < 0.05, "{}: a pad corner found {:.0} mm from the truth's", t["name"], d * 1e3);
        }
    }
    let on_footings = seg.report.piers.iter().filter(|p| p.footing.is_some()).count();
    assert_eq!(on_footings, 6, "piers standing on a footing (twin walls, three columns, a wall)");
    let clouds = seg.element_clouds(&cleaned.cloud);
    for name in ["foundation_1", "foundation_2", "foundation_3"] {
        assert!(clouds.iter().any(|(n, c)| n == name && c.len() > 500), "no {name} cloud");
    }
    // The deck top is girder, not furniture: lamp posts are a few thousand points, not tens of thousands.
    let lamps = seg.labels.iter().filter(|&&l| l == asbuilt::segment::code::LAMP).count();
    assert!(lamps < 15_000, "{lamps} points labelled lamp posts");
}

/// p4 (a quarter of p1's density): no station sees the abutment-side face of an end pier, and its side
/// faces show only to 0.01-0.36 m short of it. Each end pier is fitted as thick along the axis as the
/// truth within 10 mm: the hidden face is placed from the side points pooled over all slices (each
/// slice's a lower bound), then as far out as its twin's or its mirror's at the other end of the bridge.
/// Before, the end piers came out 0.31-0.37 m thin (each slice's side points end somewhere along the
/// last stretch; the line through them ran through its middle, and no twin was consulted), then the pair
/// at one end 87 mm thin (both pairs' side points stop short; only the other end's show the corner). The
/// fillet radius that puts the face beyond the side points' ends is the other piers' where a pier's own
/// corners do not tell it: pier_5's fitted 0, and it came out 77 mm thin.
#[test]
fn foreign_p4_end_piers_are_as_thick_as_the_truth_across_their_unseen_faces() {
    let Some(dir) = case_dir("p4") else { return };
    let truth = truth_of(&dir);
    let axis = [num(&truth["frame"]["axis_direction_xy"][0]), num(&truth["frame"]["axis_direction_xy"][1])];
    let clouds: Vec<(String, asbuilt::PointCloud)> = truth["piers"]
        .as_array()
        .expect("piers")
        .iter()
        .map(|p| {
            let name = p["name"].as_str().expect("a pier name").to_string();
            let cloud =
                asbuilt::cloud::io::read(&dir.join("segmented").join(format!("{name}.laz")), &Default::default())
                    .expect("a readable cloud");
            (name, cloud)
        })
        .collect();
    let fitted = asbuilt::fit::fit_named(&clouds, &Fit::default()).expect("the piers fit");
    let mut checked = 0;
    for p in truth["piers"].as_array().expect("piers").iter().filter(|p| p["type"] == "end") {
        let name = p["name"].as_str().expect("a name");
        let want = num(&p["thickness_along_axis"]);
        let e = fitted.iter().find(|e| e.id == name).expect("a fitted pier");
        let Geometry::Pier(g) = &e.geometry else { panic!("{name} is not a rectangular pier") };
        let s = &g.sections[g.sections.len() / 2];
        let along: Vec<f64> = s.corners.iter().map(|v| v.p[0] * axis[0] + v.p[1] * axis[1]).collect();
        let got = along.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - along.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!("p4 {name}: {got:.3} m thick along the axis, truth {want:.3} m; faces {:?}", g.faces);
        let unseen = g.faces.iter().any(|f| matches!(f, FaceSight::UnseenAtLeast | FaceSight::UnseenFromCorners));
        assert!(unseen, "{name}: no face placed unseen");
        assert!((got - want).abs() < 0.01, "{name}: {got:.3} m thick along the axis, truth {want:.3} m");
        checked += 1;
    }
    assert_eq!(checked, 4, "p4 has two end supports of two piers each");
}
