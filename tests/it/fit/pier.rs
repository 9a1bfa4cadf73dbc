//! Rectangular pier fitting against known corners: constant and flaring piers, bushes at the foot,
//! outliers, arbitrary orientation.

use super::support::*;
use asbuilt::config::PierFit;
use asbuilt::element::{ExtentSource, Geometry, VertexStatus};
use asbuilt::fit::{Fitter, Points, pier::PierFitter};

/// Per corner: distance of a fitted corner from the nearest truth corner at its height.
fn corner_errors(p: &asbuilt::element::Pier, shape: &PierShape, place: &Placement) -> (Vec<f64>, Vec<f64>) {
    let (mut measured, mut inferred) = (Vec::new(), Vec::new());
    for s in &p.sections {
        for v in &s.corners {
            let l = place.to_local(v.p);
            let truth = shape.corners(l[2]);
            let e = truth.iter().map(|t| (t[0] - l[0]).hypot(t[1] - l[1])).fold(f64::INFINITY, f64::min);
            if v.status == VertexStatus::Measured { measured.push(e) } else { inferred.push(e) }
        }
    }
    (measured, inferred)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn fit(shape: &PierShape, seed: u64, bushes: bool) -> asbuilt::element::Pier {
    let cloud = pier_cloud(shape, seed, 400.0, bushes);
    let cfg = PierFit::default();
    let defs = PierFitter { cfg: &cfg, prior_fillet: None }.fit(&Points::from_world(&cloud), 2).expect("pier fits");
    assert_eq!(defs.len(), 1);
    assert_eq!(defs[0].id, "pier_2");
    let Geometry::Pier(p) = defs[0].geometry.clone() else { panic!("pier") };
    p
}

#[test]
fn pier_corners_match_truth_on_three_seeds() {
    let place = Placement::new(0.0);
    for (seed, rot, flare) in [(1u64, 38.0, 0.0), (2, 121.0, 0.0), (3, 75.0, 3.0)] {
        let shape =
            PierShape { centre: [3.0, -2.0], rotation_deg: rot, along: [5.9, 5.9 + flare], across: 2.2, height: 12.0 };
        let p = fit(&shape, seed, true);
        let (m, i) = corner_errors(&p, &shape, &place);
        let max = m.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "pier seed {seed} rot {rot} flare {flare}: {} sections, measured n={} rms={:.2} mm max={:.2} mm, inferred n={} rms={:.2} mm",
            p.sections.len(),
            m.len(),
            rms(&m) * 1e3,
            max * 1e3,
            i.len(),
            rms(&i) * 1e3
        );
        assert!(p.sections.len() >= 40, "{} sections", p.sections.len());
        assert!(rms(&m) <= 0.005 && max <= 0.020, "measured rms {:.2} max {:.2} mm", rms(&m) * 1e3, max * 1e3);
        assert!(rms(&i) <= 0.020, "inferred rms {:.2} mm", rms(&i) * 1e3);
        // Axis vertical, extents from the cloud's extremes.
        assert!(p.axis.direction[2] > 0.9999, "{:?}", p.axis.direction);
        assert_eq!((p.bottom.source, p.top.source), (ExtentSource::CloudExtreme, ExtentSource::CloudExtreme));
        assert!(
            (p.top.station - p.bottom.station - 12.0).abs() < 0.15,
            "height {:.3}",
            p.top.station - p.bottom.station
        );
    }
}

#[test]
fn a_face_hidden_over_the_lower_part_is_inferred() {
    let place = Placement::new(0.0);
    let shape = PierShape { centre: [0.0, 0.0], rotation_deg: 20.0, along: [5.9, 5.9], across: 2.2, height: 10.0 };
    let mut cloud = pier_cloud(&shape, 9, 400.0, false);
    // Hide the face between corners 2 and 3 (one long side) below 4 m.
    let c = shape.corners(0.0);
    let (a, b) = (c[2], c[3]);
    let n = {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l = d[0].hypot(d[1]);
        [-d[1] / l, d[0] / l]
    };
    cloud.retain(|w| {
        let l = place.to_local(*w);
        let off = (l[0] - a[0]) * n[0] + (l[1] - a[1]) * n[1];
        !(l[2] < 4.0 && off.abs() < 0.05)
    });
    let cfg = PierFit::default();
    let defs = PierFitter { cfg: &cfg, prior_fillet: None }.fit(&Points::from_world(&cloud), 1).expect("pier fits");
    let Geometry::Pier(p) = &defs[0].geometry else { panic!() };
    let low: Vec<_> = p.sections.iter().filter(|s| place.to_local(s.corners[0].p)[2] < 3.8).collect();
    assert!(!low.is_empty());
    assert!(
        low.iter().all(|s| s.corners.iter().filter(|v| v.status == VertexStatus::Inferred).count() == 2),
        "two corners inferred low down"
    );
    let (m, i) = corner_errors(p, &shape, &place);
    eprintln!("hidden face: measured rms {:.2} mm, inferred n={} rms {:.2} mm", rms(&m) * 1e3, i.len(), rms(&i) * 1e3);
    assert!(rms(&i) <= 0.020 && rms(&m) <= 0.005);
    assert!(defs[0].quality.inferred_share > 0.1 && !defs[0].quality.warnings.is_empty());
}

/// Half sizes (m) and corner fillet radius of the end pier of [`scanned_end_pier`], as on foreign p4.
const END_PIER: (f64, f64, f64) = (1.25, 3.15, 0.09);

/// How a scanner sampled an end pier's faces: along vertical columns (a point every 50 mm up 8 m, 1 mm
/// noise).
#[derive(Clone, Copy)]
enum Columns {
    /// A column every 10 mm over the seen faces and the arcs of the corners between them (the corners
    /// tell their radius).
    Dense,
    /// A column every 0.2 m, none on an arc: the side faces' columns stop `short` before their tangent
    /// points at the hidden corners (0 where the last column stood there, as on one p4 end pier; 0.27 m
    /// on its mirror at the other end), and 30 mm short of the seen corners.
    Sparse { short: f64 },
}

/// An end pier 2.5 × 6.3 m with corners rounded at 90 mm, centred `dx` along x, its face towards
/// `facing` x (±1) turned to an abutment and unseen, scanned along `columns`.
fn scanned_end_pier(dx: f64, facing: f64, columns: Columns, seed: u64) -> Vec<[f64; 3]> {
    let (a, b, r) = END_PIER;
    let mut rng = asbuilt::base::robust::Rng::new(seed);
    let mut plan: Vec<[f64; 2]> = Vec::new();
    let (step, back, short) = match columns {
        Columns::Dense => (0.01, 0.0, 0.0),
        Columns::Sparse { short } => (0.2, 0.03, short),
    };
    // The side faces y = ±b from the hidden corner's tangent point (less `short`) back to the seen
    // corner's.
    let mut x = a - r - short;
    while x >= -a + r + back {
        plan.extend([[x, b], [x, -b]]);
        x -= step;
    }
    // The seen face x = -a.
    let mut y = b - r - back;
    while y >= -b + r + back {
        plan.push([-a, y]);
        y -= step;
    }
    if matches!(columns, Columns::Dense) {
        for i in 0..=15 {
            let t = std::f64::consts::FRAC_PI_2 * i as f64 / 15.0;
            plan.extend([[-a + r - r * t.cos(), b - r + r * t.sin()], [-a + r - r * t.cos(), -b + r - r * t.sin()]]);
        }
    }
    let place = Placement::new(0.0);
    let mut out = Vec::new();
    for q in plan {
        for k in 0..=160 {
            let p = [dx + facing * q[0], q[1], k as f64 * 0.05].map(|c| c + 0.001 * gauss(&mut rng));
            out.push(place.to_world(p));
        }
    }
    out
}

/// How far out of the truth a fitted end pier ([`scanned_end_pier`] at `dx`, `facing`) puts its hidden
/// face, m (negative: short).
fn hidden_face_error(p: &asbuilt::element::Pier, dx: f64, facing: f64) -> f64 {
    let place = Placement::new(0.0);
    let x = p
        .sections
        .iter()
        .flat_map(|s| s.corners.iter().map(|v| facing * place.to_local(v.p)[0]))
        .fold(f64::MIN, f64::max);
    x - (facing * dx + END_PIER.0)
}

/// Fits named pier clouds together as `fit` does a bridge's, and returns the piers by id.
fn fit_piers_together(named: Vec<(&str, Vec<[f64; 3]>)>) -> Vec<asbuilt::element::ElementDef> {
    let cloud = |pts: &[[f64; 3]]| asbuilt::cloud::PointCloud::from_world(pts).expect("cloud");
    let named: Vec<_> = named.iter().map(|(id, pts)| (id.to_string(), cloud(pts))).collect();
    asbuilt::fit::fit_named(&named, &asbuilt::config::Fit::default()).expect("fit")
}

fn pier_of<'a>(set: &'a [asbuilt::element::ElementDef], id: &str) -> (&'a asbuilt::element::Pier, &'a [String]) {
    match set.iter().find(|e| e.id == id) {
        Some(e) => match &e.geometry {
            Geometry::Pier(p) => (p, &e.quality.warnings),
            _ => panic!("{id} is no pier"),
        },
        None => panic!("no {id}"),
    }
}

#[test]
fn a_pier_whose_corners_do_not_tell_their_radius_takes_the_other_piers() {
    let cfg = asbuilt::config::Fit::default();
    let sparse = scanned_end_pier(40.0, 1.0, Columns::Sparse { short: 0.0 }, 2);
    let alone = PierFitter { cfg: &cfg.pier, prior_fillet: None }.fit(&Points::from_world(&sparse), 2).expect("fits");
    let Geometry::Pier(p) = &alone[0].geometry else { panic!("pier") };
    // Alone, the corners fit every radius up to where the columns begin: none is told, and the hidden
    // face lies where the side columns end, a fillet radius short.
    assert_eq!(p.told_fillet, None);
    let short = hidden_face_error(p, 40.0, 1.0);
    assert!((short + END_PIER.2).abs() < 0.01, "alone, the hidden face lies {:.1} mm out", short * 1e3);

    let set = fit_piers_together(vec![("pier_1", scanned_end_pier(0.0, 1.0, Columns::Dense, 1)), ("pier_2", sparse)]);
    let told = pier_of(&set, "pier_1").0.told_fillet.expect("the dense pier's corners tell their radius");
    assert!((told - END_PIER.2).abs() < 0.005, "told {:.1} mm", told * 1e3);
    let (p2, warnings) = pier_of(&set, "pier_2");
    let e = hidden_face_error(p2, 40.0, 1.0);
    eprintln!("hidden face: alone {:.1} mm, with the other pier's radius {:.1} mm", short * 1e3, e * 1e3);
    assert!(e.abs() < 0.006, "with the other pier's radius, the hidden face lies {:.1} mm out", e * 1e3);
    assert!(warnings.iter().any(|w| w.contains("other piers")), "the borrowed radius is named in the warnings");
}

#[test]
fn an_end_pier_seen_short_of_its_abutment_face_is_as_thick_as_its_mirror() {
    // The end piers of the two ends turn their abutment faces away from each other, 80 m apart. The
    // near one's side columns reach the hidden corners; the far one's stop 0.27 m before them.
    let cfg = asbuilt::config::Fit::default();
    let short = scanned_end_pier(-40.0, -1.0, Columns::Sparse { short: 0.27 }, 4);
    let alone = PierFitter { cfg: &cfg.pier, prior_fillet: Some(END_PIER.2) }
        .fit(&Points::from_world(&short), 4)
        .expect("fits");
    let Geometry::Pier(p) = &alone[0].geometry else { panic!("pier") };
    let by_itself = hidden_face_error(p, -40.0, -1.0);
    assert!(by_itself < -0.25, "alone, the hidden face lies {:.1} mm out", by_itself * 1e3);

    let set = fit_piers_together(vec![
        ("pier_1", scanned_end_pier(-40.0, -1.0, Columns::Sparse { short: 0.27 }, 4)),
        ("pier_5", scanned_end_pier(40.0, 1.0, Columns::Sparse { short: 0.0 }, 5)),
        // A dense pier that tells the corner radius, facing as pier_1 does: no mirror of it.
        ("pier_3", scanned_end_pier(0.0, -1.0, Columns::Dense, 6)),
    ]);
    let (p1, warnings) = pier_of(&set, "pier_1");
    let e = hidden_face_error(p1, -40.0, -1.0);
    eprintln!("hidden face: alone {:.1} mm, beside its mirror {:.1} mm", by_itself * 1e3, e * 1e3);
    assert!(e.abs() < 0.006, "beside its mirror, the hidden face lies {:.1} mm out", e * 1e3);
    assert!(warnings.iter().any(|w| w.contains("pier_5")), "the mirror is named: {warnings:?}");
    let e5 = hidden_face_error(pier_of(&set, "pier_5").0, 40.0, 1.0);
    assert!(e5.abs() < 0.006, "the mirror's own hidden face lies {:.1} mm out", e5 * 1e3);
}
